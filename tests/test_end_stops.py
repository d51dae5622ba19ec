"""End stops: the buffer's law, energy bookkeeping through an engagement, and a pothole carried by the stops.

Law (``components.EndStop``): past the clearance, with d = |x| - clearance, the buffer pushes back with
f = max(0, k d + k3 d^3 + c d'), along the extension F_stop = -sign(x) f.
"""
from __future__ import annotations

import re

import numpy as np
import pytest

from airsusp_fmu.cli.main import main
from airsusp_fmu.physics import (BPRParams, EndStop, FAVParams, ParameterError, PassiveParams, PassiveParams2,
                                 PassiveQuarterCar, QuarterCar2)
from airsusp_fmu.physics.constants import STOP_METAL_CONTACT, STOP_REFERENCE_CURVE
from airsusp_fmu.physics.table1 import passive_coefficients

from test_fmus import Master

POTHOLE = ["--set", "linearized=false", "--set", "resistance=3", "--road", "pothole:depth=0.08,length=2,speed=5",
           "--duration", "3"]


@pytest.mark.closed_form
def test_stop_force_law():
    # f = max(0, k d + k3 d^3 + c d'), d = |x| - clearance, along the extension F_stop = -sign(x) f
    stop = EndStop(0.06, 2e5, 1e9, 1000.0)
    for x in np.linspace(-0.1, 0.1, 81):
        d = max(0.0, abs(x) - 0.06)
        # static: k d + k3 d^3, against the motion into the buffer
        assert stop.force(x, 0.0) == pytest.approx(-np.sign(x) * (2e5 * d + 1e9 * d ** 3), abs=1e-9)
        assert stop.stored_energy(x) == pytest.approx(0.5 * 2e5 * d * d + 0.25 * 1e9 * d ** 4, abs=1e-12)
    # the buffer never pulls: leaving it fast, the damping would reverse the force; it is clamped to 0
    assert stop.force(0.065, -10.0) == 0.0
    assert stop.force(-0.065, 10.0) == 0.0
    assert stop.force(0.065, 0.1) == pytest.approx(-(2e5 * 0.005 + 1e9 * 0.005 ** 3 + 1000.0 * 0.1))
    assert stop.force(-0.065, -0.1) == pytest.approx(2e5 * 0.005 + 1e9 * 0.005 ** 3 + 1000.0 * 0.1)


@pytest.mark.closed_form
def test_stop_defaults_follow_the_reference_buffer():
    # defaults fitted to constants.STOP_REFERENCE_CURVE (Adams/Car example buffer, Chrono::Vehicle):
    # k = its initial slope F(10 mm) / 10 mm, k3 = (F(50 mm) - k 0.05) / 0.05^3, and the law within 6 %
    # (6.0 % at 10 mm, the largest) of every tabulated point; clearance + 60 mm (the reference's metal
    # contact) = the 100 mm semi-stroke; no damping (the reference is elastic); off by default
    for p in (FAVParams(end_stops=True), PassiveParams(end_stops=True), BPRParams(end_stops=True),
              PassiveParams2(end_stops=True)):
        d_lin, f_lin = STOP_REFERENCE_CURVE[4]
        d_end, f_end = STOP_REFERENCE_CURVE[-1]
        assert p.k_stop == pytest.approx(f_lin / d_lin, rel=1e-12)
        assert p.k3_stop == pytest.approx((f_end - p.k_stop * d_end) / d_end ** 3, rel=1e-12)
        assert p.c_stop == 0.0
        assert p.stop_clearance + STOP_METAL_CONTACT[0] == pytest.approx(p.h_S)
        stop = EndStop(p.stop_clearance, p.k_stop, p.k3_stop, p.c_stop)
        err = [abs(-stop.force(p.stop_clearance + d, 0.0) / f - 1.0) for d, f in STOP_REFERENCE_CURVE]
        assert max(err) < 0.061 and err[4] == pytest.approx(0.06, abs=1e-9), err
        # the same on the bump side (the reference uses one map for bump and rebound)
        assert stop.force(-(p.stop_clearance + 0.03), 0.0) == pytest.approx(-stop.force(p.stop_clearance + 0.03, 0.0))
    assert FAVParams().end_stops is False and BPRParams().end_stops is False


