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
1e3 s and 1e6 s once on each integrator of each kind. The fuzzers are in fmi_fuzzers.py, which their child
processes import (without pytest).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from fmi_fuzzers import FUZZERS, HANG_S
from fmu_kinds import CASES, fmu_of

pytestmark = pytest.mark.fmu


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
    code = f"import fmi_fuzzers as F; F.child({which!r}, {str(path)!r}, {kind!r})"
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
    res = subprocess.run([sys.executable, "-c", "import fmi_fuzzers as F; print(F.FUZZ.derandomize)"],
                         capture_output=True, text=True, env=env, timeout=120)
    if derandomized is None:
        assert res.returncode != 0 and "AIRSUSP_HYPOTHESIS = 'yes'" in res.stderr, res.stderr[-2000:]
    else:
        assert res.returncode == 0 and res.stdout.split() == [str(derandomized)], res.stderr[-2000:]
