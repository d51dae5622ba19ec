"""Tier 3: random FMI 2.0 Model Exchange call sequences on a native FMU against the standard's table.

The table (written here from FMI 2.0's Model Exchange calling sequence, the Reference-FMUs' masks, with
this project's error state) is compared with the C header's, and a hypothesis ``RuleBasedStateMachine``
drives a native PassiveQuarterCar2 instantiated with ``fmi2ModelExchange`` through valid and refused
calls: an allowed call is fmi2OK, any other fmi2Error naming the function and the state.
"""
from __future__ import annotations

import ctypes

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import fmi2EventInfo
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, rule

from airsusp_fmu.compliance.raw import ERROR, OK, RawInstance
from airsusp_fmu.export.native import native_path

from test_fmi_state_machine import ME_STATES, _c_table

pytestmark = pytest.mark.fmu


# ---------------------------------------------------------------------- the calling sequence
# The Model Exchange states of each function (FMI 2.0, 3.2.3: the Reference-FMUs' masks), with this
# project's error state (a call that returned fmi2Error) where the getters are allowed for inspection.
_INSPECT = {"initializationMode", "eventMode", "continuousTimeMode", "terminated", "error"}
ME_ONLY = {"EnterEventMode": {"eventMode", "continuousTimeMode"}, "NewDiscreteStates": {"eventMode"},
           "EnterContinuousTimeMode": {"eventMode"}, "CompletedIntegratorStep": {"continuousTimeMode"},
           "SetTime": {"eventMode", "continuousTimeMode"}, "SetContinuousStates": {"continuousTimeMode"},
           "GetEventIndicators": _INSPECT, "GetContinuousStates": _INSPECT,
           "GetDerivatives": _INSPECT - {"initializationMode"},
           "GetNominalsOfContinuousStates": {"instantiated", "eventMode", "continuousTimeMode", "terminated", "error"}}
#: the functions of both interfaces that Model Exchange's modes allow (the others: none of them)
SHARED = {"SetReal": ME_STATES, "SetInteger": {"eventMode"}, "SetBoolean": {"eventMode"}, "SetString": {"eventMode"},
          "Terminate": ME_STATES, **{f"Get{t}": ME_STATES for t in ("Real", "Integer", "Boolean", "String")},
          "GetDirectionalDerivative": ME_STATES, "SetDebugLogging": ME_STATES, "GetTypesPlatform": ME_STATES,
          "GetVersion": ME_STATES, "FreeInstance": ME_STATES, "Reset": ME_STATES,
          **{f: ME_STATES for f in ("GetFMUstate", "SetFMUstate", "FreeFMUstate", "SerializedFMUstateSize",
                                    "SerializeFMUstate", "DeSerializeFMUstate")}}


def test_c_table_is_the_standards_model_exchange_table():
    table = _c_table()
    assert {f: table[f] for f in ME_ONLY} == ME_ONLY
    assert {f: s & ME_STATES for f, s in table.items() if f not in ME_ONLY and s & ME_STATES} == SHARED


