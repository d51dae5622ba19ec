"""Tier 3: every nonlinear FMU, with each resistance law, takes the steps external masters send.

Driven three ways, as a user would: ``fmpy.simulate_fmu`` with an input table, fmpy's
command line with an input CSV, and random step sizes from 1e-7 to 0.5 s through the raw
fmi2DoStep. Each run must reach its stop time with every step fmi2OK.

The input is a sine at 1.5 Hz (near the sprung-mass resonance): a 10 mm road for the
quarter-cars (stroke about 15 mm), a 20 mm extension for the struts, both well inside
the 0.1 m semi-stroke.
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import fmpy

from airsusp_fmu.compliance.raw import LAST_SUCCESSFUL_TIME, OK, WARNING, RawInstance

pytestmark = pytest.mark.fmu

NONLINEAR = ["BPRQuarterCar", "FAVQuarterCar", "BPRStrut", "FAVStrut"]
LAWS = [1, 2, 3]
OMEGA = 2 * math.pi * 1.5
#: communication step [s] -> simulated span [s]. Masters accumulate time, so most steps are
#: h (1 +- 1e-13); before the integrator stretched a sub-step that would leave a sliver, fmpy's
#: simulate_fmu stopped at 0.0078 s with 1e-6 s steps and at 0.5002 s with 1e-4 s steps, so those
#: spans cover the first failures (1e4 and 6e3 steps); the larger steps run for 2 s (ONE_LAW_STEPS:
#: the sizes each FMU takes with one law).
SPANS = {1e-6: 0.01, 1e-5: 0.02, 1e-4: 0.6, 5e-4: 1.0, 1e-3: 2.0}


def _signals(name):
    names = ("u", "du") if "QuarterCar" in name else ("x", "dx")
    amplitude = 0.01 if "QuarterCar" in name else 0.02
    return names, amplitude


def _input_table(name, span, h):
    """The sine and its exact rate on a grid of about 2000 points (fmpy interpolates between them)."""
    (w, dw), a = _signals(name)
    t = np.linspace(0.0, span, 2001) if span / h > 2000 else np.arange(0.0, span + h / 2, h)
    return np.array(list(zip(t, a * np.sin(OMEGA * t), a * OMEGA * np.cos(OMEGA * t))),
                    dtype=[("time", float), (w, float), (dw, float)])


#: the command line: one run per FMU, the three laws and four of the five sizes among them (a run takes up to
#: 2 s, most of it the interpreter's start and imports). It runs fmpy's simulate_fmu with the same input (the
#: table as CSV in %.18e, which reads back to the same doubles) and output interval (which alone sets a
#: co-simulation's communication points), so it takes the same steps as the in-process run of that FMU, law and
#: size, which it replaces: it asserts what that run asserts, and that the start values reached the FMU (read
#: back from it)
CLI_CASES = [(name, LAWS[i % len(LAWS)], list(SPANS)[(2 * i + 1) % len(SPANS)]) for i, name in enumerate(NONLINEAR)]
#: the step sizes each FMU takes with one law only, every law on some FMU at each size (the command line's law
#: where it runs that FMU and size): at these sizes every step of every law is one Dormand-Prince attempt,
#: accepted and stretched to the step's end (counted for each FMU and law: 7 right-hand sides per step, no
#: rejection), so the laws run the same step sequence and differ only in the right-hand side's values, which the
#: larger steps (where the orifice law rejects sub-steps) take with every law
ONE_LAW_STEPS = (1e-6, 1e-5)


def _one_law(name, h):
    cli = [c[1] for c in CLI_CASES if c[0] == name and c[2] == h]
    return cli or [LAWS[(NONLINEAR.index(name) + list(SPANS).index(h)) % len(LAWS)]]


CASES = [(name, law, h) for name in NONLINEAR for h in SPANS
         for law in (LAWS if h not in ONE_LAW_STEPS else _one_law(name, h))]
SIMULATE_CASES = [c for c in CASES if c not in CLI_CASES]


def _output(name):
    return "stroke" if "QuarterCar" in name else "F_dyn"


def _assert_reaches_the_stop_time(time, y, span, h):
    """Every communication point up to the stop time, and the output finite and moving."""
    assert time[-1] == pytest.approx(span, abs=h * 1e-6)
    assert len(time) == pytest.approx(span / h + 1, abs=1)
    assert np.all(np.isfinite(y)) and np.max(np.abs(y)) > 0


@pytest.mark.parametrize("name,law,h", SIMULATE_CASES)
def test_simulate_fmu_reaches_the_stop_time(fmu_paths, name, law, h):
    span = SPANS[h]
    res = fmpy.simulate_fmu(str(fmu_paths[name]), start_values={"linearized": False, "resistance": law},
                            stop_time=span, step_size=h, output_interval=h, input=_input_table(name, span, h))
    _assert_reaches_the_stop_time(res["time"], res[_output(name)], span, h)


@pytest.mark.parametrize("name,law,h", CLI_CASES)
def test_fmpy_command_line_reaches_the_stop_time(fmu_paths, tmp_path, name, law, h):
    span = SPANS[h]
    table = _input_table(name, span, h)
    csv_in, csv_out = tmp_path / "in.csv", tmp_path / "out.csv"
    np.savetxt(csv_in, np.column_stack([table[n] for n in table.dtype.names]), delimiter=",",
               header=",".join(table.dtype.names), comments="")
    out = _output(name)
    cmd = [sys.executable, "-m", "fmpy", "simulate", str(fmu_paths[name]), "--start-values", "linearized", "false",
           "resistance", str(law), "--input-file", str(csv_in), "--output-interval", repr(h),
           "--stop-time", repr(span), "--output-variables", out, "linearized", "resistance",
           "--output-file", str(csv_out)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    head, *rows = csv_out.read_text().strip().splitlines()
    columns = dict(zip([n.strip('"') for n in head.split(",")], zip(*(row.split(",") for row in rows))))
    assert set(columns["linearized"]) == {"False"} and set(map(float, columns["resistance"])) == {law}
    _assert_reaches_the_stop_time(np.array(columns["time"], float), np.array(columns[out], float), span, h)


_log_step = st.floats(-7.0, math.log10(0.5)).map(lambda e: 10.0 ** e)


@settings(max_examples=36, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=st.sampled_from(NONLINEAR), law=st.sampled_from(LAWS),
          steps=st.lists(_log_step, min_size=1, max_size=25))
def test_random_step_sizes_reach_the_stop_time(fmu_paths, name, law, steps):
    (w, dw), a = _signals(name)
    with RawInstance(fmu_paths[name]) as f:
        f.initialize(linearized=False, resistance=law)
        t = 0.0
        for h in steps:
            w0, w1 = a * math.sin(OMEGA * t), a * math.sin(OMEGA * (t + h))
            assert f.set_real(**{w: w0, dw: (w1 - w0) / h}) == OK, f.errors()
            # fmi2Warning is a completed step (the laminar pipe warns once of turbulent flow)
            assert f.do_step(t, h) in (OK, WARNING), (t, h, f.errors())
            t += h
            st_, values = f.get_values("Real", f.outputs)
            assert st_ == OK and all(math.isfinite(v) for v in values)
        assert f.real_status(LAST_SUCCESSFUL_TIME) == (OK, pytest.approx(t, rel=1e-12))
