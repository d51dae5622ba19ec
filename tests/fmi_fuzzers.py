"""The fuzzers of tests/test_fuzz_fmi.py: hypothesis drives both kinds of every FMU through the raw fmi2* calls.

A test runs them in a child process (``child``), which imports this module and not pytest (0.4 s of each
child's start). test_fuzz_fmi.py states the properties every call is held to.
"""
from __future__ import annotations

import faulthandler
import json
import math
import os
from collections import Counter

from hypothesis import HealthCheck, example, given, settings, strategies as st

import hypothesis_profiles  # noqa: F401  (the child processes load no conftest: the same profile as the run)
from airsusp_fmu.compliance import check

EXAMPLES = 10
TRIED: Counter = Counter()
#: the calls of the current case (written to CASE_FILE before each call, so a hang names its case)
HISTORY: list = []
#: the fuzzer running in this process (for the case file)
FUZZING = [""]
CASE_FILE = os.environ.get("AIRSUSP_FUZZ_CASE_FILE")
SPECIAL = [0.0, -0.0, 5e-324, 1e-300, 1e-12, 1e300, -1e300, -1.0, math.nan, math.inf, -math.inf]
reals = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                  st.floats(-0.2, 0.2))
steps = st.one_of(st.sampled_from([0.0, 5e-324, 1e-300, 1e-12, 1e-9, 1e-3, 0.25, 1.0, 1e3, 1e6, 1e300, -1e-3,
                                   -1.0, math.nan, math.inf, -math.inf]),
                  st.floats(1e-7, 0.5))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), database=None)


HANG_S = 120

#: every special step size in one run, each after an input at an edge (a refused step resets the FMU)
EDGE_STEPS = [((a, b), h) for (a, b), h in zip([(0.0, 0.0), (0.01, -0.0), (math.nan, 0.0), (0.0, math.inf),
                                                (1e300, -1e300), (5e-324, 0.2)] * 3,
                                               [0.0, 5e-324, 1e-300, 1e-12, 1e-3, 1e300, -1e-3, -1.0, math.nan,
                                                math.inf, -math.inf, 0.25, 1e6, 1e3, 1.0, 1e-9])]
#: a nonlinear step this long integrates for minutes before it is refused (1e6 s: 50000 sub-steps, 7 s of
#: one core, about 2 min measured on a loaded machine for the pythonfmu kind), so the nonlinear runs, edge
#: and drawn, leave out the steps between 1 s and 1e300 s: test_a_long_nonlinear_step_ends takes them,
#: once each, on both integrators of both kinds
LONG_NONLINEAR_S = 1.0


def _arm() -> None:
    """(Re)start the watchdog: a case that runs HANG_S seconds dumps the stack and ends the process."""
    faulthandler.dump_traceback_later(HANG_S, exit=True)


def _checked(inst: check.LoggingInstance, what: str, call) -> int:
    """Run one FMI call; assert the status properties; return the status."""
    if CASE_FILE:
        with open(CASE_FILE, "w") as f:
            f.write(f"{inst.info.identifier}, {FUZZING[0]} fuzzer: {' ; '.join(HISTORY[-12:] + [what])}\n")
    HISTORY.append(what)
    before = len(inst.messages)
    st_ = call()
    assert st_ in (check.OK, check.WARNING, check.DISCARD, check.ERROR), f"{what} returned {st_}"
    if st_ in (check.DISCARD, check.ERROR):
        assert len(inst.messages) > before, f"{what} returned {check.STATUS_NAMES[st_]} without a message"
    return st_


def _outputs_finite_if_ok(inst: check.LoggingInstance, what: str) -> None:
    outs = inst.info.of("output", "Real")
    st_, y = inst.get_reals(outs)
    if st_ == check.OK:
        bad = [(v.name, x) for v, x in zip(outs, y) if not math.isfinite(x)]
        assert not bad, f"fmi2OK with non-finite outputs {bad} after {what}"


def _value_for(v: check.Variable, draw):
    if v.type == "Real":
        return draw(st.one_of(reals, st.floats(0.5, 2.0).map(lambda f: (v.start or 1.0) * f)))
    if v.type in ("Integer", "Enumeration"):
        return draw(st.integers(-3, 6))
    return draw(st.booleans())


def fuzz_parameters(info, kind):
    params = [v for v in info.variables if v.causality == "parameter"]

    @FUZZ
    @given(st.data())
    def run(data):
        TRIED[f"parameters {kind}"] += 1
        _arm()
        HISTORY.clear()
        chosen = data.draw(st.lists(st.sampled_from(params), max_size=4, unique_by=lambda v: v.name))
        inst = check.LoggingInstance(info, "fuzz")
        try:
            _checked(inst, "enter", inst.enter_init)
            for v in chosen:
                x = _value_for(v, data.draw)
                _checked(inst, f"set {v.name} = {x!r}", lambda: inst.set(v, x))
            if _checked(inst, "exit", inst.exit_init) != check.OK:
                return
            for k in range(data.draw(st.integers(1, 4))):
                h = data.draw(st.floats(1e-6, 0.05))
                if _checked(inst, f"step {h!r}", lambda: inst.do_step(h)) != check.OK:
                    return
                _outputs_finite_if_ok(inst, f"step {k}")
        finally:
            inst.free()
    run()


def _not_long(h: float) -> bool:
    return not LONG_NONLINEAR_S < h < 1e300


