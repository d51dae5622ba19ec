"""Closed forms on numpy arrays: Eq. 11, 16, 24 (dynamic stiffness), Eq. 27/31 (transmissibility), Eq. 34.

The coefficients come from :mod:`airsusp_fmu.physics.table1`, the same code the
FMUs run; nothing here re-derives a physical formula.
"""
from __future__ import annotations

import numpy as np

from ..physics import BPRParams, FAVParams, PassiveParams
from .rational import polynomial_ratio
from ..physics.table1 import bpr_coefficients, chi_star, fav_coefficients, h_star, passive_coefficients, psi_star

__all__ = ["coefficients", "transmissibility_dimensionless", "transmissibility", "dynamic_stiffness",
           "damper_stiffness", "passive_transmissibility", "chi_star", "h_star", "psi_star"]


def coefficients(params) -> dict:
    """Table 1 coefficients of a design (``omega_n`` [rad/s], ``psi``, ``lambda``, stiffnesses [N/m], ...)."""
    if isinstance(params, BPRParams):
        return bpr_coefficients(params)
    if isinstance(params, FAVParams):
        return fav_coefficients(params)
    if isinstance(params, PassiveParams):
        return passive_coefficients(params)
    raise TypeError(f"no closed form for {type(params).__name__}")


def transmissibility_dimensionless(chi, psi: float, lam: float) -> np.ndarray:
    """Eq. 27 at s = j chi omega_n: H = (psi lam s' + 1) / (psi s'^3 + s'^2 + psi lam s' + 1), s' = j chi.

    Parameters
    ----------
    chi : array_like [1]
        Dimensionless frequency omega / omega_n.
    psi, lam : float [1]
        Table 1 parameters. ``psi = 0`` gives Eq. 28; ``psi = inf`` gives Eq. 29.

    Returns
    -------
    H : ndarray of complex
        z/u; ``abs(H)`` is Eq. 31. The undamped limits (Eq. 28 and 29) are real; their imaginary part is
        -0.0, so that their phase is that of the damped responses they are the limits of, a lag: 0 below
        the resonance, -180 deg above (a +0.0 would put it at +180 deg).
    """
    s = 1j * np.asarray(chi, dtype=float)
    if np.isinf(psi):
        H = polynomial_ratio([1.0], [1.0 / lam, 0.0, 1.0], s)    # Eq. 29: 1 / (s^2 / lam + 1)
    else:
        H = polynomial_ratio([psi * lam, 1.0], [psi, 1.0, psi * lam, 1.0], s)
    if psi == 0.0 or np.isinf(psi):
        H = np.array(np.real(H), dtype=complex)
        H.imag = -0.0
        H = H[()]                                                # a scalar for a scalar chi
    return H


def passive_transmissibility(omega, omega_n: float, zeta: float) -> np.ndarray:
    """Eq. 34: z/u = (2 zeta omega_n s + omega_n^2) / (s^2 + 2 zeta omega_n s + omega_n^2), s = j omega [rad/s]."""
    s = 1j * np.asarray(omega, dtype=float)
    return polynomial_ratio([2 * zeta * omega_n, omega_n ** 2], [1.0, 2 * zeta * omega_n, omega_n ** 2], s)


def transmissibility(params, omega) -> np.ndarray:
    """Quarter-car transmissibility z/u of a design at ``omega`` [rad/s] (Eq. 27 or Eq. 34), complex."""
    co = coefficients(params)
    if isinstance(params, PassiveParams):
        return passive_transmissibility(omega, co["omega_n"], co["zeta"])
    return transmissibility_dimensionless(np.asarray(omega, dtype=float) / co["omega_n"], co["psi"], co["lambda"])


def dynamic_stiffness(params, omega) -> np.ndarray:
    """Strut dynamic stiffness F_dyn/x [N/m] at ``omega`` [rad/s] (Eq. 16 BPR, Eq. 24 FAV), complex.

    F/x = -k_low (s/omega_zero + 1) / (s/omega_pole + 1): k_low at low and k_high
    at high frequency (BPR k_S -> k_S + k_D; FAV k_SA -> k_S).
    """
    co = coefficients(params)
    s = 1j * np.asarray(omega, dtype=float)
    return -co["k_low"] * polynomial_ratio([1.0 / co["omega_zero"], 1.0], [1.0 / co["omega_pole"], 1.0], s)


def damper_stiffness(params: BPRParams, omega) -> np.ndarray:
    """BPR damper alone, Eq. 11: F_D/x = -beta_D s / (s/omega_D + 1) [N/m], complex."""
    co = bpr_coefficients(params)
    s = 1j * np.asarray(omega, dtype=float)
    return -co["beta_D"] * polynomial_ratio([1.0, 0.0], [1.0 / co["omega_D"], 1.0], s)
