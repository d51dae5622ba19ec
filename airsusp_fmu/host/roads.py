"""Road inputs: displacement ``u(t)`` [m] with its exact derivative ``du(t)`` [m/s], always consistent.

Every road is a :class:`Road`: ``road.u(t)`` and ``road.du(t)`` on numpy arrays
of times [s], ``du`` the analytic derivative of ``u`` (tests check them
against each other). The FMU driver (:meth:`airsusp_fmu.host.fmu.FMU.simulate`)
feeds an FMU the value at each step and the chord slope to the next one, the
piecewise-linear road the FMU integrates exactly.

Roads
-----
:class:`Sine`, :class:`SteppedSine`, :class:`Chirp` (linear or logarithmic),
:class:`Multisine`, :class:`SmoothedStep`, :class:`CosineBump`,
:class:`Pothole`, :class:`ISO8608Road` (classes A to H, vehicle speed, length,
seed; reproducible) and :class:`CSVRoad` (``time,u[,du]`` or ``time,x[,dx]``,
columns by name, every bad field named by line and column).

A road is defined for every t >= 0 unless it has an :attr:`Road.end_time`
(a CSV road): a driver calls :meth:`Road.check_duration` before a run and
:meth:`Road.check_inputs` with the FMU's input pair.

:func:`parse_road` builds one from a CLI spec such as ``sine:amplitude=0.01,frequency=1.5``
or ``iso8608:class=C,speed=20,length=200,seed=1`` (``airsusp-fmu simulate --road``).
The same roads drive a strut FMU, where the value is its extension ``x`` [m].
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ..physics import AirsuspError, ParameterError, Violation
from ..physics.errors import format_number
from ..physics.rules import Rule, check, greater_than, integer_at_least, raise_all, violation

__all__ = ["Road", "Sine", "SteppedSine", "Chirp", "Multisine", "SmoothedStep", "CosineBump", "Pothole",
           "ISO8608Road", "CSVRoad", "RoadSpecError", "RoadCSVError", "parse_road", "ROAD_KINDS", "ROAD_ALIASES",
           "iso8608_gd0", "iso8608_psd", "iso8608_variance", "ISO8608_N0", "schroeder_phases", "CSV_INPUTS"]

#: ISO 8608 reference spatial frequency n0 [cycles/m]
ISO8608_N0 = 0.1
_ISO_CLASSES = "ABCDEFGH"


class RoadSpecError(AirsuspError, ValueError):
    """A road specification (CLI ``--road``) or road parameter is not valid."""


def _python_number(value: Any) -> Any:
    """A numpy scalar as the Python number it holds (the rule table checks Python ints and floats)."""
    return value.item() if isinstance(value, np.generic) else value


def _real(name: str, value: Any, unit: str, rule: Any) -> float:
    """``value`` as a float after the rule table's check (a ParameterError in the context "road")."""
    return float(check(name, _python_number(value), unit, rule, where="road"))


def _integer(name: str, value: Any, rule: Rule) -> int:
    return int(check(name, _python_number(value), "", rule, where="road"))


