"""Closed forms of the linearized models with wall heat transfer: the Pelz transition, Eq. 27 with heat.

The linearized chamber with a wall (each chamber i: mass perturbation dm_i, temperature perturbation
theta_i = T_i - T0_i, static mass m0_i = P0 V0 / (R_g T0), c_v = R_g / (gamma - 1)):

    d(dm_i)/dt = G_in_i
    m0_i c_v d(theta_i)/dt = -P0_i sigma_i A_i dx/dt + R_g T0_i G_in_i - h_w A_w_i theta_i
    p_i / P0_i = dm_i / m0_i + theta_i / T0_i - sigma_i A_i x / V0_i

In Laplace (v_i = sigma_i A_i x the volume change, tau_i = m0_i c_v / (h_w A_w_i)):

    theta_i / T0_i = (gamma - 1) (R_g T0_i G_in_i / (P0_i V0_i) - s v_i / V0_i) / (s + 1/tau_i)
    p_i = n_i(s) (R_g T0_i G_in_i / (V0_i s) - P0_i v_i / V0_i),
    n_i(s) = (1 + gamma s tau_i) / (1 + s tau_i),

because 1/s + (gamma - 1)/(s + 1/tau) = (gamma s + 1/tau) / (s (s + 1/tau)) and
1 + (gamma - 1) s / (s + 1/tau) = (gamma s + 1/tau) / (s + 1/tau). That is Eq. 4 with gamma replaced by the
complex polytropic index n_i(s) of each chamber: gamma for h_w = 0 (tau = inf, the paper's isentrope),
1 for h_w -> inf (tau -> 0, isothermal). Every closed form of the paper therefore carries over with gamma
-> n_i(s) chamber by chamber:

- air spring alone (no flow), the Pelz-Buttenbender transition curve:
  k(s) = -F/x = A^2 P0 / V0 n(s) = A^2 P0 / V0 (1 + gamma s tau) / (1 + s tau);
- BPR damper (DA +, DB -, link DA -> DB, c = P0_D A_D / V0_D, w = R_g T_D0 / V0_D): with
  y = w G / s + c x, p_DA = -n_DA y, p_DB = n_DB y, G = (p_DA - p_DB) / R, so
  K_D = A_D c (n_DA + n_DB) s / (s + (n_DA + n_DB) w / R)   (Eq. 11 for n = gamma);
- FAV spring S and reservoir A (link S -> A, w_S = R_g T0 / V_S0, w_A = R_g T0 / V_A0, c_S = P0 A_S / V_S0):
  K = A_S c_S n_S (R s + n_A w_A) / (R s + n_S w_S + n_A w_A)   (Eq. 24 for n = gamma);
- quarter-car: H = z/u = K / (M s^2 + K)   (Eq. 27 for n = gamma).

The effective polytropic index of a chamber is n_eff(omega) = |n(j omega)| = |k(j omega)| V0 / (A^2 P0): it
moves from 1 (isothermal, omega tau << 1) to gamma (adiabatic, omega tau >> 1) and passes sqrt(gamma), the
geometric centre, at omega tau sqrt(gamma) = 1, where the loss angle arg n is largest,
atan((gamma - 1) / (2 sqrt(gamma))) (9.6 deg for air).

The wall temperature T_w does not enter: in the linear model T_w - T0 is a constant forcing of the
temperature equations, which moves the operating point but not a transfer function. A gas at another
static temperature (warmed to its wall's) is another static state: give its parameters (e.g.
:func:`airsusp_fmu.design.what_if_temperature`).

Wall areas and h_w are the design's (:func:`airsusp_fmu.physics.wall_areas`, ``params.h_w``): a chamber of
piston area A and static volume V0 is a circular cylinder, r = sqrt(A/pi), l = V0/A, A_w = 2 A + 2 pi r l;
the FAV reservoir a cylinder as tall as wide, r = (V_A0 / (2 pi))^(1/3), A_w = 6 pi r^2. The default h_w
puts the transition of the default BPR spring S at f = 0.01 Hz (omega tau sqrt(gamma) = 1, tau = 13.45 s).
"""
from __future__ import annotations

import math
from typing import Dict, List, Mapping, Optional, Tuple

import numpy as np

from . import two_mass
from ..physics import BPRParams, FAVParams
from ..physics import wall_areas as physics_wall_areas
from ..physics.errors import ParameterError, Violation

