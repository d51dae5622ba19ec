"""Model Exchange in the C engine: fmpy's CVode with the right-hand side in C (``exchange.c``).

:func:`simulate_me` is :meth:`~airsusp_fmu.host.exchange.MEInstance.integrate` as ``simulate`` drives it
(initialize, the inputs at the first point, the outputs there, then every communication point), run in one
C call: the same CVode (the SUNDIALS 7 libraries fmpy ships, :func:`cvode_libraries`), the same settings
(BDF, dense Newton, ``rtol``, absolute tolerances rtol times the FMU's nominals, 100000 steps per output
point), the same road inside every right-hand side and root function (the cubic Hermite interpolant of
:func:`~airsusp_fmu.host.simulation.hermite_road`, computed in C by the same formula), the same event
handling and the same FMU calls in the same order. Each right-hand side costs the FMU's own work and
no Python; the result equals the Python path's to rounding (tested at 1e-9 of each output's peak).

The engine's stepped units (stepped sines, ``Engine.stepped``) run a Model Exchange instance as
``MEInstance.run_steps`` does (:func:`configure`): each step's input ``u_k + du_k (t - t_k)``, CVode restarted
at the step's start and stopped at its end.

A failure is the Python path's: :func:`me_error` builds the same :class:`~airsusp_fmu.host.status.FMUError`
(function, status, context, and the FMU's messages since the previous failure) from what the engine kept.
"""
from __future__ import annotations

import ctypes
import threading
from pathlib import Path
from typing import Any, List, Mapping, Sequence, Tuple

import numpy as np

from ..status import FMUError, raise_for_status
from ...physics.errors import format_number
from .build import EngineUnavailableError

__all__ = ["simulate_me", "configure", "stepped_result", "me_error", "load_cvode", "cvode_libraries", "MAX_STEPS", "MAX_EVENTS", "MEStats"]

#: CVode's maxNumSteps per output point, as MEInstance's solver has it
MAX_STEPS = 100000
#: the event times a run keeps (its stats count every event)
MAX_EVENTS = 10000

#: fmpy's SUNDIALS libraries, in the order they load (each needs the ones before)
_SUNDIALS = ("sundials_core", "sundials_nvecserial", "sundials_sunmatrixdense", "sundials_sunlinsoldense",
             "sundials_cvode")

#: the failure contexts of engine.h (ENG_ME_*)
PLAIN, AT_TIME, TERMINATED, CVODE, INITIALIZATION = range(5)

_dp = ctypes.POINTER(ctypes.c_double)
_LOCK = threading.Lock()


class _Settings(ctypes.Structure):
    _fields_ = [("nx", ctypes.c_size_t), ("nz", ctypes.c_size_t), ("rtol", ctypes.c_double),
                ("max_steps", ctypes.c_long), ("max_events", ctypes.c_long), ("event_times", _dp)]


class MEStats(ctypes.Structure):
    """A run's counts (``steps`` CVode took, ``rhs_calls``, ``root_calls``, ``events``) and its failure record;
    ``event_times`` [s] (set by :func:`simulate_me`): the times of the first :data:`MAX_EVENTS` events."""

    _fields_ = [("done", ctypes.c_long), ("steps", ctypes.c_long), ("rhs_calls", ctypes.c_long),
                ("root_calls", ctypes.c_long), ("events", ctypes.c_long), ("time", ctypes.c_double),
                ("context", ctypes.c_int), ("cv_flag", ctypes.c_int), ("cv_code", ctypes.c_int),
                ("cv_function", ctypes.c_char * 64), ("cv_file", ctypes.c_char * 256),
                ("cv_message", ctypes.c_char * 512)]


def cvode_libraries() -> List[Path]:
    """The SUNDIALS shared libraries fmpy ships for this platform (``fmpy.sundials.libraries``), in load order.

    Raises
    ------
    EngineUnavailableError
        fmpy's SUNDIALS does not load here (its import fails).
    """
    try:
        from fmpy import sharedLibraryExtension
        from fmpy.sundials import libraries
    except Exception as exc:  # noqa: BLE001 - any failure to load fmpy's SUNDIALS means: no engine here
        raise EngineUnavailableError(f"the C engine's Model Exchange run needs fmpy's SUNDIALS libraries, which "
                                     f"do not load here ({exc}); engine='python' integrates in Python") from None
    return [Path(libraries.library_dir) / f"{name}{sharedLibraryExtension}" for name in _SUNDIALS]