def _frequencies(values: Sequence[float]) -> np.ndarray:
    """Line frequencies [Hz]: a non-empty list, each finite and > 0 (every bad line is named)."""
    f = np.asarray(values, dtype=float).ravel()
    if f.size == 0:
        raise ParameterError([Violation("frequencies", [], "Hz", "a non-empty list of frequencies")], "road")
    raise_all((violation(f"frequencies[{i}]", float(v), "Hz", "positive") for i, v in enumerate(f)), "road")
    return f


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
    #: last time [s] at which the road is defined (None: every t >= 0, e.g. a sine or an event that holds 0)
    end_time: Optional[float] = None

    def check_duration(self, duration: float) -> float:
        """Return ``duration`` [s] when the road is defined over [0, duration]; else raise.

        Only a road with an :attr:`end_time` (a CSV road) can refuse: a run beyond its
        last sample would otherwise hold the last value without a word.
        """
        return duration

    def check_inputs(self, inputs: Sequence[str]) -> None:
        """Raise when this road is not for an FMU whose two inputs are ``inputs`` (value, rate).

        Analytic roads fit any FMU (``u, du`` of a quarter-car or ``x, dx`` of a strut);
        a CSV road fits the FMU whose value input names its column.
        """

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
        self.amplitude = _real("amplitude", amplitude, "m", "finite")
        self.frequency = _real("frequency", frequency, "Hz", "positive")
        self.phase = _real("phase", phase, "rad", "finite")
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
        f = _frequencies(frequencies)
        a = np.asarray(amplitudes, dtype=float)
        if a.ndim and a.shape != f.shape:
            raise ParameterError([Violation("amplitudes", a.tolist(), "m", f"one per frequency ({f.size})")], "road")
        a = np.broadcast_to(a, f.shape).copy()
        ph = schroeder_phases(f.size) if phases is None else np.asarray(phases, dtype=float)
        if ph.shape != f.shape:
            raise ParameterError([Violation("phases", ph.tolist(), "rad", f"one per frequency ({f.size})")], "road")
        raise_all([violation(f"amplitudes[{i}]", float(v), "m", "finite") for i, v in enumerate(a)]
                  + [violation(f"phases[{i}]", float(v), "rad", "finite") for i, v in enumerate(ph)], "road")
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
        self.amplitude = _real("amplitude", amplitude, "m", "finite")
        f = _frequencies(frequencies)
        self.frequencies, self.cycles = f, _integer("cycles", cycles, integer_at_least(1))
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
        self.amplitude = _real("amplitude", amplitude, "m", "finite")
        self.f0 = _real("f0", f0, "Hz", "positive")
        self.f1 = _real("f1", f1, "Hz", "positive")
        self.duration = _real("duration", duration, "s", "positive")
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
        self.height = _real("height", height, "m", "finite")
        self.t0 = _real("t0", t0, "s", "nonneg")
        self.rise = _real("rise", rise, "s", "positive")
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
        self.height = _real("height", height, "m", "positive")
        self.length = _real("length", length, "m", "positive")
        self.speed = _real("speed", speed, "m/s", "positive")
        self.t0 = _real("t0", t0, "s", "nonneg")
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
        self.speed = _real("speed", speed, "m/s", "positive")
        self.length = _real("length", length, "m", "positive")
        self.n_min = _real("n_min", n_min, "cycles/m", "positive")
        self.n_max = _real("n_max", n_max, "cycles/m", greater_than(self.n_min, "n_min, the band's lower end"))
        self.waves = _integer("waves", waves, integer_at_least(1))
        self.seed = _integer("seed", seed, integer_at_least(0))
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
#: the input pairs a road CSV can hold, by what they drive: (value column [m], rate column [m/s])
CSV_INPUTS: Dict[str, Tuple[str, str]] = {"quarter-car road": ("u", "du"), "strut extension": ("x", "dx")}
#: problems a road CSV error lists before it says how many more there are
_CSV_PROBLEMS_SHOWN = 10


class RoadCSVError(RoadSpecError, ParameterError):
    """A road CSV file cannot be used: the message names the file and, for a bad value, its line and column.

    ``path`` is the file; ``violations`` lists each bad value (line and column,
    value, unit, rule) where the problem is a value.
    """

    def __init__(self, path, problems: Sequence[Any]):
        self.path = Path(path)
        self.violations = [p for p in problems if isinstance(p, Violation)]
        head = f"road CSV {str(path)!r}"
        shown = [str(p) for p in problems[:_CSV_PROBLEMS_SHOWN]]
        more = len(problems) - len(shown)
        if more:
            shown.append(f"and {more} more")
        if len(shown) == 1:
            msg = f"{head}: {shown[0]}"
        else:
            msg = f"{head}: {len(problems)} problems:\n" + "\n".join(f"  - {s}" for s in shown)
        ValueError.__init__(self, msg)


