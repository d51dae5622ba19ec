"""The error estimate of a measured sweep [1], per frequency: the remaining transient the settle rule
left, plus what the road's interpolation leaves in the phasor.

The road reaches the FMU as its samples with chord slopes (piecewise linear), so besides the sine the FMU
is driven by the interpolation harmonics at m = 1 + k N times the frequency (N steps per period, k = +-1, +-2, ...).
The phasor's fit takes the fundamental of what the FMU received, so what remains is the response to those
harmonics (:func:`~airsusp_fmu.sweeps.phasors.interpolation_error` gives their relative size), and, for an
output fitted from its piecewise-linear reconstruction, that fit's own error (:func:`coarse_error`).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from .phasors import RawSweep, interpolation_error
from .spec import ResponseSpec

__all__ = ["error_estimate", "coarse_error", "largest_at_or_above"]


def error_estimate(raw: RawSweep, spec: ResponseSpec, coarse: Optional[np.ndarray]) -> np.ndarray:
    """Remaining transient plus the interpolation term, relative [1]; inf where no response was measured.

    The interpolation term is the response to the road's interpolation harmonics, at 1 + k N times the
    frequency, which no sweep measures: their response is taken as at most the largest measured at or
    above the frequency (:func:`largest_at_or_above`). It is at least ``coarse`` (:func:`coarse_error`)
    where the output is fitted from its piecewise-linear reconstruction.
    """
    mag = np.abs(raw.H)
    ok = np.isfinite(mag)
    scale = largest_at_or_above(raw.frequency_hz, mag) / np.where(mag > 0, mag, np.inf)
    interp = interpolation_error(raw.theta, hermite=spec.derivative is not None)
    est = _settle(raw) + interp * np.maximum(scale, 1.0)
    if coarse is not None:
        est = np.maximum(est, coarse)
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


def coarse_error(raw: RawSweep, passed_on: float) -> np.ndarray:
    """The remaining transient plus the piecewise-linear fit's error of what the output does not pass on of the
    road at once [1]: (1 - sinc^2(theta / 2)) |H - D| / |H|, D = ``passed_on``
    (:func:`~airsusp_fmu.sweeps.measure.feedthrough`).

    The fit is exact for the part D u of the output (the road is piecewise linear) and off by about
    (omega h)^2 / 12 of the smooth rest, Y - D U: F_tyre at 0.1 Hz is 205 N/m of a tyre's 230,000 N/m, and its
    fit was 5.9 % off at 256 steps per period (this term: 5.6 %).
    """
    mag = np.abs(raw.H)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(raw.H - passed_on) / np.where(mag > 0, mag, np.inf)
    return _settle(raw) + interpolation_error(raw.theta, hermite=False) * np.where(np.isfinite(ratio), ratio, np.inf)
