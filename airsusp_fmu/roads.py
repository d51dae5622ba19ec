"""Road inputs: displacement ``u(t)`` [m] with its exact derivative ``du(t)`` [m/s], always consistent.

Every road is a :class:`Road`: ``road.u(t)`` and ``road.du(t)`` on numpy arrays
of times [s], ``du`` the analytic derivative of ``u`` (tests check them
against each other). The FMU driver (:meth:`airsusp_fmu.fmu.FMU.simulate`)
feeds an FMU the value at each step and the chord slope to the next one, the
piecewise-linear road the FMU integrates exactly.

Roads
-----
:class:`Sine`, :class:`SteppedSine`, :class:`Chirp` (linear or logarithmic),
:class:`Multisine`, :class:`SmoothedStep`, :class:`CosineBump`,
:class:`Pothole`, :class:`ISO8608Road` (classes A to H, vehicle speed, length,
seed; reproducible) and :class:`CSVRoad`.

:func:`parse_road` builds one from a CLI spec such as ``sine:amplitude=0.01,frequency=1.5``
or ``iso8608:class=C,speed=20,length=200,seed=1`` (``airsusp-fmu simulate --road``).
The same roads drive a strut FMU, where the value is its extension ``x`` [m].
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .physics import AirsuspError, ParameterError, Violation

__all__ = ["Road", "Sine", "SteppedSine", "Chirp", "Multisine", "SmoothedStep", "CosineBump", "Pothole",
           "ISO8608Road", "CSVRoad", "RoadSpecError", "parse_road", "ROAD_KINDS", "iso8608_gd0",
           "iso8608_psd", "iso8608_variance", "ISO8608_N0", "schroeder_phases"]

#: ISO 8608 reference spatial frequency n0 [cycles/m]
ISO8608_N0 = 0.1
_ISO_CLASSES = "ABCDEFGH"


class RoadSpecError(AirsuspError, ValueError):
    """A road specification (CLI ``--road``) or road parameter is not valid."""


def _positive(name: str, value: float, unit: str, allow_zero: bool = False) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and (
        value >= 0 if allow_zero else value > 0)
    if not ok:
        raise ParameterError([Violation(name, value, unit, "finite and >= 0" if allow_zero else "finite and > 0")],
                             "road")
    return float(value)


def _finite(name: str, value: float, unit: str) -> float:
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)):
        raise ParameterError([Violation(name, value, unit, "a finite number")], "road")
    return float(value)


class Road:
    """A road profile: ``u(t)`` [m] and its exact derivative ``du(t)`` [m/s].

    Attributes
    ----------
    duration : float or None [s]
        The road's natural length in time (None: unbounded, e.g. a sine).
    max_frequency : float or None [Hz]
        Highest frequency in the road (None: a corner, e.g. a CSV road).
    """

    duration: Optional[float] = None
    max_frequency: Optional[float] = None

    def u(self, t) -> np.ndarray:
        """Displacement [m] at times ``t`` [s]."""
        raise NotImplementedError

    def du(self, t) -> np.ndarray:
        """Velocity [m/s] at times ``t`` [s]: the exact derivative of :meth:`u`."""
        raise NotImplementedError

    def __call__(self, t) -> Tuple[np.ndarray, np.ndarray]:
        return self.u(t), self.du(t)

    def default_step(self, steps_per_period: int = 40) -> float:
        """A communication step [s] resolving the road: ``1 / (steps_per_period * max_frequency)``, at most 10 ms."""
        if self.max_frequency:
            return min(0.01, 1.0 / (steps_per_period * self.max_frequency))
        return 1e-3

    def describe(self) -> str:
        return type(self).__name__


# --------------------------------------------------------------------------- periodic
class Sine(Road):
    """``u = amplitude sin(2 pi frequency t + phase)``.

    Parameters
    ----------
    amplitude : float [m]
    frequency : float [Hz]
    phase : float [rad]
    """

    def __init__(self, amplitude: float = 0.01, frequency: float = 1.0, phase: float = 0.0):
        self.amplitude = _finite("amplitude", amplitude, "m")
        self.frequency = _positive("frequency", frequency, "Hz")
        self.phase = _finite("phase", phase, "rad")
        self.max_frequency = self.frequency

    def u(self, t):
        w = 2 * np.pi * self.frequency
        return self.amplitude * np.sin(w * np.asarray(t, dtype=float) + self.phase)

    def du(self, t):
        w = 2 * np.pi * self.frequency
        return self.amplitude * w * np.cos(w * np.asarray(t, dtype=float) + self.phase)

    def describe(self) -> str:
        return f"sine {self.amplitude:g} m at {self.frequency:g} Hz"


class Multisine(Road):
    """A sum of sines ``u = sum_i a_i sin(2 pi f_i t + phi_i)``.

    Parameters
    ----------
    frequencies : sequence of float [Hz]
    amplitudes : float or sequence of float [m]
        One amplitude per line (or the same for all).
    phases : sequence of float [rad], optional
        Default: Schroeder phases (:func:`schroeder_phases`), a low crest factor.
    """

    def __init__(self, frequencies: Sequence[float], amplitudes: Union[float, Sequence[float]],
                 phases: Optional[Sequence[float]] = None):
        f = np.asarray(frequencies, dtype=float).ravel()
        if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
            raise ParameterError([Violation("frequencies", list(f), "Hz", "a non-empty list of finite values > 0")],
                                 "road")
        a = np.broadcast_to(np.asarray(amplitudes, dtype=float), f.shape).copy()
        ph = schroeder_phases(f.size) if phases is None else np.asarray(phases, dtype=float)
        if ph.shape != f.shape:
            raise ParameterError([Violation("phases", list(ph), "rad", f"one per frequency ({f.size})")], "road")
        self.frequencies, self.amplitudes, self.phases = f, a, ph
        self.max_frequency = float(f.max())

    def _arg(self, t):
        t = np.asarray(t, dtype=float)
        return 2 * np.pi * self.frequencies * t[..., None] + self.phases

    def u(self, t):
        return np.sum(self.amplitudes * np.sin(self._arg(t)), axis=-1)

    def du(self, t):
        w = 2 * np.pi * self.frequencies
        return np.sum(self.amplitudes * w * np.cos(self._arg(t)), axis=-1)

    def describe(self) -> str:
        return f"multisine of {self.frequencies.size} lines, {self.frequencies.min():g}-{self.frequencies.max():g} Hz"


def schroeder_phases(n: int) -> np.ndarray:
    """Schroeder phases ``phi_k = -pi k (k - 1) / n`` [rad], k = 1..n: a flat-spectrum multisine of low crest factor."""
    k = np.arange(1, n + 1)
    return -np.pi * k * (k - 1) / n


class SteppedSine(Road):
    """Sines of increasing frequency, each held for a whole number of cycles, starting and ending at u = 0.

    ``u`` is continuous; ``du`` jumps where the frequency changes (its value
    there is the new segment's).

    Parameters
    ----------
    amplitude : float [m]
    frequencies : sequence of float [Hz]
    cycles : int
        Cycles per frequency.
    """

    def __init__(self, amplitude: float, frequencies: Sequence[float], cycles: int = 10):
        self.amplitude = _finite("amplitude", amplitude, "m")
        f = np.asarray(frequencies, dtype=float).ravel()
        if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
            raise ParameterError([Violation("frequencies", list(f), "Hz", "a non-empty list of finite values > 0")],
                                 "road")
        if not (isinstance(cycles, (int, np.integer)) and cycles >= 1):
            raise ParameterError([Violation("cycles", cycles, "", "an integer >= 1")], "road")
        self.frequencies, self.cycles = f, int(cycles)
        seg = self.cycles / f
        self.starts = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
        self.duration = float(np.sum(seg))
        self.max_frequency = float(f.max())

    def _segment(self, t):
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, self.frequencies.size - 1)
        tau = t - self.starts[i]
        inside = (t >= 0) & (t <= self.duration)
        return self.frequencies[i], tau, inside

    def u(self, t):
        f, tau, inside = self._segment(t)
        return np.where(inside, self.amplitude * np.sin(2 * np.pi * f * tau), 0.0)

    def du(self, t):
        f, tau, inside = self._segment(t)
        return np.where(inside & (np.asarray(t) < self.duration),
                        self.amplitude * 2 * np.pi * f * np.cos(2 * np.pi * f * tau), 0.0)

    def describe(self) -> str:
        return f"stepped sine {self.amplitude:g} m, {self.frequencies.size} frequencies x {self.cycles} cycles"


class Chirp(Road):
    """A swept sine ``u = amplitude sin(phi(t))`` from ``f0`` to ``f1`` [Hz] over ``duration`` [s].

    ``method="linear"``: f(t) = f0 + (f1 - f0) t / T; ``method="log"``:
    f(t) = f0 (f1 / f0)^(t / T). After ``duration`` the road holds 0.
    """

    def __init__(self, amplitude: float = 0.01, f0: float = 0.5, f1: float = 10.0, duration: float = 20.0,
                 method: str = "linear"):
        self.amplitude = _finite("amplitude", amplitude, "m")
        self.f0 = _positive("f0", f0, "Hz")
        self.f1 = _positive("f1", f1, "Hz")
        self.duration = _positive("duration", duration, "s")
        if method not in ("linear", "log"):
            raise ParameterError([Violation("method", method, "", "'linear' or 'log'")], "road")
        if method == "log" and self.f0 == self.f1:
            method = "linear"
        self.method = method
        self.max_frequency = max(self.f0, self.f1)

    def _phase_rate(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        T, f0, f1 = self.duration, self.f0, self.f1
        if self.method == "linear":
            k = (f1 - f0) / T
            phase = 2 * np.pi * (f0 * t + 0.5 * k * t * t)
            rate = 2 * np.pi * (f0 + k * t)
        else:
            r = math.log(f1 / f0) / T
            phase = 2 * np.pi * f0 * np.expm1(r * t) / r
            rate = 2 * np.pi * f0 * np.exp(r * t)
        return phase, rate

    def u(self, t):
        t = np.asarray(t, dtype=float)
        phase, _ = self._phase_rate(t)
        return np.where((t >= 0) & (t <= self.duration), self.amplitude * np.sin(phase), 0.0)

    def du(self, t):
        t = np.asarray(t, dtype=float)
        phase, rate = self._phase_rate(t)
        return np.where((t >= 0) & (t < self.duration), self.amplitude * rate * np.cos(phase), 0.0)

    def describe(self) -> str:
        return f"{self.method} chirp {self.amplitude:g} m, {self.f0:g}-{self.f1:g} Hz over {self.duration:g} s"


# --------------------------------------------------------------------------- events
class SmoothedStep(Road):
    """A step of ``height`` [m] at ``t0`` [s], smoothed by a half-cosine ramp over ``rise`` [s].

    ``u = height (1 - cos(pi tau)) / 2`` for tau = (t - t0) / rise in [0, 1]; ``du`` is continuous.
    """

    def __init__(self, height: float = 0.02, t0: float = 0.5, rise: float = 0.05):
        self.height = _finite("height", height, "m")
        self.t0 = _positive("t0", t0, "s", allow_zero=True)
        self.rise = _positive("rise", rise, "s")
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

    def __init__(self, height: float = 0.05, length: float = 0.5, speed: float = 10.0, t0: float = 0.5):
        self.height = _positive("height", height, "m")
        self.length = _positive("length", length, "m")
        self.speed = _positive("speed", speed, "m/s")
        self.t0 = _positive("t0", t0, "s", allow_zero=True)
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
    """A cosine pothole: a :class:`CosineBump` downwards, ``depth`` [m] deep and ``length`` [m] long."""

    sign = -1.0

    def __init__(self, depth: float = 0.05, length: float = 0.5, speed: float = 10.0, t0: float = 0.5):
        super().__init__(height=depth, length=length, speed=speed, t0=t0)
        self.depth = self.height


# --------------------------------------------------------------------------- ISO 8608
def iso8608_gd0(road_class: str) -> float:
    """ISO 8608 displacement PSD at n0 = 0.1 cycles/m [m^3], geometric mean of the class: 16e-6 * 4**k (A: k = 0)."""
    c = str(road_class).strip().upper()
    if len(c) != 1 or c not in _ISO_CLASSES:
        raise ParameterError([Violation("class", road_class, "", "one of the ISO 8608 classes A to H")], "road")
    return 16e-6 * 4.0 ** _ISO_CLASSES.index(c)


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
        Road length; ``duration = length / speed``.
    seed : int
    n_min, n_max : float [cycles/m]
        Band (default 0.011 to 2.83, the ISO 8608 range).
    waves : int
        Number of cosines.
    """

    def __init__(self, road_class: str = "C", speed: float = 20.0, length: float = 200.0, seed: int = 0,
                 n_min: float = 0.011, n_max: float = 2.83, waves: int = 400, start_at_zero: bool = True):
        self.road_class = str(road_class).strip().upper()
        self.gd0 = iso8608_gd0(self.road_class)
        self.speed = _positive("speed", speed, "m/s")
        self.length = _positive("length", length, "m")
        self.n_min = _positive("n_min", n_min, "cycles/m")
        self.n_max = _positive("n_max", n_max, "cycles/m")
        if self.n_max <= self.n_min:
            raise ParameterError([Violation("n_max", n_max, "cycles/m", f"> n_min = {n_min!r} cycles/m")], "road")
        if not (isinstance(waves, (int, np.integer)) and waves >= 1):
            raise ParameterError([Violation("waves", waves, "", "an integer >= 1")], "road")
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
            raise ParameterError([Violation("seed", seed, "", "an integer")], "road")
        self.seed, self.waves = int(seed), int(waves)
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


# --------------------------------------------------------------------------- CSV
class CSVRoad(Road):
    """A road read from a CSV file with a header: a time column and a displacement column [s, m].

    Column names: ``time`` (or ``t``) and ``u`` (or the second column); an
    optional ``du`` column [m/s]. Without ``du`` the road is the
    piecewise-linear interpolation of the samples and ``du`` its slope on
    each interval; with ``du`` it is the cubic Hermite interpolation of both,
    so ``u`` and ``du`` stay consistent either way. Outside the samples the
    road holds its end values (``du`` = 0).
    """

    def __init__(self, path, time_column: Optional[str] = None, u_column: Optional[str] = None,
                 du_column: Optional[str] = None):
        self.path = Path(path)
        try:
            data = np.genfromtxt(self.path, delimiter=",", names=True, dtype=float, encoding="utf-8")
        except (OSError, ValueError) as exc:
            raise RoadSpecError(f"road CSV {str(self.path)!r} cannot be read: {exc}") from None
        if data.dtype.names is None or len(data.dtype.names) < 2:
            raise RoadSpecError(f"road CSV {str(self.path)!r}: need a header and at least two columns (time, u)")
        names = data.dtype.names
        tc = time_column or next((n for n in ("time", "t") if n in names), names[0])
        uc = u_column or ("u" if "u" in names else next(n for n in names if n != tc))
        dc = du_column or ("du" if "du" in names else None)
        for col in (tc, uc) + ((dc,) if dc else ()):
            if col not in names:
                raise RoadSpecError(f"road CSV {str(self.path)!r} has no column {col!r} (columns: {', '.join(names)})")
        data = np.atleast_1d(data)
        t, u = np.asarray(data[tc], float), np.asarray(data[uc], float)
        if t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.isfinite(u)) or np.any(np.diff(t) <= 0):
            raise RoadSpecError(f"road CSV {str(self.path)!r}: need >= 2 finite rows with strictly increasing time")
        self.t, self.values = t, u
        self.rates = None
        if dc:
            d = np.asarray(data[dc], float)
            if not np.all(np.isfinite(d)):
                raise RoadSpecError(f"road CSV {str(self.path)!r}: column {dc!r} has non-finite values")
            self.rates = d
        self.duration = float(t[-1])
        self._dt = float(np.median(np.diff(t)))

    def _locate(self, t):
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        h = self.t[i + 1] - self.t[i]
        s = np.clip((t - self.t[i]) / h, 0.0, 1.0)
        inside = (t >= self.t[0]) & (t < self.t[-1])
        return i, h, s, inside

    def u(self, t):
        i, h, s, _ = self._locate(t)
        u0, u1 = self.values[i], self.values[i + 1]
        if self.rates is None:
            return u0 + (u1 - u0) * s
        d0, d1 = self.rates[i] * h, self.rates[i + 1] * h
        return ((2 * s ** 3 - 3 * s ** 2 + 1) * u0 + (s ** 3 - 2 * s ** 2 + s) * d0
                + (-2 * s ** 3 + 3 * s ** 2) * u1 + (s ** 3 - s ** 2) * d1)

    def du(self, t):
        i, h, s, inside = self._locate(t)
        u0, u1 = self.values[i], self.values[i + 1]
        if self.rates is None:
            return np.where(inside, (u1 - u0) / h, 0.0)
        d0, d1 = self.rates[i] * h, self.rates[i + 1] * h
        ds = ((6 * s ** 2 - 6 * s) * u0 + (3 * s ** 2 - 4 * s + 1) * d0 + (-6 * s ** 2 + 6 * s) * u1
              + (3 * s ** 2 - 2 * s) * d1)
        return np.where(inside, ds / h, 0.0)

    def default_step(self, steps_per_period: int = 40) -> float:
        return self._dt

    def describe(self) -> str:
        return f"road from {self.path.name} ({self.t.size} samples)"