def _expected_columns(columns: Optional[Sequence[str]]) -> str:
    """The header a road CSV needs, as an error states it."""
    if columns is not None:
        return f"time,{columns[0]}[,{columns[1]}]"
    return " or ".join(f"time,{v}[,{r}] (a {what})" for what, (v, r) in CSV_INPUTS.items())


def _csv_text(path: Path) -> List[str]:
    """The file's lines (a BOM dropped), or a RoadCSVError saying why it cannot be read."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            return fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise RoadCSVError(path, [f"cannot be read: {exc}"]) from None


def _is_content(line: str) -> bool:
    """A line that is not blank (nor only commas) and not a ``#`` comment."""
    bare = line.strip()
    return bool(bare.replace(",", "").strip()) and not bare.startswith("#")


def _csv_fields(line: str) -> List[str]:
    import csv

    return [f.strip() for f in next(csv.reader([line], skipinitialspace=True), [])]


def _csv_lines(text: List[str]) -> List[Tuple[int, List[str]]]:
    """``(line number, fields)`` of every content line (:func:`_is_content`)."""
    return [(i + 1, _csv_fields(ln)) for i, ln in enumerate(text) if _is_content(ln)]


def _csv_fast(text: List[str], header_line: int, width: int) -> Optional[np.ndarray]:
    """The data after the header when every line is a row of ``width`` finite numbers, else None.

    numpy's reader is fast but names no line; a file it does not take whole is
    read again field by field (:func:`_csv_numbers`) so that each problem is named.
    """
    body = text[header_line:]
    while body and not body[-1].strip():
        body.pop()
    if len(body) < 2 or any(not _is_content(ln) or '"' in ln for ln in body):
        return None
    try:
        data = np.loadtxt(body, delimiter=",", ndmin=2, dtype=float)
    except ValueError:
        return None
    if data.shape != (len(body), width) or not np.all(np.isfinite(data)):
        return None
    return data


def _csv_columns(path: Path, header: List[str], columns: Optional[Sequence[str]]) -> Tuple[str, str]:
    """The (value, rate) column pair of a header, by name; anything else is an error naming the expected header."""
    wanted = [tuple(columns)] if columns is not None else list(CSV_INPUTS.values())
    found = [vr for vr in wanted if vr[0] in header]
    dup = sorted({n for n in header if header.count(n) > 1})
    if len(found) == 1 and not dup:
        value, rate = found[0]
        extra = [n for n in header if n not in ("time", value, rate)]
        if "time" in header and not extra:
            return value, rate
    shown = ", ".join(header)
    raise RoadCSVError(path, [f"columns {shown}: expected the header {_expected_columns(columns)}"
                              + (f"; duplicated: {', '.join(dup)}" if dup else "")])


def _csv_numbers(lines, header: List[str], units: Dict[str, str]) -> Tuple[np.ndarray, List[Any], np.ndarray]:
    """The data rows as an array (one column per header name), the fields that are not numbers, and their rows.

    A field that is missing or not a number is named by line and column and
    left NaN in the array; the returned row mask marks it, so it is not reported twice.
    """
    reported = np.zeros(len(lines), dtype=bool)
    try:
        return np.array([f for _, f in lines], dtype=float).reshape(len(lines), len(header)), [], reported
    except ValueError:
        pass
    data = np.full((len(lines), len(header)), np.nan)
    problems: List[Any] = []
    for r, (n, fields) in enumerate(lines):
        if len(fields) != len(header):
            problems.append(f"line {n} has {len(fields)} fields; the header has {len(header)} ({', '.join(header)})")
            reported[r] = True
            continue
        for c, (col, text) in enumerate(zip(header, fields)):
            try:
                data[r, c] = float(text)
            except ValueError:
                problems.append(Violation(f"line {n}, column {col}", text, units[col], "a finite number"))
                reported[r] = True
    return data, problems, reported


