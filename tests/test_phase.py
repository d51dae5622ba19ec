"""The phase of complex responses (airsusp_fmu.sweeps.phase) and of a SweepResult: NaN where it is undefined.

A response of exactly 0 has no angle (numpy's angle(0) = 0 would read as a measured 0 deg), nor has a failed
frequency (NaN); the frequencies between such gaps unwrap as one curve. Each expected phase below is
arg(exp(i phi)) = phi exactly up to rounding, so the tolerance is 1e-9 deg.
"""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.paper.figures import Curve
from airsusp_fmu.paper.report import FigureReport
from airsusp_fmu.sweeps.phase import align_branch, phase_deviation_deg, relative_to, unwrapped_phase_deg
from airsusp_fmu.sweeps.result import SweepResult

pytestmark = pytest.mark.closed_form

#: a phase falling through -180 deg twice: unwrapping must carry it to -400 deg
PHI_DEG = np.linspace(-10.0, -400.0, 9)


def test_unwrapped_phase_skips_zeros_and_failures():
    H = np.exp(1j * np.radians(PHI_DEG)) * np.geomspace(1.0, 1e-3, PHI_DEG.size)
    H[3] = 0.0                                  # underflowed
    H[5] = complex(np.nan, np.nan)              # a failed frequency
    ph = unwrapped_phase_deg(H)
    assert np.isnan(ph[3]) and np.isnan(ph[5])
    ok = np.isfinite(ph)
    assert np.max(np.abs(ph[ok] - PHI_DEG[ok])) < 1e-9
    assert np.all(np.isnan(unwrapped_phase_deg(np.zeros(3, dtype=complex))))


def test_phase_deviation_is_undefined_where_either_is_zero():
    H = np.array([1j, 0.0, 1.0, np.inf, -1.0])
    Ha = np.array([1.0, 1.0, 0.0, 1.0, 1j])
    d = phase_deviation_deg(H, Ha)
    assert d[0] == pytest.approx(90.0, abs=1e-9) and d[4] == pytest.approx(90.0, abs=1e-9)
    assert np.all(np.isnan(d[1:4]))


def test_align_branch_uses_the_first_point_both_define():
    ref = np.array([np.nan, -350.0, -360.0])
    assert np.allclose(align_branch(np.array([5.0, 10.0, 0.0]), ref), [-355.0, -350.0, -360.0])


def test_sweep_result_phase_is_nan_where_the_response_or_closed_form_is_zero():
    phi = np.radians(np.array([-20.0, -100.0, -170.0, -190.0]))
    response = np.exp(1j * phi)
    response[2] = 0.0
    analytic = np.exp(1j * (phi + np.radians(0.5)))
    analytic[3] = 0.0
    r = SweepResult(fmu="test", quantity="transmissibility z/u", unit="1", method="stepped", amplitude=0.01,
                    frequency_hz=np.array([0.5, 1.0, 2.0, 4.0]), response=response, error_estimate=np.zeros(4),
                    analytic=analytic)
    assert np.isnan(r.phase_deg[2]) and np.isnan(r.analytic_phase_deg[3])
    assert np.allclose(r.phase_deg[[0, 1, 3]], [-20.0, -100.0, -190.0], atol=1e-9)
    dev = r.phase_deviation_deg
    assert np.allclose(dev[:2], -0.5, atol=1e-9) and np.all(np.isnan(dev[2:]))
    assert r.max_deviation()["phase_deg"] == pytest.approx(0.5, abs=1e-9)


def test_relative_to_is_undefined_against_zero():
    # (|H| - |H_a|) / |H_a| for |H| = 1.5, 2, 1 and H_a = 1, 0, -4j: 0.5, undefined, -0.75
    H, Ha = np.array([1.5, 2.0, 1.0]), np.array([1.0, 0.0, -4j])
    with np.errstate(all="raise"):              # no division warning either
        d = relative_to(np.abs(H) - np.abs(Ha), Ha)
    assert d[0] == pytest.approx(0.5, abs=1e-15) and np.isnan(d[1]) and d[2] == pytest.approx(-0.75, abs=1e-15)


def test_figure_report_skips_points_without_a_deviation(tmp_path):
    # the largest is 0.03 at 2 Hz and 4 deg at 3 Hz; NaN points (closed form 0) are no point's deviation
    c = Curve("BPR strut", "fmu", {"frequency_hz": np.array([1.0, 2.0, 3.0]),
                                   "deviation": np.array([np.nan, -0.03, 0.01]),
                                   "phase_deviation_deg": np.array([np.nan, 1.0, -4.0])})
    r = FigureReport.from_curves("5", tmp_path / "f.png", tmp_path / "f.csv", [c])
    assert (r.points, r.max_deviation, r.max_phase_deviation) == (3, 0.03, 4.0)
    assert r.max_deviation_at == "BPR strut, 2 Hz" and r.max_phase_deviation_at == "BPR strut, 3 Hz"
