"""Both kinds agree: native (C) against pythonfmu trajectories of the two-mass cars and the end stops.

The roads lift the wheel off and drive the stroke onto the stops, so every mode change (lift-off,
landing, stop engagement) is located by both kinds; each Real output and ``lift_off`` is compared
after every step.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from airsusp_fmu.export.native import native_path

from test_fmus import Master

pytestmark = pytest.mark.fmu


def _road(t):
    """Two 40 mm drops (deeper than the tyre's static deflection) and a 60 mm bump on a 5 mm sine."""
    if 0.1 <= t < 0.3 or 0.5 <= t < 0.6:
        return -0.04
    if 0.8 <= t < 0.9:
        return 0.06
    return 0.005 * math.sin(9 * t)


def _run(path, start, plan):
    m = Master(path, start=start)
    reals = [v.name for v in m.md.modelVariables if v.causality == "output" and v.type == "Real"]
    booleans = [v.name for v in m.md.modelVariables if v.causality == "output" and v.type == "Boolean"]
    w, dw, scale = ("x", "dx", 0.5) if "Strut" in str(path) else ("u", "du", 1.0)  # a strut: half the road
    rows = []
    try:
        for h in plan:
            u0, u1 = scale * _road(m.t), scale * _road(m.t + h)
            m.step(h, **{w: u0, dw: (u1 - u0) / h})
            rows.append(list(m.get(*reals)) + [float(b) for b in m.fmu.getBoolean([m.vr[n] for n in booleans])])
    finally:
        m.free()
    return reals + booleans, np.array(rows)


PLANS = {"2e-3": [2e-3] * 600, "uneven": [1e-3, 3.7e-3, 0.5e-3, 7e-3] * 100}
CASES = [("PassiveQuarterCar2", {"end_stops": True, "stop_clearance": 0.03, "c_t": 300.0}, 1e-11),
         ("FAVQuarterCar2", {}, 1e-11),
         ("BPRQuarterCar2", {"end_stops": True, "stop_clearance": 0.03}, 1e-8),
         ("FAVQuarterCar2", {"linearized": False, "end_stops": True, "stop_clearance": 0.03}, 1e-8),
         ("FAVQuarterCar", {"linearized": False, "end_stops": True, "stop_clearance": 0.03}, 1e-8),
         ("PassiveQuarterCar", {"end_stops": True, "stop_clearance": 0.02}, 1e-8),
         ("BPRStrut", {"end_stops": True, "stop_clearance": 0.02}, 1e-11),
         # the chambers' energy balance (thermal = true, the walls' heat 20 times the default's)
         ("BPRQuarterCar2", {"thermal": True, "h_w": 200.0, "end_stops": True, "stop_clearance": 0.03}, 1e-11),
         ("FAVQuarterCar", {"thermal": True, "h_w": 200.0, "linearized": False, "resistance": 2}, 1e-8),
         ("BPRStrut", {"thermal": True, "h_w": 200.0, "linearized": False, "resistance": 3}, 1e-8)]


@pytest.mark.parametrize("plan", list(PLANS))
@pytest.mark.parametrize("name,start,tol", CASES)
def test_native_equals_pythonfmu_through_lift_off_and_stops(fmu_dir, name, start, tol, plan):
    # linear modes (exact propagators) to 1e-11, a stop-engaged or nonlinear mode (Dormand-Prince) to
    # 1e-8, relative to each output's largest magnitude (measured: bit-identical, gcc on linux64); lift_off
    # equal at every step
    names, a = _run(fmu_dir / f"{name}.fmu", start, PLANS[plan])
    _, b = _run(native_path(fmu_dir, name), start, PLANS[plan])
    scale = np.max(np.abs(a), axis=0)
    err = np.max(np.abs(a - b), axis=0) / np.where(scale > 0, scale, 1.0)
    tol = np.full(len(names), tol)
    assert np.all(err <= tol), {n: e for n, e, t in zip(names, err, tol) if not e <= t}
    if "lift_off" in names:
        flown = a[:, names.index("lift_off")]
        assert flown.any() and not flown.all()
    if start.get("end_stops"):
        assert np.abs(a[:, names.index("F_stop")]).max() > 0.0
