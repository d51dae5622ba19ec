"""Test helpers: drive a model with a sampled sine and fit its steady response over whole cycles."""
from __future__ import annotations

import math

import numpy as np


def fit_phasor(t, y, omega):
    """Complex amplitude Y of y ~ Im(Y e^{j omega t}) + offset, by least squares over the samples.

    Returns Y with |Y| the amplitude and angle(Y) the phase relative to sin(omega t).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    A = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(A, y, rcond=None)
    return complex(a, b)


def sine_ramps(amplitude, omega, t0, h, n):
    """Chord-slope ramps of amplitude*sin(omega t) on the grid t0 + k h: (t_k, u_k, du_k) arrays."""
    t = t0 + h * np.arange(n + 1)
    u = amplitude * np.sin(omega * t)
    return t[:-1], u[:-1], np.diff(u) / h


def steady_response(step, read, amplitude, omega, steps_per_period=200, settle_s=25.0, fit_periods=4):
    """Complex response/input ratio to ``amplitude sin(omega t)`` after ``settle_s`` [s], fitted over whole periods.

    ``step(t, h, u, du)`` advances the model over [t, t + h] with the chord-slope ramp;
    ``read(u_end, du)`` returns the output at t + h.
    """
    T = 2 * math.pi / omega
    h = T / steps_per_period
    n_settle = int(math.ceil(settle_s / T)) * steps_per_period
    n = n_settle + fit_periods * steps_per_period
    t, u, du = sine_ramps(amplitude, omega, 0.0, h, n)
    ts, ys = [], []
    for k in range(n):
        step(t[k], h, u[k], du[k])
        if k >= n_settle:
            ts.append(t[k] + h)
            ys.append(read(u[k] + du[k] * h, du[k]))
    return fit_phasor(ts, ys, omega) / amplitude


def settle_time(A, decays: float = 12.0) -> float:
    """Settling time [s] of ``ds/dt = A s``: ``decays`` time constants of its slowest decaying mode.

    A transient has then fallen to e^-decays of where it started (6e-6 for 12): ``decays / min(-Re lambda)``
    over the eigenvalues lambda [1/s] of ``A`` that are not zero (zeros belong to the conserved gas masses and
    to the input states w' = dw, dw' = 0 a linearized model carries).
    """
    ev = np.linalg.eigvals(np.asarray(A, float))
    scale = float(np.max(np.abs(ev)))
    rates = [-e.real for e in ev if abs(e) > 1e-6 * scale]
    if not rates or min(rates) <= 0.0:
        raise ValueError(f"no decaying mode to settle: eigenvalues {ev}")
    return decays / min(rates)
