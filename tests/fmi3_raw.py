"""A raw FMI 3.0 caller for the tests (co-simulation or Model Exchange): ctypes over an FMU's x86_64-linux binary, every call's
status returned as the FMU gave it and every logged message kept (``messages``: status, category, text)."""
from __future__ import annotations

import ctypes
from pathlib import Path

from fmpy import read_model_description

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
_INSTANCE, _VR, _SIZE, _BOOL, _DOUBLE = ctypes.c_void_p, ctypes.c_uint32, ctypes.c_size_t, ctypes.c_bool, ctypes.c_double
LOG = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
#: the ctypes element type of each FMI 3.0 variable type the FMUs have
C_TYPES = {"Float64": ctypes.c_double, "Int32": ctypes.c_int32, "Boolean": ctypes.c_bool}


class Raw3:
    """One FMI 3.0 instance of the unzipped FMU in ``unzipped`` (``model`` its identifier): co-simulation, or
    Model Exchange with ``model_exchange=True``."""

    def __init__(self, unzipped: Path, name: str = "raw3", token: str = None, event_mode: bool = False,
                 model_exchange: bool = False):
        unzipped = Path(unzipped)
        md = read_model_description(str(unzipped))
        self.model = md.coSimulation.modelIdentifier
        self.token = md.instantiationToken
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.type = {v.name: v.type for v in md.modelVariables}
        self.outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"
                        and v.type == "Float64"]
        self.dll = ctypes.CDLL(str(unzipped / "binaries" / "x86_64-linux" / f"{self.model}.so"))
        self.messages = []
        self._log = LOG(lambda env, status, category, text: self.messages.append(
            (status, category.decode(), text.decode())))
        self.n_states, self.n_indicators = md.numberOfContinuousStates, md.numberOfEventIndicators
        if model_exchange:
            f = self.dll.fmi3InstantiateModelExchange
            f.restype = _INSTANCE
            f.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, _BOOL, _BOOL, ctypes.c_void_p, LOG]
            self.instance = f(name.encode(), (token or self.token).encode(), str(unzipped / "resources").encode(),
                              False, False, None, self._log)
            return
        f = self.dll.fmi3InstantiateCoSimulation
        f.restype = _INSTANCE
        f.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, _BOOL, _BOOL, _BOOL, _BOOL,
                      ctypes.c_void_p, _SIZE, ctypes.c_void_p, LOG, ctypes.c_void_p]
        self.instance = f(name.encode(), (token or self.token).encode(), str(unzipped / "resources").encode(),
                          False, False, event_mode, False, None, 0, None, self._log, None)

    def call(self, function: str, *args) -> int:
        """``fmi3<function>(instance, *args)``: the status."""
        return getattr(self.dll, f"fmi3{function}")(_INSTANCE(self.instance), *args)

    def last(self) -> str:
        """The text of the last message."""
        return self.messages[-1][2] if self.messages else ""

    def enter(self, start: float = 0.0, tolerance=None) -> int:
        return self.call("EnterInitializationMode", _BOOL(tolerance is not None), _DOUBLE(tolerance or 0.0),
                         _DOUBLE(start), _BOOL(False), _DOUBLE(0.0))

    def set_values(self, kind: str, vrs, values) -> int:
        n = len(vrs)
        return self.call(f"Set{kind}", (_VR * n)(*vrs), _SIZE(n), (C_TYPES.get(kind, ctypes.c_double) * n)(*values),
                         _SIZE(n))

    def get_values(self, kind: str, vrs):
        n = len(vrs)
        out = (C_TYPES.get(kind, ctypes.c_double) * max(n, 1))()
        status = self.call(f"Get{kind}", (_VR * n)(*vrs), _SIZE(n), out, _SIZE(n))
        return status, list(out)[:n]

    def set_float64(self, **values) -> int:
        return self.set_values("Float64", [self.vr[k] for k in values], list(values.values()))

    def do_step(self, t: float, h: float):
        """``fmi3DoStep``: (status, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime)."""
        flags = [_BOOL(True), _BOOL(True), _BOOL(True)]
        last = _DOUBLE(-1.0)
        status = self.call("DoStep", _DOUBLE(t), _DOUBLE(h), _BOOL(True), *map(ctypes.byref, flags),
                           ctypes.byref(last))
        return (status, *(f.value for f in flags), last.value)

    def vector(self, function: str, n: int):
        """``fmi3<function>(instance, x, n)`` of a vector call: (status, the values)."""
        x = (_DOUBLE * max(n, 1))()
        return self.call(function, x, _SIZE(n)), list(x)[:n]

    def update_discrete_states(self):
        """``fmi3UpdateDiscreteStates``: (status, discreteStatesNeedUpdate, terminateSimulation,
        nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime)."""
        flags = [_BOOL(True) for _ in range(5)]
        t = _DOUBLE(-1.0)
        status = self.call("UpdateDiscreteStates", *map(ctypes.byref, flags), ctypes.byref(t))
        return (status, *(f.value for f in flags), t.value)

    def completed_integrator_step(self):
        """``fmi3CompletedIntegratorStep``: (status, enterEventMode, terminateSimulation)."""
        flags = [_BOOL(True), _BOOL(True)]
        status = self.call("CompletedIntegratorStep", _BOOL(True), *map(ctypes.byref, flags))
        return (status, *(f.value for f in flags))

    def get_state(self):
        state = ctypes.c_void_p()
        return self.call("GetFMUState", ctypes.byref(state)), state

    def set_state(self, state) -> int:
        return self.call("SetFMUState", state)

    def free_state(self, state) -> int:
        return self.call("FreeFMUState", ctypes.byref(state))

    def serialize(self, state):
        size = _SIZE()
        status = self.call("SerializedFMUStateSize", state, ctypes.byref(size))
        if status != OK:
            return status, b""
        data = (ctypes.c_uint8 * size.value)()
        return self.call("SerializeFMUState", state, data, size), bytes(data)

    def deserialize(self, data: bytes):
        state = ctypes.c_void_p()
        buf = (ctypes.c_uint8 * max(len(data), 1)).from_buffer_copy(data or b"\0")
        return self.call("DeserializeFMUState", buf, _SIZE(len(data)), ctypes.byref(state)), state

    def free(self):
        if self.instance:
            self.dll.fmi3FreeInstance(_INSTANCE(self.instance))
            self.instance = None
