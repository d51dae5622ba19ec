"""airsusp-fmu: the BPR and FAV pneumatic suspensions of Quaglia, Scopesi and Franco as FMI 2.0 FMUs.

Importing the package is cheap: heavy modules (numpy, fmpy, matplotlib) load
only when their submodule is imported.
"""
from .physics import __version__

__all__ = ["__version__"]
