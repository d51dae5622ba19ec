"""plot_sweep on results with failed frequencies (``errors="record"``): every failed frequency is marked.

The results are built by hand (no FMU run): a passive quarter-car's closed form as the "measured" response,
NaN and the FMU's reason at the frequencies that failed, as :func:`airsusp_fmu.sweeps.result.assemble` leaves
them. The figures are checked through their artists (matplotlib's Agg canvas, nothing is shown).
"""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.closed_forms import one_mass
from airsusp_fmu.physics import PassiveParams
from airsusp_fmu.sweeps.plots import plot_sweep
from airsusp_fmu.sweeps.result import SweepResult

pytestmark = pytest.mark.closed_form

F_HZ = np.array([0.5, 1.0, 1.4, 2.0, 4.0])


def _result(failed, amplitude: float, closed_form: bool = True) -> SweepResult:
    """A passive quarter-car sweep over :data:`F_HZ` whose frequencies ``failed`` (indices) have no response."""
    params = PassiveParams()
    H = one_mass.transmissibility(params, 2 * np.pi * F_HZ)
    response = H.astype(complex)
    failures = np.array([""] * F_HZ.size, dtype=object)
    response[list(failed)] = complex(np.nan, np.nan)
    failures[list(failed)] = "fmi2DoStep returned fmi2Error: stroke past its end stop"
    return SweepResult(fmu="PassiveQuarterCar", quantity="transmissibility z/u", unit="1", method="stepped",
                       amplitude=amplitude, frequency_hz=F_HZ.copy(), response=response,
                       error_estimate=np.zeros(F_HZ.size), analytic=H if closed_form else None,
                       converged=np.ones(F_HZ.size, bool), label=f"A = {amplitude:g} m",
                       params=params if closed_form else None,
                       failures=failures if len(failed) else None)


def _legend(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _lines(ax, label_part):
    return [ln for ln in ax.get_lines() if label_part in ln.get_label()]


def test_failed_frequencies_are_marked_on_the_frequency_axis():
    # the 0.09 m curve failed at 1.4 and 2 Hz: they were dropped without a mark (NaN points are not drawn)
    batch = [_result([], 0.01), _result([1], 0.06), _result([2, 3], 0.09)]
    fig = plot_sweep(batch)
    am, ap = fig.axes
    texts = _legend(am)
    assert "A = 0.09 m: 2 of 5 frequencies failed (crosses on the frequency axis)" in texts
    assert "A = 0.06 m: 1 of 5 frequencies failed (crosses on the frequency axis)" in texts
    assert not any(t.startswith("A = 0.01 m") and "failed" in t for t in texts)
    (marks,) = _lines(am, "A = 0.09 m: 2 of 5")
    assert np.array_equal(marks.get_xdata(), [1.4, 2.0]) and marks.get_marker() == "x"
    assert marks.get_color() == _lines(am, "A = 0.09 m: FMU points")[0].get_color()
    # at the bottom edge of the axis (axes coordinates), so the magnitude limits are the measured points'
    assert np.array_equal(marks.get_ydata(), [0.0, 0.0])
    assert marks.get_transform() == am.get_xaxis_transform()
    crosses = [ln for ln in ap.get_lines() if ln.get_marker() == "x"]
    assert sorted(float(v) for ln in crosses for v in ln.get_xdata()) == [1.0, 1.4, 2.0]


def test_an_all_failed_result_has_no_point_entry_and_says_it_failed():
    # it drew "FMU points (circles)" in the legend with no circle and no word of the failures
    fig = plot_sweep(_result(range(F_HZ.size), 0.09), x="rad/s")
    am, ap = fig.axes
    texts = _legend(am)
    assert not any("FMU points" in t for t in texts)
    assert texts == ["A = 0.09 m: 5 of 5 frequencies failed (crosses on the frequency axis)",
                     "A = 0.09 m: closed form (line)"]
    (marks,) = _lines(am, "failed")
    assert np.allclose(marks.get_xdata(), 2 * np.pi * F_HZ, rtol=1e-15, atol=0)
    assert not [ln for ln in ap.get_lines() if ln.get_marker() == "o"]


def test_an_all_failed_result_without_closed_form_draws_only_its_marks():
    fig = plot_sweep(_result(range(F_HZ.size), 0.09, closed_form=False), phase=False, db=True)
    (am,) = fig.axes
    assert _legend(am) == ["A = 0.09 m: 5 of 5 frequencies failed (crosses on the frequency axis)"]
    assert [ln.get_marker() for ln in am.get_lines()] == ["x"]
    lo, hi = am.get_xlim()
    assert lo <= F_HZ[0] and hi >= F_HZ[-1]       # the marks set the frequency range
    fig.canvas.draw()                               # and the figure renders


def test_a_fully_measured_result_is_drawn_as_before():
    fig = plot_sweep(_result([], 0.01))
    am, ap = fig.axes
    assert _legend(am) == ["A = 0.01 m: FMU points (circles)", "A = 0.01 m: closed form (line)"]
    assert not [ln for ln in am.get_lines() + ap.get_lines() if ln.get_marker() == "x"]
