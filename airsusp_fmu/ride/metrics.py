"""Ride comfort, road holding and working space of one simulated run.

:func:`ride_metrics` takes the trajectory a quarter-car FMU run returns (the
structured array of :meth:`airsusp_fmu.host.fmu.FMU.simulate`: ``time`` first,
then the road input pair ``u, du``, then the outputs) and gives a
:class:`RideMetrics`:

- comfort: the body acceleration ``a`` [m/s2] weighted by ISO 2631-1 Wk
  (:mod:`airsusp_fmu.ride.iso2631`), its weighted RMS ``a_w`` [m/s2], its vibration
  dose value ``vdv`` [m/s1.75] and its ``crest_factor`` [1];
- road holding (two-mass cars, which have a tyre): ``tyre_load_rms_ratio``
  [1], the RMS of the dynamic tyre load ``F_tyre`` over the static tyre load
  ``(M + m_u) g``, and ``lift_off_fraction`` [1], the share of the samples
  with the tyre off the road (``lift_off`` true, or a total tyre load of 0); None for a one-mass car;
- working space: ``stroke_rms`` and ``stroke_max`` [m], the RMS and the
  largest magnitude of the suspension stroke from static equilibrium.

Pure computation: no I/O, no plotting.
"""
from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, fields
from typing import Dict, Optional

import numpy as np

from . import iso2631
from ..physics.constants import G_ACC
from ..physics.errors import ParameterError, Violation
from ..physics.rules import raise_all, violation

__all__ = ["RideMetrics", "ride_metrics", "static_tyre_load", "short_record", "ShortRecordWarning", "KEYS", "UNITS",
           "TYRE_KEYS", "quarter_car_problem"]


class ShortRecordWarning(UserWarning):
    """The measured record is shorter than one period of the weighting's band limit f1: its a_w, VDV and crest
    factor are numbers of that record, not measures of the band ISO 2631-1 weights (0.4 Hz and up)."""


@dataclass(frozen=True)
class RideMetrics:
    """The ride metrics of one run (SI units; the tyre keys None for a car without a tyre).

    Attributes
    ----------
    a_w : float [m/s2]
        Wk-weighted RMS body acceleration (ISO 2631-1 6.2.1).
    vdv : float [m/s1.75]
        Fourth-power vibration dose value of the weighted body acceleration (ISO 2631-1 6.3.2).
    crest_factor : float or None [1]
        Peak of the weighted body acceleration over a_w (None for a run at rest, a_w = 0).
    tyre_load_rms_ratio : float or None [1]
        RMS dynamic tyre load over the static tyre load (M + m_u) g.
    stroke_rms : float [m]
        RMS suspension stroke from static equilibrium.
    stroke_max : float [m]
        Largest magnitude of the stroke.
    lift_off_fraction : float or None [1]
        Share of the samples with the tyre off the road.
    """

    a_w: float
    vdv: float
    crest_factor: Optional[float]
    tyre_load_rms_ratio: Optional[float]
    stroke_rms: float
    stroke_max: float
    lift_off_fraction: Optional[float]

    def to_json(self) -> Dict[str, Optional[float]]:
        """The metrics as one JSON-ready object: exactly the keys of :data:`KEYS` (None as null)."""
        return {k: (None if v is None else float(v)) for k, v in asdict(self).items()}


#: the metric names, in the order of a table or a JSON object
KEYS = tuple(f.name for f in fields(RideMetrics))
#: the unit of each metric
UNITS: Dict[str, str] = {"a_w": "m/s2", "vdv": "m/s1.75", "crest_factor": "1", "tyre_load_rms_ratio": "1",
                         "stroke_rms": "m", "stroke_max": "m", "lift_off_fraction": "1"}
#: the metrics only a car with a tyre has
TYRE_KEYS = ("tyre_load_rms_ratio", "lift_off_fraction")


def static_tyre_load(M: float, m_u: float, g: float = G_ACC) -> float:
    """The static tyre load ``(M + m_u) g`` [N] of a two-mass quarter-car (M, m_u [kg], g [m/s2])."""
    raise_all([violation("M", M, "kg", "positive"), violation("m_u", m_u, "kg", "positive"),
               violation("g", g, "m/s2", "positive")], "static tyre load")
    return (M + m_u) * g


