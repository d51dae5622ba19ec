"""The driver API with hostile input: settings out of range, runs that fail part way, files, messages.

Each test fails on the driver as it was before these checks existed.
"""
from __future__ import annotations

import inspect
import json
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from airsusp_fmu.host import settings as S
from airsusp_fmu.sweeps.batch import SweepTask, run_sweeps
from airsusp_fmu.host.fmu import FMU, CorruptFMUError, FMUDiscard, FMUError, UnknownOutputError, write_csv
from airsusp_fmu.host.instance import FMUInstance
from airsusp_fmu.physics import ParameterError
from airsusp_fmu.host.roads import Pothole, Sine
from airsusp_fmu.host.simulation import simulate
from airsusp_fmu.sweeps.sweep import SETTINGS, sweep

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="module")
def fmus(fmu_paths):
    opened = {name: FMU(path) for name, path in fmu_paths.items()}
    yield opened
    for f in opened.values():
        f.close()


# =========================================================================== settings
def test_every_numerical_setting_has_a_stated_range():
    """The one table covers every numerical argument of sweep and simulate, each with a rule and a unit."""
    numeric = {"fmin", "fmax", "n", "amplitude", "steps_per_period", "tol", "jobs"}
    assert numeric <= set(inspect.signature(sweep).parameters) and numeric <= set(SETTINGS)
    sim = {"duration", "step", "max_subdivisions"}
    assert sim <= set(inspect.signature(simulate).parameters) and sim <= set(SETTINGS)
    for name, (rule, unit, text) in SETTINGS.items():
        assert rule.text and isinstance(unit, str) and text
        assert rule.text in S.describe_setting(name)
    for name in ("amplitude", "steps_per_period", "tol", "jobs", "n"):        # the docstring states the table
        assert SETTINGS[name][0].text in sweep.__doc__
    for name in ("duration", "step", "max_subdivisions"):
        assert SETTINGS[name][0].text in simulate.__doc__


@pytest.mark.parametrize("kwargs, names", [
    ({"steps_per_period": 1}, ["steps_per_period"]),        # gave a CSV of NaN
    ({"steps_per_period": 2}, ["steps_per_period"]),        # gave a 36 % error without a word
    ({"steps_per_period": 0}, ["steps_per_period"]),        # silently meant the default
    ({"tol": 0.0}, ["tol"]), ({"tol": -1.0}, ["tol"]),
    ({"jobs": 0}, ["jobs"]), ({"amplitude": float("nan")}, ["amplitude"]),
    ({"steps_per_period": 2, "tol": 0.0, "amplitude": -1.0}, ["amplitude", "steps_per_period", "tol"]),
])
def test_sweep_settings_out_of_range_are_refused(fmus, kwargs, names):
    with pytest.raises(ParameterError) as exc:
        sweep(fmus["PassiveQuarterCar"], [1.0], **kwargs)
    assert sorted(v.name for v in exc.value.violations) == names        # every problem at once
    for v in exc.value.violations:
        assert v.rule == SETTINGS[v.name][0].text and str(v).startswith(f"{v.name} = ")


def test_the_minimum_steps_per_period_keeps_the_stated_accuracy(fmus):
    """At the smallest accepted N the quarter-car and the strut stay within 0.5 % of the closed form."""
    N = S.MIN_STEPS_PER_PERIOD
    for name in ("BPRQuarterCar", "FAVStrut"):
        r = sweep(fmus[name], [0.3, 3.0, 20.0], steps_per_period=N, jobs=1)
        assert np.all(np.isfinite(r.response)) and np.max(r.complex_deviation) < 0.005
        assert np.all(r.complex_deviation <= r.error_estimate)
    with pytest.raises(ParameterError, match=f"an integer >= {N}"):
        sweep(fmus["BPRQuarterCar"], [1.0], steps_per_period=N - 1, jobs=1)


