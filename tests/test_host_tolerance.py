"""Tier 3: a host's relative tolerance sets the nonlinear models' sub-steps, in every kind of FMU.

FMI 2.0 suggests that a co-simulation slave with a variable-step integrator use the ``tolerance`` of
``fmi2SetupExperiment`` (``fmi3EnterInitializationMode`` in FMI 3.0) as its relative tolerance. The FMUs do:
with ``toleranceDefined`` the Dormand-Prince sub-steps of a nonlinear model go to that tolerance instead of the
default (``physics.assemblies.default_rtol``: 1e-9, 5e-10 with the orifice); without it nothing changes.
Compared here with the physics stepped to the same ``rtol``, the same inputs and steps: the kinds run the
physics' sub-step sequence, so they agree with it to rounding.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract

from airsusp_fmu import physics
from airsusp_fmu.compliance.raw import ERROR, OK, RawInstance
from fmi3_raw import Raw3
from fmu_kinds import fmu_of

pytestmark = pytest.mark.fmu

#: a 10 mm, 1.5 Hz road (near the body resonance) in 40 steps of 10 ms, as a master sends it
H, STEPS, A, OMEGA = 0.01, 40, 0.01, 2 * math.pi * 1.5


def _road(k):
    """(u [m], du [m/s]) over step k: the chord of the sine, as a master's linear ramp."""
    u0, u1 = A * math.sin(OMEGA * k * H), A * math.sin(OMEGA * (k + 1) * H)
    return u0, (u1 - u0) / H


def _physics_z(rtol, **values):
    """z [m] after each step of the physics quarter-car sub-stepping to ``rtol``."""
    model = physics.QuarterCar(physics.BPRParams(linearized=False, **values), rtol=rtol)
    out = []
    for k in range(STEPS):
        model.step(H, *_road(k))
        out.append(model.get_state()[0])
    return out


def _fmi2_z(path, tolerance, **values):
    f = RawInstance(path)
    try:
        f.initialize({"linearized": False, **values}, tolerance=tolerance)
        out = []
        for k in range(STEPS):
            u, du = _road(k)
            assert f.set_real(u=u, du=du) == OK
            assert f.do_step(k * H, H) == OK, f.texts()
            out.append(f.get_reals(["z"])[1][0])
        return out
    finally:
        f.free()


def _close(a, b, rel=1e-12):
    return all(abs(x - y) <= rel * max(abs(x), abs(y)) + 1e-18 for x, y in zip(a, b))


@pytest.mark.parametrize("kind", ["python", "native"])
@pytest.mark.parametrize("resistance", [1, 3])
def test_the_tolerance_of_fmi2_setup_experiment_sets_the_sub_steps(fmu_paths, kind, resistance):
    path = fmu_of(fmu_paths, kind, "BPRQuarterCar")
    default = _physics_z(None, resistance=resistance)
    loose = _physics_z(1e-5, resistance=resistance)
    # the two tolerances give different sub-steps: z differs by more than 1e-12 m (about 1e-10 of the 10 mm
    # response, a hundred times the 1e-12 relative of the comparison below), so that can tell which the FMU used
    assert max(abs(x - y) for x, y in zip(default, loose)) > 1e-12
    assert _close(_fmi2_z(path, 1e-5, resistance=resistance), loose)
    assert _close(_fmi2_z(path, None, resistance=resistance), default)


def test_fmi3_enter_initialization_mode_takes_the_tolerance_too(fmi3_paths, tmp_path):
    folder = Path(extract(str(fmi3_paths["BPRQuarterCar"]), unzipdir=str(tmp_path)))
    f = Raw3(folder)
    try:
        assert f.enter(0.0, tolerance=1e-5) == OK
        assert f.set_values("Boolean", [f.vr["linearized"]], [False]) == OK
        assert f.call("ExitInitializationMode") == OK
        z = []
        for k in range(STEPS):
            u, du = _road(k)
            assert f.set_float64(u=u, du=du) == OK
            assert f.do_step(k * H, H)[0] == OK, f.messages
            z.append(f.get_values("Float64", [f.vr["z"]])[1][0])
    finally:
        f.free()
    assert _close(z, _physics_z(1e-5))


