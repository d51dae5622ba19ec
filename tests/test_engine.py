"""The C stepping engine: the same numbers as the Python path (stepped sine and road runs, both kinds), the
same failures, and its build (cached per source hash, a clear error and the Python path without a compiler)."""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.host import roads
from airsusp_fmu.host.engine import EngineUnavailableError, build, engine_for, resolve_engine
from airsusp_fmu.host.fmu import FMU
from airsusp_fmu.host.instance import FMUError, RefusedStartValueError
from airsusp_fmu.physics import ParameterError
from airsusp_fmu.sweeps.measure import MeasureSettings, log_frequencies, measure, response_spec
from airsusp_fmu.sweeps.sweep import sweep

from fmu_kinds import fmu_of

pytestmark = pytest.mark.fmu


def _both(fmu, freqs, **kw):
    spec = response_spec(fmu)
    return [measure(fmu, "stepped", freqs, spec, engine=e, **kw) for e in ("python", "c")]


def _same_points(py, c):
    # the same step sequence, the same sums in the same order, the same written-out division and settle rule:
    # the same bits of every phasor and settle estimate, the same periods, steps and verdicts
    assert np.array_equal(py.frequency_hz, c.frequency_hz)
    assert np.array_equal(c.H, py.H) and np.array_equal(c.settle, py.settle)
    assert np.array_equal(py.periods, c.periods) and np.array_equal(py.N, c.N)
    assert np.array_equal(py.converged, c.converged)


@pytest.mark.parametrize("kind, name, n", [("native", "BPRQuarterCar", 12), ("native", "FAVStrut", 4),
                                           ("python", "BPRQuarterCar", 3)])
def test_the_engine_measures_what_the_python_path_measures(fmu_paths, kind, name, n):
    # z/u (Hermite, z and v) on the quarter-cars, F_dyn/x (piecewise linear, 256 steps) on the strut;
    # 0.1-10 Hz spans the settle rule's cases: a slow low end, the resonance, a fast high end
    with FMU(fmu_of(fmu_paths, kind, name)) as fmu:
        py, c = _both(fmu, log_frequencies(0.1, 10.0, n))
    _same_points(py, c)
    assert np.all(c.converged) and np.all(c.failure == "")


@pytest.mark.parametrize("name, output, steps", [("PassiveQuarterCar2", "F_tyre", 300), ("PassiveQuarterCar", "a", 100),
                                                 ("BPRQuarterCar", "z", 96)])
def test_the_engines_agree_to_the_bit_at_steps_per_period_that_are_no_power_of_two(fmu_paths, name, output, steps):
    # the road's samples and the DFT weights come from the C library's sin and cexp in both engines (numpy's own
    # sin and complex exp rounded 1 ulp otherwise at N = 300: the settle estimates then differed by 2e-7)
    with FMU(fmu_of(fmu_paths, "native", name)) as fmu:
        spec = response_spec(fmu, output)
        settings = MeasureSettings(steps_per_period=steps)
        py, c = [measure(fmu, "stepped", [0.3, 1.0, 3.0, 8.0, 50.0], spec, settings=settings, engine=e)
                 for e in ("python", "c")]
    _same_points(py, c)


def test_a_discarded_or_failed_frequency_is_reported_as_the_python_path_reports_it(fmu_paths):
    # R = 2e9 locks the damper: at 2.67 Hz the stroke passes its end stop (fmi2Error, the FMU says why);
    # "record" keeps the other frequencies, "raise" raises the same FMUError with the FMU's log
    path = fmu_of(fmu_paths, "native", "BPRQuarterCar")
    kw = dict(start_values={"R": 2e9}, tol=1e-3, jobs=1)
    py = sweep(path, [0.5, 2.67, 1.0], errors="record", engine="python", **kw)
    c = sweep(path, [0.5, 2.67, 1.0], errors="record", engine="c", **kw)
    assert list(c.failures) == list(py.failures) and c.failures[2] and "h_S = 0.1 m" in c.failures[2]
    assert np.allclose(c.response[:2], py.response[:2], rtol=1e-12, atol=0)
    errors = []
    for engine in ("python", "c"):
        with pytest.raises(FMUError) as exc:
            sweep(path, [2.67], engine=engine, **kw)
        errors.append(exc.value)
    assert type(errors[0]) is type(errors[1]) and str(errors[0]) == str(errors[1])
    assert errors[1].status == 3 and "sweep at 2.67 Hz" in str(errors[1]) and "semi-stroke" in errors[1].log_text