__all__ = ["wall_areas", "wall_coefficient", "time_constants", "polytropic_index",
           "effective_polytropic_index", "loss_angle", "transition_frequency", "spring_stiffness", "strut_stiffness", "dynamic_stiffness",
           "transmissibility", "body_transmissibility", "wheel_transmissibility", "CHAMBERS"]

#: chambers of each architecture, in the physics' order
CHAMBERS = {"BPR": ("S", "DA", "DB"), "FAV": ("S", "A")}


def _architecture(params) -> str:
    if isinstance(params, BPRParams):
        return "BPR"
    if isinstance(params, FAVParams):
        return "FAV"
    raise TypeError(f"no thermal closed form for {type(params).__name__} (BPR and FAV designs only)")


def wall_areas(params) -> Dict[str, float]:
    """Wall area [m2] of each chamber, by chamber (``S``, ``DA``, ``DB`` / ``S``, ``A``): the physics' rule,
    :func:`airsusp_fmu.physics.wall_areas` (``A_w_<chamber>`` where > 0, else from the geometry)."""
    _architecture(params)
    return {name[4:]: area for name, area in physics_wall_areas(params).items()}


def wall_coefficient(params, h_w: Optional[float] = None) -> float:
    """h_w [W/(m2.K)]: ``h_w`` when given, else ``params.h_w``."""
    h = float(params.h_w if h_w is None else h_w)
    if not (h >= 0.0):                            # NaN too
        raise ParameterError([Violation("h_w", h, "W/(m2.K)", ">= 0 (a wall heat-transfer coefficient)")],
                             "thermal closed form")
    return h


def _static_states(params) -> List[Tuple[str, float, float, float]]:
    """(chamber, P0 [Pa], V0 [m3], T0 [K]) of each chamber; the BPR spring sits at the damper's T_D0."""
    if _architecture(params) == "BPR":
        return [("S", params.P_S0, params.V_S0, params.T_D0), ("DA", params.P_D0, params.V_D0, params.T_D0),
                ("DB", params.P_D0, params.V_D0, params.T_D0)]
    return [("S", params.P_0, params.V_S0, params.T_0), ("A", params.P_0, params.V_A0, params.T_0)]


def time_constants(params, h_w: Optional[float] = None, A_w: Optional[Mapping[str, float]] = None) -> Dict[str, float]:
    """Thermal time constant tau = m0 c_v / (h_w A_w) [s] of each chamber (inf for h_w = 0, 0 for h_w = inf).

    Parameters
    ----------
    params : BPRParams or FAVParams
    h_w : float [W/(m2.K)], optional
        Wall heat-transfer coefficient; default ``params.h_w``.
    A_w : mapping, optional
        Chamber -> wall area [m2] overriding :func:`wall_areas`.
    """
    _architecture(params)
    h = wall_coefficient(params, h_w)
    areas = dict(wall_areas(params), **(A_w or {}))
    out = {}
    for name, P0, V0, T0 in _static_states(params):
        heat_capacity = P0 * V0 / ((params.gamma - 1.0) * T0)          # m0 c_v [J/K]
        conductance = h * areas[name]                                     # h_w A_w [W/K]
        out[name] = math.inf if conductance == 0.0 else heat_capacity / conductance
    return out


def polytropic_index(omega, tau: float, gamma: float) -> np.ndarray:
    """Complex polytropic index n(j omega) = (1 + gamma j omega tau) / (1 + j omega tau) [1].

    Parameters
    ----------
    omega : array_like [rad/s]
    tau : float [s]
        Thermal time constant; ``inf`` gives gamma (isentropic), 0 gives 1 (isothermal).
    gamma : float [1]
    """
    s = 1j * np.asarray(omega, dtype=float)
    if math.isinf(tau):
        return np.full(s.shape, complex(gamma))
    return (1.0 + gamma * s * tau) / (1.0 + s * tau)


def effective_polytropic_index(omega, tau: float, gamma: float) -> np.ndarray:
    """n_eff(omega) = |n(j omega)| = |k(j omega)| V0 / (A^2 P0) [1], between 1 and gamma."""
    return np.abs(polytropic_index(omega, tau, gamma))


def loss_angle(omega, tau: float, gamma: float) -> np.ndarray:
    """arg n(j omega) = atan(gamma omega tau) - atan(omega tau) [rad]: the spring's hysteresis (>= 0)."""
    return np.angle(polytropic_index(omega, tau, gamma))


def transition_frequency(tau: float, gamma: float) -> float:
    """omega [rad/s] where n_eff = sqrt(gamma) and the loss angle peaks: 1 / (tau sqrt(gamma))."""
    return 1.0 / (tau * math.sqrt(gamma))


