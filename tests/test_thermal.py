"""Heat in the chambers (thermal = true): the parameters' rules, the energy balance, its linearization.

Closed forms and independent integrations written from the equations (docs/thermal.md), not from the
package's code.
"""
from __future__ import annotations

import math

import pytest

from airsusp_fmu import physics
from airsusp_fmu.physics import thermal

pytestmark = pytest.mark.closed_form


def test_default_h_w_centres_the_spring_transition_at_0_01_hz():
    # omega tau sqrt(gamma) = 1 at f = 0.01 Hz, tau = m0 c_v / (h_w A_w_S), m0 = P_S0 V_S0 / (R_g T_D0),
    # A_w_S = 2 A_S + 2 pi r l with r = sqrt(A_S / pi), l = V_S0 / A_S (the BPR default design)
    p = physics.BPRParams()
    r, l = math.sqrt(p.A_S / math.pi), p.V_S0 / p.A_S
    A_w = 2.0 * p.A_S + 2.0 * math.pi * r * l
    m0 = p.P_S0 * p.V_S0 / (p.R_g * p.T_D0)
    tau = 1.0 / (2.0 * math.pi * 0.01 * math.sqrt(p.gamma))
    h_w = m0 * p.R_g / (p.gamma - 1.0) / (tau * A_w)
    assert tau == pytest.approx(13.45, abs=0.005)
    assert thermal.transition_h_w(p) == pytest.approx(h_w, rel=1e-14)
    assert p.h_w == float(f"{h_w:.3g}") == physics.FAVParams().h_w == 9.22


def test_wall_areas_from_the_geometry_unless_given():
    p = physics.BPRParams()
    cyl = lambda A, V: 2.0 * A + 2.0 * math.pi * math.sqrt(A / math.pi) * V / A  # noqa: E731
    assert thermal.wall_areas(p) == pytest.approx({"A_w_S": cyl(p.A_S, p.V_S0), "A_w_DA": cyl(p.A_D, p.V_D0),
                                                    "A_w_DB": cyl(p.A_D, p.V_D0)}, rel=1e-15)
    assert thermal.wall_areas(p.replace(A_w_DB=0.5))["A_w_DB"] == 0.5
    f = physics.FAVParams()
    r = (f.V_A0 / (2.0 * math.pi)) ** (1.0 / 3.0)   # a cylinder as tall (2 r) as its diameter
    assert thermal.wall_areas(f)["A_w_A"] == pytest.approx(2.0 * math.pi * r * r + 2.0 * math.pi * r * 2.0 * r,
                                                           rel=1e-15)
    assert thermal.wall_temperature(f) == f.T_0 and thermal.wall_temperature(f.replace(T_w=320.0)) == 320.0
    assert thermal.wall_temperature(p) == p.T_D0


def test_thermal_parameters_are_validated():
    with pytest.raises(physics.ParameterError) as err:
        physics.BPRParams(h_w=-1.0, A_w_S=float("nan"))
    assert {v.name for v in err.value.violations} == {"h_w", "A_w_S"}
    with pytest.raises(physics.ParameterError, match="linearized"):
        physics.FAVParams(thermal=True, linearized=True, resistance=3)


def test_sutherland_viscosity():
    # mu(T) = mu0 (T/T0)^(3/2) (T0 + 110.4) / (T + 110.4): air at 400 K from 1.81e-5 Pa s at 293 K is
    # 2.29e-5 Pa s (White, Table 1-2 gives 2.30e-5 at 400 K from 1.716e-5 at 273 K)
    assert thermal.sutherland_viscosity(1.81e-5, 293.0, 293.0) == 1.81e-5
    assert thermal.sutherland_viscosity(1.81e-5, 293.0, 400.0) == pytest.approx(
        1.81e-5 * (400 / 293) ** 1.5 * (293 + 110.4) / (400 + 110.4), rel=1e-15)
    assert thermal.sutherland_viscosity(1.716e-5, 273.0, 400.0) == pytest.approx(2.30e-5, rel=0.01)
