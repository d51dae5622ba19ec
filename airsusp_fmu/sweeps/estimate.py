"""The error estimate of a measured sweep [1], per frequency: the remaining transient the settle rule
left, plus what the road's interpolation leaves in the phasor.

The road reaches the FMU as its samples with chord slopes (piecewise linear), so besides the sine the FMU
is driven by the interpolation harmonics at m = 1 + k N times the frequency (N steps per period, k = +-1, +-2, ...).
The phasor's fit takes the fundamental of what the FMU received, so what remains is the response to those
harmonics (:func:`~airsusp_fmu.sweeps.phasors.interpolation_error` gives their relative size). For an output
fitted from its piecewise-linear reconstruction (corrected by :func:`~airsusp_fmu.sweeps.phasors.hat_fit_corrected`)
it is the harmonics' response beyond what the output passes on of the road at once (:func:`coarse_error`).
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from .phasors import ALIASING_PAIRS, RawSweep, fourier_kernels, hat_kernel, interpolation_error, passed_on_at
from .spec import ResponseSpec

__all__ = ["error_estimate", "coarse_error", "largest_at_or_above", "modelled_interpolation_error"]


def error_estimate(raw: RawSweep, spec: ResponseSpec, coarse: Optional[np.ndarray],
                   slope_passed_on: float = 0.0, modelled: Optional[np.ndarray] = None) -> np.ndarray:
    """Remaining transient plus the interpolation term, relative [1]; inf where no response was measured.

    The interpolation term is the response to the road's interpolation harmonics, at 1 + k N times the
    frequency, which no sweep measures: their response is taken as at most the largest measured at or
    above the frequency (:func:`largest_at_or_above`). An output without a derivative output, fitted from
    its piecewise-linear reconstruction, has ``coarse`` (:func:`coarse_error`) as its estimate: its harmonics
    count only with what the output does not pass on of the road (None: it is taken to pass on nothing).
    A Hermite fit whose derivative output passes on the rate input at once (``slope_passed_on`` = D_r,
    :func:`~airsusp_fmu.sweeps.phasors.hermite_fit_corrected`) is exact for the output's part D_r u: the
    harmonics count with ``|H - D_r|``. Where a closed form gives the harmonics' own response, ``modelled``
    (:func:`modelled_interpolation_error`), the estimate is at least the remaining transient plus that.
    """
    mag = np.abs(raw.H)
    ok = np.isfinite(mag)
    if spec.derivative is None:
        est = coarse if coarse is not None else coarse_error(raw, 0.0)
    else:
        rest = largest_at_or_above(raw.frequency_hz, np.abs(raw.H - slope_passed_on))
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(mag > 0, rest / mag, 1.0)   # >= 1 where D_r = 0 (rest counts |H| itself)
        est = _settle(raw) + interpolation_error(raw.theta, hermite=True) * scale
    if modelled is not None:   # (a coarse given holds it already: the same maximum)
        est = np.maximum(est, _settle(raw) + modelled)
    return np.where(ok, est, np.inf)


def modelled_interpolation_error(raw: RawSweep, model: Callable[[np.ndarray], np.ndarray], hermite: bool,
                                 passed_on: float = 0.0, rate_passed_on: float = 0.0) -> np.ndarray:
    """What the road's interpolation harmonics leave in each phasor, relative [1], with their response taken
    from ``model`` (omega [rad/s] -> the output's response per unit input: a closed form of a linear model)
    at the harmonics' own frequencies m omega, m = 1 +- k N, rather than bounded from the sweep's points.

    Why: the sweep's points tell the harmonics' response only at or above each frequency and only where they
    were taken, so a resonance between points or beyond the last one (a two-mass car's wheel hop at 12.8 Hz,
    where F_tyre's harmonics land at 0.05 Hz and 256 steps per period) is missed. A closed form knows it.

    The folded sum is the model's own error of the fit, with its signs (a pair of harmonics on a resonance
    nearly cancels in a Hermite fit; their moduli would say 100 times the error): a piecewise-linear fit
    (``hermite`` False), corrected by :func:`~airsusp_fmu.sweeps.phasors.hat_fit_corrected`, leaves
    ``sum_m G(m omega) / m^2``, G = H - D - j m omega D_r (``passed_on`` D, ``rate_passed_on`` D_r); a Hermite
    fit of an output that passes nothing on (z) ``H(omega) (P0 + j theta P1 - 1) + sum_m H(m omega) (P0 + j m
    theta P1) / m^2`` (:func:`~airsusp_fmu.sweeps.phasors.interpolation_error`). The first
    :data:`~airsusp_fmu.sweeps.phasors.ALIASING_PAIRS` pairs are summed; the weights beyond, ``1 / sinc^2(theta /
    2) - 1`` less those counted, are added at the largest ``|G|`` counted. Relative to the true response,
    which the measured ``|H|`` exceeds by at most that error E: ``E / (|H| - E)`` (inf where E reaches |H|); 0
    where ``|H|`` is not finite or exactly zero (the estimate's other terms decide there).
    """
    theta = np.asarray(raw.theta, dtype=float)
    omega = 2 * np.pi * np.asarray(raw.frequency_hz, dtype=float)
    kN = np.arange(1, ALIASING_PAIRS + 1)[None, :] * (2 * np.pi / theta)[:, None]
    m = np.concatenate([1.0 + kN, 1.0 - kN], axis=1)                        # (frequencies, 2 pairs)
    response = np.asarray(model(np.concatenate([omega[:, None], omega[:, None] * m], axis=1).ravel()),
                          dtype=complex).reshape(m.shape[0], m.shape[1] + 1)
    fundamental, G = response[:, 0], response[:, 1:]
    if hermite:
        values, where = np.unique(theta, return_inverse=True)   # a sweep's frequencies share a few thetas
        P0, P1 = (k[where.ravel()] for k in fourier_kernels(values)[:2])
        weight = (P0[:, None] + 1j * m * theta[:, None] * P1[:, None]) / m ** 2
        own, tail_share = fundamental * (P0 + 1j * theta * P1 - 1.0), np.abs(P0)
    else:
        weight = 1.0 / m ** 2
        G = G - passed_on_at(omega[:, None] * m / (2 * np.pi), passed_on, rate_passed_on)
        own, tail_share = np.zeros_like(fundamental), np.ones_like(theta)
    beyond = np.maximum(1.0 / hat_kernel(theta) - 1.0 - np.sum(1.0 / m ** 2, axis=1), 0.0)
    error = np.abs(own + np.sum(weight * G, axis=1)) + tail_share * beyond * np.max(np.abs(G), axis=1)
    mag = np.abs(np.asarray(raw.H, dtype=complex))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(error < mag, error / (mag - error), np.inf)
    return np.where(np.isfinite(mag) & (mag > 0), out, 0.0)


def largest_at_or_above(frequency_hz, mag) -> np.ndarray:
    """Per frequency, the largest finite ``mag`` at it or at a higher frequency of the sweep (0 where none)."""
    order = np.argsort(frequency_hz, kind="stable")
    m = np.where(np.isfinite(mag), mag, 0.0)[order]
    out = np.empty_like(m)
    out[order] = np.maximum.accumulate(m[::-1])[::-1]
    return out


def _settle(raw: RawSweep) -> np.ndarray:
    """The settle rule's last estimate, 1 (all of the response) where it had none."""
    return np.where(np.isfinite(raw.settle), raw.settle, 1.0)


def coarse_error(raw: RawSweep, passed_on: float, rate_passed_on: float = 0.0,
                 modelled: Optional[np.ndarray] = None) -> np.ndarray:
    """The remaining transient plus what the road's interpolation harmonics leave in the corrected
    piecewise-linear fit (:func:`~airsusp_fmu.sweeps.phasors.hat_fit_corrected`) [1]:
    ``(1 / sinc^2(theta / 2) - 1) max |G| / |H|``, G = H - D - j omega D_r (D = ``passed_on``, D_r =
    ``rate_passed_on``: :func:`~airsusp_fmu.sweeps.measure.feedthrough`), the largest ``|G|`` at or above the
    frequency standing for the harmonics' (:func:`largest_at_or_above`).

    The corrected fit is exact for what the output passes on of the road and its rate at once; of the rest, G,
    it keeps ``sum_{k != 0} G(m omega) / m^2``, whose weights add up to about ``(omega h)^2 / 12``. It is large
    where the output nearly cancels what it passes on: F_tyre at 0.1 Hz is 218 N/m of a tyre's 230,000 N/m
    (this term: 6.2 % at 256 steps per period). With ``modelled`` (:func:`modelled_interpolation_error`) it is
    at least the remaining transient plus that.
    """
    mag = np.abs(raw.H)
    G = raw.H - passed_on_at(raw.frequency_hz, passed_on, rate_passed_on)
    rest = largest_at_or_above(raw.frequency_hz, np.abs(G))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = rest / np.where(mag > 0, mag, np.inf)
    est = _settle(raw) + interpolation_error(raw.theta, hermite=False) * np.where(np.isfinite(ratio), ratio, np.inf)
    return est if modelled is None else np.maximum(est, _settle(raw) + modelled)
