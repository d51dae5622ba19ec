"""The paper's parameter algebra: Table 1, Eq. 12, 17, 22-24, 32-33 (standard library only).

This module is the single source of the linear coefficients. The FMUs, the
analytic transfer functions (``airsusp_fmu.closed_forms.one_mass``) and the design tool all
take their numbers from here.

Symbols (SI units): ``k`` stiffness [N/m], ``omega`` [rad/s], ``psi`` and
``lam`` (lambda) dimensionless.
"""
from __future__ import annotations

import math
from typing import Dict, Optional

from .errors import ParameterError, Violation
from .floats import ieee_div, ieee_pow


# --------------------------------------------------------------------------- Eq. 32, 33
def chi_star(lam: float) -> float:
    """Invariant-point frequency chi* = sqrt(2 lambda / (lambda + 1)) (Eq. 32) [1]."""
    _check_lambda(lam)
    return math.sqrt(2.0 * lam / (lam + 1.0))


def h_star(lam: float) -> float:
    """Invariant-point transmissibility H* = (lambda + 1) / (lambda - 1) (Eq. 32) [1]."""
    _check_lambda(lam)
    return (lam + 1.0) / (lam - 1.0)


def psi_star(lam: float) -> float:
    """Optimal psi* = sqrt((lambda + 1) / (2 lambda^2)) (Eq. 33) [1]."""
    _check_lambda(lam)
    return math.sqrt((lam + 1.0) / (2.0 * lam * lam))


def lambda_from_h_star(H: float) -> float:
    """Invert Eq. 32: lambda = (H* + 1) / (H* - 1) [1]; requires H* > 1."""
    if not (math.isfinite(H) and H > 1.0):
        raise ParameterError([Violation("H_star", H, "1", "H* > 1 (Eq. 32 gives H* -> 1 only as lambda -> infinity)")])
    return (H + 1.0) / (H - 1.0)


def _check_lambda(lam: float) -> None:
    if not (math.isfinite(lam) and lam > 1.0):
        raise ParameterError([Violation("lambda", lam, "1", "lambda > 1")])


# --------------------------------------------------------------------------- BPR
def bpr_coefficients(p, R: Optional[float] = None) -> Dict[str, float]:
    """Linear coefficients of a BPR design (Eq. 12, 13, 16, 17 and Table 1).

    Parameters
    ----------
    p : BPRParams
        The design.
    R : float, optional [s Pa/kg]
        The resistance they use; default the design's effective linear resistance ``p.R_linear``.

    Returns
    -------
    dict
        ``k_S`` [N/m] spring stiffness (Eq. 13), ``k_D`` [N/m] damper
        high-frequency stiffness, ``omega_D`` [rad/s] damper corner,
        ``beta_D`` [N s/m] (Eq. 12), ``omega_SD`` [rad/s] (Eq. 17),
        ``omega_n`` [rad/s], ``psi``, ``lambda`` (Table 1), ``F0`` [N].
        A design beyond doubles gets inf, 0 or nan where C gets them (``floats``), not an exception.
    """
    R = p.R_linear if R is None else R
    k_S = p.gamma * ieee_pow(p.A_S, 2) * p.P_S0 / p.V_S0
    k_D = 2.0 * p.gamma * ieee_pow(p.A_D, 2) * p.P_D0 / p.V_D0
    omega_D = ieee_div(2.0 * p.gamma * p.R_g * p.T_D0, R * p.V_D0)
    omega_SD = ieee_div(k_S, k_S + k_D) * omega_D
    omega_n = math.sqrt(k_S / p.M)
    return {
        "k_S": k_S, "k_D": k_D, "omega_D": omega_D, "beta_D": ieee_div(k_D, omega_D),
        "omega_SD": omega_SD, "omega_n": omega_n, "psi": ieee_div(omega_n, omega_D),
        "lambda": ieee_div(omega_D, omega_SD), "F0": (p.P_S0 - p.P_atm) * p.A_S,
        "k_low": k_S, "k_high": k_S + k_D, "omega_zero": omega_SD, "omega_pole": omega_D,
    }


