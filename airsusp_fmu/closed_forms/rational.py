"""A ratio of two polynomials at complex frequencies, finite wherever its limit is.

Written out as ``(a s + 1) / (b s^3 + s^2 + a s + 1)``, a transfer function
overflows at |s| near 1e103 (s^3) and returns inf / inf = NaN there, where its
true value underflows to 0. :func:`polynomial_ratio` evaluates it by Horner's
rule in s where |s| <= 1 and in 1/s where |s| > 1 (numerator and denominator
both divided by s^deg(den)), so no power of s above 1 in magnitude is formed.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["polynomial_ratio"]


def polynomial_ratio(num: Sequence[float], den: Sequence[float], s) -> np.ndarray:
    """p(s) / q(s) for coefficients ``num``, ``den`` (highest power first, as :func:`numpy.polyval`) at ``s``.

    Parameters
    ----------
    num, den : sequence of float
        Coefficients; deg(num) <= deg(den) (a proper transfer function), leading zeros allowed.
    s : array_like of complex [rad/s or 1]
        Where to evaluate (for a frequency response, j omega).

    Returns
    -------
    ndarray of complex (a complex scalar for a scalar ``s``)
        Equal to ``polyval(num, s) / polyval(den, s)`` to rounding where that is finite; its limit (0 for a
        strictly proper ratio) where ``s`` is too large for the powers.
    """
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    if num.size > den.size:
        raise ValueError(f"num has degree {num.size - 1} > {den.size - 1}, the degree of den: not a proper ratio")
    s = np.asarray(s, dtype=complex)
    out = np.empty(s.shape, dtype=complex)
    big = np.abs(s) > 1.0
    near = s[~big]
    out[~big] = np.polyval(num, near) / np.polyval(den, near)
    r = 1.0 / s[big]
    # p(s) / s^d = r^(d - n) p~(r), with p~ the reversed polynomial: a_0 + a_1 r + ... + a_n r^n
    out[big] = r ** (den.size - num.size) * np.polyval(num[::-1], r) / np.polyval(den[::-1], r)
    return out[()] if out.ndim == 0 else out
