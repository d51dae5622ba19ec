"""No output leaves its declared [min, max] with fmi2OK.

The linearized model (Eq. 4, 9) gives each absolute pressure as P0 + dP, linear in the stroke: a
large stroke drives a chamber below 0 Pa, the min every pressure declares. Each kind then returns
fmi2Warning with a message naming the variable, its value with its unit and the range, once per
excursion (when the pressure leaves its range; again only after it came back and left again).
The table of ranges (``physics.outputs``) is the one source of the modelDescription's min/max and
of both kinds' checks.
"""
from __future__ import annotations

import pytest

from airsusp_fmu import physics
from airsusp_fmu.physics.outputs import OUTPUT_RANGES, RangeWatch, excursion_text, range_text


def _ramp_road(model, height=0.092, rise=0.02, h=1e-3, n=100):
    """Outputs after each step of a road that rises by ``height`` [m] linearly over ``rise`` [s], then holds."""
    rows = []
    for k in range(n):
        t0, t1 = k * h, (k + 1) * h
        u0, u1 = height * min(1.0, t0 / rise), height * min(1.0, t1 / rise)
        du = (u1 - u0) / h
        model.step(h, u0, du)
        rows.append((t1, model.outputs(u1, du)))
    return rows


@pytest.mark.closed_form
def test_every_pressure_and_temperature_declares_min_0_and_nothing_else_has_a_range():
    absolute = {"P_S", "P_DA", "P_DB", "P_A", "T_S", "T_DA", "T_DB", "T_A"}
    assert set(OUTPUT_RANGES) == absolute
    assert all(OUTPUT_RANGES[p] == (0.0, None) for p in absolute)
    assert range_text("P_DB", "Pa") == "[0.0, inf) Pa"


@pytest.mark.closed_form
def test_the_linearized_bpr_car_drives_p_db_below_zero_on_a_92_mm_step_and_the_nonlinear_does_not():
    lin = _ramp_road(physics.QuarterCar(physics.BPRParams(linearized=True)))
    non = _ramp_road(physics.QuarterCar(physics.BPRParams(linearized=False)))
    # the linearized P_DB = P_D0 + dP_DB goes to about -16 kPa at the end of the ramp (a 92 mm stroke of the
    # damper of P_D0 = 4.7 bar); the nonlinear Eq. 2 keeps every pressure positive (its volumes stay positive)
    assert min(o["P_DB"] for _, o in lin) < -1e4
    assert min(min(o[p] for p in ("P_S", "P_DA", "P_DB")) for _, o in non) > 1e5


@pytest.mark.closed_form
def test_the_watch_reports_once_per_excursion():
    watch = RangeWatch(["z", "P_S", "P_DB"])
    assert watch.names == ["P_S", "P_DB"]                    # z declares no range: not watched
    seq = [5e5, -1.0, -2.0, 0.0, 3.0, -0.5, -0.5, float("nan"), -1.0]
    left = [watch.update({"z": 0.0, "P_S": 6e5, "P_DB": p}) for p in seq]
    # leaves at -1 (reported), stays out, back in at 0 (the min itself is in range), leaves at -0.5 (reported);
    # a NaN is refused elsewhere with fmi2Error and counts as not outside, so the next -1 is a new excursion
    assert left == [[], ["P_DB"], [], [], [], ["P_DB"], [], [], ["P_DB"]]
    saved = watch.get_state()
    assert saved == ["P_DB"]
    fresh = RangeWatch(["P_S", "P_DB"])
    fresh.set_state(saved)
    assert fresh.update({"P_S": 6e5, "P_DB": -3.0}) == []      # a restored state carries the excursion


@pytest.mark.closed_form
def test_the_message_names_the_variable_its_value_with_unit_the_range_and_the_linearization():
    text = excursion_text("P_DB", -26602.01736, "Pa", 0.018, linearized=True)
    assert text.startswith("at t = 0.018 s P_DB = -26602.01736 Pa left its declared range [0.0, inf) Pa: ")
    assert "linearization no longer holds" in text and "linearized = false" in text
    assert "linearization" not in excursion_text("P_DB", -1.0, "Pa", 0.0, linearized=False)