# --------------------------------------------------------------------------- FAV
def fav_coefficients(p, R: Optional[float] = None) -> Dict[str, float]:
    """Linear coefficients of an FAV design (Eq. 21-24 and Table 1), with the resistance ``R`` [s Pa/kg]
    (default ``p.R_linear``).

    Returns
    -------
    dict
        ``k_S`` [N/m] spring alone (Eq. 23), ``k_SA`` [N/m] spring plus
        reservoir (Eq. 22), ``omega_A`` [rad/s] zero, ``omega_SA`` [rad/s] pole
        (Eq. 24), ``omega_n`` [rad/s], ``psi``, ``lambda``, ``F0`` [N]; beyond doubles inf, 0 or nan, as in C.
    """
    R = p.R_linear if R is None else R
    k_S = p.gamma * p.P_0 * ieee_pow(p.A_S, 2) / p.V_S0
    k_SA = ieee_div(p.gamma * p.P_0 * ieee_pow(p.A_S, 2), p.V_S0 + p.V_A0)
    omega_A = ieee_div(p.gamma * p.R_g * p.T_0, R * p.V_A0)
    omega_SA = ieee_div(omega_A * k_S, k_SA)
    omega_n = math.sqrt(k_SA / p.M)
    return {
        "k_S": k_S, "k_SA": k_SA, "omega_A": omega_A, "omega_SA": omega_SA,
        "omega_n": omega_n, "psi": ieee_div(omega_n, omega_SA), "lambda": ieee_div(omega_SA, omega_A),
        "F0": (p.P_0 - p.P_atm) * p.A_S,
        "k_low": k_SA, "k_high": k_S, "omega_zero": omega_A, "omega_pole": omega_SA,
    }


def passive_coefficients(p) -> Dict[str, float]:
    """Passive reference (Eq. 34): ``k`` [N/m] = M omega_n^2, ``c`` [N s/m] = 2 zeta omega_n M."""
    return {"k": p.M * ieee_pow(p.omega_n, 2), "c": 2.0 * p.zeta * p.omega_n * p.M,
            "omega_n": p.omega_n, "zeta": p.zeta}


def tyre_terms(p) -> Dict[str, float]:
    """The two-mass car's tyre terms: the static tyre load ``F_t0`` = (M + m_u) g [N], its static deflection
    ``delta_t0`` = F_t0 / k_t [m] and the wheel's rates ``k_t/m_u`` [1/s2], ``c_t/m_u`` [1/s]."""
    F_t0 = (p.M + p.m_u) * p.g
    return {"F_t0": F_t0, "delta_t0": F_t0 / p.k_t, "k_t/m_u": p.k_t / p.m_u, "c_t/m_u": p.c_t / p.m_u}


# --------------------------------------------------------------------------- Section 5, inverse
def bpr_section5(M: float, P0: float, h_D: float, T0: float, omega_chi: float,
                 lam: float, gamma: float, R_g: float, P_atm: float, g: float) -> Dict[str, float]:
    """BPR parameters from requirements, exactly as Section 5.1 (Eq. 37-41), P_S0 = P_D0 = P0.

    Returns the FMU parameter values ``A_S, V_S0, P_S0, A_D, V_D0, P_D0, T_D0, R``
    [SI] plus ``omega_n`` [rad/s] and ``psi``.
    """
    A_S = M * g / (P0 - P_atm)                                  # Eq. 37
    omega_n = omega_chi * math.sqrt((lam + 1.0) / (2.0 * lam))   # Eq. 38
    V_S0 = gamma * A_S ** 2 * P0 / (M * omega_n ** 2)           # Eq. 39
    A_D = h_D * A_S ** 2 * (lam - 1.0) / (2.0 * V_S0)           # Eq. 40 (P_S0 = P_D0)
    V_D0 = A_D * h_D
    psi = psi_star(lam)
    R = 2.0 * psi * gamma * R_g * T0 / (V_D0 * omega_n)         # Eq. 41
    return {"A_S": A_S, "V_S0": V_S0, "P_S0": P0, "A_D": A_D, "V_D0": V_D0, "P_D0": P0,
            "T_D0": T0, "R": R, "omega_n": omega_n, "psi": psi}


def fav_section5(M: float, P0: float, h_S: float, T0: float, lam: float, gamma: float,
                 R_g: float, P_atm: float, g: float) -> Dict[str, float]:
    """FAV parameters from requirements, exactly as Section 5.2 (Eq. 43-46).

    Returns ``A_S, V_S0, V_A0, P_0, T_0, R`` [SI] plus ``omega_n`` [rad/s],
    ``psi`` and ``omega_chi_star`` [rad/s] (a consequence of lambda and h_S).
    """
    A_S = M * g / (P0 - P_atm)                                  # Eq. 44
    V_S0 = h_S * A_S
    V_A0 = (lam - 1.0) * V_S0                                   # Eq. 45
    omega_n = math.sqrt(gamma * A_S ** 2 * P0 / (M * (V_S0 + V_A0)))
    psi = psi_star(lam)
    R = gamma * R_g * T0 * lam * psi / (V_A0 * omega_n)         # Eq. 46
    return {"A_S": A_S, "V_S0": V_S0, "V_A0": V_A0, "P_0": P0, "T_0": T0, "R": R,
            "omega_n": omega_n, "psi": psi, "omega_chi_star": omega_n * chi_star(lam)}
