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

from .instance import (ASSEMBLIES, FMUDiscard, FMUError, FMUInstance, LogMessage, RefusedStartValueError,
                       STATUS_LABELS, UnknownOutputError)
from .locate import CorruptFMUError, FMUNotFoundError, UnsupportedFMUError, file_digest, resolve_fmu
from .simulation import simulate
from .start_values import (CheckedStartValues, SetFileError, StartValueError, load_set_file, params_class,
                           parse_assignments)
from .tables import write_csv

__all__ = ["FMU", "FMUError", "FMUDiscard", "FMUNotFoundError", "UnsupportedFMUError", "CorruptFMUError",
           "StartValueError", "RefusedStartValueError", "UnknownOutputError", "SetFileError", "CheckedStartValues",
           "LogMessage",
           "resolve_fmu", "load_set_file", "parse_assignments", "write_csv", "params_class", "file_digest",
           "STATUS_LABELS", "ASSEMBLIES"]


class FMU(FMUInstance):
    """An FMI 2.0 co-simulation FMU driven through fmpy's ``FMU2Slave``, one instance reused.

    The parameters (``fmu``, ``fmu_dir``, ``build``, ``debug_logging``, ``kind``) are those of
    :class:`~airsusp_fmu.host.instance.FMUInstance`; this class adds :meth:`simulate`.

    Examples
    --------
    >>> with FMU("BPRQuarterCar") as fmu:                               # doctest: +SKIP
    ...     out = fmu.simulate(roads.Sine(0.01, 1.5), duration=5.0, start_values={"R": 2e7})
    """

    def simulate(self, road, duration: float, step: Optional[float] = None, start_values: Any = None,
                 outputs: Optional[Sequence[str]] = None, max_subdivisions: int = 8,
                 progress: bool = False, engine: Optional[str] = None) -> np.ndarray:
        """Drive the FMU with a road (quarter-car) or an extension history (strut).

        See :func:`airsusp_fmu.host.simulation.simulate` (the parameters, the result and the errors).
        """
        return simulate(self, road, duration, step, start_values, outputs, max_subdivisions, progress, engine)
