"""Tier 3: random FMI 2.0 call sequences against a model of the co-simulation state machine.

A hypothesis ``RuleBasedStateMachine`` drives a built FAVStrut through fmpy's raw fmi2*
functions with valid and invalid calls and arguments, and predicts each call's status
from a Python model of the standard's state table (written here from the FMI 2.0
co-simulation calling sequence, independently of the C table, which a separate test
compares with it). The FMU's status must be the predicted one for every call, no call may
crash the process, and outputs read with fmi2OK are never NaN.

The strut is the subject because its extension is its stroke: whether a step leaves the
semi-stroke is known from the inputs alone (x + dx h), so the model predicts it exactly.
"""
from __future__ import annotations

import ctypes
import math
import re

import pytest
from hypothesis import HealthCheck, settings, strategies as st
from hypothesis.stateful import Bundle, RuleBasedStateMachine, consumes, initialize, invariant, rule

from airsusp_fmu.compliance.raw import (DISCARD, DO_STEP_STATUS, ERROR, LAST_SUCCESSFUL_TIME, OK, TERMINATED,
                                        WARNING, RawInstance)
from airsusp_fmu.export.common import include_dir

pytestmark = pytest.mark.fmu

HEADER = include_dir() / "fmi2_state_machine.h"

# ----------------------------------------------------------------------------- the standard's table
START_END, INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_IN_PROGRESS, STEP_FAILED, STEP_CANCELED, \
    TERMINATED_STATE, ERROR_STATE, FATAL = ("startAndEnd", "instantiated", "initializationMode", "stepComplete",
                                            "stepInProgress", "stepFailed", "stepCanceled", "terminated", "error",
                                            "fatal")
LIVE = {INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_IN_PROGRESS, STEP_FAILED, STEP_CANCELED,
        TERMINATED_STATE, ERROR_STATE}
SETTLED = LIVE - {STEP_IN_PROGRESS}
GETTABLE = {INITIALIZATION, STEP_COMPLETE, STEP_FAILED, STEP_CANCELED, TERMINATED_STATE, ERROR_STATE}
SETTABLE = {INSTANTIATED, INITIALIZATION, STEP_COMPLETE}
#: FMI 2.0 co-simulation: the states in which each function may be called
ALLOWED = {
    "GetTypesPlatform": LIVE | {START_END}, "GetVersion": LIVE | {START_END},
    "SetDebugLogging": LIVE, "Instantiate": {START_END}, "FreeInstance": SETTLED,
    "SetupExperiment": {INSTANTIATED}, "EnterInitializationMode": {INSTANTIATED},
    "ExitInitializationMode": {INITIALIZATION}, "Terminate": {STEP_COMPLETE, STEP_FAILED}, "Reset": SETTLED,
    **{f"Get{t}": GETTABLE for t in ("Real", "Integer", "Boolean", "String")},
    **{f"Set{t}": SETTABLE for t in ("Real", "Integer", "Boolean", "String")},
    **{f: SETTLED for f in ("GetFMUstate", "SetFMUstate", "FreeFMUstate", "SerializedFMUstateSize",
                            "SerializeFMUstate", "DeSerializeFMUstate")},
    "GetDirectionalDerivative": GETTABLE, "SetRealInputDerivatives": SETTABLE,
    "GetRealOutputDerivatives": {STEP_COMPLETE, STEP_FAILED, STEP_CANCELED, TERMINATED_STATE, ERROR_STATE},
    "DoStep": {STEP_COMPLETE}, "CancelStep": {STEP_IN_PROGRESS},
    **{f"Get{t}Status": {STEP_COMPLETE, STEP_IN_PROGRESS, STEP_FAILED, TERMINATED_STATE}
       for t in ("", "Real", "Integer", "Boolean", "String")},
}


def _c_table():
    """{function: set of state names} from the C header's FMI2SM_ALLOWED_* masks."""
    text = HEADER.read_text().replace("\\\n", " ")
    values = {m.group(1): 1 << int(m.group(2))
              for m in re.finditer(r"(FMI2SM_[A-Z_]+)\s*=\s*1\s*<<\s*(\d+)", text)}
    names = {values[m.group(1)]: m.group(2)
             for m in re.finditer(r"case (FMI2SM_[A-Z_]+): return \"(\w+)\";", text)}
    macros = dict(re.findall(r"#define (FMI2SM_\w+)\s+(.+)", text))

    def value(name):
        if name in values:
            return values[name]
        expr = re.sub(r"FMI2SM_\w+", lambda m: str(value(m.group(0))), macros[name])
        return eval(expr, {"__builtins__": {}})
    return {k[len("FMI2SM_ALLOWED_"):]: {names[b] for b in names if value(k) & b}
            for k in macros if k.startswith("FMI2SM_ALLOWED_")}