def test_simulate_settings(fmus):
    fmu = fmus["PassiveQuarterCar"]
    for kw in ({"duration": 0.0}, {"duration": 1.0, "step": 0.0}, {"duration": 1.0, "step": -1e-3},
               {"duration": 1.0, "max_subdivisions": -1}):
        with pytest.raises(ParameterError):
            fmu.simulate(Sine(0.01, 1.0), **kw)


def test_a_duration_that_cannot_fit_is_refused_before_allocating(fmus):
    """--duration 1e9 tried to allocate 745 GiB; now a ParameterError stating the limit, at once."""
    with pytest.raises(ParameterError) as exc:
        fmus["PassiveQuarterCar"].simulate(Sine(0.01, 1.0), 1e9, step=1e-3)
    (v,) = exc.value.violations
    assert v.name == "duration" and v.unit == "s" and "at most" in v.rule and "GiB" in v.rule


# =========================================================================== runs that fail part way
def test_a_run_that_fails_part_way_carries_its_partial_trajectory(fmus):
    """The stroke limit at about 0.97 s: the rows up to the failure, same dtype as a full result, and the time."""
    fmu = fmus["FAVQuarterCar"]
    road = Pothole(depth=0.09, length=2.0, speed=5.0)
    with pytest.raises(FMUError) as exc:
        fmu.simulate(road, 3.0, start_values={"linearized": False, "resistance": 3})
    e = exc.value
    full = fmu.simulate(Sine(0.001, 1.0), 0.01)
    assert e.partial is not None and e.partial.dtype == full.dtype and len(e.partial) > 50
    assert 0.5 < e.failed_at < 3.0 and e.partial["time"][-1] == pytest.approx(e.failed_at)
    assert np.all(np.isfinite(e.partial["z"])) and "stroke" in e.log_text
    # the step that failed, from its start (failed_at) to its end: "failed at t = 0.0 s" read as the time the
    # FMU named, which is the step's end
    step = e.partial["time"][1] - e.partial["time"][0]
    assert (f"the run failed in the step from t = {e.failed_at:.12g} s to {e.failed_at + step:.12g} s; "
            f"{len(e.partial)} of ") in str(e)


def test_a_discarded_step_restores_the_saved_state_before_stepping_again(fmus, monkeypatch):
    """FMI 2.0: after fmi2Discard the master restores a state (fmi2SetFMUstate) before the next fmi2DoStep."""
    fmu = fmus["PassiveQuarterCar"]
    real_run, real_set = FMUInstance.run_steps, FMUInstance.set_state
    events = []

    def flaky(self, t0, h, inputs, names_in, names_out):
        events.append("run")
        if h > 0.015 and t0 <= 0.1 < t0 + h * len(inputs) - 1e-12:
            k = int((0.1 - t0) / h + 1e-9)
            done = real_run(self, t0, h, inputs[:k], names_in, names_out) if k else np.empty((0, len(names_out)))
            exc = FMUDiscard(self.name, "fmi2DoStep", 2, [], "test")
            exc.completed, exc.partial, exc.failed_at = k, done, self.time
            events.append("discard")
            raise exc
        return real_run(self, t0, h, inputs, names_in, names_out)

    def recording_set(self, saved):
        events.append("restore")
        return real_set(self, saved)

    monkeypatch.setattr(FMUInstance, "run_steps", flaky)
    monkeypatch.setattr(FMUInstance, "set_state", recording_set)
    data = fmu.simulate(Sine(0.01, 1.0), 0.5, step=0.02, engine="python")   # the restore is the Python path's
    i = events.index("discard")
    assert events[i + 1] == "restore"                   # restored before any further step
    monkeypatch.undo()
    ref = fmu.simulate(Sine(0.01, 1.0), 0.5, step=0.02)
    assert np.allclose(data["z"], ref["z"], rtol=1e-3, atol=1e-7)


