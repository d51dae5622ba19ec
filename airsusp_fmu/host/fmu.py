"""The driver's FMU: open by path or by name, set start values by name, step, simulate a road.

Everything else in the driver (roads, sweeps, batches, the CLI) talks to an FMU
through :class:`FMU`. It is assembled from three layers, cut where FMPy cuts:

- :mod:`airsusp_fmu.host.start_values`: start values as pure functions of the
  model description (typing, checks, set files, ``NAME=VALUE`` parsing);
- :mod:`airsusp_fmu.host.instance`: the instance (life cycle, the one FMI status
  check, raw I/O, states);
- :mod:`airsusp_fmu.host.simulation`: driving an instance with a road.

:mod:`airsusp_fmu.host.locate` finds the file (:func:`resolve_fmu`, the one way
from a path or a model identifier to an FMU). Results of :meth:`FMU.simulate`
are numpy structured arrays, ``time`` first; :func:`write_csv` exports them.
"""
from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from .exchange import ME_SOLVER, MEInstance
from .exchange3 import ME3Instance
from .instance3 import FMU3Instance
from .instance import (ASSEMBLIES, FMUDiscard, FMUError, FMUInstance, LogMessage, RefusedStartValueError,
                       STATUS_LABELS, UnknownOutputError)
from .locate import (INTERFACES, CorruptFMUError, FMUNotFoundError, IncompleteFMUError, UnsupportedFMUError, file_digest, interfaces_of, read_description, resolve_fmu)
from .simulation import simulate
from .start_values import (CheckedStartValues, SetFileError, StartValueError, load_set_file, params_class,
                           parse_assignments)
from .tables import write_csv

__all__ = ["FMU", "FMUError", "FMUDiscard", "FMUNotFoundError", "UnsupportedFMUError", "CorruptFMUError", "IncompleteFMUError",
           "StartValueError", "RefusedStartValueError", "UnknownOutputError", "SetFileError", "CheckedStartValues",
           "LogMessage",
           "resolve_fmu", "load_set_file", "parse_assignments", "write_csv", "params_class", "file_digest",
           "STATUS_LABELS", "ASSEMBLIES", "INTERFACES", "ME_SOLVER", "fmu_class"]


class FMU(FMUInstance):
    """An FMU the driver runs: FMI 2.0 co-simulation, FMI 2.0 Model Exchange or FMI 3.0 co-simulation.

    The parameters ``fmu``, ``fmu_dir``, ``build``, ``debug_logging``, ``kind`` and ``max_unzipped_size``
    are those of :class:`~airsusp_fmu.host.instance.FMUInstance`; this class adds :meth:`simulate` and two:

    Parameters
    ----------
    fmi : {"2", "3"} or None
        For a model identifier, the FMI version (``"3"``: ``fmu_dir/fmi3/<Name>.fmu``, native kind); a
        path's own ``fmiVersion`` decides for a path.
    interface : {"cs", "me"} or None
        Co-simulation (fmpy's ``FMU2Slave`` calls, or FMI 3.0's) or Model Exchange, integrated by fmpy's
        CVode (:data:`ME_SOLVER`, :mod:`airsusp_fmu.host.exchange`). Default: co-simulation where the FMU
        declares it. An FMU without the interface asked is an :class:`UnsupportedFMUError` (one line).

    The object is an instance of the class that drives that version and interface (:func:`fmu_class`),
    so ``isinstance(fmu, FMU)`` holds for each.

    Examples
    --------
    >>> with FMU("BPRQuarterCar") as fmu:                               # doctest: +SKIP
    ...     out = fmu.simulate(roads.Sine(0.01, 1.5), duration=5.0, start_values={"R": 2e7})
    >>> FMU("BPRQuarterCar", kind="native", interface="me")          # doctest: +SKIP
    >>> FMU("BPRQuarterCar", kind="native", fmi=3)                   # doctest: +SKIP
    """

    def __new__(cls, fmu=None, fmu_dir=None, build: bool = True, debug_logging: bool = False, kind: str = "python",
                max_unzipped_size=None, fmi=None, interface: Optional[str] = None):
        if cls is FMU:
            cls = fmu_class(resolve_fmu(fmu, fmu_dir, build, kind=kind, max_unzipped_size=max_unzipped_size,
                                        fmi=fmi), interface, max_unzipped_size)
        return object.__new__(cls)

    def __init__(self, fmu, fmu_dir=None, build: bool = True, debug_logging: bool = False, kind: str = "python",
                 max_unzipped_size=None, fmi=None, interface: Optional[str] = None):
        super().__init__(fmu, fmu_dir, build, debug_logging, kind, max_unzipped_size, fmi)

    def simulate(self, road, duration: float, step: Optional[float] = None, start_values: Any = None,
                 outputs: Optional[Sequence[str]] = None, max_subdivisions: int = 8,
                 progress: bool = False, engine: Optional[str] = None,
                 relative_tolerance: Optional[float] = None) -> np.ndarray:
        """Drive the FMU with a road (quarter-car) or an extension history (strut).

        See :func:`airsusp_fmu.host.simulation.simulate` (the parameters, the result and the errors).
        """
        return simulate(self, road, duration, step, start_values, outputs, max_subdivisions, progress, engine,
                        relative_tolerance)


class _FMU2ME(MEInstance, FMU):
    """FMI 2.0 Model Exchange, through fmpy's CVode."""


class _FMU3(FMU3Instance, FMU):
    """FMI 3.0 co-simulation."""


class _FMU3ME(ME3Instance, FMU):
    """FMI 3.0 Model Exchange, through fmpy's CVode (the FMI 2.0 Model Exchange loop)."""


def fmu_class(path, interface: Optional[str] = None, max_unzipped_size=None) -> type:
    """The :class:`FMU` class that drives the FMU file at ``path`` through ``interface`` (None: co-simulation
    where declared, else Model Exchange).

    Raises
    ------
    UnsupportedFMUError
        An interface that is not ``cs`` or ``me`` or one the FMU does not declare; each in one line.
    """
    if interface is not None and interface not in INTERFACES:
        raise UnsupportedFMUError(f"interface = {interface!r}: give one of {', '.join(INTERFACES)}")
    md = read_description(path, max_unzipped_size, interface)
    have = interfaces_of(md)
    interface = interface or (have[0] if have else "cs")
    version = md.fmiVersion
    return {("2.0", "cs"): FMU, ("2.0", "me"): _FMU2ME, ("3.0", "cs"): _FMU3,
            ("3.0", "me"): _FMU3ME}.get((version, interface), FMU)
