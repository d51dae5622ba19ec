"""Ride metrics of one run: synthetic trajectories against closed forms, seeded ISO 8608 roads, a one-mass FMU run."""
from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from airsusp_fmu.ride import iso2631
from airsusp_fmu.physics import ParameterError
from airsusp_fmu.ride.metrics import KEYS, RideMetrics, ShortRecordWarning, ride_metrics, static_tyre_load
from airsusp_fmu.host.roads import ISO8608Road

pytestmark = pytest.mark.closed_form


def _trajectory(n=40000, fs=2000.0, a=None, stroke=None, tyre=None, lift_off=None):
    cols = [("time", float), ("u", float), ("du", float), ("a", float), ("stroke", float)]
    if tyre is not None:
        cols += [("F_tyre", float), ("lift_off", float)]
    d = np.zeros(n, dtype=cols)
    d["time"] = np.arange(n) / fs
    if a is not None:
        d["a"] = a(d["time"])
    if stroke is not None:
        d["stroke"] = stroke(d["time"])
    if tyre is not None:
        d["F_tyre"] = tyre(d["time"])
        d["lift_off"] = lift_off(d["time"])
    return d


def test_metrics_of_sines_by_hand():
    # body acceleration A sin(2 pi f t), stroke S sin(2 pi f t), tyre load L sin: a_w = A |Wk| / sqrt 2
    # (after the high pass has settled: the first 10 s are skipped), stroke RMS S / sqrt 2, max S,
    # tyre ratio (L / sqrt 2) / static load, lift-off in the samples where it is set
    A, S, L, f = 0.6, 0.02, 900.0, 4.0
    w = 2 * np.pi * f
    d = _trajectory(a=lambda t: A * np.sin(w * t), stroke=lambda t: S * np.sin(w * t),
                    tyre=lambda t: L * np.sin(w * t), lift_off=lambda t: (t >= 15.0).astype(float))
    m = ride_metrics(d, static_load=5400.0, skip=10.0)
    assert m.a_w == pytest.approx(A * iso2631.magnitude("Wk", f) / math.sqrt(2), rel=2e-3)
    assert m.crest_factor == pytest.approx(math.sqrt(2), rel=2e-3)
    T = 10.0
    assert m.vdv == pytest.approx(A * iso2631.magnitude("Wk", f) * (3 * T / 8) ** 0.25, rel=3e-3)
    assert m.stroke_rms == pytest.approx(S / math.sqrt(2), rel=1e-6)
    assert m.stroke_max == pytest.approx(S, rel=1e-6)
    assert m.tyre_load_rms_ratio == pytest.approx(L / math.sqrt(2) / 5400.0, rel=1e-6)
    assert m.lift_off_fraction == pytest.approx(0.5, abs=1e-4)  # set from 15 s: half of 10 .. 20 s


def test_one_mass_trajectory_has_null_tyre_keys_and_json_has_exactly_the_keys():
    d = _trajectory(a=lambda t: np.sin(2 * np.pi * t), stroke=lambda t: 0.01 * np.sin(2 * np.pi * t))
    m = ride_metrics(d)
    assert m.tyre_load_rms_ratio is None and m.lift_off_fraction is None
    doc = m.to_json()
    assert tuple(doc) == KEYS == ("a_w", "vdv", "crest_factor", "tyre_load_rms_ratio", "stroke_rms",
                                  "stroke_max", "lift_off_fraction")
    text = json.dumps(doc, allow_nan=False)
    assert '"tyre_load_rms_ratio": null' in text and '"lift_off_fraction": null' in text


def test_a_run_at_rest_has_no_crest_factor():
    m = ride_metrics(_trajectory(n=6000))
    assert m.a_w == 0.0 and m.vdv == 0.0 and m.crest_factor is None
    json.dumps(m.to_json(), allow_nan=False)


def test_a_record_shorter_than_the_band_limits_period_is_warned():
    # Wk's band limit passes 0.4 Hz and up: a measured record spanning less than 1 / 0.4 Hz = 2.5 s (its last time
    # less its first, after skip) holds less than one cycle of it; a 0.5 ms ride gave a_w = 6.6e-10 m/s2 unremarked
    sine = dict(a=lambda t: np.sin(2 * np.pi * t), stroke=lambda t: 0.01 * np.sin(2 * np.pi * t))
    with pytest.warns(ShortRecordWarning, match=r"record is 0\.0005 s, shorter than one period \(1 / f1 = 2\.5 s\) "
                                                r"of the Wk weighting's 0\.4 Hz band limit"):
        ride_metrics(_trajectory(n=2, fs=2000.0, **sine))
    with pytest.warns(ShortRecordWarning, match=r"record is 2\.4995 s.*past the skipped start"):
        ride_metrics(_trajectory(n=6000, **sine), skip=0.5)          # 3 s less the 0.5 s skipped
    with pytest.warns(ShortRecordWarning, match="Wd weighting"):
        ride_metrics(_trajectory(n=4000, **sine), weighting="Wd")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ride_metrics(_trajectory(n=5001, **sine))                   # 0 .. 2.5 s: one whole period of 0.4 Hz


