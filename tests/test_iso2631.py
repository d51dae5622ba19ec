"""ISO 2631-1 frequency weightings Wk and Wd and the vibration measures a_w, crest factor and VDV."""
from __future__ import annotations

import math

import numpy as np
import pytest

from airsusp_fmu.ride import iso2631
from airsusp_fmu.physics import ParameterError

pytestmark = pytest.mark.closed_form

# ISO 2631-1:1997 Table 3 (principal frequency weightings in one-third octaves), the factors
# (printed there x 1000) of Wk and Wd at the nominal band centre frequencies 0.5 .. 80 Hz.
TABLE3_F = [0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0,
            31.5, 40.0, 50.0, 63.0, 80.0]
TABLE3_WK = [0.418, 0.459, 0.477, 0.482, 0.484, 0.494, 0.531, 0.631, 0.804, 0.967, 1.039, 1.054, 1.036, 0.988,
             0.902, 0.768, 0.636, 0.513, 0.405, 0.314, 0.246, 0.186, 0.132]
TABLE3_WD = [0.853, 0.944, 0.992, 1.011, 1.008, 0.968, 0.890, 0.776, 0.642, 0.512, 0.409, 0.323, 0.253, 0.212,
             0.161, 0.125, 0.100, 0.0800, 0.0632, 0.0494, 0.0388, 0.0295, 0.0211]
# The printed Wd factor at 10 Hz, 0.212, is the one entry the standard's own filter definition
# (Annex A) does not give: above f4 = 2 Hz Wd falls as 1/f, 0.253 x 8/10 = 0.202 from the 8 Hz entry,
# and the filter gives 0.2017. It is checked against that slope below instead.
WD_PRINTED_OUTLIER = 10.0


@pytest.mark.parametrize("f, factor", list(zip(TABLE3_F, TABLE3_WK)))
def test_wk_matches_table3(f, factor):
    assert iso2631.magnitude("Wk", f) == pytest.approx(factor, rel=0.02)


@pytest.mark.parametrize("f, factor", [(f, w) for f, w in zip(TABLE3_F, TABLE3_WD) if f != WD_PRINTED_OUTLIER])
def test_wd_matches_table3(f, factor):
    assert iso2631.magnitude("Wd", f) == pytest.approx(factor, rel=0.02)


def test_wd_at_10_hz_follows_the_table_slope():
    # |Wd| ~ 1/f well above f4 = 2 Hz: the 8 and 12.5 Hz entries bracket 10 Hz on that slope
    assert iso2631.magnitude("Wd", 10.0) == pytest.approx(0.253 * 8.0 / 10.0, rel=0.01)
    assert iso2631.magnitude("Wd", 10.0) == pytest.approx(0.161 * 12.5 / 10.0, rel=0.01)


def test_limits_of_the_weightings():
    # low frequencies: the high pass (f/f1)^2; Wk's upward step gives (f5/f6)^2 below f5
    f = 0.01
    assert iso2631.magnitude("Wd", f) == pytest.approx((f / 0.4) ** 2, rel=1e-3)
    assert iso2631.magnitude("Wk", f) == pytest.approx((f / 0.4) ** 2 * (2.37 / 3.35) ** 2, rel=1e-3)
    # far above f2 = 100 Hz: the low pass (f2/f)^2 times the a-v transition's w4^2/(w3 w) (f3 = f4)
    f = 1e4
    assert iso2631.magnitude("Wd", f) == pytest.approx((100 / f) ** 2 * 2.0 / f, rel=2e-3)


def test_unknown_weighting_and_bad_frequency_are_named():
    with pytest.raises(ParameterError, match="weighting = 'Wz' violates the rule: one of Wk, Wd"):
        iso2631.magnitude("Wz", 1.0)
    with pytest.raises(ParameterError, match=r"f\[1\] = -1.0 Hz"):
        iso2631.magnitude("Wk", [1.0, -1.0])


def _sine(f, fs, periods, amplitude=1.0):
    n = int(round(periods * fs / f))
    t = np.arange(n) / fs
    return amplitude * np.sin(2 * np.pi * f * t)