# ---------------------------------------------------------------------- the slave (tier 2)
def _updown_road(t):
    """Up 92 mm over 20 ms at t = 0, down again at 1.5 s, up again at 3 s [m] (each ramp linear)."""
    def ramp(t0):
        return min(1.0, max(0.0, (t - t0) / 0.02))
    return 0.092 * (ramp(0.0) - ramp(1.5) + ramp(3.0))


@pytest.mark.slave
def test_the_slave_warns_once_per_excursion_and_the_state_carries_it(staged_slaves):
    import importlib
    from pythonfmu.enums import Fmi2Status
    module = importlib.import_module("BPRQuarterCar")
    s = module.BPRQuarterCar(instance_name="test", resources=str(staged_slaves))
    vr = {v.name: v.value_reference for v in s.vars.values()}
    s.exit_initialization_mode()
    h, seen, low = 1e-3, [], []
    for k in range(4500):
        t = k * h
        u0, u1 = _updown_road(t), _updown_road(t + h)
        s.set_real([vr["u"], vr["du"]], [u0, (u1 - u0) / h])
        n = len(s.log_queue)
        assert s.do_step(t, h)                                 # a warning does not stop the run
        seen += [(t + h, m.msg) for m in s.log_queue[n:] if m.status == Fmi2Status.warning]
        low.append((t + h, s.get_real([vr["P_DB"]])[0]))
    db = [(t, m) for t, m in seen if " P_DB = " in m]
    # P_DB leaves [0, inf) on each way up (the damper's DB chamber expands by A_D x), and is back in
    # range long before the next one (the car has settled by 1.5 s): two excursions, two warnings
    assert len(db) == 2, seen
    first_negative = [next(t for t, p in low if p < 0 and t > t0) for t0 in (0.0, 3.0)]
    assert [t for t, _ in db] == pytest.approx(first_negative)
    assert all(p >= 0 for t, p in low if 1.0 < t < 3.0)
    assert all("left its declared range [0.0, inf) Pa: the linearization no longer holds" in m for _, m in db)
    assert not [m for m in s.log_queue if m.status >= Fmi2Status.error]


def _slave(staged_slaves):
    import importlib
    module = importlib.import_module("BPRQuarterCar")
    s = module.BPRQuarterCar(instance_name="test", resources=str(staged_slaves))
    s.exit_initialization_mode()
    return s, {v.name: v.value_reference for v in s.vars.values()}


def _step_until_warned(s, vr):
    """Step the up-down road until a step warns; (its end time, the state before it, the state after it)."""
    from pythonfmu.enums import Fmi2Status
    h = 1e-3
    for k in range(100):
        t = k * h
        before = s._get_fmu_state()
        u0, u1 = _updown_road(t), _updown_road(t + h)
        s.set_real([vr["u"], vr["du"]], [u0, (u1 - u0) / h])
        n = len(s.log_queue)
        s.do_step(t, h)
        if any(m.status == Fmi2Status.warning for m in s.log_queue[n:]):
            return t + h, before, s._get_fmu_state()
    raise AssertionError("no warning in 0.1 s")


@pytest.mark.slave
def test_a_restored_state_carries_the_excursion(staged_slaves):
    from pythonfmu.enums import Fmi2Status
    s, vr = _slave(staged_slaves)
    t_w, before, after = _step_until_warned(s, vr)
    other, _ = _slave(staged_slaves)
    n = len(other.log_queue)
    other._set_fmu_state(after)                                  # saved inside the excursion
    assert other.get_real([vr["P_DB"]])[0] < 0
    assert not [m for m in other.log_queue[n:] if m.status >= Fmi2Status.warning]   # already warned of
    other._set_fmu_state(before)                                 # saved before it: the step warns again
    u0, u1 = _updown_road(t_w - 1e-3), _updown_road(t_w)
    other.set_real([vr["u"], vr["du"]], [u0, (u1 - u0) / 1e-3])
    n = len(other.log_queue)
    assert other.do_step(t_w - 1e-3, 1e-3)
    assert [m.msg for m in other.log_queue[n:] if m.status == Fmi2Status.warning][0].startswith(
        f"at t = {t_w!r} s P_DB = -")


