"""Output columns of the instance layers: Real and Boolean outputs read side by side, in the caller's order."""
from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["in_order"]


def in_order(names: Sequence[str], reals: Sequence[str], out_r: np.ndarray, out_b: np.ndarray) -> np.ndarray:
    """The Real and the Boolean (0 or 1) output columns side by side, in the order of ``names``."""
    if out_b.shape[1] == 0:
        return out_r
    out = np.empty((out_r.shape[0], len(names)), dtype=float)
    ri = {n: i for i, n in enumerate(reals)}
    bi = {n: i for i, n in enumerate(o for o in names if o not in ri)}
    for j, name in enumerate(names):
        out[:, j] = out_r[:, ri[name]] if name in ri else (out_b[:, bi[name]] != 0)
    return out
