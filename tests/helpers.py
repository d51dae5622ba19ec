"""Test helpers: fit a steady sinusoid over whole cycles (least squares on sin/cos)."""
from __future__ import annotations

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
