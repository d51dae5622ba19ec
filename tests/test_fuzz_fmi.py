"""Property-based fuzzing (hypothesis) of both kinds of every FMU through the raw fmi2* functions.

Three properties of every call, whatever the parameters, inputs, step sizes (0, tiny, huge, negative,
NaN, infinite, uneven) and call sequence:

- its status is fmi2OK, fmi2Warning, fmi2Discard or fmi2Error: never fmi2Fatal, never a crash;
- a fmi2Discard or fmi2Error comes with a log message from that call;
- fmi2OK never goes with a NaN or an infinity among the outputs read after it.

A hang is caught by a watchdog (faulthandler): a case still running after 120 s dumps the stack and ends
the process. Hypothesis found one: a linearized step of 1e300 s looped for ever in the balancing of
expm(A h) (A h overflowed to inf); a regression test below runs it in a subprocess with a timeout.
Each fuzzer starts from explicit cases at the edges (every special step size in one run, each call out
of order) and then tries EXAMPLES drawn cases; the number of cases each tried is written at the end of
the run (the ``cases`` summary), to quote it. The nonlinear model's steps longer than LONG_NONLINEAR_S
(7 s of one core for 1e6 s in the pythonfmu kind) are not drawn: test_a_long_nonlinear_step_ends takes
1e3 s and 1e6 s once on each integrator of each kind.
"""
from __future__ import annotations

import faulthandler
import json
import math
import os
import subprocess
import sys
from collections import Counter

import pytest
from hypothesis import HealthCheck, example, given, settings, strategies as st

import hypothesis_profiles  # noqa: F401  (the child processes load no conftest: the same profile as the run)
from airsusp_fmu.compliance import check
from fmu_kinds import CASES, fmu_of

pytestmark = pytest.mark.fmu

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


@pytest.mark.parametrize("kind,name", CASES)
def test_fuzz(fmu_paths, kind, name, tmp_path, record_property):
    """Every fuzzer on one FMU in a child process: a crash or a hang fails this test, not the run, and
    names the fuzzer and the call it was in."""
    path = fmu_of(fmu_paths, kind, name)
    which = ",".join(sorted(FUZZERS))
    here = os.path.dirname(os.path.abspath(__file__))
    case_file = tmp_path / "case.txt"
    env = dict(os.environ, AIRSUSP_FUZZ_CASE_FILE=str(case_file),
               PYTHONPATH=os.pathsep.join([here, os.path.dirname(here), os.environ.get("PYTHONPATH", "")]))
    code = f"import test_fuzz_fmi as T; T.child({which!r}, {str(path)!r}, {kind!r})"
    try:
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                             timeout=len(FUZZERS) * HANG_S + 60)
        rc, out, err = res.returncode, res.stdout, res.stderr
    except subprocess.TimeoutExpired as exc:
        rc, out, err = "timeout", exc.stdout or "", exc.stderr or ""
    last = case_file.read_text().strip() if case_file.is_file() else "(none)"
    assert rc == 0, (f"{which} fuzzing of {kind} {name}: exit {rc} (a hang ends the child after {HANG_S} s); "
                     f"the call it was in: {last}\n{(err if isinstance(err, str) else err.decode())[-3000:]}")
    for key, n in json.loads(out.strip().splitlines()[-1]).items():
        record_property("cases", ("fuzz_fmi", f"{key} {name}", n))


# --------------------------------------------------------------------------- what the fuzzing found
_LONG_STEP = """
import sys
from airsusp_fmu import check
for path in sys.argv[1:]:
    info = check.load(path)
    inst = check.LoggingInstance(info, "long")
    inst.initialize()
    ins = info.of("input", "Real")
    inst.set(ins[0], 0.01)
    inst.set(ins[1], 0.0)
    st = inst.do_step(1e300)
    y = inst.get_reals(info.of("output", "Real"))[1]
    print(info.identifier, check.STATUS_NAMES[st], all(abs(v) < float("inf") for v in y),
          inst.texts(check.DISCARD)[-1:])
    inst.free()
"""


