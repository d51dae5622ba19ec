"""The phase of complex responses (unwrapped, put on a branch, compared) and deviations relative to a
reference; NaN wherever they are undefined.

A response of exactly 0 (a closed form that underflowed far above its poles, an output that does not
move) has no angle: numpy's ``angle(0) = 0`` would be read as a measured 0 deg, so it is NaN here, as is a
failed frequency (NaN or inf), and the other frequencies unwrap across such gaps. Relative to a reference
of 0 nothing is defined either (0 / 0 would warn and inf mislead): NaN too.
"""
from __future__ import annotations

import numpy as np

__all__ = ["unwrapped_phase_deg", "align_branch", "phase_deviation_deg", "relative_to"]


def unwrapped_phase_deg(values) -> np.ndarray:
    """Phase of complex ``values`` [deg], unwrapped along them; NaN where a value is 0 or not finite."""
    v = np.asarray(values)
    out = np.full(v.shape, np.nan)
    ok = np.isfinite(v) & (v != 0)
    out[ok] = np.degrees(np.unwrap(np.angle(v[ok])))
    return out


def align_branch(phase_deg, reference_deg) -> np.ndarray:
    """``phase_deg`` shifted by a multiple of 360 deg onto the branch of ``reference_deg`` (first points) [deg]."""
    ph = np.asarray(phase_deg, dtype=float)
    ref = np.atleast_1d(np.asarray(reference_deg, dtype=float))
    both = np.flatnonzero(np.isfinite(ref[:ph.size]) & np.isfinite(ph[:ref.size])) if ph.size else []
    if len(both) == 0:
        return ph
    i = both[0]                     # the first frequency measured in both
    return ph + 360.0 * np.round((ref[i] - ph[i]) / 360.0)


def phase_deviation_deg(H, reference) -> np.ndarray:
    """The phase of ``H`` [deg] less that of ``reference``, in (-180, 180]; NaN where either is 0 or not finite."""
    H, ref = np.asarray(H, dtype=complex), np.asarray(reference, dtype=complex)
    ok = np.isfinite(H) & np.isfinite(ref) & (H != 0) & (ref != 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ok, np.degrees(np.angle(H / np.where(ok, ref, 1.0))), np.nan)


def relative_to(value, reference) -> np.ndarray:
    """``value`` / |``reference``| [1] (both in one unit); NaN where the reference is 0."""
    ref = np.asarray(reference)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ref == 0, np.nan, np.asarray(value) / np.abs(ref))
