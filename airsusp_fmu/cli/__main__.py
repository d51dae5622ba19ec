"""``python -m airsusp_fmu.cli`` is ``airsusp-fmu``."""
import sys

from .main import main

sys.exit(main())