def _csv_value_problems(lines, header: List[str], data: np.ndarray, units: Dict[str, str],
                        reported: np.ndarray) -> List[Any]:
    """Non-finite values, then times that do not increase, each named by line and column.

    ``reported`` marks the rows already named for a field that is not a number.
    """
    numbers = [n for n, _ in lines]
    problems: List[Any] = []
    for r, c in zip(*np.nonzero(~np.isfinite(data) & ~reported[:, None])):
        problems.append(violation(f"line {numbers[r]}, column {header[c]}", float(data[r, c]), units[header[c]],
                                  "finite"))
    t = data[:, header.index("time")]
    for r in np.nonzero(~(np.diff(t) > 0) & np.isfinite(t[1:]) & np.isfinite(t[:-1]))[0]:
        problems.append(violation(f"line {numbers[r + 1]}, column time", float(t[r + 1]), "s",
                                  greater_than(float(t[r]), f"the time at line {numbers[r]}: times increase")))
    return problems


def _read_road_csv(path: Path, columns: Optional[Sequence[str]]):
    """``(value column, rate column, header, data)`` of a road CSV; every problem found is raised at once."""
    text = _csv_text(path)
    first = next((i for i, ln in enumerate(text) if _is_content(ln)), None)
    if first is None:
        raise RoadCSVError(path, [f"is empty: expected the header {_expected_columns(columns)} and at "
                                  "least 2 data rows"])
    header = _csv_fields(text[first])
    value, rate = _csv_columns(path, header, columns)
    data = _csv_fast(text, first + 1, len(header))
    if data is None or not np.all(np.diff(data[:, header.index("time")]) > 0):
        rows = _csv_lines(text)[1:]
        if len(rows) < 2:
            raise RoadCSVError(path, [f"has {len(rows)} data row{'' if len(rows) == 1 else 's'} after its "
                                      "header: a road needs at least 2 (its start and end time)"])
        units = {"time": "s", value: "m", rate: "m/s"}
        data, problems, reported = _csv_numbers(rows, header, units)
        problems += _csv_value_problems(rows, header, data, units, reported)
        if problems:
            raise RoadCSVError(path, problems)
    return value, rate, header, data


