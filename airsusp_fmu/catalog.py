"""The project's FMUs by name: model identifiers, kinds, and where a build puts them.

Plain data, read by every layer (the builder, the driver, the studies, the command
line), so that naming an FMU never needs the build code.
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["FMU_NAMES", "BODY_NAMES", "ALL_NAMES", "FMU_KINDS", "DEFAULT_OUT", "NATIVE_SUBDIR", "FMI3_SUBDIR",
           "fmu_path"]

#: the suspension FMUs, by model identifier: one-mass quarter-cars (Fig. 1 with its body), struts (no mass,
#: for a host that owns the masses) and two-mass quarter-cars (a wheel mass and a tyre spring)
FMU_NAMES = ("BPRQuarterCar", "FAVQuarterCar", "PassiveQuarterCar", "BPRStrut", "FAVStrut",
             "BPRQuarterCar2", "FAVQuarterCar2", "PassiveQuarterCar2")
#: FMUs for coupling a strut FMU in a toolchain (built on request: their interface is not a suspension's)
BODY_NAMES = ("SprungBody",)
ALL_NAMES = FMU_NAMES + BODY_NAMES
#: the kinds of a project FMU a model identifier can mean: the pythonfmu FMU (``<fmu_dir>/<Name>.fmu``)
#: or the native C FMU (``<fmu_dir>/native/<Name>.fmu``)
FMU_KINDS = ("python", "native")
#: where a build puts the FMUs unless told otherwise (relative to the working directory)
DEFAULT_OUT = Path("build") / "fmus"
#: the sub-folder of a build folder that holds the native kind
NATIVE_SUBDIR = "native"
#: the sub-folder of a build folder that holds the FMI 3.0 FMUs (native C, co-simulation)
FMI3_SUBDIR = "fmi3"


def fmu_path(folder: Path, name: str, kind: str) -> Path:
    """Where a build into ``folder`` puts the FMU ``name`` of ``kind``: ``"python"`` or ``"native"`` (FMI 2.0),
    or ``"fmi3"`` (the native model as an FMI 3.0 FMU)."""
    folder = Path(folder)
    sub = {"native": NATIVE_SUBDIR, "fmi3": FMI3_SUBDIR}.get(kind)
    return folder / sub / f"{name}.fmu" if sub else folder / f"{name}.fmu"