def _sequences(step_sizes):
    return st.lists(st.tuples(st.lists(reals, min_size=2, max_size=2), step_sizes), min_size=1, max_size=8)


#: (nonlinear, [((a, b), h), ...]): the nonlinear model's steps leave out the long ones (LONG_NONLINEAR_S)
_input_and_step_cases = st.one_of(st.tuples(st.just(False), _sequences(steps)),
                                  st.tuples(st.just(True), _sequences(steps.filter(_not_long))))


def fuzz_inputs_and_steps(info, kind):
    inputs = info.of("input", "Real")

    @FUZZ
    @given(_input_and_step_cases)
    @example((False, EDGE_STEPS))
    @example((True, [(ab, h) for ab, h in EDGE_STEPS if _not_long(h)]))
    def run(case):
        nonlinear, sequence = case
        TRIED[f"inputs and steps {kind}"] += 1
        _arm()
        HISTORY.clear()
        inst = check.LoggingInstance(info, "fuzz")
        try:
            values = {v: False for v in info.variables if v.name == "linearized" and nonlinear}
            inst.initialize(values)
            for (a, b), h in sequence:
                for v, x in zip(inputs, (a, b)):
                    _checked(inst, f"set {v.name} = {x!r}", lambda: inst.set(v, x))
                st_ = _checked(inst, f"step {h!r} at t = {inst.time!r}", lambda: inst.do_step(h))
                _outputs_finite_if_ok(inst, f"step {h!r}")
                if st_ == check.ERROR:
                    assert _checked(inst, "reset", lambda: inst.call("Reset")) == check.OK
                    inst.time = info.start
                    inst.initialize(values)
        finally:
            inst.free()
    run()


OPS = ("setup", "enter", "exit", "set", "get", "step", "get_state", "set_state", "serialize", "reset",
       "terminate", "status")
#: call sequences out of the FMI order: before initialization, after terminate, states before and after reset
EDGE_CALLS = [["step", "get", "set", "exit", "get_state", "set_state"],
              ["enter", "step", "terminate", "step", "reset", "set", "step", "get"],
              ["enter", "exit", "get_state", "reset", "set_state", "step", "serialize", "status"],
              ["setup", "setup", "enter", "enter", "exit", "exit", "terminate", "terminate", "reset", "terminate"]]


def fuzz_call_sequences(info, kind):
    inputs, outs = info.of("input", "Real"), info.of("output", "Real")

    def edge(calls):
        return example([(op, 0.01, 1e-3) for op in calls])

    @FUZZ
    @given(st.lists(st.tuples(st.sampled_from(OPS), reals, steps), min_size=1, max_size=20))
    @edge(EDGE_CALLS[0])
    @edge(EDGE_CALLS[1])
    @edge(EDGE_CALLS[2])
    @edge(EDGE_CALLS[3])
    def run(ops):
        TRIED[f"call sequences {kind}"] += 1
        _arm()
        HISTORY.clear()
        inst = check.LoggingInstance(info, "fuzz")
        states = []
        try:
            for op, x, h in ops:
                call = {
                    "setup": lambda: inst.enter_init() if False else inst.call(
                        "SetupExperiment", *_setup_args(info)),
                    "enter": lambda: inst.call("EnterInitializationMode"),
                    "exit": inst.exit_init,
                    "set": lambda: inst.set(inputs[0], x),
                    "get": lambda: inst.get_reals(outs)[0],
                    "step": lambda: inst.do_step(h),
                    "get_state": lambda: _save(inst, states),
                    "set_state": lambda: inst.call("SetFMUstate", states[-1]) if states else check.OK,
                    "serialize": lambda: inst.serialize(states[-1])[0] if states else check.OK,
                    "reset": lambda: inst.call("Reset"),
                    "terminate": lambda: inst.call("Terminate"),
                    "status": lambda: _status(inst),
                }[op]
                st_ = _checked(inst, op, call)
                if op == "reset" and st_ == check.OK:
                    inst.time = info.start
                if op in ("step", "set") and st_ == check.OK:
                    _outputs_finite_if_ok(inst, op)
            for s in states:
                _checked(inst, "free state", lambda: inst.call("FreeFMUstate", __import__("ctypes").byref(s)))
        finally:
            inst.free()
    run()


def _setup_args(info):
    from fmpy.fmi2 import fmi2Boolean, fmi2Real
    return fmi2Boolean(0), fmi2Real(0.0), fmi2Real(info.start), fmi2Boolean(0), fmi2Real(0.0)


def _save(inst, states):
    st_, state = inst.get_state()
    if st_ == check.OK:
        states.append(state)
    return st_


def _status(inst):
    import ctypes
    value = ctypes.c_double()
    return inst.call("GetRealStatus", ctypes.c_int(2), ctypes.byref(value))  # fmi2LastSuccessfulTime


# --------------------------------------------------------------------------- each fuzz in a child process
FUZZERS = {"parameters": fuzz_parameters, "inputs_and_steps": fuzz_inputs_and_steps,
           "call_sequences": fuzz_call_sequences}


def child(which: str, path: str, kind: str) -> None:
    """Entry point of the child process: run the fuzzers ``which`` (comma-separated) on one FMU, print
    the cases tried."""
    info = check.load(path)
    for name in which.split(","):
        FUZZING[0] = name
        FUZZERS[name](info, kind)
    print(json.dumps(dict(TRIED)))
