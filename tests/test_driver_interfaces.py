"""Tier 3: the driver runs FMI 2.0 co-simulation, FMI 2.0 Model Exchange and FMI 3.0 co-simulation FMUs.

Model Exchange (``interface="me"``) is integrated by fmpy's CVode (BDF, rtol 1e-10, absolute tolerances
rtol times the FMU's nominals) with the inputs set in every right-hand side:

- ``simulate`` gives CVode the cubic Hermite road through the exact ``u(t_k)``, ``du(t_k)``; co-simulation
  gets the chord of each step, whose value error is ``(omega h)^2 / 8`` of the amplitude. At 1.5 Hz and
  h = 0.25 ms that is 2.8e-6 of the 1 cm road, and the body follows the road below its resonance, so
  z, v and the stroke of both runs agree within 1e-6 of their peak (the rates an output reads directly,
  a passive damper's ``du``, differ by the chord's first-order error instead: not compared there).
- ``run_steps`` (what sweeps use) gives CVode co-simulation's own input, ``u_k + du_k (t - t_k)`` over
  each step, CVode restarted at every step: then every output agrees to the integration tolerance (on
  the linear passive car, whose co-simulation step is exact: 6.3e-8 of its peak measured over 300
  restarts at rtol 1e-10, held to 2e-7).

FMI 3.0 runs the FMI 2.0 model under the FMI 3.0 calls: the same rows (1e-12; 0 is seen).
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from airsusp_fmu.export.native import native_path
from airsusp_fmu.host import roads
from airsusp_fmu.host.engine import chosen_engine, runs_in_engine
from airsusp_fmu.host.fmu import FMU, UnsupportedFMUError
from airsusp_fmu.sweeps.sweep import sweep

pytestmark = pytest.mark.fmu

ROAD = roads.Sine(0.01, 1.5)
NONLINEAR = {"linearized": False}


def _peak_error(a, b, names):
    return {n: float(np.max(np.abs(a[n] - b[n])) / max(np.max(np.abs(a[n])), 1e-300)) for n in names}


@pytest.mark.parametrize("name, start", [("PassiveQuarterCar", None), ("BPRQuarterCar", NONLINEAR)])
def test_simulate_model_exchange_equals_co_simulation(fmu_dir, name, start):
    path = native_path(fmu_dir, name)
    with FMU(path, build=False) as cs, FMU(path, build=False, interface="me") as me:
        assert (cs.interface, me.interface) == ("cs", "me")
        a = cs.simulate(ROAD, duration=0.5, step=2.5e-4, start_values=start)
        b = me.simulate(ROAD, duration=0.5, step=2.5e-4, start_values=start)
    err = _peak_error(a, b, ["z", "v", "stroke"])
    assert max(err.values()) < 1e-6, err
    assert np.array_equal(a["time"], b["time"]) and np.array_equal(a["u"], b["u"])


def test_model_exchange_steps_equal_co_simulation(fmu_dir):
    """The same chord ramps through run_steps: every output, the damper force on du included, to 2e-7."""
    path = native_path(fmu_dir, "PassiveQuarterCar")
    h, n = 1e-3, 300
    t = np.arange(n + 1) * h
    w = ROAD.u(t)
    inputs = np.column_stack([w[:-1], np.diff(w) / h])
    rows = []
    for interface in ("cs", "me"):
        with FMU(path, build=False, interface=interface) as fmu:
            fmu.initialize()
            rows.append(fmu.run_steps(0.0, h, inputs, ["u", "du"], fmu.outputs))
            outs = fmu.outputs
    peak = np.maximum(np.max(np.abs(rows[0]), axis=0), 1e-300)
    err = dict(zip(outs, np.max(np.abs(rows[0] - rows[1]), axis=0) / peak))
    assert max(v for k, v in err.items() if k != "F_stop") < 2e-7, err


@pytest.mark.parametrize("name, start, tol", [("BPRQuarterCar", NONLINEAR, 1e-6), ("FAVQuarterCar", None, 1e-7)])
def test_model_exchange_integrates_the_dissipated_energy(fmu_dir, name, start, tol):
    """E_diss = int P_diss dt [J], a continuous state in Model Exchange (its rate the dissipated power: the
    isentropic enthalpy drop at the resistance, or (p_a - p_b)^2 / (R rho0) when linearized), against the
    co-simulation step's quadrature over the same chord ramps. Measured over 500 steps of 1 ms of the 1.5 Hz
    road (6.6 J dissipated): 3.1e-8 of the final E_diss (nonlinear BPR) and 3.7e-8 (linearized FAV, whose
    co-simulation quadrature is exact): CVode's error at rtol 1e-10 through 500 restarts, held to the issue's
    1e-6 for a nonlinear model and to 1e-7 for the linear one (1e-8 is the held-road test's, at rtol 1e-11,
    in test_model_exchange.py)."""
    path = native_path(fmu_dir, name)
    h, n = 1e-3, 500
    w = ROAD.u(np.arange(n + 1) * h)
    inputs = np.column_stack([w[:-1], np.diff(w) / h])
    rows = []
    for interface in ("cs", "me"):
        with FMU(path, build=False, interface=interface) as fmu:
            fmu.initialize(start_values=start)
            rows.append(fmu.run_steps(0.0, h, inputs, ["u", "du"], ["E_diss"])[:, 0])
    assert rows[0][-1] > 1.0                  # [J]: the resistance did work
    assert np.max(np.abs(rows[1] - rows[0])) <= tol * rows[0][-1], np.max(np.abs(rows[1] - rows[0])) / rows[0][-1]


def test_fmi3_simulate_equals_fmi2(fmu_dir, fmi3_paths):
    with FMU(native_path(fmu_dir, "BPRQuarterCar"), build=False) as f2, \
            FMU(fmi3_paths["BPRQuarterCar"], build=False) as f3:
        assert (f2.fmi_version, f3.fmi_version, f3.interface) == ("2.0", "3.0", "cs")
        start = {**NONLINEAR, "R": 3e7}            # a Float64 start value, typed and checked as a Real one
        a = f2.simulate(ROAD, duration=0.5, step=1e-3, start_values=start, engine="python")
        b = f3.simulate(ROAD, duration=0.5, step=1e-3, start_values=start)
    err = _peak_error(a, b, a.dtype.names)
    assert max(err.values()) <= 1e-12, err


def test_an_fmi3_failure_names_fmi3_statuses(fmi3_paths):
    # "fmi3DoStep returned fmi2Error" with "[fmi2Error]" in the FMU's log
    from airsusp_fmu.host.fmu import FMUError
    with FMU(fmi3_paths["BPRQuarterCar"], build=False) as f3:
        with pytest.raises(FMUError) as exc:
            f3.simulate(roads.Sine(0.3, 1.0), duration=1.0, step=1e-3)
    text = str(exc.value)
    assert "fmi3DoStep returned fmi3Error" in text and "[fmi3Error]" in text and "fmi2" not in text


def test_by_name_fmi3_and_model_exchange(fmu_dir):
    with FMU("PassiveQuarterCar", fmu_dir=fmu_dir, build=False, kind="native", fmi=3) as f3:
        assert f3.path.parent.name == "fmi3" and f3.fmi_version == "3.0"
    with FMU("PassiveQuarterCar", fmu_dir=fmu_dir, build=False, kind="native", interface="me") as me:
        assert me.interface == "me" and isinstance(me, FMU)


def test_engine_runs_model_exchange_and_not_fmi3(fmu_dir, fmi3_paths):
    """The C engine runs FMI 2.0 co-simulation and Model Exchange (fmpy's CVode, the right-hand side in C, the
    Python path's result to rounding: tests/test_engine_exchange.py); FMI 3.0 runs in the Python path."""
    path = native_path(fmu_dir, "PassiveQuarterCar")
    with FMU(path, build=False, interface="me") as me, FMU(fmi3_paths["PassiveQuarterCar"], build=False) as f3, \
            FMU(path, build=False) as cs:
        assert runs_in_engine(cs) and runs_in_engine(me) and not runs_in_engine(f3)
        assert chosen_engine(me, "c") is not None and chosen_engine(f3, "c") is None
        a = me.simulate(ROAD, duration=0.1, step=1e-3, engine="c")
        b = me.simulate(ROAD, duration=0.1, step=1e-3, engine="python")
        assert max(_peak_error(b, a, a.dtype.names).values()) <= 1e-9
        c = f3.simulate(ROAD, duration=0.1, step=1e-3, engine="c")
        d = cs.simulate(ROAD, duration=0.1, step=1e-3, engine="python")
        assert np.array_equal(c, d)


def test_refusals_are_one_line(fmu_paths, fmi3_paths):
    with pytest.raises(UnsupportedFMUError) as e:
        FMU(fmu_paths["PassiveQuarterCar"], build=False, interface="me")      # pythonfmu: co-simulation only
    assert "\n" not in str(e.value) and "without Model Exchange" in str(e.value)
    with pytest.raises(UnsupportedFMUError, match="interface = 'xx'"):
        FMU(fmi3_paths["PassiveQuarterCar"], build=False, interface="xx")
    cli = [sys.executable, "-m", "airsusp_fmu.cli", "simulate", str(fmu_paths["PassiveQuarterCar"]),
           "--interface", "me", "--road", "sine", "--duration", "0.1", "--out", "-"]
    done = subprocess.run(cli, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and "without Model Exchange" in done.stderr


def test_sweep_through_model_exchange(fmu_dir):
    """A stepped sine through Model Exchange (run_steps) measures the co-simulation's transmissibility."""
    path = native_path(fmu_dir, "PassiveQuarterCar")
    with FMU(path, build=False) as cs, FMU(path, build=False, interface="me") as me:
        a = sweep(cs, frequencies=[1.0], jobs=1)
        b = sweep(me, frequencies=[1.0], jobs=1)
    assert abs(b.magnitude[0] - a.magnitude[0]) < 1e-6 * a.magnitude[0]
    assert abs(b.phase_deg[0] - a.phase_deg[0]) < 1e-4


def test_cross_check_model_exchange_and_fmi3_parts(fmu_dir, fmi3_paths, tmp_path):
    """The 2.0/me, 3.0/cs and 3.0/me parts of the Cross-Check tree: written, imported (fmusim among the
    importers of 3.0/me, with --interface-type me), passed, valid to fmpy."""
    from airsusp_fmu.compliance import crosscheck as xc
    from tools import find
    fmus = {"native": {"PassiveQuarterCar": native_path(fmu_dir, "PassiveQuarterCar")},
            "fmi3": {"PassiveQuarterCar": fmi3_paths["PassiveQuarterCar"]}}
    lines = xc.cross_check(tmp_path, fmus, fmusim=find("fmusim"), fmucheck=find("fmuCheck"),
                           parts=[("2.0", "me"), ("3.0", "cs"), ("3.0", "me")])
    for part in ("2.0/me", "3.0/cs", "3.0/me"):
        folder = tmp_path / "fmus" / part / "linux64/airsusp-fmu-native/0.1.0/PassiveQuarterCar"
        assert sorted(p.name for p in folder.iterdir()) == sorted(
            ["PassiveQuarterCar.fmu", "PassiveQuarterCar_in.csv", "PassiveQuarterCar_ref.csv",
             "PassiveQuarterCar_ref.opt", "ReadMe.md"])
        assert list((tmp_path / "results" / part / "linux64/FMPy").rglob("passed"))
    if find("fmusim"):
        assert list((tmp_path / "results/3.0/me/linux64/fmusim").rglob("passed"))
    assert all(ok for ok, _ in lines), lines
    assert {line.split(": ")[1].split(" native")[0].split(" fmi3")[0] for _, line in lines} == {
        "FMI 2.0 me", "FMI 3.0 cs", "FMI 3.0 me"}
    n_fmus, n_results, problems = xc.validate(tmp_path)
    assert n_fmus == 3 and n_results == len(lines)
    assert problems == []