def test_a_start_value_the_fmu_refuses_is_the_same_usage_error(fmu_paths):
    with FMU(fmu_of(fmu_paths, "native", "BPRQuarterCar")) as fmu:
        spec = response_spec(fmu)
        seen = []
        for engine in ("python", "c"):
            with pytest.raises(RefusedStartValueError) as exc:
                # R = 0 passes the modelDescription's min (0); the FMU refuses it at initialization
                measure(fmu, "stepped", [1.0], spec, fmu.check_start_values({"R": 0}), engine=engine)
            seen.append(exc.value)
        assert np.isfinite(measure(fmu, "stepped", [1.0], spec, engine="c").H).all()   # recovers through reset
    assert [v.name for v in seen[1].violations] == ["R"] and str(seen[0]) == str(seen[1])
    assert seen[1].function == "fmi2ExitInitializationMode"


@pytest.mark.parametrize("kind, duration", [("native", 3.0), ("python", 0.3)])
def test_a_road_run_in_the_engine_gives_the_same_rows(fmu_paths, kind, duration):
    # the same inputs at the same times through the same FMI calls: bit-identical rows (two-mass car,
    # every output, lift_off a Boolean read as 0 or 1)
    with FMU(fmu_of(fmu_paths, kind, "BPRQuarterCar2")) as fmu:
        road = roads.Sine(0.02, 9.0)
        py = fmu.simulate(road, duration, step=1e-3, start_values={"R": 3e7}, engine="python")
        c = fmu.simulate(road, duration, step=1e-3, start_values={"R": 3e7}, engine="c")
    assert py.dtype == c.dtype and len(c) == int(round(duration / 1e-3)) + 1
    for name in py.dtype.names:
        assert np.array_equal(py[name], c[name]), name


def test_a_road_run_that_fails_part_way_keeps_the_same_partial_rows(fmu_paths):
    with FMU(fmu_of(fmu_paths, "native", "BPRQuarterCar")) as fmu:
        road = roads.Sine(0.5, 2.0)                                  # 0.5 m: beyond the stroke
        seen = []
        for engine in ("python", "c"):
            with pytest.raises(FMUError) as exc:
                fmu.simulate(road, 2.0, step=1e-3, engine=engine)
            seen.append(exc.value)
    py, c = seen
    assert str(py) == str(c) and py.failed_at == c.failed_at and 0 < len(c.partial) < 2001
    for name in py.partial.dtype.names:
        assert np.array_equal(py.partial[name], c.partial[name]), name


def test_without_a_compiler_c_is_a_clear_error_and_the_default_is_python(fmu_paths, no_c_compiler):
    with pytest.raises(EngineUnavailableError, match=r"C compiler.*engine='python'"):
        resolve_engine("c")
    assert resolve_engine(None) == "python"
    r = sweep(fmu_of(fmu_paths, "native", "PassiveQuarterCar"), [1.0], jobs=1)   # the default: measured in Python
    assert r.converged.all()
    with pytest.raises(ParameterError, match="engine = 'fortran'"):
        resolve_engine("fortran")


def test_the_engine_is_compiled_once_per_source_into_the_user_cache(tmp_path, monkeypatch):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setattr(build, "_LOADED", {})
    build.engine_library()
    folder = tmp_path / "cache" / "engine" / build.engine_hash()
    lib = folder / "airsusp_engine.so"
    assert [p.name for p in folder.iterdir()] == [lib.name]          # renamed into place: no temporary left
    stamp = lib.stat().st_mtime_ns
    monkeypatch.setattr(build, "_LOADED", {})
    build.engine_library()
    assert lib.stat().st_mtime_ns == stamp                            # found in the cache, not compiled again


