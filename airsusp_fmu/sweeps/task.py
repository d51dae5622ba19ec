"""One sweep to run, as the executor (:mod:`~airsusp_fmu.sweeps.batch`) takes it: :class:`SweepTask`."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Sequence

from ..host.settings import DEFAULT_AMPLITUDE, DEFAULT_TOL, read_once
from .measure import MeasureSettings

__all__ = ["SweepTask"]


@dataclass
class SweepTask:
    """One sweep to run: an FMU (open, path or name), its frequencies [Hz] and settings.

    The fields mean what the arguments of :func:`airsusp_fmu.sweeps.sweep.sweep` of the same name do;
    :data:`airsusp_fmu.host.settings.SETTINGS` holds each setting's valid range. They are checked when the
    batch runs (:func:`~airsusp_fmu.sweeps.batch.run_sweeps`), every problem of every task at once.

    Parameters
    ----------
    fmu : FMU, path or str
        An open FMU, a ``.fmu`` file or a model identifier (resolved in the ``fmu_dir`` of
        :func:`~airsusp_fmu.sweeps.batch.run_sweeps`).
    frequencies : sequence of float [Hz]
        Each finite and > 0, each once; any iterable (a generator is read once).
    amplitude : float [m]
        Road (quarter-car) or extension (strut) amplitude, > 0; default 0.01 m (None: the default).
    method : {"stepped", "multisine"}
        Stepped sine, or one multisine run.
    start_values : mapping or parameter dataclass, optional
        FMU parameters by name (default: the FMU's own).
    output : str, optional
        The output measured; default ``z`` (quarter-car) or ``F_dyn`` (strut).
    steps_per_period : int, optional
        Communication steps per period, >= 64 (multisine: per period of the highest line); default 64 for
        an output whose derivative the FMU also outputs (``z`` with ``v``), else 256 (``F_dyn``).
    tol : float [1]
        Settle tolerance (estimated remaining transient relative to the response), 0 < tol <= 0.01;
        default 2e-5 (None: the default).
    label : str
        The result's label (:attr:`SweepResult.label`); default "".
    stiffness : bool
        A strut's dynamic stiffness K = -F_dyn/x [N/m] instead of F_dyn/x; default False.
    max_periods : int, optional
        Periods simulated at most per frequency (multisine: per run), >= 3; default 400 (stepped) or 20
        (multisine).
    extrapolate : bool
        Stepped sine: stop each frequency when its phasors extrapolated past the transient modes settle;
        default False.
    relative_tolerance : float [1], optional
        The FMU's nonlinear sub-step tolerance (``fmi2SetupExperiment``), 1e-12 to 1e-3; default None,
        the FMU's own.
    """

    fmu: Any
    frequencies: Sequence[float]
    amplitude: float = DEFAULT_AMPLITUDE
    method: str = "stepped"
    start_values: Any = None
    output: Optional[str] = None
    steps_per_period: Optional[int] = None
    tol: float = DEFAULT_TOL
    label: str = ""
    stiffness: bool = False
    max_periods: Optional[int] = None
    extrapolate: bool = False
    relative_tolerance: Optional[float] = None

    def __post_init__(self) -> None:
        self.frequencies = read_once(self.frequencies)     # checked, then measured: a generator read twice is empty
        # None means the default (driver.md): for these two, the default's value, which every later step reads
        if self.amplitude is None:
            self.amplitude = DEFAULT_AMPLITUDE
        if self.tol is None:
            self.tol = DEFAULT_TOL

    @property
    def settings(self) -> MeasureSettings:
        return MeasureSettings(amplitude=self.amplitude, steps_per_period=self.steps_per_period, tol=self.tol,
                               max_periods=self.max_periods, extrapolate=bool(self.extrapolate),
                               relative_tolerance=self.relative_tolerance)
