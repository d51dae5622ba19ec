#!/usr/bin/env python3
"""Build the airsusp FMUs into build/fmus/ (``--out DIR`` to choose): every suspension FMU that
airsusp_fmu/catalog.py names in FMU_NAMES (one-mass quarter-cars, struts, two-mass quarter-cars), each as a
pythonfmu FMU (build/fmus/NAME.fmu), a native C FMU (build/fmus/native/NAME.fmu) and the native model as an
FMI 3.0 FMU (build/fmus/fmi3/NAME.fmu; ``--fmi 2|3|all``); ``--help`` gives the count. See
airsusp_fmu/export/build.py."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # a fresh checkout works without installing

from airsusp_fmu.export.build import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
