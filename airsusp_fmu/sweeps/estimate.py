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

from typing import Optional

import numpy as np

from .phasors import RawSweep, interpolation_error, passed_on_at
from .spec import ResponseSpec

__all__ = ["error_estimate", "coarse_error", "largest_at_or_above"]


def error_estimate(raw: RawSweep, spec: ResponseSpec, coarse: Optional[np.ndarray],
                   slope_passed_on: float = 0.0) -> np.ndarray:
    """Remaining transient plus the interpolation term, relative [1]; inf where no response was measured.

    The interpolation term is the response to the road's interpolation harmonics, at 1 + k N times the
    frequency, which no sweep measures: their response is taken as at most the largest measured at or
    above the frequency (:func:`largest_at_or_above`). An output without a derivative output, fitted from
    its piecewise-linear reconstruction, has ``coarse`` (:func:`coarse_error`) as its estimate: its harmonics
    count only with what the output does not pass on of the road (None: it is taken to pass on nothing).
    A Hermite fit whose derivative output passes on the rate input at once (``slope_passed_on`` = D_r,
    :func:`~airsusp_fmu.sweeps.phasors.hermite_fit_corrected`) is exact for the output's part D_r u: the
    harmonics count with ``|H - D_r|``.
    """
    mag = np.abs(raw.H)
    ok = np.isfinite(mag)
    if spec.derivative is None:
        return np.where(ok, coarse if coarse is not None else coarse_error(raw, 0.0), np.inf)
    rest = largest_at_or_above(raw.frequency_hz, np.abs(raw.H - slope_passed_on))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(mag > 0, rest / mag, 1.0)   # >= 1 where D_r = 0 (rest counts |H| itself)
    est = _settle(raw) + interpolation_error(raw.theta, hermite=True) * scale
    return np.where(ok, est, np.inf)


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


def coarse_error(raw: RawSweep, passed_on: float, rate_passed_on: float = 0.0) -> np.ndarray:
    """The remaining transient plus what the road's interpolation harmonics leave in the corrected
    piecewise-linear fit (:func:`~airsusp_fmu.sweeps.phasors.hat_fit_corrected`) [1]:
    ``(1 / sinc^2(theta / 2) - 1) max |G| / |H|``, G = H - D - j omega D_r (D = ``passed_on``, D_r =
    ``rate_passed_on``: :func:`~airsusp_fmu.sweeps.measure.feedthrough`), the largest ``|G|`` at or above the
    frequency standing for the harmonics' (:func:`largest_at_or_above`).

    The corrected fit is exact for what the output passes on of the road and its rate at once; of the rest, G,
    it keeps ``sum_{k != 0} G(m omega) / m^2``, whose weights add up to about ``(omega h)^2 / 12``. It is large
    where the output nearly cancels what it passes on: F_tyre at 0.1 Hz is 218 N/m of a tyre's 230,000 N/m
    (this term: 6.2 % at 256 steps per period).
    """
    mag = np.abs(raw.H)
    G = raw.H - passed_on_at(raw.frequency_hz, passed_on, rate_passed_on)
    rest = largest_at_or_above(raw.frequency_hz, np.abs(G))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = rest / np.where(mag > 0, mag, np.inf)
    return _settle(raw) + interpolation_error(raw.theta, hermite=False) * np.where(np.isfinite(ratio), ratio, np.inf)