@pytest.mark.closed_form
def test_clearance_beyond_the_stroke_is_refused():
    with pytest.raises(ParameterError) as exc:
        PassiveParams(end_stops=True, stop_clearance=0.1)
    assert "stop_clearance = 0.1 m" in str(exc.value) and "stop_clearance < h_S = 0.1 m" in str(exc.value)
    PassiveParams(end_stops=False, stop_clearance=0.1)  # off: not checked
    with pytest.raises(ParameterError) as exc:
        FAVParams(end_stops=True, k_stop=-1.0, c_stop=float("inf"))
    assert "k_stop = -1.0 N/m" in str(exc.value) and "c_stop = inf N.s/m" in str(exc.value)


@pytest.mark.fmu
def test_strut_stop_force_curve_through_the_fmu(fmu_paths):
    # the FAVStrut with the stops on, driven quasi-statically (dx = 0 held): F_stop = k d + k3 d^3 law,
    # and F - F_stop is the pneumatic force of the same strut without stops
    xs = np.linspace(-0.095, 0.095, 39)
    got = {}
    for on in (True, False):
        with Master(fmu_paths["FAVStrut"], start={"end_stops": on}) as m:
            vals = []
            for x in xs:
                m.step(1e-3, x=float(x), dx=0.0)
                vals.append(m.get("F", "F_stop"))
            got[on] = np.array(vals)
    p = FAVParams()                                      # the FMU's defaults are the physics' defaults
    d = np.maximum(0.0, np.abs(xs) - p.stop_clearance)
    assert np.allclose(got[True][:, 1], -np.sign(xs) * (p.k_stop * d + p.k3_stop * d ** 3), rtol=1e-12, atol=1e-9)
    assert np.abs(got[True][:, 1]).max() > 1e4           # deep in the buffer at the ends of the sweep
    assert np.all(got[False][:, 1] == 0.0)
    assert np.allclose(got[True][:, 0] - got[True][:, 1], got[False][:, 0], rtol=1e-12, atol=1e-6)


def _energy_run(model, road, h, t_end):
    """Sampled outputs and road of ``model`` over ``road(t) -> (u, du)`` with chord-slope steps of ``h``."""
    n = int(round(t_end / h))
    t = h * np.arange(n + 1)
    u = np.array([road(tk)[0] for tk in t])
    rows = [dict(model.outputs(0.0, 0.0), du=0.0)]
    for k in range(n):
        du = (u[k + 1] - u[k]) / h
        model.step(h, u[k], du)
        rows.append(dict(model.outputs(u[k + 1], du), du=du))
    return t, u, rows


@pytest.mark.closed_form
def test_energy_bookkeeping_through_an_engagement():
    # passive quarter-car on damped stops (a 90 mm dip over 0.3 s drives the stroke past the 40 mm clearance):
    # road work  int F du dt  =  M v^2/2 + k x^2/2 + E_stop(x)  +  int c x'^2 dt  +  int (f - k d - k3 d^3) d' dt
    # (force F on the body, x = z - u; the last term is the buffer's damping). Trapezoid sums over 1e-4 s samples.
    p = PassiveParams(end_stops=True, c_stop=1000.0)
    co = passive_coefficients(p)
    model = PassiveQuarterCar(p)
    stop = model.stop
    T = 0.3

    def road(t):
        return (-0.09 * np.sin(np.pi * t / T) ** 2 if t < T else 0.0), 0.0
    t, u, rows = _energy_run(model, road, 1e-4, 1.0)
    F = np.array([r["F"] for r in rows])
    v = np.array([r["v"] for r in rows])
    x = np.array([r["stroke"] for r in rows])
    Fs = np.array([r["F_stop"] for r in rows])
    assert np.abs(Fs).max() > 1e3                        # the rebound stop engaged
    dx = np.gradient(x, t)
    du = np.gradient(u, t)
    W_road = np.trapezoid(F * du, t)
    stored = 0.5 * p.M * v[-1] ** 2 + 0.5 * co["k"] * x[-1] ** 2 + stop.stored_energy(x[-1])
    diss_damper = np.trapezoid(co["c"] * dx ** 2, t)
    d = np.maximum(0.0, np.abs(x) - stop.clearance)
    f_el = stop.k * d + stop.k3 * d ** 3
    diss_stop = np.trapezoid((np.abs(Fs) - np.where(d > 0, f_el, 0.0)) * np.sign(x) * dx, t)
    assert diss_stop > 0.0
    scale = np.trapezoid(np.abs(F * du), t)
    assert W_road == pytest.approx(stored + diss_damper + diss_stop, abs=2e-3 * scale)


