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
    omega = np.asarray(omega, dtype=float)
    return _share(strut_stiffness(params, omega), _inertia(params.M, omega))


def wheel_transmissibility(params, omega) -> np.ndarray:
    """Z_u / U [1] at ``omega`` [rad/s]: K_t / (m_u s^2 + K_t + M s^2 H1), complex."""
    return wheel_transmissibility_of(strut_stiffness(params, omega), params, omega)


def body_transmissibility(params, omega) -> np.ndarray:
    """Z / U [1] at ``omega`` [rad/s]: H1 Z_u / U, complex."""
    return body_transmissibility_of(strut_stiffness(params, omega), params, omega)


def wheel_transmissibility_of(K, params, omega) -> np.ndarray:
    """Z_u / U [1] of a strut of stiffness ``K`` = -F_dyn/x [N/m] (complex, at ``omega`` [rad/s]) between the body
    ``params.M`` [kg] and the wheel ``params.m_u`` [kg] on the tyre ``k_t`` [N/m], ``c_t`` [N s/m]."""
    omega = np.asarray(omega, dtype=float)
    Kt = params.k_t + params.c_t * 1j * omega
    body = _inertia(params.M, omega)
    # M s^2 H1 = K (M s^2) / (K + M s^2), the body seen through the strut: K times the body's share
    return Kt / (_inertia(params.m_u, omega) + Kt + K * _share(body, K))


def body_transmissibility_of(K, params, omega) -> np.ndarray:
    """Z / U [1] of a strut of stiffness ``K`` [N/m] (as :func:`wheel_transmissibility_of`): H1 Z_u / U."""
    omega = np.asarray(omega, dtype=float)
    return _share(K, _inertia(params.M, omega)) * wheel_transmissibility_of(K, params, omega)


def _inertia(mass: float, omega) -> np.ndarray:
    """mass s^2 at s = j omega [N/m]: -mass omega^2, real; -inf beyond the largest double, never NaN (the complex
    square of a huge j omega has a NaN imaginary part)."""
    with np.errstate(over="ignore"):
        return -mass * np.square(omega)


def _share(a, b) -> np.ndarray:
    """a / (a + b), computed in the form whose ratio is at most 1 in magnitude: 1 / (1 + b / a) or
    (a / b) / (1 + a / b), so an infinite b gives 0 and a zero b gives 1, as the limits do."""
    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        small_b = np.abs(b) <= np.abs(a)
        out = np.where(small_b, 1.0 / (1.0 + b / a), (a / b) / (1.0 + a / b))
    return out[()] if out.ndim == 0 else out


def tyre_load_transmissibility(params, omega) -> np.ndarray:
    """F_tyre / U [N/m] at ``omega`` [rad/s]: K_t (1 - Z_u / U), complex (positive = more load)."""
    s = 1j * np.asarray(omega, dtype=float)
    return (params.k_t + params.c_t * s) * (1.0 - wheel_transmissibility(params, omega))
