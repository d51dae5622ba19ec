"""A master that holds the inputs over a step (dx = 0 or du = 0) moves a thermal model's extension by jumps.

The energy balance's chamber states are chosen so that a jump is adiabatic, as Eq. 2's gas masses make it in
the isentropic model: per chamber E = U (V/V0)^(gamma-1) (nonlinear), theta_s = theta + (gamma-1) T0 sigma A x
/ V0 (linearized), whose rates carry no dx/dt. Checked in both kinds: the Python physics (what the pythonfmu
FMUs run) and the C model (the native FMUs', through the harness of test_thermal_native).
"""
from __future__ import annotations

import ctypes
import dataclasses
import math

import numpy as np
import pytest

from airsusp_fmu import physics
from airsusp_fmu.physics import BPRParams, FAVParams
from test_thermal_native import lib  # noqa: F401  (the C model's harness, a module fixture)

pytestmark = pytest.mark.closed_form

STRUT = 2  # the C harness's kind of the strut


class CStrut:
    """The C strut through the harness, with the Python Strut's step/outputs calls."""

    def __init__(self, lib, params):
        lib.h_clear()
        for f in dataclasses.fields(params):
            assert lib.h_set(f.name.encode(), float(getattr(params, f.name))) == 1, f.name
        self.lib, self.n = lib, lib.h_init(STRUT, 1 if isinstance(params, BPRParams) else 2)
        self.out, self.names = (ctypes.c_double * self.n)(), (ctypes.c_char_p * self.n)()

    def step(self, h, x, dx):
        assert self.lib.h_step(h, x, dx) == 0

    def outputs(self, x, dx):
        assert self.lib.h_outputs(x, dx, self.out, self.names) == self.n
        return {self.names[i].decode(): self.out[i] for i in range(self.n)}


def strut(kind, lib, params):
    return physics.Strut(params) if kind == "python" else CStrut(lib, params)


def adiabat(params, x):
    """{P_i: (P [Pa], T [K])} after a jump of the extension 0 -> x [m] from rest, no time for heat or flow.

    Nonlinear (Eq. 2): P = P0 (V0/V)^gamma, T = T0 (V0/V)^(gamma-1), V = V0 + sigma A x.
    Linearized (Eq. 4): p = -gamma P0 sigma A x / V0, theta = -(gamma-1) T0 sigma A x / V0.
    """
    g, out = params.gamma, {}
    for ch in physics.network_for(params).chambers:
        if params.linearized:
            e = ch.sigma * ch.A * x / ch.V0
            out[ch.name] = (ch.P0 - g * ch.P0 * e, ch.T0 - (g - 1.0) * ch.T0 * e)
        else:
            r = ch.V0 / ch.volume(x)
            out[ch.name] = (ch.P0 * r ** g, ch.T0 * r ** (g - 1.0))
    return out


KINDS = ["python", "c"]
JUMPS = [(BPRParams, False), (BPRParams, True), (FAVParams, False), (FAVParams, True)]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("cls,linearized", JUMPS, ids=[f"{c.__name__}-{'lin' if lin else 'nonlin'}"
                                                       for c, lin in JUMPS])
def test_a_jump_of_the_extension_is_adiabatic(lib, kind, cls, linearized):  # noqa: F811
    """Rest, then the extension jumps to x = 30 mm: every chamber's P and T are the adiabat's (formulas in
    ``adiabat``) to 1e-12 of P and T (of p and theta linearized). With the states (m, U) of the first version
    the jump kept T: P = P0 V0 / V, the isothermal pressure, 1/gamma of the adiabat's change."""
    params = cls(linearized=linearized, thermal=True, h_w=0.0)
    s, x = strut(kind, lib, params), 0.03
    s.step(1e-3, 0.0, 0.0)
    o = s.outputs(x, 0.0)
    for name, (P, T) in adiabat(params, x).items():
        ch = next(c for c in physics.network_for(params).chambers if c.name == name)
        scale = (abs(P - ch.P0), abs(T - ch.T0)) if linearized else (P, T)
        assert abs(o[name] - P) <= 1e-12 * scale[0], (name, o[name], P)
        assert abs(o["T_" + name[2:]] - T) <= 1e-12 * scale[1], (name, o["T_" + name[2:]], T)
    if cls is BPRParams:  # the spring chamber S has no link: held there with h_w = 0 it stays on the adiabat
        s.step(0.05, x, 0.0)
        P_S = s.outputs(x, 0.0)["P_S"]
        assert abs(P_S - adiabat(params, x)["P_S"][0]) <= 1e-12 * abs(P_S - (params.P_S0 if linearized else 0.0))


F, A, H, STEPS = 2.0, 0.02, 1e-3, 500  # one cycle of a 20 mm, 2 Hz extension in 1 ms steps


def held_and_ramp(s_held, s_ramp, names):
    """Pressures [Pa] at t_k of the two drives (rows k, columns ``names``) and each one's largest change over a
    step: the held drive at x_k with dx = 0 over [t_k, t_k+1], the ramp x_k + dx_k t; both read at x_k (the
    held one after its input was set, before its step)."""
    x = [A * math.sin(2.0 * math.pi * F * k * H) for k in range(STEPS + 1)]
    held, ramp = [], []
    for k in range(STEPS):
        dx = (x[k + 1] - x[k]) / H
        o, q = s_held.outputs(x[k], 0.0), s_ramp.outputs(x[k], dx)
        held.append([o[n] for n in names])
        ramp.append([q[n] for n in names])
        s_held.step(H, x[k], 0.0)
        s_ramp.step(H, x[k], dx)
    return np.array(held), np.array(ramp)


HOLDS = [(BPRParams, False), (FAVParams, True)]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("cls,linearized", HOLDS, ids=[f"{c.__name__}-{'lin' if lin else 'nonlin'}"
                                                       for c, lin in HOLDS])
def test_held_inputs_give_the_ramps_pressures(lib, kind, cls, linearized):  # noqa: F811
    """A thermal strut (walls at h_w = 200 W/(m2 K), the energy balance's heat and flow at work) driven over a
    cycle with held inputs and with ramps: the held drive is the ramp's delayed by about half a step, so their
    pressures differ by at most one step's change of the ramp's (measured 0.02-0.52 of it, the swings within
    1.2 %). With (m, U) or (dm, theta) as states every hold's jump was isothermal: the held swings were 0.70-0.74
    of the ramp's (1/gamma = 0.71) and the differences 11-30 steps' changes."""
    params = cls(linearized=linearized, thermal=True, h_w=200.0)
    names = [ch.name for ch in physics.network_for(params).chambers]
    held, ramp = held_and_ramp(strut(kind, lib, params), strut(kind, lib, params), names)
    per_step = np.max(np.abs(np.diff(ramp, axis=0)), axis=0)
    diff = np.max(np.abs(held - ramp), axis=0)
    assert np.all(diff <= per_step), dict(zip(names, diff / per_step))
    swing = np.max(ramp, axis=0) - np.min(ramp, axis=0)
    assert np.all(np.abs((np.max(held, axis=0) - np.min(held, axis=0)) / swing - 1.0) <= 0.02)
