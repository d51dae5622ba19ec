"""IEEE 754 results where Python raises (standard library only).

Python raises on a float division by zero and on a power beyond doubles, where C (and IEEE 754) give
inf, -inf or nan. The coefficients a design derives from its parameters are computed with these two, so a
design whose coefficients leave doubles shows, in the message that refuses it, the values the C model
(``fmu_src/model``) computes, instead of raising in one kind and computing in the other.
"""
from __future__ import annotations

import math


def ieee_div(a: float, b: float) -> float:
    """``a / b``; by a zero: +-inf, or nan for 0 / 0 and nan / 0 (as C's division)."""
    if b == 0.0:
        if a == 0.0 or math.isnan(a):
            return math.nan
        return math.copysign(math.inf, a) * math.copysign(1.0, b)
    return a / b


def ieee_pow(x: float, y: float) -> float:
    """``x ** y`` (for x >= 0 or an integer y); beyond doubles: inf, -inf for a negative x and an odd y (as C's pow)."""
    try:
        return x ** y
    except OverflowError:
        odd = float(y).is_integer() and int(y) % 2 == 1
        return math.copysign(math.inf, x) if odd else math.inf
