"""One ride run: a quarter-car FMU driven over a road, and the ride metrics of what it measured.

:func:`run_ride` is the ``airsusp-fmu ride`` command's run and each run of
:func:`~airsusp_fmu.ride.compare.compare`; :func:`ride_history` returns the time history with the metrics.
"""
from __future__ import annotations

import os
from typing import Any, Mapping, Optional, Sequence, Tuple

from ..physics.constants import G_ACC
from .metrics import RideMetrics, quarter_car_problem, ride_metrics, static_tyre_load

__all__ = ["run_ride", "ride_history", "RIDE_STEP", "RIDE_OUTPUTS"]

#: the outputs a ride run records: body acceleration, stroke and, with a tyre, the dynamic tyre load
RIDE_OUTPUTS = ("a", "stroke", "F_tyre")


def _static_load(fmu, start_values: Mapping[str, Any]) -> Optional[float]:
    """(M + m_u) g [N] for a car with a tyre (an ``F_tyre`` output), else None."""
    if "F_tyre" not in fmu.outputs:
        return None
    values = dict(fmu.default_start_values())
    values.update(start_values)
    return static_tyre_load(float(values["M"]), float(values["m_u"]), float(values.get("g", G_ACC)))


#: the longest communication step of a ride run [s]: 1 kHz, well above the 200 Hz the ISO 2631-1 Wk weighting's
#: IIR filter needs (twice its band limit f2 = 100 Hz)
RIDE_STEP = 1e-3


def run_ride(fmu, road, duration: float, start_values: Optional[Mapping[str, Any]] = None,
             progress: bool = False, engine: Optional[str] = None, step: Optional[float] = None,
             relative_tolerance: Optional[float] = None) -> RideMetrics:
    """Drive a quarter-car FMU over ``road`` for ``duration`` [s] and return its ride metrics.

    Parameters
    ----------
    fmu : FMU, path or str
        An open quarter-car FMU, or its path or model identifier (then opened and closed here).
    road : Road
        The road profile: a road of :mod:`airsusp_fmu.host.roads` (:class:`~airsusp_fmu.host.roads.ISO8608Road`,
        ``CSVRoad``, ...) or any object with methods ``u(t)`` [m] and ``du(t)`` [m/s].
    duration : float [s]
        Simulated time from 0, > 0.
    start_values : mapping, optional
        FMU parameters by name (checked against the FMU: unknown names and values outside min/max are
        errors); default None, the FMU's own. The static tyre load of the lift-off metrics is taken from
        them (``M``, ``m_u``, ``g``).
    progress : bool
        A tqdm progress bar over the steps (of a run in Python; default False).
    engine : {"c", "python"} or None
        Where the run steps (:func:`airsusp_fmu.host.simulation.simulate`); None (the default): the C
        stepping engine where it builds, else Python.
    step : float [s], optional
        The communication step; default the road's own (``road.step_for(duration, RIDE_STEP)``), at most
        :data:`RIDE_STEP` (1 ms; a CSV road's longer grid step is divided evenly, so its samples stay on the
        grid).
    relative_tolerance : float [1], optional
        The FMU's nonlinear sub-step tolerance (as :func:`~airsusp_fmu.host.simulation.simulate`); None (the
        default): the FMU's own.

    Returns
    -------
    RideMetrics
        The metrics of :func:`airsusp_fmu.ride.metrics.ride_metrics` for the run.

    Raises
    ------
    UnsupportedFMUError
        Before any run: an FMU without a body acceleration ``a`` and a ``stroke`` (a strut: ride metrics
        need a quarter-car).
    StartValueError, FMUError
        The driver's errors (bad start values, an FMU that stops the run), as they are.
    """
    return ride_history(fmu, road, duration, start_values, progress, engine=engine, step=step,
                        relative_tolerance=relative_tolerance)[1]


def ride_history(fmu, road, duration: float, start_values: Optional[Mapping[str, Any]] = None,
                 progress: bool = False, outputs: Sequence[str] = (), engine: Optional[str] = None,
                 step: Optional[float] = None, relative_tolerance: Optional[float] = None
                 ) -> Tuple[Any, RideMetrics]:
    """:func:`run_ride` with the time history it measured: ``(data, metrics)``, ``data`` the driver's
    structured array of the outputs the metrics need, then ``outputs``."""
    if isinstance(fmu, (str, os.PathLike)):
        from ..host.fmu import FMU
        with FMU(fmu) as opened:
            return ride_history(opened, road, duration, start_values, progress, outputs, engine, step,
                                relative_tolerance)
    from ..host.locate import UnsupportedFMUError
    from ..host.simulation import as_road
    if quarter_car_problem(fmu) is not None:    # a strut: the run would measure nothing
        raise UnsupportedFMUError(quarter_car_problem(fmu))
    values = dict(start_values or {})
    # only the Real outputs the metrics need (lift-off follows from F_tyre: a total tyre load of 0)
    needed = [o for o in RIDE_OUTPUTS if o in fmu.outputs]
    needed += [o for o in outputs if o not in needed]
    road = as_road(road)
    defaulted = step is None
    if defaulted:                   # the road's own step, divided evenly below RIDE_STEP (a CSV's samples stay on it)
        step = road.step_for(duration, RIDE_STEP)
    data = fmu.simulate(road, duration, step=step, start_values=values or None, outputs=needed, progress=progress,
                        engine=engine, relative_tolerance=relative_tolerance)
    if defaulted:
        road.check_grid(data["time"])
    return data, ride_metrics(data, static_load=_static_load(fmu, values))
