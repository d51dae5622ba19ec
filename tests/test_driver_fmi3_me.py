"""Tier 3: the driver runs FMI 3.0 Model Exchange (``fmi3/<Name>.fmu``, ``interface="me"``) on the CVode loop
of FMI 2.0 Model Exchange (one loop, the FMI 3.0 calls underneath).

- Against FMI 2.0 Model Exchange (the same model under the same CVode settings: the same right-hand sides,
  steps and roots): every output within 1e-10 of its peak (a difference of 0 is measured).
- Against co-simulation over the held road of test_model_exchange.py (two drops that lift the wheel
  off, a bump onto the stops, 5 ms hold; ``run_steps``: CVode stopped and restarted at each step): 1e-8 of
  each output's peak for the models whose modes are all linear (the co-simulation step is expm, exact; the
  linearized two-mass car through its 20 contact changes at rtol 1e-11, as there), 1e-6 for the nonlinear
  two-mass car with stops.
- The state events CVode's root finding located (``state_events``): lift-off and stop engagement within
  1e-8 s of the co-simulation model's own event time (a bisection of its step, as test_model_exchange.py).
- The command line: ``simulate`` of an FMI 3.0 FMU with ``--interface me``, its sidecar naming the solver; ``check``
  runs its interface checks (fmusim ``--interface-type me``, the driver, the comparison with co-simulation).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from airsusp_fmu.export.native import native_path
from airsusp_fmu.host import roads
from airsusp_fmu.host.fmu import FMU

from test_model_exchange import H, N, STOPS, _co_simulation_event, road

pytestmark = pytest.mark.fmu

NONLINEAR_STOPS = {"linearized": False, **STOPS}


def _held_inputs():
    return np.array([[road(k * H), 0.0] for k in range(N)])


def _peak_error(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300))


def test_fmi3_model_exchange_equals_fmi2_model_exchange(fmu_dir, fmi3_paths):
    name = "FAVQuarterCar2"
    with FMU(native_path(fmu_dir, name), build=False, interface="me") as m2, \
            FMU(fmi3_paths[name], build=False, interface="me") as m3:
        assert (m3.fmi_version, m3.interface) == ("3.0", "me")
        a = m2.simulate(roads.Sine(0.01, 1.5), duration=0.5, step=1e-3, start_values=NONLINEAR_STOPS)
        b = m3.simulate(roads.Sine(0.01, 1.5), duration=0.5, step=1e-3, start_values=NONLINEAR_STOPS)
    err = {n: _peak_error(a[n], b[n]) for n in a.dtype.names}
    assert max(err.values()) <= 1e-10, err


@pytest.mark.parametrize("fmi, name, start, rtol, tol", [(3, "PassiveQuarterCar", {}, 1e-10, 1e-8),
                                                         (3, "FAVQuarterCar2", {}, 1e-11, 1e-8),
                                                         (3, "FAVQuarterCar2", NONLINEAR_STOPS, 1e-10, 1e-6),
                                                         (2, "FAVQuarterCar2", {}, 1e-11, 1e-8)])
def test_model_exchange_steps_equal_co_simulation_through_lift_off(fmu_dir, fmi3_paths, fmi, name, start, rtol, tol):
    """Each step's start is an input event of the loop: the road dropping away at a step's start lifts the wheel
    off there (the inputs had been set in continuous-time mode, where no indicator crossed: the tyre stayed on
    the road, z 4 % off co-simulation after the first drop, FMI 2.0 as 3.0)."""
    path = fmi3_paths[name] if fmi == 3 else native_path(fmu_dir, name)
    rows = {}
    for interface in ("cs", "me"):
        with FMU(path, build=False, interface=interface) as fmu:
            fmu.rtol = rtol
            fmu.initialize(start_values=start)
            names = [n for n in fmu.outputs if fmu.variables[n].type in ("Real", "Float64")]
            rows[interface] = fmu.run_steps(0.0, H, _held_inputs(), list(fmu.input_pair), names)
    err = {n: _peak_error(rows["cs"][:, j], rows["me"][:, j]) for j, n in enumerate(names)}
    assert max(err.values()) <= tol, err
    if "E_diss" in names:
        assert rows["me"][-1, names.index("E_diss")] > 0.0     # [J]: integrated, not left at 0


def _first_event_inside_a_step(path, crossed_rows, crossed):
    """The co-simulation event time [s] of the first step that ends crossed and starts not, located inside the
    step (a crossing at a step's start is the held road's input event, not a state event)."""
    for k in np.flatnonzero(crossed_rows[1:] & ~crossed_rows[:-1]) + 1:
        t = _co_simulation_event(path, NONLINEAR_STOPS, crossed, int(k))
        if t - k * H > 1e-9:
            return t
    raise AssertionError("no state event inside a step")


def test_fmi3_model_exchange_locates_lift_off_and_stop_engagement(fmu_dir, fmi3_paths):
    name = "FAVQuarterCar2"
    with FMU(fmi3_paths[name], build=False, interface="me") as me:
        me.initialize(start_values=NONLINEAR_STOPS)
        out = me.run_steps(0.0, H, _held_inputs(), ["u", "du"], ["lift_off", "stroke"])
        events = list(me.state_events)
    path = native_path(fmu_dir, name)                      # FMI 2.0 co-simulation: FMI 3.0's, bit for bit
    t_lift = _first_event_inside_a_step(path, out[:, 0] > 0.5, lambda m: m.fmu.getBoolean([m.vr["lift_off"]])[0])
    t_stop = _first_event_inside_a_step(path, np.abs(out[:, 1]) >= STOPS["stop_clearance"],
                                        lambda m: abs(m.get("stroke")[0]) > STOPS["stop_clearance"])
    assert min(abs(t - t_lift) for t in events) < 1e-8, (t_lift, events)
    assert min(abs(t - t_stop) for t in events) < 1e-8, (t_stop, events)


def test_cli_simulates_fmi3_model_exchange(fmi3_paths, tmp_path):
    out = tmp_path / "me3.csv"
    done = subprocess.run([sys.executable, "-m", "airsusp_fmu.cli", "simulate", str(fmi3_paths["BPRQuarterCar"]),
                           "--interface", "me", "--road", "sine", "--duration", "0.05", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = np.genfromtxt(out, delimiter=",", names=True)
    assert rows["E_diss"][-1] > 0.0 and np.all(np.isfinite(rows["z"]))
    about = json.loads(Path(str(out) + ".json").read_text())["fmu"]
    assert (about["fmi_version"], about["interface"]) == ("3.0", "me") and "CVode" in about["solver"]


def test_check_runs_fmi3_model_exchange(fmi3_paths):
    from airsusp_fmu.compliance.interfaces import INTERFACE_CHECKS, run_interface_checks
    from tools import find
    results = run_interface_checks(fmi3_paths["PassiveQuarterCar"], "me", fmusim=find("fmusim"))
    status = {r.name: r.status for r in results}
    assert list(status) == list(INTERFACE_CHECKS)
    assert status.pop("compliance-checker") == "skip"       # it reads FMI 1.0 and 2.0 only
    assert status.pop("fmusim") == ("pass" if find("fmusim") else "skip")
    assert set(status.values()) == {"pass"}, [r.line() for r in results]


def _cli(*args):
    done = subprocess.run([sys.executable, "-m", "airsusp_fmu.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done


def test_cli_sweeps_and_rides_fmi3_model_exchange(fmu_dir, fmi3_paths, tmp_path):
    # sweep: the passive car's |z/u| at 1 Hz through FMI 3.0 Model Exchange against Eq. 34,
    # H = (1 + 2 zeta j r) / (1 - r^2 + 2 zeta j r), r = f / f_n (the CSV's analytic columns), to 1e-5
    _cli("sweep", fmi3_paths["PassiveQuarterCar"], "--interface", "me", "--fmin", "1", "--fmax", "1", "--n", "1",
         "--jobs", "1", "--out", tmp_path / "s.csv", "-q")
    s = np.genfromtxt(tmp_path / "s.csv", delimiter=",", names=True)
    assert abs(s["magnitude"] - s["analytic_magnitude"]) < 1e-5 * s["analytic_magnitude"]
    assert abs(s["phase_deg"] - s["analytic_phase_deg"]) < 1e-3
    # ride: the two-mass BPR car over 1 s of class C road through FMI 3.0 Model Exchange: its metrics equal FMI 2.0
    # Model Exchange's to 1e-9 (the same road, solver and settings) and co-simulation's to 1e-3 (Model Exchange
    # takes the road's cubic Hermite, co-simulation its chords: the tyre load, 1e-4 apart, sees that most)
    metrics = {}
    for key, fmu, extra in (("me3", fmi3_paths["BPRQuarterCar2"], ("--interface", "me")),
                            ("me2", native_path(fmu_dir, "BPRQuarterCar2"), ("--interface", "me")),
                            ("cs2", native_path(fmu_dir, "BPRQuarterCar2"), ())):
        _cli("ride", fmu, *extra, "--road-class", "C", "--speed", "20", "--duration", "1", "--json",
             tmp_path / f"{key}.json", "-q")
        metrics[key] = json.loads((tmp_path / f"{key}.json").read_text())
    for name in ("a_w", "vdv", "stroke_rms", "tyre_load_rms_ratio"):
        assert metrics["me3"][name] == pytest.approx(metrics["me2"][name], rel=1e-9), name
        assert metrics["me3"][name] == pytest.approx(metrics["cs2"][name], rel=1e-3), name


def test_a_failed_model_exchange_run_leaves_stderr_to_the_driver(fmi3_paths, capfd):
    # SUNDIALS' default error handler printed "[ERROR][rank 0][...cvode.c:...][cvHandleFailure] ..." under fmpy's,
    # beside the FMUError that says the same
    from airsusp_fmu.host.fmu import FMUError
    with FMU(fmi3_paths["BPRQuarterCar"], build=False, interface="me") as fmu:
        with pytest.raises(FMUError, match=r"stroke = -0.1000\d* m violates the rule: \|stroke\| <= h_S = 0.1 m"):
            fmu.simulate(roads.Sine(0.3, 1.0), 1.0, step=1e-3)
        rest = fmu.simulate(roads.Sine(0.01, 1.0), 0.2, step=1e-3)        # the instance runs on
    assert "[ERROR]" not in capfd.readouterr().err and np.all(np.isfinite(rest["z"]))
