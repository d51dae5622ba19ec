"""Single events: :class:`SmoothedStep`, :class:`CosineBump` and :class:`Pothole`."""
from __future__ import annotations


import numpy as np

from .base import Road, road_settings


# --------------------------------------------------------------------------- events
class SmoothedStep(Road):
    """A step of ``height`` [m] at ``t0`` [s], smoothed by a half-cosine ramp over ``rise`` [s].

    ``u = height (1 - cos(pi tau)) / 2`` for tau = (t - t0) / rise in [0, 1]; ``du`` is continuous.
    """

    def __init__(self, height: float = 0.02, t0: float = 0.5, rise: float = 0.05):
        self.height, self.t0, self.rise = road_settings(
            ("height", height, "m", "finite"), ("t0", t0, "s", "nonneg"), ("rise", rise, "s", "positive"))
        self.max_frequency = 1.0 / (2.0 * self.rise)

    def u(self, t):
        tau = np.clip((np.asarray(t, dtype=float) - self.t0) / self.rise, 0.0, 1.0)
        return self.height * 0.5 * (1.0 - np.cos(np.pi * tau))

    def du(self, t):
        tau = (np.asarray(t, dtype=float) - self.t0) / self.rise
        inside = (tau > 0.0) & (tau < 1.0)
        return np.where(inside, self.height * 0.5 * np.pi / self.rise * np.sin(np.pi * np.clip(tau, 0, 1)), 0.0)

    def default_step(self, steps_per_period: int = 40) -> float:
        return min(0.01, self.rise / 20.0)

    def describe(self) -> str:
        return f"smoothed step {self.height:g} m at {self.t0:g} s, rise {self.rise:g} s"


class CosineBump(Road):
    """A cosine bump of ``height`` [m] and ``length`` [m] crossed at ``speed`` [m/s], starting at ``t0`` [s].

    ``u = height (1 - cos(2 pi tau)) / 2`` for tau = (t - t0) speed / length in [0, 1].
    """

    sign = 1.0
    #: the name the constructor gives the height (its messages name it so)
    height_name = "height"

    def __init__(self, height: float = 0.05, length: float = 0.5, speed: float = 10.0, t0: float = 0.5):
        self.height, self.length, self.speed, self.t0 = road_settings(
            (self.height_name, height, "m", "positive"), ("length", length, "m", "positive"),
            ("speed", speed, "m/s", "positive"), ("t0", t0, "s", "nonneg"))
        self.crossing = self.length / self.speed
        self.max_frequency = 1.0 / self.crossing

    def u(self, t):
        tau = np.clip((np.asarray(t, dtype=float) - self.t0) / self.crossing, 0.0, 1.0)
        return self.sign * self.height * 0.5 * (1.0 - np.cos(2 * np.pi * tau))

    def du(self, t):
        tau = (np.asarray(t, dtype=float) - self.t0) / self.crossing
        inside = (tau > 0.0) & (tau < 1.0)
        return np.where(inside, self.sign * self.height * np.pi / self.crossing * np.sin(2 * np.pi * np.clip(tau, 0, 1)),
                        0.0)

    def default_step(self, steps_per_period: int = 40) -> float:
        return min(0.01, self.crossing / steps_per_period)

    def describe(self) -> str:
        return f"{type(self).__name__.lower()} {self.height:g} m x {self.length:g} m at {self.speed:g} m/s"


class Pothole(CosineBump):
    """A cosine pothole: a :class:`CosineBump` downwards, ``depth`` [m] deep and ``length`` [m] long.

    ``u = -depth (1 - cos(2 pi tau)) / 2`` for tau = (t - t0) speed / length in [0, 1], else 0.

    Parameters
    ----------
    depth : float [m]
        Depth of the pothole, finite and > 0; default 0.05 m.
    length : float [m]
        Length of the pothole along the road, finite and > 0; default 0.5 m.
    speed : float [m/s]
        Speed at which the car crosses it, finite and > 0; default 10 m/s (a crossing of length / speed).
    t0 : float [s]
        Time the wheel enters the pothole, finite and >= 0; default 0.5 s.

    Raises
    ------
    ParameterError
        Every setting that breaks its rule, at once (context "road").
    """

    sign = -1.0
    height_name = "depth"

    def __init__(self, depth: float = 0.05, length: float = 0.5, speed: float = 10.0, t0: float = 0.5):
        super().__init__(height=depth, length=length, speed=speed, t0=t0)
        self.depth = self.height
