"""Step integrators (standard library only).

- :class:`ExactLinearStep`: ``s(t+h) = expm(A h) s(t)`` for an autonomous linear
  system whose inputs are part of the state (a ramp input u + du t is the pair
  u' = du, du' = 0), so a step is exact to rounding whatever its size.
- :func:`dopri45`: adaptive Dormand-Prince 5(4) over one communication step,
  to a stated relative/absolute tolerance.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from typing import Callable, List, Sequence, Tuple

from .errors import IntegrationError
from .linalg import Matrix, expm, matvec


class ExactLinearStep:
    """Exact propagation of ``ds/dt = A s`` over any step ``h`` [s], with a small cache of expm(A h)."""

    def __init__(self, A: Matrix, cache_size: int = 16):
        self.A = A
        self._cache: "OrderedDict[float, Matrix]" = OrderedDict()
        self._cache_size = cache_size

    def propagator(self, h: float) -> Matrix:
        P = self._cache.get(h)
        if P is None:
            P = expm([[a * h for a in row] for row in self.A])
            self._cache[h] = P
            if len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(h)
        return P

    def step(self, s: Sequence[float], h: float) -> List[float]:
        return matvec(self.propagator(h), s)


# Dormand-Prince 5(4) tableau
_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
_B5 = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0)
_E = (71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)  # b5 - b4


def dopri45(f: Callable[[float, List[float]], List[float]], t0: float, y0: Sequence[float], h: float,
            rtol: float, atol: Sequence[float], h_try: float = 0.0,
            max_substeps: int = 50000) -> Tuple[List[float], float, int]:
    """Integrate ``dy/dt = f(t, y)`` from ``t0`` over ``h`` [s] with error control.

    The local error estimate of each accepted sub-step satisfies
    ``max_i |err_i| / (atol_i + rtol |y_i|) <= 1``.

    Returns
    -------
    y : list
        State at ``t0 + h``.
    h_next : float [s]
        Suggested next sub-step (keep it in the FMU state for exact restore).
    n : int
        Accepted sub-steps.
    """
    t = 0.0
    y = list(y0)
    n = len(y)
    hs = h_try if 0.0 < h_try <= h else h
    k1 = f(t0, y)
    accepted = 0
    tries = 0
    while t < h:
        if tries > max_substeps:
            raise IntegrationError(f"more than {max_substeps} sub-steps in a {h!r} s step (tolerance {rtol!r})")
        tries += 1
        last = False
        if t + hs >= h * (1.0 - 1e-12):
            hs = h - t
            last = True
        ks = [k1]
        for i in range(1, 7):
            a = _A[i]
            yi = [y[m] + hs * sum(a[j] * ks[j][m] for j in range(i)) for m in range(n)]
            ks.append(f(t0 + t + _C[i] * hs, yi))
        y5 = yi  # stage 7 point equals the 5th-order solution (FSAL)
        err = 0.0
        for m in range(n):
            e = hs * sum(_E[j] * ks[j][m] for j in range(7))
            sc = atol[m] + rtol * max(abs(y[m]), abs(y5[m]))
            err = max(err, abs(e) / sc)
        if not math.isfinite(err):
            raise IntegrationError("non-finite state in the nonlinear integrator")
        if err <= 1.0:
            t = h if last else t + hs
            y = y5
            k1 = ks[6]
            accepted += 1
            factor = 5.0 if err == 0.0 else min(5.0, 0.9 * err ** -0.2)
            hs_next = hs * factor
            if not last:
                hs = hs_next
        else:
            hs = hs * max(0.1, 0.9 * err ** -0.25)
            last = False
            hs_next = hs
        if hs <= 1e-14 * max(1.0, abs(t0)):
            raise IntegrationError(f"sub-step fell below {hs!r} s at t = {t0 + t!r} s")
    return y, min(hs_next, h) if accepted else hs, accepted