def _indices(params, omega, h_w, A_w) -> Dict[str, np.ndarray]:
    return {k: polytropic_index(omega, t, params.gamma) for k, t in time_constants(params, h_w, A_w).items()}


def spring_stiffness(params, omega, h_w: Optional[float] = None,
                     A_w: Optional[Mapping[str, float]] = None) -> np.ndarray:
    """The air spring S alone, closed (no flow): k(j omega) = A_S^2 P0 / V_S0 n_S(j omega) [N/m], complex.

    The Pelz-Buttenbender transition from the isothermal A_S^2 P0 / V_S0 to the adiabatic gamma times it.
    ``omega`` [rad/s]; ``h_w``, ``A_w`` as :func:`time_constants`.
    """
    P0 = params.P_S0 if _architecture(params) == "BPR" else params.P_0
    return params.A_S ** 2 * P0 / params.V_S0 * _indices(params, omega, h_w, A_w)["S"]


def strut_stiffness(params, omega, h_w: Optional[float] = None,
                    A_w: Optional[Mapping[str, float]] = None) -> np.ndarray:
    """K(j omega) = -F_dyn/x [N/m] of the whole suspension with wall heat transfer, complex.

    BPR: spring plus damper, K = k_S n_S / gamma + A_D c (n_DA + n_DB) s / (s + (n_DA + n_DB) w / R);
    FAV: K = A_S c_S n_S (R s + n_A w_A) / (R s + n_S w_S + n_A w_A) (module docstring). With h_w = 0
    this is Eq. 16 / Eq. 24. ``omega`` [rad/s]; ``h_w``, ``A_w`` as :func:`time_constants`.
    """
    n = _indices(params, omega, h_w, A_w)
    s = 1j * np.asarray(omega, dtype=float)
    R = params.R_linear
    if _architecture(params) == "BPR":
        c = params.P_D0 * params.A_D / params.V_D0
        w = params.R_g * params.T_D0 / params.V_D0
        nD = n["DA"] + n["DB"]
        K_D = params.A_D * c * nD * s / (s + nD * w / R)
        return spring_stiffness(params, omega, h_w, A_w) + K_D
    c_S = params.P_0 * params.A_S / params.V_S0
    w_S = params.R_g * params.T_0 / params.V_S0
    w_A = params.R_g * params.T_0 / params.V_A0
    return params.A_S * c_S * n["S"] * (R * s + n["A"] * w_A) / (R * s + n["S"] * w_S + n["A"] * w_A)


def dynamic_stiffness(params, omega, h_w: Optional[float] = None,
                      A_w: Optional[Mapping[str, float]] = None) -> np.ndarray:
    """F_dyn/x [N/m], complex: -:func:`strut_stiffness`, the sign of :func:`airsusp_fmu.closed_forms.one_mass.dynamic_stiffness`."""
    return -strut_stiffness(params, omega, h_w, A_w)


def transmissibility(params, omega, h_w: Optional[float] = None,
                     A_w: Optional[Mapping[str, float]] = None) -> np.ndarray:
    """One-mass quarter-car z/u = K / (M s^2 + K) with wall heat transfer at ``omega`` [rad/s], complex.

    Eq. 27 for h_w = 0; for h_w -> inf Eq. 27 of the isothermal design (every stiffness and corner
    frequency divided by gamma: lambda kept, omega_n / sqrt(gamma), psi sqrt(gamma)).
    ``abs`` gives |H| [1], ``np.angle`` its phase [rad].
    """
    s = 1j * np.asarray(omega, dtype=float)
    K = strut_stiffness(params, omega, h_w, A_w)
    return K / (params.M * s ** 2 + K)


def wheel_transmissibility(params, omega, h_w: Optional[float] = None,
                           A_w: Optional[Mapping[str, float]] = None) -> np.ndarray:
    """Two-mass quarter-car Z_u/U [1] with wall heat transfer at ``omega`` [rad/s] (:mod:`.two_mass` with this K)."""
    K = strut_stiffness(params, omega, h_w, A_w)
    return two_mass.wheel_transmissibility_of(K, params, omega)


def body_transmissibility(params, omega, h_w: Optional[float] = None,
                          A_w: Optional[Mapping[str, float]] = None) -> np.ndarray:
    """Two-mass quarter-car Z/U [1] with wall heat transfer at ``omega`` [rad/s] (:mod:`.two_mass` with this K)."""
    K = strut_stiffness(params, omega, h_w, A_w)
    return two_mass.body_transmissibility_of(K, params, omega)