@pytest.mark.parametrize("kind", ["python", "native"])
def test_a_restored_state_keeps_the_tolerance_it_was_saved_with(fmu_paths, kind):
    # saved at step 10 of a run at 1e-5, restored into an instance set up without a tolerance (after fmi2Reset):
    # the rest of the run must be the run at 1e-5, not at the default
    path = fmu_of(fmu_paths, kind, "BPRQuarterCar")
    expected = _physics_z(1e-5)
    f = RawInstance(path)
    try:
        f.initialize({"linearized": False}, tolerance=1e-5)
        for k in range(10):
            f.set_real(**dict(zip(("u", "du"), _road(k))))
            assert f.do_step(k * H, H) == OK
        st, state = f.get_state()
        assert st == OK
        st, blob = f.serialize(state)
        assert st == OK
        f.free_state(state)
        assert f.reset() == OK
        f.initialize({"linearized": False})
        st, restored = f.deserialize(blob)
        assert st == OK and f.set_state(restored) == OK, f.texts()
        z = []
        for k in range(10, STEPS):
            f.set_real(**dict(zip(("u", "du"), _road(k))))
            assert f.do_step(k * H, H) == OK, f.texts()
            z.append(f.get_reals(["z"])[1][0])
    finally:
        f.free()
    assert _close(z, expected[10:])


@pytest.mark.parametrize("kind", ["python", "native"])
@pytest.mark.parametrize("tolerance, shown", [(0.1, "0.1"), (1e-13, "1e-13"), (0.0, "0.0"), (float("inf"), "inf")])
def test_a_tolerance_outside_its_rule_is_refused_naming_it(fmu_paths, kind, tolerance, shown):
    f = RawInstance(fmu_of(fmu_paths, kind, "BPRQuarterCar"))
    try:
        assert f.setup(tolerance=tolerance) == ERROR
        assert f.errors()[-1] == (f"fmi2SetupExperiment: tolerance = {shown} violates the rule: "
                                  f"{physics.rules.RULES['tolerance'].text}")
    finally:
        f.free()


def test_the_bounds_of_the_rule_are_taken(fmu_paths):
    for tolerance in (1e-12, 1e-3):
        assert _fmi2_z(fmu_of(fmu_paths, "native", "BPRQuarterCar"), tolerance)[-1] == pytest.approx(
            _physics_z(tolerance)[-1], rel=1e-12)


def test_model_exchange_leaves_the_tolerance_to_the_host(fmu_paths):
    # in Model Exchange the host integrates: its tolerance (here one a co-simulation would refuse) is its own
    f = RawInstance(fmu_of(fmu_paths, "native", "BPRQuarterCar"), model_exchange=True)
    try:
        assert f.setup(tolerance=0.1) == OK, f.texts()
    finally:
        f.free()


# ---------------------------------------------------------------------- the driver passes it on
def _native(fmu_paths, name="BPRQuarterCar"):
    return fmu_of(fmu_paths, "native", name)


NONLINEAR = {"linearized": False}


def test_a_sweep_passes_its_relative_tolerance_to_both_engines(fmu_paths):
    from airsusp_fmu.sweeps.sweep import sweep
    path = _native(fmu_paths)
    kw = dict(fmin=0.3, fmax=3.0, n=4, jobs=1, start_values=NONLINEAR)
    default = sweep(path, engine="c", **kw)
    c = sweep(path, engine="c", relative_tolerance=1e-5, **kw)
    python = sweep(path, engine="python", relative_tolerance=1e-5, **kw)
    # the same FMU calls in C and in Python: the same numbers to rounding
    assert np.max(np.abs(c.response - python.response) / np.abs(python.response)) < 1e-12
    moved = np.max(np.abs(c.response - default.response) / np.abs(default.response))
    # the tolerance reached the FMU (the sub-steps differ) and the measurement stays within the settle tolerance
    assert 1e-9 < moved < 2e-5


def test_a_batch_gives_every_variant_and_worker_the_tolerance(fmu_paths):
    from airsusp_fmu.sweeps.batch import sweep_batch
    from airsusp_fmu.sweeps.sweep import sweep
    path = _native(fmu_paths)
    variants = [dict(NONLINEAR, R=r) for r in (2e7, 4e7)]
    batch = sweep_batch(path, variants=variants, fmin=0.5, fmax=2.0, n=3, jobs=2, relative_tolerance=1e-5)
    for v, res in zip(variants, batch):
        alone = sweep(path, fmin=0.5, fmax=2.0, n=3, jobs=1, start_values=v, relative_tolerance=1e-5)
        assert np.array_equal(res.response, alone.response)


