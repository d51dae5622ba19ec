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


@pytest.mark.parametrize("kind", ["python", "native"])
@pytest.mark.parametrize("linearized", [False, True], ids=["nonlin", "lin"])
def test_a_held_input_jump_is_adiabatic_in_the_fmu(fmu_paths, tmp_path, kind, linearized):
    """The FMU held at rest for a step, then its extension set to x = 30 mm and held (dx = 0) over a step:
    the isolated spring chamber S without wall heat is on the adiabat, P_S = P_S0 (V_S0 / V_S)^gamma (Eq. 2;
    linearized Eq. 4, p_S = -gamma P_S0 A_S x / V_S0), to 1e-12 of P_S (of p_S). With the energy balance's
    first states (m, U; dm, theta) the jump kept T_S: P_S = P_S0 V_S0 / V_S, isothermal."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmu_kinds import fmu_of
    path = fmu_of(fmu_paths, kind, "BPRStrut")
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="jump")
    fmu.instantiate()
    try:
        fmu.setBoolean([vr["thermal"], vr["linearized"]], [True, linearized])
        fmu.setReal([vr["h_w"]], [0.0])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        x = 0.03
        fmu.doStep(0.0, 1e-3)
        fmu.setReal([vr["x"], vr["dx"]], [x, 0.0])
        fmu.doStep(1e-3, 1e-2)
        P_S, P_DA, T_DA = fmu.getReal([vr["P_S"], vr["P_DA"], vr["T_DA"]])
        assert fmu.getBoolean([vr["thermal"]]) == [True]
        fmu.terminate()
    finally:
        fmu.freeInstance()
    p = physics.BPRParams()
    if not linearized:  # the energy balance is on: the by-pass flow took damper chamber DA off its isentrope
        assert abs(T_DA - physics.network_for(p).chambers[1].temperature(P_DA, p.gamma)) > 1.0
    if linearized:  # (linearized with h_w = 0 the balance is Eq. 4 exactly, for DA too)
        p_S = -p.gamma * p.P_S0 * p.A_S * x / p.V_S0
        assert abs(P_S - p.P_S0 - p_S) <= 1e-12 * abs(p_S)
    else:
        assert abs(P_S - p.P_S0 * (p.V_S0 / (p.V_S0 + p.A_S * x)) ** p.gamma) <= 1e-12 * P_S
