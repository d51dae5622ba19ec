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
def test_every_pressure_declares_min_0_and_nothing_else_has_a_range():
    pressures = {"P_S", "P_DA", "P_DB", "P_A"}
    assert set(OUTPUT_RANGES) == pressures
    assert all(OUTPUT_RANGES[p] == (0.0, None) for p in pressures)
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
