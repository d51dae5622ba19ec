"""Periodic roads for frequency responses: :class:`Sine`, :class:`Multisine` (Schroeder phases),
:class:`SteppedSine` and :class:`Chirp` (linear or logarithmic)."""
from __future__ import annotations

import math
from typing import Optional, Sequence, Union

import numpy as np

from ...physics import Violation
from ...physics.rules import integer_at_least, raise_all, violation
from .base import Road, line_frequencies, road_settings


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
        self.amplitude, self.frequency, self.phase = road_settings(
            ("amplitude", amplitude, "m", "finite"), ("frequency", frequency, "Hz", "positive"),
            ("phase", phase, "rad", "finite"))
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
        f, problems = line_frequencies(frequencies)
        a = np.asarray(amplitudes, dtype=float)
        ph = None if phases is None else np.asarray(phases, dtype=float)
        if f is not None and a.ndim and a.shape != f.shape:
            problems.append(Violation("amplitudes", a.tolist(), "m", f"one per frequency ({f.size})"))
        if f is not None and ph is not None and ph.shape != f.shape:
            problems.append(Violation("phases", ph.tolist(), "rad", f"one per frequency ({f.size})"))
        problems += [violation(f"amplitudes[{i}]" if a.ndim else "amplitudes", float(v), "m", "finite")
                     for i, v in enumerate(a.ravel())]
        problems += [violation(f"phases[{i}]", float(v), "rad", "finite") for i, v in enumerate(np.ravel(ph))
                     ] if ph is not None else []
        raise_all(problems, "road")
        a = np.broadcast_to(a, f.shape).copy()
        ph = schroeder_phases(f.size) if ph is None else ph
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
        f, problems = line_frequencies(frequencies)
        self.amplitude, self.cycles = road_settings(("amplitude", amplitude, "m", "finite"),
                                                    ("cycles", cycles, "", integer_at_least(1), int), also=problems)
        self.frequencies = f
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
        n = self.frequencies.size
        return (f"stepped sine {self.amplitude:g} m, {n} frequenc{'ies' if n != 1 else 'y'} x {self.cycles} "
                f"cycle{'s' if self.cycles != 1 else ''}")


class Chirp(Road):
    """A swept sine ``u = amplitude sin(phi(t))`` from ``f0`` to ``f1`` [Hz] over ``duration`` [s].

    ``method="linear"``: f(t) = f0 + (f1 - f0) t / T; ``method="log"``:
    f(t) = f0 (f1 / f0)^(t / T). After ``duration`` the road holds 0.
    """

    def __init__(self, amplitude: float = 0.01, f0: float = 0.5, f1: float = 10.0, duration: float = 20.0,
                 method: str = "linear"):
        bad_method = None if method in ("linear", "log") else Violation("method", method, "", "'linear' or 'log'")
        self.amplitude, self.f0, self.f1, self.duration = road_settings(
            ("amplitude", amplitude, "m", "finite"), ("f0", f0, "Hz", "positive"), ("f1", f1, "Hz", "positive"),
            ("duration", duration, "s", "positive"), also=[bad_method])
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
