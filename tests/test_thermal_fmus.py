"""The pythonfmu FMUs with thermal = true run the Python energy balance: their outputs are the physics'."""
from __future__ import annotations

import math

import fmpy
import numpy as np
import pytest

from airsusp_fmu import physics

pytestmark = pytest.mark.fmu

CASES = [("BPRQuarterCar", physics.QuarterCar, physics.BPRParams, {"linearized": False, "resistance": 2}),
         ("FAVStrut", physics.Strut, physics.FAVParams, {"linearized": True}),
         ("FAVQuarterCar2", physics.QuarterCar2, physics.FAVParams2, {"linearized": False})]


@pytest.mark.parametrize("name, assembly, params, start", CASES, ids=[c[0] for c in CASES])
def test_pythonfmu_runs_the_energy_balance(fmu_paths, name, assembly, params, start):
    start = dict(start, thermal=True, h_w=30.0)
    w, dw = ("x", "dx") if "Strut" in name else ("u", "du")
    h, n, a, omega = 0.01, 30, 0.02, 2 * math.pi * 1.5
    t = np.arange(n + 1) * h
    table = np.array(list(zip(t, a * np.sin(omega * t), a * omega * np.cos(omega * t))),
                     dtype=[("time", float), (w, float), (dw, float)])
    outs = ["T_S", "Q_w", "E_diss", "P_S", "F" if "Strut" in name else "z"]
    res = fmpy.simulate_fmu(str(fmu_paths[name]), start_values=start, stop_time=n * h, step_size=h,
                            output_interval=h, input=table, output=outs)
    model = assembly(params(**start))
    for k in range(n):   # the master sets the sampled value and rate at each step (a jump between ramps)
        model.step(h, table[w][k], table[dw][k])
        ref = model.outputs(table[w][k] + table[dw][k] * h, table[dw][k])
        for o in outs:
            # fmpy's input interpolation at t_k (its times accumulate h) moves the inputs by rounding
            assert res[o][k + 1] == pytest.approx(ref[o], rel=1e-9, abs=1e-12), (k, o)
    assert res["E_diss"][-1] > 0.0 and res["Q_w"][-1] != 0.0
    assert res["T_S"][-1] != pytest.approx(physics.network_for(params()).chambers[0].temperature(
        res["P_S"][-1], params().gamma), rel=1e-6)    # off the isentrope: the gas exchanged heat