#: the columns every run needs, and what for
_NEEDED = (("time", "the sample times"), ("a", "the body acceleration, for comfort"),
           ("stroke", "the suspension stroke, for working space"))


def quarter_car_problem(fmu) -> Optional[str]:
    """Why an open FMU cannot be ridden, else None: it lacks an output the metrics need (:data:`_NEEDED`), as a
    strut, which has no body, lacks ``a`` and ``stroke``. The message names the quarter-cars to drive instead."""
    from ..catalog import FMU_NAMES
    missing = [name for name, _ in _NEEDED[1:] if name not in fmu.outputs]
    if not missing:
        return None
    what = "a strut (inputs x, dx)" if fmu.assembly == "strut" else f"no quarter-car (inputs {', '.join(fmu.inputs)})"
    cars = [n for n in FMU_NAMES if "QuarterCar" in n]
    return (f"{fmu.name} is not a quarter-car: it is {what} and has no output {' or '.join(missing)}; the ride "
            f"metrics need a body acceleration a [m/s2] and a stroke [m]: drive a quarter-car FMU "
            f"({', '.join(cars)})")


def _column_problem(trajectory: np.ndarray, name: str, needed_for: str) -> Optional[Violation]:
    """The Violation of a column that is missing or has a value that is not finite, else None."""
    names = trajectory.dtype.names or ()
    if name not in names:
        return Violation("trajectory", f"columns {', '.join(names) or 'none'}", "", f"a column {name!r} ({needed_for})")
    x = np.asarray(trajectory[name], dtype=float)
    bad = np.flatnonzero(~np.isfinite(x))
    return Violation(f"{name}[{int(bad[0])}]", float(x[bad[0]]), "", "finite") if bad.size else None


def _sample_rate_problem(time: np.ndarray) -> Optional[Violation]:
    """The Violation of a time grid that is not uniform with at least two points (relative spread of the
    steps <= 1e-6), else None."""
    if time.size < 2:
        return Violation("trajectory", f"{time.size} row(s)", "", "at least two rows")
    dt = np.diff(time)
    h = float(np.mean(dt))
    problem = violation("time step", h, "s", "positive")
    if problem is not None:
        return problem
    spread = float(np.max(np.abs(dt - h)) / h)
    if spread > 1e-6:
        return Violation("time step spread", spread, "1", "<= 1e-6 of the mean step (the weighting needs uniform "
                                                          "samples)")
    return None


def _problems(trajectory, static_load, weighting: str, method: str, skip) -> list:
    """Every problem of :func:`ride_metrics`'s arguments at once (None where there is none)."""
    if not (isinstance(trajectory, np.ndarray) and trajectory.dtype.names):
        raise TypeError(f"trajectory = an object of type {type(trajectory).__name__}: ride metrics take a "
                        "structured ndarray with named columns, as FMU.simulate returns")
    problems = [_column_problem(trajectory, name, why) for name, why in _NEEDED]
    if problems[0] is None:
        problems.append(_sample_rate_problem(np.asarray(trajectory["time"], dtype=float)))
    if weighting not in iso2631.WEIGHTINGS:
        problems.append(Violation("weighting", weighting, "", f"one of {', '.join(iso2631.WEIGHTINGS)}"))
    if method not in iso2631.METHODS:
        problems.append(Violation("method", method, "", f"one of {', '.join(iso2631.METHODS)}"))
    problems.append(violation("skip", skip, "s", "nonneg"))
    if "F_tyre" in trajectory.dtype.names:
        problems.append(_column_problem(trajectory, "F_tyre", "the dynamic tyre load"))
        problems.append(violation("static_load", static_load, "N", "positive",
                                  note="the static tyre load (M + m_u) g, needed with a tyre"))
    if "lift_off" in trajectory.dtype.names:
        problems.append(_column_problem(trajectory, "lift_off", "the tyre's lift-off flag"))
    return problems