def load_cvode(lib: ctypes.CDLL) -> None:
    """Bind the engine's Model Exchange run to fmpy's CVode (once per process).

    Raises
    ------
    EngineUnavailableError
        fmpy's SUNDIALS libraries do not load, lack a function, or are not SUNDIALS 7.
    """
    with _LOCK:
        if getattr(lib, "_airsusp_cvode", False):
            return
        paths = (ctypes.c_char_p * len(_SUNDIALS))(*[str(p).encode() for p in cvode_libraries()])
        err = ctypes.create_string_buffer(1024)
        fn = lib.eng_cvode_load
        fn.restype, fn.argtypes = ctypes.c_int, [ctypes.POINTER(ctypes.c_char_p), ctypes.c_char_p, ctypes.c_size_t]
        if fn(paths, err, len(err)) != 0:
            raise EngineUnavailableError(f"the C engine's Model Exchange run: {err.value.decode('utf-8', 'replace')}; "
                                         f"engine='python' integrates in Python")
        run = lib.eng_me_simulate
        run.restype = ctypes.c_int
        run.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(_Settings), ctypes.c_void_p, ctypes.c_long,
                        _dp, _dp, _dp, _dp, ctypes.POINTER(MEStats)]
        lib.eng_me_configure.restype, lib.eng_me_configure.argtypes = None, [ctypes.c_void_p, ctypes.POINTER(_Settings)]
        lib.eng_me_result.restype, lib.eng_me_result.argtypes = ctypes.POINTER(MEStats), [ctypes.c_void_p]
        lib._airsusp_cvode = True


def _settings(eng, rtol: float, events=None) -> _Settings:
    md = eng.fmu.model_description
    return _Settings(md.numberOfContinuousStates, md.numberOfEventIndicators, float(rtol), MAX_STEPS,
                     0 if events is None else events.size, None if events is None else events.ctypes.data_as(_dp))


def configure(eng) -> None:
    """Give a Model Exchange engine its instance's CVode settings for the stepped units (``eng.stepped``,
    ``eng.simulate``: ``MEInstance.run_steps`` step by step), the tolerance the instance has now."""
    eng.lib.eng_me_configure(eng.handle, ctypes.byref(_settings(eng, eng.fmu.rtol)))


def stepped_result(eng) -> MEStats:
    """The last stepped unit's counts and failure record (a copy)."""
    out = MEStats()
    ctypes.memmove(ctypes.byref(out), eng.lib.eng_me_result(eng.handle), ctypes.sizeof(MEStats))
    return out


def simulate_me(eng, values: Mapping[str, Any], inputs: Sequence[str], outputs: Sequence[str], rtol: float,
                times: np.ndarray, w: np.ndarray, dw: np.ndarray) -> Tuple[np.ndarray, int, MEStats]:
    """A Model Exchange run over the road sampled at ``times`` [s] (an equal-step grid from the start):
    ``w`` [m] and ``dw`` [m/s] its values and rates there, ``rtol`` [1] CVode's relative tolerance.

    Returns
    -------
    rows : ndarray, shape (len(times), len(outputs))
        The outputs at ``times`` (NaN from the first row not reached).
    status : int
        0, or the FMI status of the failure (:func:`me_error` makes its exception).
    stats : MEStats
        The run's counts and failure record.
    """
    start, keep_s = eng.start(values)
    io, order, keep_io = eng.io(inputs, outputs)
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (times, w, dw)]
    n = arrays[0].size - 1
    rows = np.full((n + 1, len(order)), np.nan)
    events = np.zeros(MAX_EVENTS)
    settings = _settings(eng, rtol, events)
    stats = MEStats()
    status = eng.lib.eng_me_simulate(eng.handle, ctypes.byref(start), ctypes.byref(settings), ctypes.byref(io), n,
                                     *[a.ctypes.data_as(_dp) for a in arrays], rows.ctypes.data_as(_dp),
                                     ctypes.byref(stats))
    del keep_s, keep_io
    stats.event_times = events[:min(stats.events, MAX_EVENTS)]
    return rows[:, [order.index(o) for o in outputs]], int(status), stats


def me_error(eng, stats: MEStats) -> FMUError:
    """The exception of a Model Exchange run's failure after initialization, as ``MEInstance.integrate`` or
    ``run_steps`` raise it (``Engine.error`` calls this; a failure in initialization it words itself)."""
    status, function, t, _ = eng.failure()
    context = {PLAIN: "", TERMINATED: f"the FMU asked to terminate at t = {format_number(t)} s"}.get(
        stats.context, f"t = {format_number(t)} s")
    if stats.context == CVODE:
        detail = (f"CVode error (code {stats.cv_code}) in module {stats.cv_function.decode()}, function "
                  f"{stats.cv_file.decode()}: {stats.cv_message.decode('utf-8', 'replace')}")
        context = f"CVode failed after t = {format_number(t)} s: {detail}"
    try:
        raise_for_status(eng.fmu.name, status, function, eng.taken_log(), context)
    except FMUError as exc:
        return exc
    return FMUError(eng.fmu.name, function, status, eng.taken_log(), context)
