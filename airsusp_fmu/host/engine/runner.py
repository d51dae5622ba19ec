"""The stepping engine's instances, typed: :class:`Engine` runs one FMU's stepped sines and road runs in C.

An :class:`Engine` belongs to one :class:`~airsusp_fmu.host.instance.FMUInstance` (:func:`engine_for`):
it loads the same extracted binary (``dlopen``; the archive was checked when the instance read it)
and makes an FMI instance of its own, with the engine's own logger, reset before every frequency or
run. A failure comes back as the status, the FMI function and the time, with what the FMU logged;
:meth:`Engine.error` turns it into the :class:`~airsusp_fmu.host.status.FMUError` (or
:class:`~airsusp_fmu.host.status.RefusedStartValueError`) the Python path raises for the same failure.
"""
from __future__ import annotations

import atexit
import ctypes
import weakref
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..instance import FMUInstance
from ..locate import extract
from ..start_values import violations_in_log
from ..status import DeferredInterrupt, FMUError, LogMessage, RefusedStartValueError, raise_for_status
from ...physics.errors import format_number
from .build import EngineUnavailableError, engine_library

__all__ = ["Engine", "engine_for", "POINT_FIELDS"]

_u32p, _dp, _ip = ctypes.POINTER(ctypes.c_uint32), ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)


class _Start(ctypes.Structure):
    _fields_ = [("tolerance_defined", ctypes.c_int), ("tolerance", ctypes.c_double),
                ("n_real", ctypes.c_size_t), ("vr_real", _u32p), ("real", _dp),
                ("n_integer", ctypes.c_size_t), ("vr_integer", _u32p), ("integer", _ip),
                ("n_boolean", ctypes.c_size_t), ("vr_boolean", _u32p), ("boolean", _ip),
                ("n_string", ctypes.c_size_t), ("vr_string", _u32p), ("string", ctypes.POINTER(ctypes.c_char_p))]


class _IO(ctypes.Structure):
    _fields_ = [("vr_in", ctypes.c_uint32 * 2), ("n_real", ctypes.c_size_t), ("vr_real", _u32p),
                ("n_boolean", ctypes.c_size_t), ("vr_boolean", _u32p)]


class _Stepped(ctypes.Structure):
    _fields_ = [("amplitude", ctypes.c_double), ("tol", ctypes.c_double), ("min_periods", ctypes.c_int),
                ("confirm", ctypes.c_int), ("max_periods", ctypes.c_int), ("retries", ctypes.c_int),
                ("derivative", ctypes.c_int), ("extrapolate", ctypes.c_int), ("lift_off", ctypes.c_int)]


class _Point(ctypes.Structure):
    _fields_ = [("H_re", ctypes.c_double), ("H_im", ctypes.c_double), ("settle", ctypes.c_double),
                ("theta", ctypes.c_double), ("converged", ctypes.c_int), ("periods", ctypes.c_int),
                ("N", ctypes.c_int), ("status", ctypes.c_int), ("lifted", ctypes.c_int)]


#: the numpy view of the engine's per-frequency results
POINT_DTYPE = np.dtype([("H_re", "f8"), ("H_im", "f8"), ("settle", "f8"), ("theta", "f8"), ("converged", "i4"),
                        ("periods", "i4"), ("N", "i4"), ("status", "i4"), ("lifted", "i4")], align=True)
POINT_FIELDS = POINT_DTYPE.names
assert POINT_DTYPE.itemsize == ctypes.sizeof(_Point)

_PROTOTYPES = {
    "eng_open": (ctypes.c_void_p, [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_int,
                                   ctypes.c_int, ctypes.c_char_p, ctypes.c_size_t]),
    "eng_close": (None, [ctypes.c_void_p]),
    "eng_log_count": (ctypes.c_long, [ctypes.c_void_p]),
    "eng_log_message": (ctypes.c_char_p, [ctypes.c_void_p, ctypes.c_long, _ip, ctypes.POINTER(ctypes.c_char_p)]),
    "eng_log_at": (ctypes.c_char_p, [ctypes.c_void_p, ctypes.c_long, _ip, ctypes.POINTER(ctypes.c_char_p)]),
    "eng_log_taken": (None, [ctypes.c_void_p, ctypes.POINTER(ctypes.c_long), ctypes.POINTER(ctypes.c_long)]),
    "eng_failed_function": (ctypes.c_char_p, [ctypes.c_void_p]),
    "eng_failed_status": (ctypes.c_int, [ctypes.c_void_p]),
    "eng_failed_time": (ctypes.c_double, [ctypes.c_void_p]),
    "eng_stop_flag": (ctypes.c_void_p, [ctypes.c_void_p]),
    "eng_failed_step": (ctypes.c_long, [ctypes.c_void_p]),
    "eng_stepped": (ctypes.c_long, [ctypes.c_void_p, ctypes.POINTER(_Start), ctypes.POINTER(_IO), ctypes.c_long, _dp,
                                    ctypes.c_int, _dp, ctypes.POINTER(_Stepped), ctypes.c_void_p]),
    "eng_simulate": (ctypes.c_int, [ctypes.c_void_p, ctypes.POINTER(_Start), ctypes.POINTER(_IO), ctypes.c_long,
                                    ctypes.c_double, _dp, _dp, _dp, ctypes.POINTER(ctypes.c_long)]),
}