def test_a_simulation_passes_it_in_both_engines(fmu_paths):
    from airsusp_fmu.host import roads
    from airsusp_fmu.host.fmu import FMU
    with FMU(_native(fmu_paths)) as fmu:
        run = [fmu.simulate(roads.Sine(0.01, 1.5), 1.0, step=0.01, start_values=NONLINEAR, engine=e,
                            relative_tolerance=1e-5) for e in ("c", "python")]
        default = fmu.simulate(roads.Sine(0.01, 1.5), 1.0, step=0.01, start_values=NONLINEAR, engine="c")
    assert np.array_equal(run[0]["z"], run[1]["z"])
    assert np.max(np.abs(run[0]["z"] - default["z"])) > 1e-12


def test_a_relative_tolerance_outside_its_rule_is_refused_before_any_run(fmu_paths):
    from airsusp_fmu.host import roads
    from airsusp_fmu.host.fmu import FMU
    from airsusp_fmu.sweeps.sweep import sweep
    rule = physics.rules.RULES["tolerance"].text
    with pytest.raises(physics.ParameterError, match=f"relative_tolerance = 0.1 violates the rule: {re.escape(rule)}"):
        sweep(_native(fmu_paths), n=2, jobs=1, relative_tolerance=0.1)
    with FMU(_native(fmu_paths)) as fmu, pytest.raises(physics.ParameterError, match="relative_tolerance = 0.0 "):
        fmu.simulate(roads.Sine(0.01, 1.5), 0.1, step=0.01, relative_tolerance=0.0)


def test_model_exchange_refuses_it_naming_its_own_integration(fmu_paths):
    from airsusp_fmu.host import roads
    from airsusp_fmu.host.fmu import FMU
    with FMU(_native(fmu_paths), interface="me") as fmu:
        with pytest.raises(physics.ParameterError, match=r"relative_tolerance = 1e-06 violates the rule: "
                                                         r"co-simulation only: BPRQuarterCar runs as Model Exchange"):
            fmu.simulate(roads.Sine(0.01, 1.5), 0.1, step=0.01, relative_tolerance=1e-6)


def test_the_command_line_takes_it_records_it_and_refuses_a_bad_one(capsys, fmu_paths, tmp_path):
    import json
    from airsusp_fmu.cli.main import main
    out = tmp_path / "s.csv"
    base = ["sweep", str(_native(fmu_paths)), "--n", "2", "--fmin", "1", "--fmax", "2", "--set", "linearized=false",
            "--jobs", "1", "-q", "--out", str(out)]
    assert main(base + ["--relative-tolerance", "1e-5"]) == 0
    assert json.loads(Path(str(out) + ".json").read_text())["relative_tolerance"] == 1e-5
    capsys.readouterr()
    assert main(base + ["--relative-tolerance", "0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--relative-tolerance" in err[0] and "1e-12 <= value <= 0.001" in err[0], err


def test_compare_passes_it_to_every_run(fmu_paths, tmp_path):
    # the nonlinear BPR two-mass car with the orifice compared on a short class C road: each run at
    # relative_tolerance = 1e-5 is run_ride's at 1e-5, in this process and in a pool of two, and not the default's
    # (with the linear R law a 1 ms ride step is one Dormand-Prince sub-step at any tolerance: nothing would move)
    from airsusp_fmu.ride.compare import RoadSpec, compare
    from airsusp_fmu.ride.run import run_ride
    from airsusp_fmu.host.fmu import FMU
    path = _native(fmu_paths, "BPRQuarterCar2")
    values = tmp_path / "nonlinear.txt"
    values.write_text("linearized=false\nresistance=3\n")
    road = RoadSpec("C", 20.0, 20.0, 1)
    kw = dict(models={"BPR": str(path)}, set_file=values, factors=[2.0])
    runs = [compare(road, jobs=j, relative_tolerance=1e-5, **kw).runs for j in (1, 2)]
    default = compare(road, jobs=1, **kw).runs
    with FMU(path, build=False) as fmu:
        alone = [run_ride(fmu, road.road(), road.duration, r.case.start_values, relative_tolerance=1e-5)
                 for r in runs[0]]
    assert len(runs[0]) == 3 and all(r.metrics is not None for r in runs[0])
    assert [r.metrics for r in runs[0]] == [r.metrics for r in runs[1]] == alone
    assert all(abs(r.metrics.stroke_max - d.metrics.stroke_max) > 0 for r, d in zip(runs[0], default))


def test_compare_refuses_a_bad_one_before_any_run():
    from airsusp_fmu.ride.compare import RoadSpec, compare
    with pytest.raises(physics.ParameterError, match=r"relative_tolerance = 0.5 violates the rule: "):
        compare(RoadSpec("C", 20.0, 20.0, 1), relative_tolerance=0.5, models={"XYZ": "x"})
