"""Random roads of ISO 8608 (classes A to H): the displacement PSD and :class:`ISO8608Road`, a
reproducible sum of cosines at a vehicle speed."""
from __future__ import annotations


from typing import List, Optional

import numpy as np

from ...physics import Violation
from ...physics.rules import greater_than, integer_at_least, integer_in, plain_number, raise_all, violation
from .base import Road


#: ISO 8608 reference spatial frequency n0 [cycles/m]
ISO8608_N0 = 0.1
#: the ISO 8608 road classes, smoothest first
ISO_CLASSES = "ABCDEFGH"


def _class_problem(road_class: str) -> Optional[Violation]:
    c = str(road_class).strip().upper()
    if len(c) != 1 or c not in ISO_CLASSES:
        return Violation("class", road_class, "", "one of the ISO 8608 classes A to H")
    return None


def iso8608_gd0(road_class: str) -> float:
    """ISO 8608 displacement PSD at n0 = 0.1 cycles/m [m^3], geometric mean of the class: 16e-6 * 4**k (A: k = 0)."""
    raise_all([_class_problem(road_class)], "road")
    return 16e-6 * 4.0 ** ISO_CLASSES.index(str(road_class).strip().upper())


#: most cosines of a road (the default is 400 over the ISO band's 8 octaves): a road of 10**9 asked for tens of GB
#: for its amplitudes and phases before anything ran, and a run evaluates every cosine at every step
MAX_WAVES = 100_000


def _road_problems(road_class, speed, length, n_min, n_max, waves, seed) -> List[Optional[Violation]]:
    """Every problem of an :class:`ISO8608Road`'s settings at once (None where there is none)."""
    low = violation("n_min", plain_number(n_min), "cycles/m", "positive")
    band = greater_than(plain_number(n_min), "n_min, the band's lower end") if low is None else "positive"
    return [_class_problem(road_class), violation("speed", plain_number(speed), "m/s", "positive"),
            violation("length", plain_number(length), "m", "positive"), low,
            violation("n_max", plain_number(n_max), "cycles/m", band),
            violation("waves", plain_number(waves), "", integer_in(1, MAX_WAVES)),
            violation("seed", plain_number(seed), "", integer_at_least(0))]


def iso8608_psd(n, road_class: str) -> np.ndarray:
    """ISO 8608 one-sided displacement PSD G_d(n) = G_d(n0) (n / n0)^-2 [m^3] at spatial frequencies ``n`` [cycles/m]."""
    n = np.asarray(n, dtype=float)
    return iso8608_gd0(road_class) * (n / ISO8608_N0) ** -2


def iso8608_variance(road_class: str, n_min: float, n_max: float) -> float:
    """Variance [m^2] of an ISO 8608 road in the band [n_min, n_max] [cycles/m]: the integral of G_d."""
    return iso8608_gd0(road_class) * ISO8608_N0 ** 2 * (1.0 / n_min - 1.0 / n_max)


class ISO8608Road(Road):
    """A random road of ISO 8608 class A to H, driven at ``speed`` [m/s], as a sum of cosines.

    The profile in space is ``u(x) = sum_i a_i cos(2 pi n_i x + phi_i)`` with
    ``waves`` spatial frequencies n_i log-spaced over [n_min, n_max]
    [cycles/m] (bin centres, geometric), ``a_i = sqrt(2 int_bin G_d(n) dn)``
    (so the variance is exactly the class integral over the band) and
    phases phi_i uniform on [0, 2 pi) from ``numpy.random.default_rng(seed)``:
    the same seed gives the same road. In time x = speed t, so
    ``du = speed du/dx`` analytically. ``start_at_zero`` subtracts u(0) so the
    road starts where the FMU's static equilibrium is.

    Parameters
    ----------
    road_class : str
        ``"A"`` .. ``"H"``; G_d(n0) = 16e-6 * 4**k m^3 (geometric mean of the class).
    speed : float [m/s]
    length : float [m]
        Road length; ``duration = length / speed``. A run past it drives on along the same sum of
        cosines, which is defined at every x and stationary: the road stays of its class.
    seed : int
    n_min, n_max : float [cycles/m]
        Band (default 0.011 to 2.83, the ISO 8608 range).
    waves : int
        Number of cosines, 1 to :data:`MAX_WAVES`.
    """

    def __init__(self, road_class: str = "C", speed: float = 20.0, length: float = 200.0, seed: int = 0,
                 n_min: float = 0.011, n_max: float = 2.83, waves: int = 400, start_at_zero: bool = True):
        raise_all(_road_problems(road_class, speed, length, n_min, n_max, waves, seed), "road")
        self.road_class = str(road_class).strip().upper()
        self.gd0 = iso8608_gd0(self.road_class)
        self.speed, self.length = float(plain_number(speed)), float(plain_number(length))
        self.n_min, self.n_max = float(plain_number(n_min)), float(plain_number(n_max))
        self.waves, self.seed = int(plain_number(waves)), int(plain_number(seed))
        edges = np.geomspace(self.n_min, self.n_max, self.waves + 1)
        self.n = np.sqrt(edges[:-1] * edges[1:])
        band = self.gd0 * ISO8608_N0 ** 2 * (1.0 / edges[:-1] - 1.0 / edges[1:])  # int of G_d over each bin
        self.a = np.sqrt(2.0 * band)
        self.phi = np.random.default_rng(self.seed).uniform(0.0, 2 * np.pi, self.waves)
        self.duration = self.length / self.speed
        self.max_frequency = self.n_max * self.speed
        self.offset = 0.0
        if start_at_zero:
            self.offset = float(self.profile(np.array([0.0]))[0])

    @property
    def variance(self) -> float:
        """Variance of the synthesized profile [m^2] (sum a_i^2 / 2 = the class integral over the band)."""
        return float(np.sum(self.a ** 2) / 2.0)

    def profile(self, x, derivative: bool = False, chunk: int = 20000) -> np.ndarray:
        """Profile height [m] (or slope du/dx [1]) at positions ``x`` [m], without the offset."""
        x = np.asarray(x, dtype=float)
        flat = x.ravel()
        out = np.empty_like(flat)
        k = 2 * np.pi * self.n
        for s in range(0, flat.size, chunk):
            arg = np.outer(flat[s:s + chunk], k) + self.phi
            if derivative:
                out[s:s + chunk] = -(np.sin(arg) * (self.a * k)).sum(axis=1)
            else:
                out[s:s + chunk] = (np.cos(arg) * self.a).sum(axis=1)
        return out.reshape(x.shape)

    def u(self, t):
        return self.profile(self.speed * np.asarray(t, dtype=float)) - self.offset

    def du(self, t):
        return self.speed * self.profile(self.speed * np.asarray(t, dtype=float), derivative=True)

    def describe(self) -> str:
        return (f"ISO 8608 class {self.road_class} road, {self.length:g} m at {self.speed:g} m/s "
                f"(seed {self.seed})")