@pytest.mark.parametrize("weighting", ["Wk", "Wd"])
@pytest.mark.parametrize("f", [0.5, 2.0, 6.3, 20.0, 63.0])
def test_iir_gain_on_sines_matches_the_analogue_magnitude(weighting, f):
    # steady-state gain of the digital filter = the analogue |W(f)| within the stated accuracy
    fs = 2000.0
    a = _sine(f, fs, periods=max(40, 40 * f))
    y = iso2631.weight(a, fs, weighting)
    tail = y[y.size // 2:]  # start-up (the 0.4 Hz high pass settles in a few seconds) dropped
    gain = math.sqrt(2) * iso2631.weighted_rms(tail)
    assert gain == pytest.approx(iso2631.magnitude(weighting, f), rel=0.005)


@pytest.mark.parametrize("fs, bound", [(400.0, 0.10), (1000.0, 0.015), (2000.0, 0.004)])
def test_stated_iir_accuracy(fs, bound):
    for w in ("Wk", "Wd"):
        assert iso2631.digital_deviation(w, fs, 0.1, 80.0) < bound


def test_fft_method_is_exact_on_whole_periods():
    fs = 150.0  # below the IIR method's limit of 200 Hz: the FFT method takes any rate
    a = _sine(4.0, fs, periods=40)
    y = iso2631.weight(a, fs, "Wk", method="fft")
    assert math.sqrt(2) * iso2631.weighted_rms(y) == pytest.approx(iso2631.magnitude("Wk", 4.0), rel=1e-9)


def test_iir_needs_a_rate_above_twice_the_band_limit():
    with pytest.raises(ParameterError, match=r"sample_rate = 150.0 Hz violates the rule: finite and > 200"):
        iso2631.weight(np.zeros(10), 150.0, "Wk")
    iso2631.weight(np.zeros(10), 150.0, "Wk", method="fft")


def test_a_w_of_a_sine_by_hand():
    # a_w = A |Wk(f)| / sqrt(2) for a sine of amplitude A at f
    A, f, fs = 0.8, 5.0, 2000.0
    y = iso2631.weight(_sine(f, fs, periods=200, amplitude=A), fs, "Wk")
    tail = y[y.size // 2:]
    assert iso2631.weighted_rms(tail) == pytest.approx(A * iso2631.magnitude("Wk", f) / math.sqrt(2), rel=2e-3)


def test_vdv_of_a_sine_in_closed_form():
    # int_0^T (B sin wt)^4 dt = 3/8 B^4 T over whole periods: VDV = B (3 T / 8)^(1/4)
    B, f, fs, periods = 1.3, 2.5, 1000.0, 25
    x = _sine(f, fs, periods, amplitude=B)
    T = periods / f
    assert iso2631.vibration_dose_value(x, fs) == pytest.approx(B * (3 * T / 8) ** 0.25, rel=1e-9)
    # and of the weighted sine, amplitude A |W|
    A = 0.5
    y = iso2631.weight(_sine(f, fs, 2 * periods, amplitude=A), fs, "Wk")[int(periods * fs / f):]
    assert iso2631.vibration_dose_value(y, fs) == pytest.approx(
        A * iso2631.magnitude("Wk", f) * (3 * T / 8) ** 0.25, rel=2e-3)


def test_crest_factor_of_a_sine_is_sqrt2():
    assert iso2631.crest_factor(_sine(1.0, 1000.0, 10, amplitude=3.0)) == pytest.approx(math.sqrt(2), rel=1e-6)


def test_bad_signals_are_named():
    with pytest.raises(ParameterError, match=r"signal\[2\] = nan m/s2 violates the rule: finite"):
        iso2631.weighted_rms([0.0, 1.0, float("nan")])
    with pytest.raises(ParameterError, match="non-empty one-dimensional"):
        iso2631.weighted_rms([])
    with pytest.raises(ParameterError, match="a crest factor divides by it"):
        iso2631.crest_factor(np.zeros(5))
    with pytest.raises(ParameterError, match="sample_rate = -1.0 Hz"):
        iso2631.vibration_dose_value([1.0], -1.0)
    with pytest.raises(ParameterError, match="method = 'fir'"):
        iso2631.weight([1.0], 1000.0, method="fir")