def test_one_engine_per_instance_reused(fmu_paths):
    with FMU(fmu_of(fmu_paths, "native", "PassiveQuarterCar")) as fmu:
        assert engine_for(fmu) is engine_for(fmu)


def test_the_extrapolated_rule_stops_both_engines_at_the_same_period_far_above_the_body_mode(fmu_paths):
    # Shanks' e_3 divides by the period-to-period changes of the phasor; far above the body mode they are
    # small, so a last-bit difference between the engines' phasors (numpy's blocked dot product and complex
    # division against the C loop's) once moved FAVQuarterCar's stop by periods, 5.5e-7 apart at 0.1-100 Hz
    with FMU(fmu_of(fmu_paths, "native", "FAVQuarterCar")) as fmu:
        py, c = _both(fmu, log_frequencies(0.1, 100.0, 20), settings=MeasureSettings(extrapolate=True))
    _same_points(py, c)


def test_extrapolated_settling_does_not_scale_with_one_over_damping(fmu_paths):
    # the BPR quarter-car's damping peaks near its design R; R x0.05 and x20 are lightly damped (the
    # waiting rule needs up to 10x the periods, and hits max_periods at x0.05). With extrapolate=True
    # (Shanks' e_3 of the period phasors, exact for three geometric transient modes) every variant
    # costs at most 3x the design's steps, and the phasors are within the reported settle estimate
    # (1.5x: the estimate is a geometric tail, not a bound) of a 1e-12 reference
    freqs = log_frequencies(0.1, 10.0, 12)
    with FMU(fmu_of(fmu_paths, "native", "BPRQuarterCar")) as fmu:
        spec, R = response_spec(fmu), fmu.default_start_values()["R"]
        steps = {}
        for factor in (1.0, 0.05, 20.0):
            values = fmu.check_start_values({"R": R * factor})
            ref = measure(fmu, "stepped", freqs, spec, values, MeasureSettings(amplitude=1e-3, tol=1e-12,
                                                                              max_periods=4000), engine="c")
            wait = measure(fmu, "stepped", freqs, spec, values, MeasureSettings(amplitude=1e-3), engine="c")
            fast = [measure(fmu, "stepped", freqs, spec, values, MeasureSettings(amplitude=1e-3, extrapolate=True),
                            engine=e) for e in ("c", "python")]
            assert ref.converged.all() and fast[0].converged.all()
            err = np.abs(fast[0].H - ref.H) / np.abs(ref.H)
            assert np.all(err <= np.maximum(1.5 * fast[0].settle, 1e-10)) and err.max() < 2e-5
            _same_points(fast[1], fast[0])                          # the Python path: the same rule, the same bits
            steps[factor] = (int((wait.periods * wait.N).sum()), int((fast[0].periods * fast[0].N).sum()))
    assert max(steps[0.05][0], steps[20.0][0]) > 5 * steps[1.0][0]          # waiting scales with 1/damping
    assert max(steps[0.05][1], steps[20.0][1]) <= 3 * steps[1.0][1]         # extrapolating does not


def test_a_batch_streams_its_results_and_an_interrupt_keeps_the_finished_ones(fmu_paths, monkeypatch):
    # iter_sweeps yields each task's result as it is done (the same as run_sweeps'); a Ctrl-C in the
    # middle of run_sweeps leaves the finished results on the interrupt
    from airsusp_fmu.sweeps import batch
    path = fmu_of(fmu_paths, "native", "PassiveQuarterCar")
    tasks = [batch.SweepTask(path, [0.5, 2.0], start_values={"zeta": z}) for z in (0.2, 0.35, 0.5)]
    streamed = dict(batch.iter_sweeps(tasks, jobs=1))
    whole = batch.run_sweeps(tasks, jobs=1)
    assert sorted(streamed) == [0, 1, 2]
    assert all(np.array_equal(streamed[i].response, whole[i].response) for i in range(3))
    real, calls = batch.assemble, []

    def interrupted(*a, **k):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*a, **k)
    monkeypatch.setattr(batch, "assemble", interrupted)
    with pytest.raises(KeyboardInterrupt) as exc:
        batch.run_sweeps(tasks, jobs=1)
    assert len(exc.value.partial) == 2 and np.array_equal(exc.value.partial[1].response, whole[1].response)