# --------------------------------------------------------------------------- spec parsing
def _float_list(text: str) -> List[float]:
    return [float(x) for x in text.replace(";", "/").split("/") if x.strip()]


# kind -> (factory, {key: (parameter name, converter, help)})
_F = float
ROAD_KINDS: Dict[str, Tuple[Any, Dict[str, Tuple[str, Any, str]]]] = {
    "sine": (Sine, {"amplitude": ("amplitude", _F, "m"), "frequency": ("frequency", _F, "Hz"),
                    "phase": ("phase", _F, "rad")}),
    "stepped": (SteppedSine, {"amplitude": ("amplitude", _F, "m"),
                              "frequencies": ("frequencies", _float_list, "Hz, slash-separated (0.5/1/2)"),
                              "cycles": ("cycles", int, "per frequency")}),
    "chirp": (Chirp, {"amplitude": ("amplitude", _F, "m"), "f0": ("f0", _F, "Hz"), "f1": ("f1", _F, "Hz"),
                      "duration": ("duration", _F, "s"), "method": ("method", str, "linear or log")}),
    "multisine": (Multisine, {"frequencies": ("frequencies", _float_list, "Hz, slash-separated"),
                              "amplitude": ("amplitudes", _F, "m per line")}),
    "step": (SmoothedStep, {"height": ("height", _F, "m"), "t0": ("t0", _F, "s"), "rise": ("rise", _F, "s")}),
    "bump": (CosineBump, {"height": ("height", _F, "m"), "length": ("length", _F, "m"),
                          "speed": ("speed", _F, "m/s"), "t0": ("t0", _F, "s")}),
    "pothole": (Pothole, {"depth": ("depth", _F, "m"), "length": ("length", _F, "m"),
                          "speed": ("speed", _F, "m/s"), "t0": ("t0", _F, "s")}),
    "iso8608": (ISO8608Road, {"class": ("road_class", str, "A to H"), "speed": ("speed", _F, "m/s"),
                              "length": ("length", _F, "m"), "seed": ("seed", int, "integer"),
                              "n_min": ("n_min", _F, "cycles/m"), "n_max": ("n_max", _F, "cycles/m"),
                              "waves": ("waves", int, "number of cosines")}),
    "csv": (CSVRoad, {"path": ("path", str, "file with time,u[,du] columns")}),
}
_ALIASES = {"logchirp": ("chirp", {"method": "log"}), "iso": ("iso8608", {})}