class CSVRoad(Road):
    """A road read from a CSV file: ``time,u[,du]`` (a quarter-car road) or ``time,x[,dx]`` (a strut extension).

    Columns are found by name, in any order: ``time`` [s], the value [m] and,
    optionally, its rate [m/s]. ``columns`` names the FMU's input pair
    (``("u", "du")`` or ``("x", "dx")``, e.g. ``FMU.input_pair``); without it the
    header must hold exactly one of the two. Any other column, a missing one, a
    field that is not a finite number and a time that does not increase are
    errors naming the line (counted from 1, the header included) and the column.
    Blank lines and lines starting with ``#`` are skipped. Two rows make a
    valid (short) road.

    Without the rate column the road is the piecewise-linear interpolation of
    the samples and its rate the slope on each interval; with it, the cubic
    Hermite interpolation of both, so value and rate stay consistent either
    way. The road is defined up to its last time, :attr:`end_time` [s]:
    :meth:`check_duration` refuses a run beyond it (the road would hold its
    last value there, ``du`` = 0). Before its first time the road holds its
    first value.

    Raises
    ------
    RoadCSVError
        The file cannot be read, is empty or has only a header, its columns
        are not the expected ones, or a field breaks its rule.
    """

    def __init__(self, path, columns: Optional[Sequence[str]] = None):
        self.path = Path(path)
        if columns is not None and (isinstance(columns, str) or len(columns) != 2):
            raise RoadSpecError(f"road CSV columns = {columns!r}: expected a (value, rate) pair such as ('u', 'du')")
        value, rate, header, data = _read_road_csv(self.path, columns)
        self.columns = (value, rate)
        self.t = data[:, header.index("time")]
        self.values = data[:, header.index(value)]
        self.rates = data[:, header.index(rate)] if rate in header else None
        self.duration = self.end_time = float(self.t[-1])
        self._dt = float(np.median(np.diff(self.t)))

    def check_duration(self, duration: float) -> float:
        """Return ``duration`` [s] if it is within the CSV, at most :attr:`end_time`; else raise RoadCSVError."""
        end = self.end_time
        rule = Rule("<= end_time", f"finite and <= {format_number(end)} s, the CSV's end time (its last row)",
                    lambda v, c: v <= end)
        v = violation("duration", _python_number(duration), "s", rule)
        if v is not None:
            raise RoadCSVError(self.path, [v])
        return duration

    def check_inputs(self, inputs: Sequence[str]) -> None:
        """Raise RoadCSVError unless the CSV's value column is ``inputs[0]`` (the FMU's value input)."""
        names = tuple(inputs)
        if names[:1] != self.columns[:1]:
            what = next((w for w, vr in CSV_INPUTS.items() if vr[0] == self.columns[0]), "road")
            raise RoadCSVError(self.path, [f"holds {self.columns[0]} (a {what}), but the FMU's inputs are "
                                           f"{', '.join(names)}: expected the header {_expected_columns(names)}"])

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
    "csv": (CSVRoad, {"path": ("path", str, "file with time,u[,du] or time,x[,dx] columns")}),
}
#: another name for a road kind -> (the kind, the keys it presets)
ROAD_ALIASES = {"logchirp": ("chirp", {"method": "log"}), "iso": ("iso8608", {})}


def parse_road(spec: str, inputs: Optional[Sequence[str]] = None) -> Road:
    """A road from a spec ``KIND:key=value,key=value`` (``KIND`` alone for the defaults).

    Kinds and keys (SI units): ``sine`` (amplitude, frequency, phase),
    ``stepped`` (amplitude, frequencies=0.5/1/2, cycles), ``chirp`` (amplitude,
    f0, f1, duration, method=linear|log), ``logchirp``, ``multisine``
    (frequencies, amplitude), ``step`` (height, t0, rise), ``bump`` (height,
    length, speed, t0), ``pothole`` (depth, length, speed, t0), ``iso8608``
    (class, speed, length, seed, n_min, n_max, waves) and ``csv`` (path). A
    bare path ending in ``.csv`` is a CSV road.

    ``inputs`` is the input pair of the FMU the road will drive (``FMU.input_pair``:
    ``("u", "du")`` or ``("x", "dx")``); a CSV road then reads those columns
    (:class:`CSVRoad`). Analytic roads fit either.

    Raises
    ------
    RoadSpecError
        Unknown kind or key (the message lists the valid ones), a value that
        does not convert; :class:`~airsusp_fmu.physics.ParameterError` for a
        value that breaks a rule; :class:`RoadCSVError` for a CSV that cannot be used.
    """
    text = spec.strip()
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind not in ROAD_KINDS and kind not in ROAD_ALIASES and text.lower().endswith(".csv"):
        return CSVRoad(text, columns=inputs)
    preset: Dict[str, Any] = {}
    if kind in ROAD_ALIASES:
        kind, preset = ROAD_ALIASES[kind][0], dict(ROAD_ALIASES[kind][1])
    if kind not in ROAD_KINDS:
        raise RoadSpecError(f"road kind {kind!r} unknown: choose from {', '.join(list(ROAD_KINDS) + list(ROAD_ALIASES))}")
    factory, keys = ROAD_KINDS[kind]
    kwargs = dict(preset)
    if kind == "csv":
        path = rest.strip()
        if path.startswith("path="):
            path = path[5:]
        if not path:
            raise RoadSpecError("road csv needs a file: csv:path=road.csv")
        return CSVRoad(path, columns=inputs)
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
