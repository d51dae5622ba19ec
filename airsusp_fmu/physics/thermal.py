"""Heat in the chambers (``thermal = true``): the wall rules and the gas properties the energy balance reads.

Standard library only. One place for each rule the Python physics and the C model share: the wall
areas a design's chambers exchange heat through (:func:`wall_areas`), the wall temperature
(:func:`wall_temperature`), the viscosity of air at the gas temperature (:func:`sutherland_viscosity`),
and the derivation of the default wall heat-transfer coefficient (:func:`transition_h_w`).
"""
from __future__ import annotations

import math
from typing import Dict

from . import constants as c
from .components import sutherland_viscosity  # noqa: F401 (one of the rules this module gathers)
from .params import BPRParams, FAVParams


def cylinder_wall_area(A: float, V0: float) -> float:
    """Wall area [m2] of a chamber of piston area ``A`` [m2] and static volume ``V0`` [m3].

    The chamber is a circular cylinder of radius r = sqrt(A / pi) and length l = V0 / A at the static
    stroke; its wall is both end faces and the mantle: A_w = 2 A + 2 pi r l.
    """
    r = math.sqrt(A / math.pi)
    return 2.0 * A + 2.0 * math.pi * r * (V0 / A)


def reservoir_wall_area(V0: float) -> float:
    """Wall area [m2] of a reservoir of volume ``V0`` [m3]: a cylinder as tall as its diameter,
    r = (V0 / (2 pi))^(1/3), A_w = 2 pi r^2 + 2 pi r (2 r) = 6 pi r^2."""
    r = (V0 / (2.0 * math.pi)) ** (1.0 / 3.0)
    return 6.0 * math.pi * r * r


def wall_areas(p) -> Dict[str, float]:
    """Wall area [m2] of every chamber of a BPR or FAV design, by parameter name (``A_w_S``, ...).

    A parameter given > 0 is taken as it is; 0 means from the geometry: the cylinders by
    :func:`cylinder_wall_area` (S: A_S, V_S0; DA and DB: A_D, V_D0), the FAV reservoir by
    :func:`reservoir_wall_area` (V_A0).
    """
    if isinstance(p, BPRParams):
        rule = {"A_w_S": cylinder_wall_area(p.A_S, p.V_S0), "A_w_DA": cylinder_wall_area(p.A_D, p.V_D0),
                "A_w_DB": cylinder_wall_area(p.A_D, p.V_D0)}
    elif isinstance(p, FAVParams):
        rule = {"A_w_S": cylinder_wall_area(p.A_S, p.V_S0), "A_w_A": reservoir_wall_area(p.V_A0)}
    else:
        raise TypeError(f"no chamber walls in {type(p).__name__}")
    return {name: getattr(p, name) if getattr(p, name) > 0.0 else geometric for name, geometric in rule.items()}


def wall_temperature(p) -> float:
    """The wall temperature [K] of a BPR or FAV design: ``T_w``, or its chambers' static temperature when 0."""
    if p.T_w > 0.0:
        return p.T_w
    return p.T_D0 if isinstance(p, BPRParams) else p.T_0


def transition_h_w(p, f: float = c.F_THERMAL_TRANSITION) -> float:
    """The h_w [W/(m2.K)] that centres the spring chamber S's stiffness transition at ``f`` [Hz].

    omega tau sqrt(gamma) = 1 with tau = m0 c_v / (h_w A_w_S), m0 = P0 V_S0 / (R_g T0), c_v = R_g / (gamma - 1):
    h_w = m0 c_v 2 pi f sqrt(gamma) / A_w_S (the derivation of :data:`H_W_DEFAULT`).
    """
    P0, T0 = (p.P_S0, p.T_D0) if isinstance(p, BPRParams) else (p.P_0, p.T_0)
    m0 = P0 * p.V_S0 / (p.R_g * T0)
    c_v = p.R_g / (p.gamma - 1.0)
    return m0 * c_v * 2.0 * math.pi * f * math.sqrt(p.gamma) / wall_areas(p)["A_w_S"]