@pytest.mark.closed_form
def test_two_mass_car_on_its_stops_conserves_energy_in_flight_and_contact():
    # a wheel falling into a 90 mm drop flies; the rebound stop catches it. With c = c_t = c_stop = 0 and
    # zeta = 0 nothing dissipates: KE + spring + stop + tyre (while in contact) + gravity energies stay
    # constant to 1e-6 of the energy exchanged (W times the drop)
    p = PassiveParams2(end_stops=True, zeta=0.0, c_stop=0.0, c_t=0.0, stop_clearance=0.04)
    co = passive_coefficients(p)
    m = QuarterCar2(p)
    W = (p.M + p.m_u) * p.g
    d0 = W / p.k_t
    u = -0.09

    def energy():
        # dynamic forces from static equilibrium: M z'' = -k x + F_stop, m_u z_u'' = k x - F_stop + F_t - W
        # (x = z - z_u, F_t = k_t max(0, d0 + u - z_u)): the energy M v^2/2 + m_u v_u^2/2 + k x^2/2 + E_stop(x)
        # + W z_u + k_t max(0, d0 + u - z_u)^2 / 2 is conserved (W z_u: the weights' potential on the tyre)
        z, v, zu, vu = m.y
        pen = max(0.0, d0 + u - zu)
        return (0.5 * p.M * v * v + 0.5 * p.m_u * vu * vu + 0.5 * co["k"] * (z - zu) ** 2
                + m.stop.stored_energy(z - zu) + W * zu + 0.5 * p.k_t * pen * pen)
    es, engaged, flew = [], False, False
    for _ in range(600):
        m.step(1e-3, u, 0.0)
        o = m.outputs(u, 0.0)
        engaged |= o["F_stop"] != 0.0
        flew |= o["lift_off"] == 1.0
        es.append(energy())
    assert engaged and flew
    span = max(es) - min(es)
    assert span < 1e-6 * W * 0.09, span


@pytest.mark.fmu
def test_pothole_fails_without_stops_and_runs_through_with_them(fmu_paths, tmp_path, capsys):
    fmu = str(fmu_paths["FAVQuarterCar"])
    code = main(["simulate", fmu, *POTHOLE, "--out", str(tmp_path / "off.csv")])
    err = capsys.readouterr().err
    # the stroke limit at 0.99 s (the time as the driver accumulates it: 0.99 to rounding)
    assert code != 0 and re.search(r"at t = 0\.99(0000000000\d*)? s: stroke = 0\.10\d* m", err) and "h_S = 0.1 m" in err, err
    code = main(["simulate", fmu, *POTHOLE, "--set", "end_stops=true", "--out", str(tmp_path / "on.csv")])
    assert code == 0, capsys.readouterr().err
    data = np.genfromtxt(tmp_path / "on.csv", delimiter=",", names=True)
    assert data["time"][-1] == pytest.approx(3.0)
    assert 0.04 < data["stroke"].max() < 0.1            # carried by the rebound stop, short of the end
    assert data["F_stop"].min() < -1e4


@pytest.mark.fmu
def test_a_road_beyond_the_cylinder_end_is_still_an_error_with_stops(fmu_paths, tmp_path, capsys):
    code = main(["simulate", str(fmu_paths["FAVQuarterCar"]), "--set", "end_stops=true", "--road",
                 "pothole:depth=0.3,length=2,speed=5", "--duration", "2", "--out", str(tmp_path / "x.csv")])
    err = capsys.readouterr().err
    assert code != 0 and "fmi2Error" in err and "h_S = 0.1 m" in err
