#!/usr/bin/env python3
"""Build the airsusp FMUs into build/fmus/: the eight suspension FMUs of both kinds by default (``--only
NAME ...`` to choose, ``SprungBody`` among them; ``--out DIR``, ``--kind``). See airsusp_fmu/export/build.py."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # a fresh checkout works without installing

from airsusp_fmu.export.build import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