def test_the_command_line_chooses_the_engine(fmu_paths, tmp_path):
    from airsusp_fmu.cli.main import main
    path = fmu_of(fmu_paths, "native", "PassiveQuarterCar")
    for engine in ("c", "python"):
        assert main(["sweep", str(path), "--n", "2", "--engine", engine, "--extrapolate",
                     "--out", str(tmp_path / f"{engine}.csv"), "-q"]) == 0
    c, py = ((tmp_path / f"{e}.csv").read_text().splitlines() for e in ("c", "python"))
    assert len(c) == 3 and c == py        # printed to 10 digits: the two engines agree far below that


def test_simulate_ride_and_compare_choose_the_engine(fmu_paths, fmu_dir, tmp_path, capsys, monkeypatch):
    # each command hands --engine to the driver: with c the engine runs the road (Engine.simulate is called),
    # with python it is not, and both write the same rows and metrics (the same steps through the same binary)
    import json
    from airsusp_fmu.cli.main import main
    from airsusp_fmu.host.engine import Engine
    from airsusp_fmu.ride import compare as ride_compare
    calls, real_simulate, real_run_all = [], Engine.simulate, ride_compare._run_all
    monkeypatch.setattr(Engine, "simulate", lambda self, *a, **k: calls.append(1) or real_simulate(self, *a, **k))
    path, got = str(fmu_of(fmu_paths, "native", "BPRQuarterCar")), {}
    for engine in ("c", "python"):
        del calls[:]
        out = tmp_path / f"{engine}.csv"
        assert main(["simulate", path, "--road", "sine:amplitude=0.01,frequency=1.5", "--duration", "0.5",
                     "--engine", engine, "--out", str(out), "-q"]) == 0
        assert main(["ride", path, "--duration", "1", "--engine", engine, "--quiet", "--json"]) == 0
        got[engine] = (out.read_text(), json.loads(capsys.readouterr().out), len(calls))
    assert got["c"][:2] == got["python"][:2] and got["c"][2] == 2 and got["python"][2] == 0
    engines = []
    # _run_all(todo, road, workers, progress, engine, relative_tolerance)
    monkeypatch.setattr(ride_compare, "_run_all", lambda *a: engines.append(a[4]) or real_run_all(*a))
    assert main(["compare", "--fmu-dir", str(fmu_dir), "--kind", "native", "--out", str(tmp_path / "cmp"), "--length",
                 "20", "--factors", "2", "--jobs", "1", "--quiet", "--engine", "python"]) == 0
    assert engines == ["python"]


def test_a_road_phasor_that_underflows_is_no_phasor_in_either_engine(fmu_paths):
    # A = 1e-170 m: |U|^2 ~ 1e-340 underflows to 0, so z conj(U) / |U|^2 has no value; both engines say so in
    # the same words (no division by zero inside the Python path)
    from airsusp_fmu.sweeps.phasors import MeasurementError, divide
    assert divide(1 + 1j, 1e-170j) != divide(1 + 1j, 1e-170j)            # NaN
    path = fmu_of(fmu_paths, "native", "BPRQuarterCar")
    texts = []
    for engine in ("python", "c"):
        with pytest.raises(MeasurementError) as exc:
            sweep(path, [1.0], amplitude=1e-170, jobs=1, engine=engine)
        texts.append(str(exc.value))
    assert texts[0] == texts[1] and "no finite response at 1 Hz" in texts[0]