def short_record(length: float, weighting: str = "Wk") -> Optional[str]:
    """Why a measured record spanning ``length`` [s] (its last time less its first) is too short for
    ``weighting``'s measures, else None.

    The band limiting's high pass at f1 (0.4 Hz for Wk and Wd) is the lowest frequency the weighting passes:
    a record shorter than its period 1 / f1 (2.5 s) holds less than one cycle of it, and its start-up from rest
    is most of the record.
    """
    f1 = iso2631.WEIGHTINGS[weighting].f1
    if length >= 1.0 / f1:
        return None
    return (f"the measured record is {length:.6g} s, shorter than one period (1 / f1 = {1.0 / f1:g} s) of the "
            f"{weighting} weighting's {f1:g} Hz band limit: its a_w, vdv and crest_factor are not ISO 2631-1 "
            f"measures of that band; drive at least {1.0 / f1:g} s past the skipped start")


def _airborne(trajectory: np.ndarray, tyre: np.ndarray, load: float) -> np.ndarray:
    """True where the tyre is off the road: the ``lift_off`` column where recorded, else where the
    dynamic tyre load is the static load's negative (a total tyre load of zero, to rounding)."""
    if "lift_off" in (trajectory.dtype.names or ()):
        return np.asarray(trajectory["lift_off"], dtype=float) != 0.0
    return tyre + load <= 1e-9 * load


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x)))


def ride_metrics(trajectory: np.ndarray, static_load: Optional[float] = None, weighting: str = "Wk",
                 method: str = "iir", skip: float = 0.0) -> RideMetrics:
    """The ride metrics of one run.

    Parameters
    ----------
    trajectory : structured ndarray
        A quarter-car run (:meth:`airsusp_fmu.host.fmu.FMU.simulate`) on a uniform
        time grid, with the columns ``time`` [s], ``a`` [m/s2] and ``stroke`` [m],
        and for a two-mass car ``F_tyre`` [N] (and ``lift_off``, else the
        tyre is off the road where ``F_tyre`` = -static_load); it starts at
        static equilibrium (the road at 0), as the IIR weighting starts from rest.
    static_load : float [N], optional
        The static tyre load (M + m_u) g (:func:`static_tyre_load`); required
        when the trajectory has ``F_tyre``.
    weighting, method : str
        Passed to :func:`airsusp_fmu.ride.iso2631.weight` (``"Wk"``, ``"iir"``: the
        trajectory's sample rate must exceed 200 Hz; ``"fft"`` takes any).
    skip : float [s]
        Time at the start left out of every measure (the weighting still runs
        over it): for a record that does not start at rest. 0 for a run from
        static equilibrium; less than the record's length.

    Returns
    -------
    RideMetrics

    Warns
    -----
    ShortRecordWarning
        The measured record (after ``skip``) spans less than one period of the weighting's band limit,
        1 / f1 = 2.5 s (:func:`short_record`).
    """
    raise_all(_problems(trajectory, static_load, weighting, method, skip), "ride metrics")
    time, a, stroke = (np.asarray(trajectory[n], dtype=float) for n, _ in _NEEDED)
    fs, skip = 1.0 / float(np.mean(np.diff(time))), float(skip)
    keep = time - time[0] >= skip - 1e-9 / fs
    if np.count_nonzero(keep) < 2:
        raise ParameterError([Violation("skip", skip, "s", f"shorter than the record, {time[-1] - time[0]!r} s, "
                                        "by at least one step")], "ride metrics")
    a_w = iso2631.weight(a, fs, weighting, method)[keep]   # refuses a rate its method cannot weight
    short = short_record(float(time[keep][-1] - time[keep][0]), weighting)
    if short is not None:                 # warned only for a record that is measured
        warnings.warn(short, ShortRecordWarning, stacklevel=2)
    stroke = stroke[keep]
    rms = iso2631.weighted_rms(a_w)
    crest = iso2631.crest_factor(a_w) if rms > 0.0 else None  # a run at rest has no crest factor
    tyre_ratio = lift_off = None
    if "F_tyre" in trajectory.dtype.names:
        load = float(static_load)
        tyre = np.asarray(trajectory["F_tyre"], dtype=float)
        tyre_ratio = _rms(tyre[keep]) / load
        lift_off = float(np.mean(_airborne(trajectory, tyre, load)[keep]))
    return RideMetrics(a_w=rms, vdv=iso2631.vibration_dose_value(a_w, fs), crest_factor=crest,
                       tyre_load_rms_ratio=tyre_ratio, stroke_rms=_rms(stroke),
                       stroke_max=float(np.max(np.abs(stroke))), lift_off_fraction=lift_off)