#: the states only a Model Exchange instance reaches (its table: test_model_exchange.py)
ME_STATES = {"eventMode", "continuousTimeMode"}


def test_c_table_is_the_standards_table():
    table = _c_table()
    assert set(ALLOWED) <= set(table)
    assert {f: table[f] - ME_STATES for f in ALLOWED} == ALLOWED


# ----------------------------------------------------------------------------- the model
STROKE = 0.1     # the FAV strut's semi-stroke h_S [m]


class Model:
    """What the FMU's state should be: machine state, time, inputs, parameter validity."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.state, self.time, self.last, self.x, self.dx = INSTANTIATED, 0.0, 0.0, 0.0, 0.0
        self.bad, self.initialized = False, False

    def snapshot(self):
        return dict(vars(self))

    def restore(self, snap):
        vars(self).update(snap)

    def expect(self, function, status_if_allowed):
        """The status of ``function``: refused (state error) where not allowed, else ``status_if_allowed``."""
        if self.state not in ALLOWED[function]:
            self.state = ERROR_STATE
            return ERROR
        if status_if_allowed == ERROR:
            self.state = ERROR_STATE
        return status_if_allowed


def _mostly(valid, invalid):
    """Three valid draws in four: sequences that break on every call never reach the later states."""
    return st.integers(0, 3).flatmap(lambda k: invalid if k == 0 else valid)


_input = _mostly(st.floats(-0.05, 0.05), st.sampled_from([float("nan"), float("inf")]))
_rate = _mostly(st.floats(-0.5, 0.5), st.sampled_from([float("-inf"), float("nan")]))
_step = _mostly(st.floats(1e-4, 0.1), st.sampled_from([0.0, -0.01, float("nan")]))
_off_time = st.integers(0, 5).map(lambda k: k == 0)


class FMICallSequences(RuleBasedStateMachine):
    states = Bundle("states")
    blobs = Bundle("blobs")

    @initialize(ready=st.booleans())
    def start(self, ready):
        self.fmu = RawInstance(FMICallSequences.path, "sm")
        self.model = Model()
        self.vr = self.fmu.vr
        self.saved = []
        if ready:
            self.setup(0.0)
            self.enter()
            self.exit()

    def check(self, got, expected, what):
        assert got == expected, (what, self.model.snapshot(), self.fmu.messages[-3:])

    # ---------------------------------------------------------------- life cycle
    @rule(start=st.sampled_from([0.0, 1.5]))
    def setup(self, start):
        expected = self.model.expect("SetupExperiment", OK)
        self.check(self.fmu.setup(start), expected, "setup")
        if expected == OK:
            self.model.time = self.model.last = start

    @rule()
    def enter(self):
        expected = self.model.expect("EnterInitializationMode", OK)
        self.check(self.fmu.call("EnterInitializationMode"), expected, "enter")
        if expected == OK:
            self.model.state = INITIALIZATION

    @rule()
    def exit(self):
        expected = self.model.expect("ExitInitializationMode", ERROR if self.model.bad else OK)
        self.check(self.fmu.call("ExitInitializationMode"), expected, "exit")
        if expected == OK:
            self.model.state, self.model.initialized = STEP_COMPLETE, True

    @rule()
    def terminate(self):
        expected = self.model.expect("Terminate", OK)
        self.check(self.fmu.call("Terminate"), expected, "terminate")
        if expected == OK:
            self.model.state = TERMINATED_STATE

    @rule()
    def reset(self):
        expected = self.model.expect("Reset", OK)
        self.check(self.fmu.call("Reset"), expected, "reset")
        if expected == OK:
            self.model.reset()

    @rule(start=st.sampled_from([0.0, 1.5]))
    def reset_and_initialize(self, start):
        # the ordinary way into stepComplete, so that random sequences spend time there
        self.reset()
        self.setup(start)
        self.enter()
        self.exit()

    # ---------------------------------------------------------------- values
    @rule(value=_input)
    def set_extension(self, value):
        self.set_input("x", value)

    @rule(value=_rate)
    def set_rate(self, value):
        self.set_input("dx", value)

    def set_input(self, which, value):
        expected = self.model.expect("SetReal", OK if math.isfinite(value) else ERROR)
        self.check(self.fmu.set_real(**{which: value}), expected, f"set {which} = {value!r}")
        if expected == OK:
            setattr(self.model, which, value)

    @rule(value=st.sampled_from([0.1, -1.0, float("nan")]))
    def set_parameter(self, value):
        # h_S: 0.1 m is valid, -1 m breaks its rule (found at fmi2ExitInitializationMode), NaN is refused
        # when set; after initialization every parameter is fixed
        fixed = self.model.state == STEP_COMPLETE
        expected = self.model.expect("SetReal", ERROR if fixed or math.isnan(value) else OK)
        self.check(self.fmu.set_real(h_S=value), expected, f"set h_S = {value!r}")
        if expected == OK:
            self.model.bad = value < 0

    @rule(value=st.booleans())
    def set_linearized(self, value):
        expected = self.model.expect("SetBoolean", ERROR if self.model.state == STEP_COMPLETE else OK)
        self.check(self.fmu.set_values("Boolean", [self.vr["linearized"]], [value]), expected, "set linearized")

    @rule()
    def get_outputs(self):
        # before initialization the outputs come from the parameters set so far: invalid ones are reported
        expected = self.model.expect("GetReal", ERROR if self.model.bad and not self.model.initialized else OK)
        st_, values = self.fmu.get_values("Real", self.fmu.outputs)
        self.check(st_, expected, "get outputs")
        if st_ == OK:
            assert all(math.isfinite(v) for v in values), values

    # ---------------------------------------------------------------- stepping
    @rule(h=_step, off_time=_off_time)
    def do_step(self, h, off_time):
        m = self.model
        t = m.time + (1.0 if off_time else 0.0)
        x_end = m.x + m.dx * h
        ok = not off_time and math.isfinite(h) and h > 0 and abs(x_end) <= STROKE
        expected = m.expect("DoStep", OK if ok else ERROR)
        got = self.fmu.do_step(t, h)
        if expected == OK and got == WARNING:
            # the linearized strut after a jump of x (-47 mm to +47 mm at one point, found by hypothesis): a pressure
            # it reports left its declared range, so the step completes with fmi2Warning and says why
            assert "left its declared range" in self.fmu.messages[-1][2], self.fmu.messages[-1]
            got = OK
        self.check(got, expected, f"step t = {t!r}, h = {h!r}, x_end = {x_end!r}")
        if expected == OK:
            m.time = m.last = t + h
            m.x = x_end

    @rule(n=st.integers(1, 6), h=st.floats(1e-4, 0.05), x=st.floats(-0.05, 0.05), dx=st.floats(-0.5, 0.5))
    def run(self, n, h, x, dx):
        # what a master does most: set the inputs, step; repeated (from a reset if the instance is not ready)
        if self.model.state != STEP_COMPLETE:
            self.reset_and_initialize(0.0)
        for _ in range(n):
            self.set_input("x", x)
            self.set_input("dx", dx)
            self.do_step(h, False)

    @rule()
    def statuses(self):
        m = self.model
        expected = m.expect("GetRealStatus", OK)
        st_, last = self.fmu.real_status(LAST_SUCCESSFUL_TIME)
        self.check(st_, expected, "last successful time")
        if st_ == OK:
            assert last == pytest.approx(m.last, rel=1e-12, abs=1e-15)
        expected = m.expect("GetBooleanStatus", OK)
        st_, terminated = self.fmu.boolean_status(TERMINATED)
        self.check((st_, terminated if st_ == OK else 0), (expected, 0), "terminated")
        expected = m.expect("GetStatus", DISCARD)                # no asynchronous step: not available
        value = ctypes.c_int()
        self.check(self.fmu.call("GetStatus", ctypes.c_int(DO_STEP_STATUS), ctypes.byref(value)), expected,
                   "do-step status")

    # ---------------------------------------------------------------- states
    @rule(target=states)
    def get_state(self):
        expected = self.model.expect("GetFMUstate", OK)
        st_, state = self.fmu.get_state()
        self.check(st_, expected, "get state")
        if st_ != OK:
            return None
        self.saved.append(state)
        return (state, self.model.snapshot())

    @rule(saved=states)
    def set_state(self, saved):
        if saved is None:
            return
        state, snap = saved
        expected = self.model.expect("SetFMUstate", OK)
        self.check(self.fmu.set_state(state), expected, "set state")
        if expected == OK:
            self.model.restore(snap)

    @rule(saved=consumes(states))
    def free_state(self, saved):
        if saved is None:
            return
        state, _ = saved
        expected = self.model.expect("FreeFMUstate", OK)
        self.check(self.fmu.free_state(state), expected, "free state")
        if expected == OK:
            self.saved.remove(state)
        else:
            self.saved.append(state)                             # refused: still ours to free

    @rule(target=blobs, saved=states)
    def serialize(self, saved):
        if saved is None:
            return None
        state, snap = saved
        expected = self.model.expect("SerializeFMUstate", OK)
        st_, blob = self.fmu.serialize(state)
        self.check(st_, expected, "serialize")
        return (blob, snap) if st_ == OK else None

    @rule(target=states, blob=blobs)
    def deserialize(self, blob):
        if blob is None:
            return None
        data, snap = blob
        expected = self.model.expect("DeSerializeFMUstate", OK)
        st_, state = self.fmu.deserialize(data)
        self.check(st_, expected, "deserialize")
        if st_ != OK:
            return None
        self.saved.append(state)
        return (state, snap)

    # ---------------------------------------------------------------- other calls
    @rule(categories=st.lists(st.sampled_from(["logAll", "logStatusError", "nonsense%s"]), max_size=3))
    def debug_logging(self, categories):
        expected = self.model.expect("SetDebugLogging", ERROR if "nonsense%s" in categories else OK)
        self.check(self.fmu.set_debug_logging(True, categories), expected, "debug logging")

    @rule(call=st.sampled_from(["unknown reference", "cancel step", "garbage state", "NULL component",
                                "directional derivative"]),
          kind=st.sampled_from(["Real", "Integer", "Boolean", "String"]), setting=st.booleans(),
          data=st.binary(max_size=200))
    def hostile(self, call, kind, setting, data):
        """A call that is always refused with fmi2Error (or, with a NULL component, changes nothing)."""
        f = self.fmu
        if call == "unknown reference":
            self.model.expect(("Set" if setting else "Get") + kind, ERROR)
            st_ = (f.set_values(kind, [9999], ["s" if kind == "String" else 0]) if setting
                   else f.get_values(kind, [9999])[0])
        elif call == "cancel step":
            self.model.expect("CancelStep", ERROR)
            st_ = f.call("CancelStep")
        elif call == "garbage state":
            self.model.expect("DeSerializeFMUstate", ERROR)
            st_ = f.deserialize(data)[0]
        elif call == "directional derivative":
            self.model.expect("GetDirectionalDerivative", ERROR)
            vr, dv = (ctypes.c_uint * 1)(f.vr["F"]), (ctypes.c_double * 1)(1.0)
            st_ = f.call("GetDirectionalDerivative", vr, ctypes.c_size_t(1), vr, ctypes.c_size_t(1), dv,
                         (ctypes.c_double * 1)())
        else:
            st_ = f.dll.fmi2DoStep(None, ctypes.c_double(0.0), ctypes.c_double(0.01), 1)
        self.check(st_, ERROR, call)

    @invariant()
    def never_fatal(self):
        if hasattr(self, "fmu"):
            assert not any(s >= 4 for s, _, _ in self.fmu.messages), self.fmu.messages[-3:]

    def teardown(self):
        if hasattr(self, "fmu"):
            for state in self.saved:
                assert self.fmu.free_state(state) == OK
            self.fmu.free()


@pytest.fixture(scope="module")
def strut(fmu_paths):
    FMICallSequences.path = fmu_paths["FAVStrut"]
    return FMICallSequences


def test_random_call_sequences_follow_the_state_machine(strut):
    from hypothesis.stateful import run_state_machine_as_test
    run_state_machine_as_test(strut, settings=settings(max_examples=30, stateful_step_count=40, deadline=None,
                                                       suppress_health_check=[HealthCheck.too_slow]))
