"""The strut's force rate ``dF``: the time derivative of its force ``F`` along the step's input ramp.

dF(t_k + h) = d/dh F(t_k + h) for the input x + dx (t - t_k) held over the step. Checked against a
central difference in the step length from the same state, (F(h + e) - F(h - e)) / (2 e), for both
architectures, linearized and nonlinear, with and without engaged end stops; the stops' own rate
against the difference of their static law; the FMU's output equal to the physics' (both kinds agree
with it through ``test_native_fmus``).
"""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.physics import BPRParams, EndStop, FAVParams, Strut

from test_fmus import Master

CASES = [(cls, dict(linearized=lin, **stops)) for cls in (BPRParams, FAVParams) for lin in (True, False)
         for stops in ({}, {"end_stops": True, "stop_clearance": 0.02, "c_stop": 800.0})]


def _ramp_state(model, n=40, h=2e-3):
    """Drive ``model`` along x = 0.045 sin(2 pi 1.5 t) with chord slopes; return the last x and a rate
    (0.3 m/s) for the step under test."""
    for k in range(n):
        x0, x1 = 0.045 * np.sin(3 * np.pi * k * h), 0.045 * np.sin(3 * np.pi * (k + 1) * h)
        model.step(h, x0, (x1 - x0) / h)
    return x1, 0.3


@pytest.mark.closed_form
@pytest.mark.parametrize("cls, kw", CASES, ids=[f"{c.__name__}-{sorted(k.items())}" for c, k in CASES])
def test_force_rate_is_the_derivative_along_the_ramp(cls, kw):
    model = Strut(cls(**kw))
    x, dx = _ramp_state(model)
    s0 = model.get_state()
    h, e = 4e-3, 1e-5

    def F_after(length):
        model.set_state(s0)
        model.step(length, x, dx)
        return model.outputs(x + dx * length, dx)

    end = F_after(h)
    fd = (F_after(h + e)["F"] - F_after(h - e)["F"]) / (2 * e)
    # the difference's own error: e^2 F''' / 6 and the integrator's rtol (1e-9) of F over 2 e; measured
    # 4e-10 to 4e-9 relative in the eight cases
    assert end["dF"] == pytest.approx(fd, rel=1e-7), (end["dF"], fd)
    assert abs(end["dF"]) > 1e3                            # a moving strut: the check is not 0 = 0
    if kw.get("end_stops"):
        assert end["F_stop"] != 0.0                          # the stop is engaged at the end of the step


@pytest.mark.closed_form
def test_stop_force_rate_is_the_slope_of_its_law():
    stop = EndStop(0.04, 1e5, 6e7, 800.0)
    for x, dx in ((0.07, 0.2), (-0.07, -0.2), (0.05, 0.05), (-0.06, -0.5)):
        e = 1e-7
        # along the ramp dx is held, so the damping c dx is constant and only k d + k3 d^3 moves
        fd = (stop.force(x + dx * e, dx) - stop.force(x - dx * e, dx)) / (2 * e)
        assert stop.force_rate(x, dx) == pytest.approx(fd, rel=1e-6)
    assert stop.force_rate(0.03, 1.0) == 0.0                 # free
    assert stop.force(0.045, -10.0) == 0.0                   # leaving fast: clamped to 0 ...
    assert stop.force_rate(0.045, -10.0) == 0.0              # ... and so is its rate


@pytest.mark.fmu
@pytest.mark.parametrize("name", ["BPRStrut", "FAVStrut"])
def test_fmu_force_rate_is_the_physics_one(fmu_paths, name):
    cls = BPRParams if name == "BPRStrut" else FAVParams
    model = Strut(cls(linearized=False))
    h = 2e-3
    with Master(fmu_paths[name], start={"linearized": False}) as m:
        for k in range(60):
            x0, x1 = 0.03 * np.sin(2 * np.pi * k * h), 0.03 * np.sin(2 * np.pi * (k + 1) * h)
            m.step(h, x=x0, dx=(x1 - x0) / h)
            model.step(h, x0, (x1 - x0) / h)
            want = model.outputs(x1, (x1 - x0) / h)
            # the FMU's dF output is the rate at the end of its step, for the step's input rate
            assert m.get("dF")[0] == pytest.approx(want["dF"], rel=1e-12, abs=1e-9)