def test_bad_trajectories_are_named():
    d = _trajectory(n=1000, tyre=lambda t: 0 * t, lift_off=lambda t: 0 * t)
    with pytest.raises(ParameterError, match=r"static_load = None N violates the rule: finite and > 0 "
                                             r"\(the static tyre load"):
        ride_metrics(d)
    with pytest.raises(ParameterError, match="a column 'a'"):
        ride_metrics(d[["time", "u", "du", "stroke"]])
    bad = d.copy()
    bad["a"][7] = np.inf
    with pytest.raises(ParameterError, match=r"a\[7\] = inf"):
        ride_metrics(bad, static_load=1.0)
    uneven = d.copy()
    uneven["time"][500:] += 1e-4
    with pytest.raises(ParameterError, match="uniform samples"):
        ride_metrics(uneven, static_load=1.0)
    with pytest.raises(ParameterError, match="skip = 0.5 s violates the rule: shorter than the record"):
        ride_metrics(d, static_load=1.0, skip=0.5)
    with pytest.raises(ParameterError, match="skip = -1.0 s"):
        ride_metrics(d, static_load=1.0, skip=-1.0)
    with pytest.raises(ParameterError, match="at least two rows"):
        ride_metrics(d[:1], static_load=1.0)


def test_every_problem_of_a_ride_metrics_call_is_named_at_once():
    # the first problem alone was raised (a missing column hid a wrong weighting, method and skip), and a list
    # of numbers gave AttributeError
    d = _trajectory(n=1000, tyre=lambda t: 0 * t, lift_off=lambda t: 0 * t)
    bad = d.copy()
    bad["F_tyre"][3] = np.nan
    with pytest.raises(ParameterError) as exc:
        ride_metrics(bad[["time", "a", "F_tyre"]], weighting="Wz", method="spline", skip=-1.0)
    assert sorted(v.name for v in exc.value.violations) == ["F_tyre[3]", "method", "skip", "static_load",
                                                            "trajectory", "weighting"]
    assert "a column 'stroke'" in str(exc.value) and "one of Wk, Wd" in str(exc.value)
    with pytest.raises(TypeError, match="a structured ndarray with named columns"):
        ride_metrics([0.0, 1.0, 2.0])
    slow = _trajectory(n=1000, fs=100.0)
    with pytest.raises(ParameterError, match="sample_rate = 100.0 Hz"):
        ride_metrics(slow)
    assert ride_metrics(slow, method="fft").a_w == 0.0
    # above 1e6 samples/s the IIR sections lose the weighting: 1.3 % at 1e7 Hz, 100 % at 1e8 and, from 1e10, no
    # second-order sections at all (numpy's "all the input array dimensions ... must match"); refused, by name
    from airsusp_fmu.ride.iso2631 import IIR_MAX_SAMPLE_RATE, digital_deviation
    assert digital_deviation("Wk", IIR_MAX_SAMPLE_RATE) < 2e-4
    fast = _trajectory(n=1000, fs=1e7)    # 1000 samples at 1e7 Hz: a 1e-4 s record, too short
    with pytest.raises(ParameterError, match=r"sample_rate = 10000000(\.0)? Hz violates the rule: at most 1e\+06 Hz "
                                             r"for the IIR method"):
        ride_metrics(fast)              # refused before the short record is warned
    with pytest.warns(ShortRecordWarning, match=r"record is 9\.99e-05 s"):
        assert ride_metrics(fast, method="fft").a_w == 0.0


def test_static_tyre_load():
    assert static_tyre_load(500.0, 50.0, 9.81) == pytest.approx(550.0 * 9.81)
    with pytest.raises(ParameterError, match=r"(?s)2 invalid parameters:.*M = -1.0 kg.*m_u = 0.0 kg"):
        static_tyre_load(-1.0, 0.0)


def test_seeded_iso8608_road_is_reproducible_and_seeds_differ():
    t = np.linspace(0.0, 10.0, 2001)
    a, b = ISO8608Road("C", 20.0, 200.0, seed=3), ISO8608Road("C", 20.0, 200.0, seed=3)
    np.testing.assert_array_equal(a.u(t), b.u(t))
    c = ISO8608Road("C", 20.0, 200.0, seed=4)
    assert np.max(np.abs(a.u(t) - c.u(t))) > 0.1 * np.std(a.u(t))
    # same class and band: the same variance whatever the seed (amplitudes fixed, phases random)
    assert a.variance == pytest.approx(c.variance, rel=1e-12)


def test_ride_metrics_is_frozen():
    m = RideMetrics(1.0, 1.0, 1.0, None, 0.0, 0.0, None)
    with pytest.raises(Exception):
        m.a_w = 2.0  # type: ignore[misc]


def test_lift_off_without_a_flag_column_is_a_total_tyre_load_of_zero():
    # the driver records Real outputs only: without a lift_off column the tyre is off the road where
    # F_tyre = -(M + m_u) g (no load); here it flies for 5 of 20 s
    load = 5000.0
    d = _trajectory(a=lambda t: np.sin(2 * np.pi * t), stroke=lambda t: 0 * t,
                    tyre=lambda t: np.where((t >= 5.0) & (t < 10.0), -load, 100.0), lift_off=lambda t: 0 * t)
    d = d[["time", "u", "du", "a", "stroke", "F_tyre"]]
    m = ride_metrics(d, static_load=load)
    assert m.lift_off_fraction == pytest.approx(0.25, abs=1e-4)
    # RMS of F_tyre: sqrt(0.25 load^2 + 0.75 * 100^2)
    assert m.tyre_load_rms_ratio == pytest.approx(math.sqrt(0.25 * load ** 2 + 0.75 * 1e4) / load, rel=1e-4)