# ---------------------------------------------------------------------- both kinds through the FMI C API (tier 3)
def _step_road_run(path):
    """The CLI's repro (road step:height=0.092,t0=0,rise=0.02, 0.1 s at 1 ms): (statuses, warnings, P_DB)."""
    import numpy as np
    from airsusp_fmu.compliance.raw import RawInstance
    from airsusp_fmu.host.roads import SmoothedStep
    road = SmoothedStep(height=0.092, t0=0.0, rise=0.02)
    statuses, warnings, p_db = [], [], []
    with RawInstance(path) as f:
        f.initialize()
        h = 1e-3
        for k in range(100):
            u = road.u(np.array([k * h, (k + 1) * h]))
            assert f.set_real(u=float(u[0]), du=float((u[1] - u[0]) / h)) == 0
            n = len(f.messages)
            statuses.append(f.do_step(k * h, h))
            warnings.append([m for s, _, m in f.messages[n:] if s >= 1])
            st, (value,) = f.get_reals(["P_DB"])
            assert st == 0                                     # the read after the warned step: same excursion
            p_db.append(value)
    return statuses, warnings, p_db


@pytest.mark.fmu
@pytest.mark.parametrize("kind", ["python", "native"])
def test_the_step_that_drives_p_db_below_zero_returns_fmi2warning_once(fmu_paths, kind):
    import re
    from fmu_kinds import fmu_of
    statuses, warnings, p_db = _step_road_run(fmu_of(fmu_paths, kind, "BPRQuarterCar"))
    assert min(p_db) < -2.6e4                                  # -26.6 kPa absolute, as reported
    k = next(i for i, p in enumerate(p_db) if p < 0)
    assert statuses[k] == 1 and statuses[:k] == [0] * k and statuses[k + 1:] == [0] * (99 - k)
    (text,) = warnings[k]
    m = re.fullmatch(r"at t = (\S+) s P_DB = (\S+) Pa left its declared range \[0\.0, inf\) Pa: "
                     r"the linearization no longer holds .*linearized = false gives the nonlinear model", text)
    assert m, text
    assert float(m.group(1)) == pytest.approx((k + 1) * 1e-3, rel=1e-12)
    assert float(m.group(2)) == pytest.approx(p_db[k], rel=1e-11)   # the value the master reads
    assert sum(len(w) for w in warnings) == 1


@pytest.mark.fmu
def test_both_kinds_word_the_warning_alike_and_declare_the_same_ranges(fmu_paths):
    from fmpy import read_model_description
    from fmu_kinds import fmu_of
    runs = [_step_road_run(fmu_of(fmu_paths, kind, "BPRQuarterCar")) for kind in ("python", "native")]
    (text_py,), (text_c,) = [next(w for w in run[1] if w) for run in runs]
    head = text_py.split(" P_DB = ")[0]
    assert text_c.startswith(head) and text_c.split(" Pa left ")[1] == text_py.split(" Pa left ")[1]
    for kind in ("python", "native"):
        md = read_model_description(str(fmu_of(fmu_paths, kind, "FAVStrut")))
        declared = {v.name: (v.min, v.max) for v in md.modelVariables if v.causality == "output"}
        for name, (lo, hi) in declared.items():
            want = OUTPUT_RANGES.get(name, (None, None))
            assert (None if lo is None else float(lo), None if hi is None else float(hi)) == want, (kind, name)
