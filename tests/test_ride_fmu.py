"""Ride metrics of a built one-mass quarter-car FMU on a seeded ISO 8608 road."""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.ride import iso2631
from airsusp_fmu.ride.metrics import ride_metrics
from airsusp_fmu.host.roads import ISO8608Road

pytestmark = pytest.mark.fmu


def test_one_mass_fmu_run_on_an_iso_road(fmu_paths):
    # a one-mass quarter-car: no tyre keys, a_w of the FMU's body acceleration a, the stroke as z - u,
    # and a seeded road gives the same metrics twice
    from airsusp_fmu.host.fmu import FMU
    fmu = FMU(fmu_paths["PassiveQuarterCar"], build=False)
    try:
        road = ISO8608Road("C", 20.0, 100.0, seed=1)
        d1 = fmu.simulate(road, 3.0)
        d2 = fmu.simulate(ISO8608Road("C", 20.0, 100.0, seed=1), 3.0)
    finally:
        fmu.close()
    m1, m2 = ride_metrics(d1), ride_metrics(d2)
    assert m1 == m2
    assert m1.tyre_load_rms_ratio is None and m1.lift_off_fraction is None
    assert 0.05 < m1.a_w < 5.0 and m1.crest_factor > 1.0
    assert m1.a_w == pytest.approx(iso2631.weighted_rms(iso2631.weight(d1["a"], 1 / (d1["time"][1]), "Wk")))
    assert m1.stroke_max == pytest.approx(np.max(np.abs(d1["z"] - d1["u"])), rel=1e-9)


def test_two_mass_fmu_run_has_the_tyre_keys(fmu_paths):
    # tyre_load_rms_ratio = RMS(F_tyre) / ((M + m_u) g) from the FMU's own start values
    from airsusp_fmu.ride.run import run_ride
    from airsusp_fmu.host.fmu import FMU
    with FMU(fmu_paths["FAVQuarterCar2"], build=False) as fmu:
        road = ISO8608Road("C", 20.0, 60.0, seed=1)
        m = run_ride(fmu, road, 3.0)
        d = fmu.simulate(road, 3.0, outputs=["a", "stroke", "F_tyre"])
        sv = fmu.default_start_values()
    load = (sv["M"] + sv["m_u"]) * sv["g"]
    assert m.tyre_load_rms_ratio == pytest.approx(np.sqrt(np.mean(d["F_tyre"] ** 2)) / load, rel=1e-12)
    assert 0.0 <= m.lift_off_fraction <= 1.0
    assert m == ride_metrics(d, static_load=load)


def test_a_ride_runs_by_path_on_any_road_at_a_step_its_weighting_can_take(fmu_paths):
    # run_ride took only an open FMU (a path raised AttributeError) and ran a sine at the sine's own step
    # (1/60 s at 1.5 Hz), whose 60 Hz the ISO 2631-1 Wk filter refused after the run
    from airsusp_fmu.host.fmu import FMU
    from airsusp_fmu.host.roads import Sine
    from airsusp_fmu.host.simulation import simulate
    from airsusp_fmu.ride.run import RIDE_STEP, run_ride
    road = Sine(0.01, 1.5)
    m = run_ride(fmu_paths["PassiveQuarterCar2"], road, 2.5)
    with FMU(fmu_paths["PassiveQuarterCar2"], build=False) as fmu:
        d = fmu.simulate(road, 2.5, step=RIDE_STEP, outputs=["a", "stroke", "F_tyre"])
        sv = fmu.default_start_values()
        assert m == ride_metrics(d, static_load=(sv["M"] + sv["m_u"]) * sv["g"])
        assert run_ride(fmu, road, 2.5, step=RIDE_STEP / 2) != m       # a step of one's own is taken
    with pytest.raises(TypeError, match=r"simulate drives an open FMU, not str .*FMU\(path\)\.simulate"):
        simulate(str(fmu_paths["PassiveQuarterCar2"]), road, 0.1)


def test_a_strut_is_refused_before_its_ride_runs(fmu_paths, monkeypatch):
    """run_ride of a strut ran the whole simulation, then refused with 'a column a': now refused before any
    run (simulate is never called), the message saying a strut has no body and which FMUs to ride."""
    from airsusp_fmu.host.fmu import FMU
    from airsusp_fmu.host.locate import UnsupportedFMUError
    from airsusp_fmu.host.roads import Sine
    from airsusp_fmu.ride.run import run_ride

    def no_run(*args, **kwargs):
        raise AssertionError("the strut was simulated before it was refused")
    monkeypatch.setattr(FMU, "simulate", no_run)
    with FMU(fmu_paths["BPRStrut"], build=False) as fmu:
        with pytest.raises(UnsupportedFMUError) as ei:
            run_ride(fmu, Sine(0.01, 1.5), 3.0)
    msg = str(ei.value)
    assert "BPRStrut is not a quarter-car: it is a strut (inputs x, dx) and has no output a or stroke" in msg
    assert "body acceleration a [m/s2]" in msg and "BPRQuarterCar, FAVQuarterCar, PassiveQuarterCar" in msg


def test_a_ride_on_a_csv_road_keeps_its_samples_below_the_ride_step(fmu_paths, tmp_path):
    """A CSV sampled every 1.5 ms: the ride's 1 ms bound cut the road's step to 1 ms, which every other sample
    missed; now the step is 0.75 ms, so the car rides the road's own samples."""
    from airsusp_fmu.host.fmu import FMU
    from airsusp_fmu.host.roads import CSVRoad
    from airsusp_fmu.ride.run import ride_history
    t = np.arange(2001) * 0.0015
    p = tmp_path / "r.csv"
    p.write_text("time,u\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), (0.01 * np.sin(7 * t)).tolist())))
    with FMU(fmu_paths["PassiveQuarterCar"], build=False) as fmu:
        data, _ = ride_history(fmu, CSVRoad(p), 3.0)
    assert data["time"][1] == pytest.approx(0.00075, rel=1e-9)
    assert np.array_equal(data["u"][::2], CSVRoad(p).values)