class ModelExchangeCalls(RuleBasedStateMachine):
    """Random Model Exchange call sequences on a native FMU against the table above: an allowed call is
    fmi2OK, any other fmi2Error naming the function and the state, which then is error."""

    path = None

    @initialize()
    def start(self):
        self.m = RawInstance(self.path, "me-sm", model_exchange=True)
        # fmpy declares no prototype of a co-simulation function on a Model Exchange instance
        self.m.dll.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        self.m.dll.fmi2DoStep.restype = ctypes.c_int
        md = read_model_description(str(self.path))
        self.nx, self.ni = md.numberOfContinuousStates, md.numberOfEventIndicators
        self.state, self.initialized, self.saved = "instantiated", False, None

    def teardown(self):
        if getattr(self, "m", None) is not None:
            if self.saved is not None:
                self.m.free_state(self.saved[0])
            self.m.free()

    def _expect(self, function, status, allowed, after=None, ok=OK):
        if self.state not in allowed:
            assert status == ERROR, (function, self.state, status)
            assert f"fmi2{function}: not allowed in state {self.state}" in self.m.messages[-1].text
            self.state = "error"
            return False
        assert status == ok, (function, self.state, status, self.m.texts()[-3:])
        self.state = "error" if ok == ERROR else after or self.state
        return True

    @rule()
    def enter_initialization(self):
        self.m.setup(0.0) if self.state == "instantiated" else None
        self._expect("EnterInitializationMode", self.m.call("EnterInitializationMode"), {"instantiated"},
                     "initializationMode")

    @rule()
    def exit_initialization(self):
        if self._expect("ExitInitializationMode", self.m.exit_init(), {"initializationMode"}, "eventMode"):
            self.initialized = True

    @rule()
    def enter_event_mode(self):
        self._expect("EnterEventMode", self.m.call("EnterEventMode"), ME_ONLY["EnterEventMode"], "eventMode")

    @rule()
    def new_discrete_states(self):
        info = fmi2EventInfo()
        self._expect("NewDiscreteStates", self.m.call("NewDiscreteStates", ctypes.byref(info)),
                     ME_ONLY["NewDiscreteStates"])

    @rule()
    def enter_continuous_time_mode(self):
        self._expect("EnterContinuousTimeMode", self.m.call("EnterContinuousTimeMode"),
                     ME_ONLY["EnterContinuousTimeMode"], "continuousTimeMode")

    @rule()
    def completed_integrator_step(self):
        enter, stop = ctypes.c_int(), ctypes.c_int()
        self._expect("CompletedIntegratorStep", self.m.call("CompletedIntegratorStep", 1, ctypes.byref(enter),
                                                            ctypes.byref(stop)), ME_ONLY["CompletedIntegratorStep"])

    @rule(t=st.sampled_from([0.0, 0.01, 0.5]))
    def set_time(self, t):
        self._expect("SetTime", self.m.call("SetTime", ctypes.c_double(t)), ME_ONLY["SetTime"])

    @rule(scale=st.sampled_from([0.0, 1e-3]))
    def set_states(self, scale):
        x = (ctypes.c_double * self.nx)(*([scale] * 2 + [0.0] * (self.nx - 2)))
        self._expect("SetContinuousStates", self.m.call("SetContinuousStates", x, self.nx),
                     ME_ONLY["SetContinuousStates"])

    @rule(function=st.sampled_from(["GetDerivatives", "GetContinuousStates", "GetNominalsOfContinuousStates",
                                    "GetEventIndicators"]))
    def get_vector(self, function):
        n = self.ni if function == "GetEventIndicators" else self.nx
        status = self.m.call(function, (ctypes.c_double * max(n, 1))(), n)
        if function == "GetDerivatives" and self.state in ME_ONLY[function] and not self.initialized:
            self._expect(function, status, ME_ONLY[function], ok=ERROR)  # no model before initialization
        else:
            self._expect(function, status, ME_ONLY[function])

    @rule(u=st.sampled_from([0.0, 0.01]))
    def set_road(self, u):
        self._expect("SetReal", self.m.set("u", u), {"instantiated", "initializationMode"} | ME_STATES)

    @rule()
    def get_output(self):
        self._expect("GetReal", self.m.call("GetReal", (ctypes.c_uint * 1)(self.m.vr["z"]), 1,
                                            (ctypes.c_double * 1)()), _INSPECT)

    @rule()
    def do_step(self):
        self._expect("DoStep", self.m.call("DoStep", ctypes.c_double(0.0), ctypes.c_double(1e-3), 1), set())

    @rule()
    def terminate(self):
        self._expect("Terminate", self.m.terminate(), ME_STATES, "terminated")

    @rule()
    def reset(self):
        if self._expect("Reset", self.m.reset(), ME_STATES | {"instantiated", "initializationMode", "terminated",
                                                              "error"}, "instantiated"):
            self.initialized = False

    @rule()
    def get_state(self):
        if self.saved is not None:
            self.m.free_state(self.saved[0])
            self.saved = None
        status, state = self.m.get_state()
        assert status == OK
        self.saved = (state, self.state, self.initialized)

    @rule()
    def set_state(self):
        if self.saved is not None:
            assert self.m.set_state(self.saved[0]) == OK
            self.state, self.initialized = self.saved[1], self.saved[2]


def test_random_model_exchange_call_sequences_follow_the_fmi_state_machine(fmu_dir):
    ModelExchangeCalls.path = native_path(fmu_dir, "PassiveQuarterCar2")
    runner = ModelExchangeCalls.TestCase
    runner.settings = settings(max_examples=40, stateful_step_count=30, deadline=None)
    runner().runTest()