def parse_road(spec: str) -> Road:
    """A road from a spec ``KIND:key=value,key=value`` (``KIND`` alone for the defaults).

    Kinds and keys (SI units): ``sine`` (amplitude, frequency, phase),
    ``stepped`` (amplitude, frequencies=0.5/1/2, cycles), ``chirp`` (amplitude,
    f0, f1, duration, method=linear|log), ``logchirp``, ``multisine``
    (frequencies, amplitude), ``step`` (height, t0, rise), ``bump`` (height,
    length, speed, t0), ``pothole`` (depth, length, speed, t0), ``iso8608``
    (class, speed, length, seed, n_min, n_max, waves) and ``csv`` (path). A
    bare path ending in ``.csv`` is a CSV road.

    Raises
    ------
    RoadSpecError
        Unknown kind or key (the message lists the valid ones), a value that
        does not convert; :class:`~airsusp_fmu.physics.ParameterError` for a
        value that breaks a rule.
    """
    text = spec.strip()
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind not in ROAD_KINDS and kind not in _ALIASES and text.lower().endswith(".csv"):
        return CSVRoad(text)
    preset: Dict[str, Any] = {}
    if kind in _ALIASES:
        kind, preset = _ALIASES[kind][0], dict(_ALIASES[kind][1])
    if kind not in ROAD_KINDS:
        raise RoadSpecError(f"road kind {kind!r} unknown: choose from {', '.join(list(ROAD_KINDS) + list(_ALIASES))}")
    factory, keys = ROAD_KINDS[kind]
    kwargs = dict(preset)
    if kind == "csv":
        path = rest.strip()
        if path.startswith("path="):
            path = path[5:]
        if not path:
            raise RoadSpecError("road csv needs a file: csv:path=road.csv")
        return CSVRoad(path)
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or key not in keys:
            raise RoadSpecError(f"road {kind}: {item!r} is not KEY=VALUE with KEY one of "
                                + ", ".join(f"{k} [{v[2]}]" for k, v in keys.items()))
        pname, conv, unit = keys[key]
        try:
            kwargs[pname] = conv(value.strip())
        except ValueError:
            raise RoadSpecError(f"road {kind}: {key} = {value.strip()!r} is not a valid value ({unit})") from None
    return factory(**kwargs)