def test_do_step_gets_the_running_time_exactly(fmus):
    """fmi2DoStep's currentCommunicationPoint is the FMU's own time (the sum of the steps), not t0 + k h."""
    fmu = fmus["PassiveQuarterCar"]
    fmu.initialize()
    seen = []
    real = fmu._fast["step"]
    fmu._fast["step"] = lambda c, t, h, flag: seen.append(t) or real(c, t, h, flag)
    try:
        h = 0.1
        fmu.run_steps(fmu.time, h, np.zeros((10, 2)), ["u", "du"], ["z"])
        fmu.run_steps(fmu.time, h, np.zeros((5, 2)), ["u", "du"], ["z"])
    finally:
        fmu._fast["step"] = real
    running = [0.0]
    for _ in range(14):
        running.append(running[-1] + h)
    assert seen == running and fmu.time == running[-1] + h
    assert any(a != k * h for k, a in enumerate(seen))    # what t0 + k h would have given differs


# =========================================================================== files
def test_write_csv_is_atomic_and_keeps_a_comment_in_its_sidecar(tmp_path, monkeypatch):
    p = tmp_path / "r.csv"
    p.write_text("earlier result\n")
    data = np.zeros(3, dtype=[("time", float), ("z", float)])
    import airsusp_fmu.host.tables as T

    def failing(fh, *a, **k):
        fh.write("0,0\n")
        raise OSError("disk full")
    monkeypatch.setattr(T.np, "savetxt", failing)
    with pytest.raises(OSError):
        write_csv(data, p)
    assert p.read_text() == "earlier result\n" and list(tmp_path.iterdir()) == [p]   # intact, no leftovers
    monkeypatch.undo()
    write_csv(data, p, comment="partial: stopped at t = 0.97 s\nsecond line")
    lines = p.read_text().splitlines()
    assert lines[0] == "time,z" and len(lines) == 4                     # no comment line before the header
    doc = json.loads((tmp_path / "r.csv.json").read_text())
    assert doc["comment"] == "partial: stopped at t = 0.97 s\nsecond line" and doc["csv"] == "r.csv"


