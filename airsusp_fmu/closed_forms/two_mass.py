"""Closed forms of the linearized two-mass quarter-cars on numpy arrays (tyre always in contact).

With the strut's dynamic stiffness K(s) = -F_dyn/x (Eq. 16 BPR, Eq. 24 FAV, k + c s for the
passive reference) and the tyre's K_t(s) = k_t + c_t s, the body M and the wheel m_u obey

    M s^2 Z = -K (Z - Z_u),    m_u s^2 Z_u = K (Z - Z_u) + K_t (U - Z_u),

so

    Z_u / U = K_t / (m_u s^2 + K_t + M s^2 H1),    H1 = K / (M s^2 + K)  (the one-mass Eq. 27 / 34),
    Z / U   = H1 Z_u / U,
    F_tyre / U = K_t (1 - Z_u / U)   (dynamic tyre load per road displacement [N/m]).

As m_u -> 0 and k_t -> inf, Z_u / U -> 1 and Z / U -> H1: the paper's quarter-car without a tyre.
The coefficients come from :mod:`airsusp_fmu.closed_forms.one_mass`; nothing here re-derives the strut.
"""
from __future__ import annotations

import numpy as np

from . import one_mass
from ..physics import PassiveParams
from ..physics.table1 import passive_coefficients

__all__ = ["strut_stiffness", "one_mass_transmissibility", "wheel_transmissibility",
           "body_transmissibility", "tyre_load_transmissibility", "wheel_transmissibility_of",
           "body_transmissibility_of"]


def strut_stiffness(params, omega) -> np.ndarray:
    """K(j omega) = -F_dyn/x [N/m] of the suspension (Eq. 16, 24; k + c s for the passive), complex."""
    omega = np.asarray(omega, dtype=float)
    if isinstance(params, PassiveParams):
        co = passive_coefficients(params)
        return co["k"] + co["c"] * 1j * omega
    return -one_mass.dynamic_stiffness(params, omega)


def one_mass_transmissibility(params, omega) -> np.ndarray:
    """H1 = K / (M s^2 + K) at s = j omega [rad/s]: the one-mass quarter-car (equals Eq. 27 / 34)."""
    s = 1j * np.asarray(omega, dtype=float)
    K = strut_stiffness(params, omega)
    return K / (params.M * s ** 2 + K)


def wheel_transmissibility(params, omega) -> np.ndarray:
    """Z_u / U [1] at ``omega`` [rad/s]: K_t / (m_u s^2 + K_t + M s^2 H1), complex."""
    return wheel_transmissibility_of(strut_stiffness(params, omega), params, omega)


def body_transmissibility(params, omega) -> np.ndarray:
    """Z / U [1] at ``omega`` [rad/s]: H1 Z_u / U, complex."""
    return body_transmissibility_of(strut_stiffness(params, omega), params, omega)


def wheel_transmissibility_of(K, params, omega) -> np.ndarray:
    """Z_u / U [1] of a strut of stiffness ``K`` = -F_dyn/x [N/m] (complex, at ``omega`` [rad/s]) between the body
    ``params.M`` [kg] and the wheel ``params.m_u`` [kg] on the tyre ``k_t`` [N/m], ``c_t`` [N s/m]."""
    s = 1j * np.asarray(omega, dtype=float)
    Kt = params.k_t + params.c_t * s
    H1 = K / (params.M * s ** 2 + K)
    return Kt / (params.m_u * s ** 2 + Kt + params.M * s ** 2 * H1)


def body_transmissibility_of(K, params, omega) -> np.ndarray:
    """Z / U [1] of a strut of stiffness ``K`` [N/m] (as :func:`wheel_transmissibility_of`): H1 Z_u / U."""
    s = 1j * np.asarray(omega, dtype=float)
    return K / (params.M * s ** 2 + K) * wheel_transmissibility_of(K, params, omega)


def tyre_load_transmissibility(params, omega) -> np.ndarray:
    """F_tyre / U [N/m] at ``omega`` [rad/s]: K_t (1 - Z_u / U), complex (positive = more load)."""
    s = 1j * np.asarray(omega, dtype=float)
    return (params.k_t + params.c_t * s) * (1.0 - wheel_transmissibility(params, omega))