def _library() -> ctypes.CDLL:
    lib = engine_library()
    if not getattr(lib, "_airsusp_typed", False):
        for name, (res, args) in _PROTOTYPES.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args
        lib._airsusp_typed = True
    return lib


def _u32(values: Sequence[int]):
    return (ctypes.c_uint32 * max(1, len(values)))(*values)


_OPEN: "weakref.WeakKeyDictionary[FMUInstance, Engine]" = weakref.WeakKeyDictionary()


@atexit.register
def _close_engines() -> None:
    """Free every engine's instance at exit, while the interpreter a pythonfmu slave lives in is whole."""
    for eng in list(_OPEN.values()):
        eng.close()


def engine_for(fmu: FMUInstance) -> "Engine":
    """The engine of an open FMU instance (made at the first call, then reused)."""
    eng = _OPEN.get(fmu)
    if eng is None or eng.handle is None:
        eng = Engine(fmu)
        _OPEN[fmu] = eng
    return eng


class Engine:
    """One FMU's binary in the C stepping engine, with an FMI instance of its own.

    Parameters
    ----------
    fmu : FMUInstance
        The FMU (its checked, extracted archive and its modelDescription are used), instantiated in the
        engine with the same fmi2Type (``fmu.FMI_TYPE``: a Model Exchange instance's engine runs
        :func:`~airsusp_fmu.host.engine.model_exchange.simulate_me` and needs fmpy's CVode).

    Raises
    ------
    EngineUnavailableError
        The engine does not build here, the FMU has no linux64 binary with the FMI 2.0 functions of its
        interface, or (Model Exchange) fmpy's SUNDIALS libraries do not load.
    """

    def __init__(self, fmu: FMUInstance):
        self.lib = _library()
        self.fmi_type = int(getattr(fmu, "FMI_TYPE", 1))
        if self.fmi_type == 0:
            from .model_exchange import load_cvode
            load_cvode(self.lib)
        self.fmu = fmu
        unzip = Path(extract(fmu.path, identifier=fmu.name))
        binary = unzip / "binaries" / "linux64" / f"{fmu.name}.so"
        if not binary.is_file():
            raise EngineUnavailableError(f"{fmu.name}: the FMU has no binary for linux64 ({binary.name})")
        err = ctypes.create_string_buffer(1024)
        md = fmu.model_description
        self.handle = self.lib.eng_open(str(binary).encode(), f"{fmu.name}_engine".encode(), md.guid.encode(),
                                        (unzip / "resources").as_uri().encode(), 1 if fmu.debug_logging else 0,
                                        self.fmi_type, err, len(err))
        if not self.handle:
            raise EngineUnavailableError(f"{fmu.name}: {err.value.decode('utf-8', 'replace')}")
        self._stop = ctypes.c_int.from_address(self.lib.eng_stop_flag(self.handle))

    def __del__(self):
        try:
            self.close()
        except Exception:  # pragma: no cover - at interpreter exit
            pass

    def close(self) -> None:
        """Free the engine's FMI instance (the FMU's library stays loaded)."""
        if getattr(self, "handle", None):
            self.lib.eng_close(self.handle)
            self.handle = None

    # ------------------------------------------------------------------ arguments
    def start(self, values: Mapping[str, Any], relative_tolerance: Optional[float] = None
              ) -> Tuple[_Start, List[Any]]:
        """Checked start values as the engine's typed arrays (and the objects that keep them alive), with the
        relative tolerance [1] for fmi2SetupExperiment when given."""
        groups: Dict[str, List[Tuple[int, Any]]] = {"Real": [], "Integer": [], "Boolean": [], "String": []}
        for name, value in values.items():
            var = self.fmu.variables[name]
            kind = {"Enumeration": "Integer"}.get(var.type, var.type)
            groups[kind if kind in groups else "String"].append((var.valueReference, value))
        conv = {"Real": (ctypes.c_double, float), "Integer": (ctypes.c_int, int),
                "Boolean": (ctypes.c_int, lambda v: 1 if v else 0),
                "String": (ctypes.c_char_p, lambda v: str(v).encode("utf-8"))}
        s, keep = _Start(), []
        if relative_tolerance is not None:
            s.tolerance_defined, s.tolerance = 1, float(relative_tolerance)
        for kind, items in groups.items():
            ctype, convert = conv[kind]
            vrs = _u32([vr for vr, _ in items])
            vals = (ctype * max(1, len(items)))(*[convert(v) for _, v in items])
            keep += [vrs, vals]
            setattr(s, f"n_{kind.lower()}", len(items))
            setattr(s, f"vr_{kind.lower()}", ctypes.cast(vrs, _u32p))
            setattr(s, kind.lower(), ctypes.cast(vals, dict(_Start._fields_)[kind.lower()]))
        return s, keep

    def io(self, inputs: Sequence[str], outputs: Sequence[str]) -> Tuple[_IO, List[str], List[Any]]:
        """The input pair and the outputs (Reals first, then Booleans: the order of the rows returned)."""
        v = self.fmu.variables
        reals = [o for o in outputs if v[o].type != "Boolean"]
        bools = [o for o in outputs if o not in reals]
        if len(bools) > 64:
            raise ValueError("the engine reads at most 64 Boolean outputs")
        vr_r, vr_b = _u32([v[o].valueReference for o in reals]), _u32([v[o].valueReference for o in bools])
        io = _IO((ctypes.c_uint32 * 2)(*[v[n].valueReference for n in inputs]), len(reals),
                 ctypes.cast(vr_r, _u32p), len(bools), ctypes.cast(vr_b, _u32p))
        return io, reals + bools, [vr_r, vr_b]

    # ------------------------------------------------------------------ failures
    def log(self) -> List[LogMessage]:
        """What the FMU logged since the last initialization (the latest 64 messages), oldest first."""
        out = []
        status, cat = ctypes.c_int(), ctypes.c_char_p()
        for i in range(self.lib.eng_log_count(self.handle)):
            msg = self.lib.eng_log_message(self.handle, i, ctypes.byref(status), ctypes.byref(cat))
            out.append(LogMessage(status.value, (cat.value or b"").decode("utf-8", "replace"),
                                  (msg or b"").decode("utf-8", "replace")))
        return out

    def taken_log(self) -> List[LogMessage]:
        """What the FMU logged between the failure before the last one (or the initialization) and the last
        one: what the Python path's log capture hands the last failure's exception (the latest 64 at most)."""
        first, last = ctypes.c_long(), ctypes.c_long()
        self.lib.eng_log_taken(self.handle, ctypes.byref(first), ctypes.byref(last))
        out = []
        status, cat = ctypes.c_int(), ctypes.c_char_p()
        for j in range(first.value, last.value):
            msg = self.lib.eng_log_at(self.handle, j, ctypes.byref(status), ctypes.byref(cat))
            if msg is not None:
                out.append(LogMessage(status.value, (cat.value or b"").decode("utf-8", "replace"),
                                      msg.decode("utf-8", "replace")))
        return out

    def failure(self) -> Tuple[int, str, float, int]:
        """The last failure: (status, FMI function, time [s], step index or -1 outside the steps)."""
        h = self.handle
        return (self.lib.eng_failed_status(h), self.lib.eng_failed_function(h).decode(),
                self.lib.eng_failed_time(h), self.lib.eng_failed_step(h))

    def error(self, h: float = 0.0, stats=None) -> FMUError:
        """The exception of the last failure, as the Python path builds it for the same call and status
        (``h`` [s]: the step, named in a failed fmi2DoStep's context; ``stats``: a Model Exchange road run's
        record, else the stepped units')."""
        status, function, t, step = self.failure()
        if self.fmi_type == 0 and step >= 0:
            from .model_exchange import me_error, stepped_result
            return me_error(self, stats if stats is not None else stepped_result(self))
        log = self.log()
        if function in ("fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString",
                        "fmi2ExitInitializationMode") and step < 0:
            settable = {n: v for n, v in self.fmu.variables.items() if v.causality in ("parameter", "input")}
            found = violations_in_log([m.message for m in log], settable)
            if found:
                return RefusedStartValueError(found, self.fmu.name, function, status, log, self.fmu.settable)
        try:
            raise_for_status(self.fmu.name, status, function, log, _context(function, t, step, h))
        except FMUError as exc:
            return exc
        return FMUError(self.fmu.name, function, status, log, _context(function, t, step, h))

    def _configure(self) -> None:
        """A Model Exchange engine's CVode settings for the stepped units (the instance's rtol now)."""
        if self.fmi_type == 0:
            from .model_exchange import configure
            configure(self)

    def _call(self, function, *args):
        """One engine run on this instance. A pythonfmu model runs in this interpreter, so a Ctrl-C during the
        run would raise inside the slave (or pythonfmu's glue, which can crash on it): it is held
        (:class:`~airsusp_fmu.host.status.DeferredInterrupt`), the engine stops before its next step, and the
        KeyboardInterrupt is raised here."""
        self._stop.value = 0
        with DeferredInterrupt(active=self.fmu.kind == "python", flag=self._stop) as held:
            result = function(self.handle, *args)
            held.check()
        return result

    # ------------------------------------------------------------------ measurement units
    def stepped(self, values: Mapping[str, Any], inputs: Sequence[str], outputs: Sequence[str],
                frequencies: np.ndarray, N: int, kernels: np.ndarray, settings: Mapping[str, Any]
                ) -> Tuple[np.ndarray, int]:
        """Stepped-sine points at ``frequencies`` [Hz] from the first; (points, index of the first failure or n).

        ``kernels``: shape (retries + 1, 5), Re and Im of P0 and P1 and PL at N, 2N, ... steps per period.
        ``outputs``: the output, its derivative output where ``settings["derivative"]``, and last the Boolean
        lift-off flag where ``settings["lift_off"]``.
        """
        self._configure()
        start, keep_s = self.start(values, settings.get("relative_tolerance"))
        io, _, keep_io = self.io(inputs, outputs)
        f = np.ascontiguousarray(frequencies, dtype=float)
        k = np.ascontiguousarray(kernels, dtype=float)
        pts = np.zeros(f.size, dtype=POINT_DTYPE)
        s = _Stepped(float(settings["amplitude"]), float(settings["tol"]), int(settings["min_periods"]),
                     int(settings["confirm"]), int(settings["max_periods"]), k.shape[0] - 1,
                     1 if settings["derivative"] else 0, 1 if settings.get("extrapolate") else 0,
                     1 if settings.get("lift_off") else 0)
        done = self._call(self.lib.eng_stepped, ctypes.byref(start), ctypes.byref(io), f.size,
                          f.ctypes.data_as(_dp), int(N), k.ctypes.data_as(_dp), ctypes.byref(s), pts.ctypes.data)
        del keep_s, keep_io
        return pts, int(done)

    def simulate(self, values: Mapping[str, Any], inputs: Sequence[str], outputs: Sequence[str], h: float,
                 w: np.ndarray, slope: np.ndarray, relative_tolerance: Optional[float] = None
                 ) -> Tuple[np.ndarray, int, int]:
        """A run over the sampled road: (rows in the order of ``outputs``, rows done, status); ``relative_tolerance``
        [1] for fmi2SetupExperiment when given."""
        self._configure()
        start, keep_s = self.start(values, relative_tolerance)
        io, order, keep_io = self.io(inputs, outputs)
        w, slope = np.ascontiguousarray(w, dtype=float), np.ascontiguousarray(slope, dtype=float)
        n = slope.size
        rows = np.full((n + 1, len(order)), np.nan)
        done = ctypes.c_long()
        status = self._call(self.lib.eng_simulate, ctypes.byref(start), ctypes.byref(io), n, float(h),
                            w.ctypes.data_as(_dp), slope.ctypes.data_as(_dp), rows.ctypes.data_as(_dp),
                            ctypes.byref(done))
        del keep_s, keep_io
        return rows[:, [order.index(o) for o in outputs]], int(done.value), int(status)


def _context(function: str, t: float, step: int, h: float) -> str:
    """Where a call failed, worded as the Python path words it."""
    if step < 0:
        return ""
    if function == "fmi2SetReal":
        return f"before the step at t = {format_number(t)} s"
    if function == "fmi2DoStep":
        return f"t = {format_number(t)} s, h = {format_number(h)} s"
    return f"after the step at t = {format_number(t)} s"