def test_sweep_result_to_csv_is_atomic(fmus, tmp_path, monkeypatch):
    r = sweep(fmus["PassiveQuarterCar"], [1.0], jobs=1)
    p = tmp_path / "s.csv"
    p.write_text("keep\n")
    import airsusp_fmu.host.tables as T
    monkeypatch.setattr(T.np, "savetxt", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        r.to_csv(p)
    assert p.read_text() == "keep\n"


def test_a_corrupt_fmu_is_named(tmp_path):
    bad = tmp_path / "Broken.fmu"
    bad.write_bytes(b"not a zip archive")
    with pytest.raises(CorruptFMUError, match="Broken.fmu"):
        FMU(bad)


def test_a_folder_or_no_path_given_as_an_fmu_is_said_to_be_what_it_is(tmp_path):
    # a folder was "an FMU file that does not exist", None a TypeError from os.fspath
    from airsusp_fmu.host.locate import FMUNotFoundError
    with pytest.raises(FMUNotFoundError, match=r"is a folder, not an FMU file \(a .fmu archive\); a folder of built "
                                               r"FMUs is given as fmu_dir"):
        FMU(tmp_path)
    with pytest.raises(TypeError, match=r"fmu = None: a path to a .fmu file or the model identifier"):
        FMU(None)


# =========================================================================== messages
def test_an_unknown_output_is_said_to_be_no_output(fmus):
    fmu = fmus["BPRQuarterCar"]
    with pytest.raises(UnknownOutputError) as exc:
        fmu.simulate(Sine(0.01, 1.0), 0.1, outputs=["z", "bogus"])
    text = str(exc.value)
    assert isinstance(exc.value, ParameterError) and exc.value.names == ["bogus"]
    assert text.startswith("bogus is not an output of BPRQuarterCar; its outputs are ")
    assert all(o in text for o in fmu.outputs) and "None" not in text


def test_a_road_of_ones_own_that_returns_no_finite_number_per_time_is_named(fmus):
    # a NaN was blamed on the start values ("u = nan m refused by the FMU"), a wrong length failed inside numpy;
    # a constant (one number for every time) is a road like any other
    import numpy as np
    from airsusp_fmu.physics import InputError

    class Road:
        def __init__(self, u):
            self._u = u

        def u(self, t):
            return self._u(t)

        def du(self, t):
            return np.zeros_like(t)

    fmu = fmus["BPRQuarterCar"]
    with pytest.raises(InputError, match=r"^road u\(t = 0.051 s\) = nan m violates the rule: a finite number "
                                         r"\(50 of 101 times are not\)$"):
        fmu.simulate(Road(lambda t: np.where(t > 0.05, np.nan, 0.0)), 0.1, step=1e-3)
    with pytest.raises(TypeError, match=r"road u\(t\) on 101 times \[s\] returned no 101 numbers \[m\]"):
        fmu.simulate(Road(lambda t: np.zeros(3)), 0.1, step=1e-3)
    rest = fmu.simulate(Road(lambda t: 0.0), 0.1, step=1e-3)
    assert np.all(rest["u"] == 0.0) and np.all(np.isfinite(rest["z"]))


def test_the_plots_say_what_they_draw_when_given_something_else():
    # plot_sweep(None) raised AttributeError, plot_sweep([]) IndexError, plot_simulation(None) AttributeError
    from airsusp_fmu.sweeps.plots import plot_simulation, plot_sweep
    for given, shown in ((None, "one holding NoneType"), ([], "an empty list"), ([1.0], "one holding float")):
        with pytest.raises(TypeError, match=f"plot_sweep draws a SweepResult or a non-empty list of them .*, not "
                                            f"{shown}"):
            plot_sweep(given)
    with pytest.raises(TypeError, match=r"plot_simulation draws a simulation's result .*, not NoneType"):
        plot_simulation(None)


def test_outputs_are_one_name_or_a_list_of_names_each_named_once(fmus):
    # a text was read letter by letter ("zv" gave z and v), a name given twice failed inside numpy after the run
    fmu = fmus["BPRQuarterCar"]
    assert fmu.simulate(Sine(0.01, 1.0), 0.02, outputs="z").dtype.names == ("time", "u", "du", "z")
    with pytest.raises(UnknownOutputError, match="^zv is not an output of BPRQuarterCar"):
        fmu.simulate(Sine(0.01, 1.0), 0.02, outputs="zv")
    with pytest.raises(ParameterError, match=r"outputs = 'z' violates the rule: each output named once \(here 3 "
                                             r"times\)") as exc:
        fmu.simulate(Sine(0.01, 1.0), 0.02, outputs=["z", "v", "z", "z"])
    assert len(exc.value.violations) == 1
    with pytest.raises(ParameterError, match="outputs = 5 violates the rule: an output's name or a list of them"):
        fmu.simulate(Sine(0.01, 1.0), 0.02, outputs=5)
    with pytest.raises(UnknownOutputError, match="^1 is not an output"):
        fmu.simulate(Sine(0.01, 1.0), 0.02, outputs=[1])


def test_a_failed_sweep_names_the_fmu_the_frequency_and_the_fmu_message(fmu_paths):
    task = SweepTask(fmu_paths["BPRQuarterCar"], [1.0, 1.5], amplitude=0.5)     # 0.5 m: beyond the stroke
    for jobs in (1, 2):
        with pytest.raises(FMUError) as exc:
            run_sweeps([task, SweepTask(fmu_paths["PassiveQuarterCar"], [1.0])], jobs=jobs)
        text = str(exc.value)
        assert "BPRQuarterCar" in text and re.search(r"sweep at 1(\.5)? Hz", text) and "semi-stroke" in text
        assert "chunk" not in text and "batch unit" not in text


def test_an_open_fmu_is_used_not_reopened(fmus, monkeypatch):
    fmu = fmus["PassiveQuarterCar"]
    opened = []
    real = FMUInstance.__init__
    monkeypatch.setattr(FMUInstance, "__init__", lambda self, *a, **k: opened.append(a) or real(self, *a, **k))
    r = sweep(fmu, [0.5, 1.0, 2.0, 4.0], jobs=2)
    assert opened == [] and r.fmu == "PassiveQuarterCar"


# =========================================================================== units, stiffness, plots
def test_magnitude_units_and_the_strut_stiffness(fmus):
    q = sweep(fmus["BPRQuarterCar"], [1.0], jobs=1)
    assert q.magnitude_unit == "1"
    f = [0.01, 0.02]
    plain = sweep(fmus["BPRStrut"], f, jobs=1)
    K = sweep(fmus["BPRStrut"], f, jobs=1, stiffness=True)
    assert plain.magnitude_unit == K.magnitude_unit == "N/m" and K.quantity == "dynamic stiffness K = -F_dyn/x"
    assert np.abs(np.abs(plain.phase_deg[0]) - 180.0) < 10.0      # F_dyn/x near -180 deg at low frequency
    assert np.abs(K.phase_deg[0]) < 10.0                          # K = -F_dyn/x near 0 deg
    assert np.allclose(K.response, -plain.response, rtol=0, atol=0)
    assert np.allclose(K.analytic, -plain.analytic) and np.max(K.complex_deviation) < 5e-3
    assert K.to_csv.__func__ is plain.to_csv.__func__
    with pytest.raises(ParameterError, match="stiffness"):
        sweep(fmus["BPRQuarterCar"], [1.0], jobs=1, stiffness=True)


def test_plot_legend_and_axis_say_what_is_drawn(fmus):
    from airsusp_fmu.sweeps.plots import plot_sweep
    r = sweep(fmus["FAVStrut"], [0.5, 2.0], jobs=1)
    fig = plot_sweep(r)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("FMU points" in t for t in labels) and any("closed form" in t for t in labels)
    assert "[N/m]" in ax.get_ylabel()
    assert plot_sweep(sweep(fmus["FAVQuarterCar"], [1.0], jobs=1)).axes[0].get_ylabel() == "|z/u| [1]"
    k = sweep(fmus["FAVStrut"], [0.5], jobs=1, stiffness=True)
    assert plot_sweep(k, db=True).axes[0].get_ylabel() == "|K| [dB re 1 N/m]"


def test_plot_options_are_checked_and_name_what_they_may_be(fmus):
    """plot_sweep(r, x="khz") drew in rad/s without a word and plot_simulation(data, columns=["nope"]) raised
    numpy's "no field of name nope": now one ParameterError names every bad option with the allowed values
    (the frequency axes; the result's columns), before anything is drawn."""
    from airsusp_fmu.sweeps.plots import plot_simulation, plot_sweep
    r = sweep(fmus["PassiveQuarterCar"], [1.0], jobs=1)
    with pytest.raises(ParameterError, match=r"^plot_sweep: x = 'khz' violates the rule: one of 'hz', 'rad/s'"):
        plot_sweep(r, x="khz")
    with pytest.raises(ParameterError) as ei:
        plot_sweep(r, db="False", title=3, fig=object())
    assert [v.name for v in ei.value.violations] == ["db", "title", "fig"]
    assert plot_sweep(r, x="rad/s").axes[-1].get_xlabel() == "angular frequency [rad/s]"
    data = fmus["PassiveQuarterCar"].simulate(Sine(0.01, 1.0), 0.05, step=0.01)
    there = ", ".join(n for n in data.dtype.names if n != "time")
    with pytest.raises(ParameterError, match=re.escape(f"plot_simulation: columns = 'nope' violates the rule: a "
                                                       f"column of the result: {there}")):
        plot_simulation(data, columns=["nope"])
    with pytest.raises(ParameterError) as ei:
        plot_simulation(data, columns=["z", "z", 1], units=["m"])
    assert {str(v) for v in ei.value.violations} >= {"columns = 'z' violates the rule: each column once",
                                                     f"columns = 1 violates the rule: a column of the result: {there}"}
    with pytest.raises(ParameterError, match=r"columns = \[\] violates the rule: a column's name or a non-empty"):
        plot_simulation(data, columns=[])
    assert len(plot_simulation(data, columns="z").axes) == 1           # one name: one panel, not one per letter


# =========================================================================== a plain script
@pytest.mark.parametrize("how", ["script", "module", "command"])
def test_sweep_with_its_defaults_works_without_a_main_guard(fmu_paths, tmp_path, how):
    """The default is a spawn pool; a main module without ``if __name__ == "__main__":`` crashed with
    BrokenProcessPool (a script, ``python -m``); ``python -c`` stands for an interactive session."""
    code = textwrap.dedent(f"""
        from airsusp_fmu.sweeps.sweep import sweep
        r = sweep({str(fmu_paths["PassiveQuarterCar"])!r}, [0.5, 1.0, 2.0, 4.0])
        print("RESULT", r.frequency_hz.size, bool(r.converged.all()))
    """)
    (tmp_path / "plain.py").write_text(code)
    argv = {"script": [str(tmp_path / "plain.py")], "module": ["-m", "plain"], "command": ["-c", code]}[how]
    res = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("RESULT 4 True") == 1                 # the workers did not run the main module again
    assert "BrokenProcessPool" not in res.stderr and "bootstrapping" not in res.stderr


# =========================================================================== the paper's figures
def test_the_paper_rebuilds_a_stale_fmu(fmu_paths, tmp_path):
    """reproduce() goes through resolve_fmu: a BPRStrut built from other sources is rebuilt, not run."""
    import json
    import zipfile
    from airsusp_fmu.export.build import STAMP, is_current
    from airsusp_fmu.paper import reproduce
    folder = tmp_path / "fmus"
    folder.mkdir()
    stale = folder / "BPRStrut.fmu"
    with zipfile.ZipFile(fmu_paths["BPRStrut"]) as zin, zipfile.ZipFile(stale, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, json.dumps({"source_hash": "old"}) if item.filename == STAMP else data)
    assert not is_current(stale)
    rep = reproduce(tmp_path / "out", fmu_dir=folder, jobs=1, points=2, figures=["4", 4], progress=False)
    assert is_current(stale) and rep.figures[0].points == 2 and rep.figures[0].max_deviation < 5e-3
    assert len(rep.figures) == 1          # a figure asked for twice was made and reported twice


def test_a_discarded_multisine_restarts_finer(fmus, monkeypatch):
    """fmi2Discard in a multisine run: the run starts again from fmi2Reset with twice the steps per period."""
    from airsusp_fmu.closed_forms.one_mass import transmissibility
    from airsusp_fmu.physics import PassiveParams
    fmu = fmus["PassiveQuarterCar"]
    real = FMUInstance.run_steps
    steps = []

    def coarse_fails(self, t0, h, inputs, names_in, names_out):
        steps.append(h)
        if h > 1.0 / (4.0 * 100):                       # fewer than 100 steps per period of the 4 Hz line
            exc = FMUDiscard(self.name, "fmi2DoStep", 2, [], "test")
            exc.completed, exc.partial = 0, np.empty((0, len(names_out)))
            raise exc
        return real(self, t0, h, inputs, names_in, names_out)

    monkeypatch.setattr(FMUInstance, "run_steps", coarse_fails)
    r = sweep(fmu, [1.0, 2.0, 4.0], method="multisine", jobs=1)
    assert r.steps_per_period[-1] >= 128 and np.all(r.converged)
    ref = transmissibility(PassiveParams(), r.omega_rad_s)
    assert np.max(np.abs(r.response - ref) / np.abs(ref)) < 2e-4


def test_an_fmu_that_exists_but_does_not_fit_has_its_own_error(fmu_paths, tmp_path):
    """Not found and unsuitable are two errors: a model-exchange-only FMU asked for co-simulation is an
    UnsupportedFMUError (without an interface asked, the driver opens it as Model Exchange)."""
    import zipfile
    from airsusp_fmu.host.fmu import FMUNotFoundError, UnsupportedFMUError
    me = tmp_path / "ModelExchangeOnly.fmu"
    with zipfile.ZipFile(fmu_paths["PassiveQuarterCar"]) as zin, zipfile.ZipFile(me, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb"<CoSimulation [^>]*?(modelIdentifier=\"\w+\")[^>]*/>", rb"<ModelExchange \1/>", data)
            zout.writestr(item, data)
    with pytest.raises(UnsupportedFMUError, match="co-simulation") as exc:
        FMU(me, interface="cs")
    assert not isinstance(exc.value, FMUNotFoundError) and "\n" not in str(exc.value)
    with FMU(me) as opened:
        assert opened.interface == "me"
    with pytest.raises(FMUNotFoundError):
        FMU(tmp_path / "Missing.fmu")


# =========================================================================== what the API refuses, every problem at once
def test_sweep_names_every_bad_setting_at_once(fmus):
    # jobs was checked alone before the task's settings: three problems, one error listing all three
    with pytest.raises(ParameterError) as exc:
        sweep(fmus["BPRQuarterCar"], [1.0], tol=0, jobs=0, steps_per_period=3)
    assert sorted(v.name for v in exc.value.violations) == ["jobs", "steps_per_period", "tol"]
    assert "3 invalid parameters" in str(exc.value)


def test_simulate_names_every_bad_setting_at_once(fmus):
    with pytest.raises(ParameterError) as exc:
        fmus["BPRQuarterCar"].simulate(Sine(0.01, 1.0), -1.0, step=0.0, max_subdivisions=-1)
    assert sorted(v.name for v in exc.value.violations) == ["duration", "max_subdivisions", "step"]


@pytest.mark.parametrize("road, shown", [(lambda t: 0.01 * np.sin(t), "the function <lambda>"),
                                         (np.zeros(100), "ndarray (shape (100,))")])
def test_a_road_that_is_not_a_road_is_a_type_error_naming_the_roads(fmus, road, shown):
    # a function or an array of samples gave AttributeError: 'function' object has no attribute 'check_inputs'
    from airsusp_fmu.host.simulation import ROAD_CLASSES
    with pytest.raises(TypeError) as exc:
        fmus["BPRQuarterCar"].simulate(road, duration=1.0)
    text = str(exc.value)
    assert shown in text and "u(t) [m] and du(t) [m/s]" in text
    assert all(name in text for name in ROAD_CLASSES) and {"Sine", "ISO8608Road", "CSVRoad"} <= set(ROAD_CLASSES)


def test_an_object_with_u_and_du_drives_like_the_road_it_equals(fmus):
    class Own:                                          # not a Road subclass: duck-typed, as documented
        def u(self, t):
            return Sine(0.01, 1.0).u(t)

        def du(self, t):
            return Sine(0.01, 1.0).du(t)
    fmu = fmus["BPRQuarterCar"]
    a, b = fmu.simulate(Own(), 0.5, step=1e-3), fmu.simulate(Sine(0.01, 1.0), 0.5, step=1e-3)
    assert np.array_equal(a["z"], b["z"])


def test_a_boolean_output_is_refused_for_a_sweep_naming_its_type(fmus):
    # lift_off was swept as 0/1 samples and gave magnitude 0
    with pytest.raises(ParameterError) as exc:
        sweep(fmus["BPRQuarterCar2"], [1.0], output="lift_off", jobs=1)
    text = str(exc.value)
    assert "output = 'lift_off'" in text and "a Real output" in text and "Boolean" in text
    assert "F_tyre" in text and "lift_off," not in text      # the Real outputs listed, not the Boolean


def test_an_fmu_without_road_inputs_is_refused_by_simulate_and_sweep(body_fmu):
    # the body's inputs are a force F [N] and its rate: it was driven with the road as a force (x/F = 1.25e7 at
    # 0.1 Hz, the body falling 4.9 m/s); now refused, naming its inputs and what the driver feeds
    from airsusp_fmu.host.fmu import UnsupportedFMUError
    with FMU(body_fmu) as fmu:
        for run in (lambda: fmu.simulate(Sine(0.01, 1.0), 1.0), lambda: sweep(fmu, [0.1], jobs=1)):
            with pytest.raises(UnsupportedFMUError) as exc:
                run()
            text = str(exc.value)
            assert text.startswith("SprungBody: cannot be driven by a road: its inputs are F [N], dF [N/s]")
            assert "u [m], du [m/s]" in text and "x [m], dx [m/s]" in text