@pytest.mark.parametrize("kind", ["python", "native"])
def test_a_step_of_1e300_s_ends(fmu_paths, kind):
    """A linearized step so long that A h may overflow ends: fmi2OK with finite outputs, or refused with a message."""
    import subprocess
    import sys
    from airsusp_fmu.catalog import FMU_NAMES
    paths = [str(fmu_of(fmu_paths, kind, n)) for n in FMU_NAMES]
    res = subprocess.run([sys.executable, "-c", _LONG_STEP, *paths], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr[-2000:]
    lines = res.stdout.splitlines()
    assert len(lines) == len(FMU_NAMES)
    for line in lines:  # fmi2OK with finite outputs (a stable model at rest), or refused with a message
        assert line.split()[1:3] == ["fmi2OK", "True"] or (
            line.split()[1] in ("fmi2Discard", "fmi2Error") and not line.endswith("[]")), line
    print("\n" + "\n".join(lines))


_LONG_NONLINEAR_STEP = """
import sys
from airsusp_fmu import check
for path in sys.argv[1:]:
    for h in (1e3, 1e6):
        info = check.load(path)
        inst = check.LoggingInstance(info, "long")
        inst.initialize({v: False for v in info.variables if v.name == "linearized"})
        ins = info.of("input", "Real")
        inst.set(ins[0], 0.01)
        inst.set(ins[1], 0.0)
        st = inst.do_step(h)
        y = inst.get_reals(info.of("output", "Real"))[1]
        print(info.identifier, h, check.STATUS_NAMES[st], all(abs(v) < float("inf") for v in y),
              inst.texts(check.DISCARD)[-1:])
        inst.free()
"""
#: the nonlinear models of each integrator: the adaptive one (BPRQuarterCar) and the piecewise one (its tyre
#: lifts off: BPRQuarterCar2); the native kind is fast enough to take every nonlinear model
_LONG_NONLINEAR_MODELS = {"python": ("BPRQuarterCar", "BPRQuarterCar2"),
                          "native": ("BPRQuarterCar", "FAVQuarterCar", "BPRStrut", "FAVStrut", "BPRQuarterCar2",
                                     "FAVQuarterCar2")}


@pytest.mark.parametrize("kind", ["python", "native"])
def test_a_long_nonlinear_step_ends(fmu_paths, kind):
    """A nonlinear step of 1e3 s and of 1e6 s (the long steps the fuzzers leave out for the nonlinear model)
    ends within the watchdog's time: fmi2OK with finite outputs, or fmi2Discard / fmi2Error with a message."""
    paths = [str(fmu_of(fmu_paths, kind, n)) for n in _LONG_NONLINEAR_MODELS[kind]]
    res = subprocess.run([sys.executable, "-c", _LONG_NONLINEAR_STEP, *paths], capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    lines = res.stdout.splitlines()
    assert len(lines) == 2 * len(paths)
    for line in lines:
        status, finite = line.split()[2:4]
        assert (status, finite) == ("fmi2OK", "True") or (
            status in ("fmi2Discard", "fmi2Error") and not line.endswith("[]")), line
    print("\n" + "\n".join(lines))


def test_balance_ends_on_an_infinite_entry():
    import subprocess
    import sys
    code = "from airsusp_fmu.physics.linalg import balance; print(balance([[1.0, float('inf')], [1.0, 2.0]]))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert res.returncode == 0 and res.stdout.strip() == "[1.0, 1.0]"


@pytest.mark.parametrize("value,derandomized", [(None, True), ("random", False), ("yes", None)])
def test_the_fuzzers_draw_the_same_cases_unless_fresh_ones_are_asked_for(value, derandomized):
    """The profile of tests/hypothesis_profiles.py in a child process, as the fuzzers' children load it:
    derandomized unless AIRSUSP_HYPOTHESIS=random; another value is refused, naming the variable."""
    here = os.path.dirname(os.path.abspath(__file__))
    env = {k: v for k, v in os.environ.items() if k != "AIRSUSP_HYPOTHESIS"}
    if value is not None:
        env["AIRSUSP_HYPOTHESIS"] = value
    env["PYTHONPATH"] = os.pathsep.join([here, os.path.dirname(here), os.environ.get("PYTHONPATH", "")])
    res = subprocess.run([sys.executable, "-c", "import test_fuzz_fmi as T; print(T.FUZZ.derandomize)"],
                         capture_output=True, text=True, env=env, timeout=120)
    if derandomized is None:
        assert res.returncode != 0 and "AIRSUSP_HYPOTHESIS = 'yes'" in res.stderr, res.stderr[-2000:]
    else:
        assert res.returncode == 0 and res.stdout.split() == [str(derandomized)], res.stderr[-2000:]
