"""The command line's files: outputs checked before any work, written atomically, partial runs marked.

Also the inputs that used to end in a traceback (an empty road CSV, a corrupt
``.fmu``, a run too long for memory, a wrong dask address): one line, exit 2.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from airsusp_fmu.cli.main import main
from tools import require_module

pytestmark = pytest.mark.fmu

SINE = "sine:amplitude=0.01,frequency=1"
#: FAV with the nonlinear ISO 6358 orifice over a deep pothole: the stroke passes h_S = 0.1 m at t = 0.97 s
POTHOLE = ["--set", "linearized=false", "--set", "resistance=3", "--road", "pothole:depth=0.09,length=2,speed=5",
           "--duration", "3"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


class WorkStarted(Exception):
    """Raised by a stand-in for the simulation, sweep, paper or build: the check came too late."""


@pytest.fixture
def no_work(monkeypatch):
    """Make every kind of work fail loudly, so a test sees whether a check ran before it."""
    import airsusp_fmu.export.build
    import airsusp_fmu.paper
    import airsusp_fmu.sweeps.sweep
    from airsusp_fmu.host.fmu import FMU

    def work(*args, **kwargs):
        raise WorkStarted("the run started before its output was checked")
    monkeypatch.setattr(FMU, "simulate", work)
    monkeypatch.setattr(airsusp_fmu.sweeps.sweep, "sweep", work)
    monkeypatch.setattr(airsusp_fmu.paper, "reproduce", work)
    monkeypatch.setattr(airsusp_fmu.export.build, "build_all", work)


# =========================================================================== outputs checked before any work
def _bad_outputs(tmp_path, fmu_paths):
    afile = tmp_path / "afile"
    afile.write_text("a file, not a folder\n")
    folder = tmp_path / "folder"
    folder.mkdir()
    return {"proc": ("/proc/x.csv", "cannot be written"), "under a file": (afile / "x.csv", "not a folder"),
            "folder": (folder, "folder"), "fmu": (fmu_paths["BPRQuarterCar"], "FMU")}


@pytest.mark.parametrize("case", ["proc", "under a file", "folder", "fmu"])
@pytest.mark.parametrize("command, option", [("simulate", "--out"), ("simulate", "--plot"), ("sweep", "--out"),
                                             ("sweep", "--plot")])
def test_unwritable_output_is_one_line_before_any_work(capsys, tmp_path, fmu_paths, no_work, command, option,
                                                       case):
    path, needle = _bad_outputs(tmp_path, fmu_paths)[case]
    argv = [command, fmu_paths["PassiveQuarterCar"]]
    argv += ["--road", SINE, "--duration", "1"] if command == "simulate" else ["--n", "2", "--jobs", "1"]
    argv += ["--out", tmp_path / "ok.csv", "--plot", path] if option == "--plot" else ["--out", path]
    code, _, err = run(capsys, *argv)
    line = one_line(err)
    assert code == 2 and line.startswith(f"airsusp-fmu {command}: error: {option} ") and needle in line
    assert not (tmp_path / "ok.csv").exists()


@pytest.mark.parametrize("case", ["proc", "under a file"])
@pytest.mark.parametrize("command", ["paper", "build"])
def test_unwritable_output_folder_is_one_line_before_any_work(capsys, tmp_path, fmu_paths, no_work, command, case):
    path, _ = _bad_outputs(tmp_path, fmu_paths)[case]
    code, _, err = run(capsys, command, "--out", Path(path).parent if case == "proc" else path)
    line = one_line(err)
    assert code == 2 and line.startswith(f"airsusp-fmu {command}: error: --out ")


def test_an_fmu_is_never_overwritten(capsys, tmp_path, fmu_paths, no_work):
    fmu = tmp_path / "BPRQuarterCar.fmu"
    shutil.copy(fmu_paths["BPRQuarterCar"], fmu)
    before = fmu.read_bytes()
    code, _, err = run(capsys, "sweep", fmu, "--n", "2", "--jobs", "1", "--out", fmu)
    assert code == 2 and "FMU" in one_line(err) and fmu.read_bytes() == before


def test_the_road_csv_and_the_set_file_are_never_overwritten(capsys, tmp_path, fmu_paths, no_work):
    road = tmp_path / "r.csv"
    road.write_text("time,u\n0,0\n0.5,0.01\n1,0\n")
    code, _, err = run(capsys, "simulate", fmu_paths["BPRQuarterCar"], "--road", f"csv:path={road}", "--out", road)
    assert code == 2 and "one of this run's inputs" in one_line(err)
    assert road.read_text() == "time,u\n0,0\n0.5,0.01\n1,0\n"
    values = tmp_path / "values.txt"
    values.write_text("R = 2e7\n")
    for command, extra in (("simulate", ["--road", SINE, "--duration", "1"]), ("sweep", ["--n", "2"])):
        code, _, err = run(capsys, command, fmu_paths["BPRQuarterCar"], *extra, "--set-file", values,
                           "--out", values)
        assert code == 2 and "one of this run's inputs" in one_line(err), command
        assert values.read_text() == "R = 2e7\n"


def test_plot_and_out_may_not_be_the_same_file(capsys, tmp_path, fmu_paths, no_work):
    same = tmp_path / "x.csv"
    code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "1",
                       "--out", same, "--plot", same)
    assert code == 2 and "same file" in one_line(err)


@pytest.mark.parametrize("plot", ["x.txt", "x"])
def test_a_plot_format_matplotlib_cannot_write_is_refused_before_any_work(capsys, tmp_path, fmu_paths, no_work,
                                                                           plot):
    code, _, err = run(capsys, "sweep", fmu_paths["PassiveQuarterCar"], "--n", "2", "--out", tmp_path / "x.csv",
                       "--plot", tmp_path / plot)
    line = one_line(err)
    assert code == 2 and "--plot" in line and ".png" in line and ".svg" in line


# =========================================================================== atomic results
def test_a_failed_sweep_leaves_an_earlier_result_intact(capsys, tmp_path, fmu_paths):
    out = tmp_path / "s.csv"
    out.write_text("an earlier result\n")
    code, _, err = run(capsys, "sweep", fmu_paths["FAVQuarterCar"], "--set", "linearized=false", "--amplitude",
                       "0.08", "--fmin", "0.5", "--fmax", "2", "--n", "2", "--jobs", "1", "--out", out, "--quiet")
    assert code == 1 and "semi-stroke" in err                     # the FMU refused a step
    assert out.read_text() == "an earlier result\n"


def test_a_plot_that_fails_while_saving_leaves_an_earlier_plot_intact(capsys, tmp_path, fmu_paths, monkeypatch):
    from matplotlib.figure import Figure
    png = tmp_path / "sim.png"
    png.write_bytes(b"an earlier plot")

    def half_then_fail(self, target, *args, **kwargs):     # a disk that fills up half way through the PNG
        if hasattr(target, "write"):
            target.write(b"\x89PNG half")
        else:
            Path(target).write_bytes(b"\x89PNG half")
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(Figure, "savefig", half_then_fail)
    code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "0.5",
                       "--out", tmp_path / "sim.csv", "--plot", png, "--quiet")
    assert code == 1 and "No space left on device" in one_line(err)
    assert png.read_bytes() == b"an earlier plot"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []     # no temporary file left


def test_an_interrupted_write_leaves_an_earlier_result_intact(capsys, tmp_path, fmu_paths, monkeypatch):
    out = tmp_path / "s.csv"
    out.write_text("an earlier result\n")
    real = np.savetxt

    def interrupted(fname, X, *args, **kwargs):             # Ctrl-C half way through the rows
        real(fname, X[: len(X) // 2], *args, **kwargs)
        raise KeyboardInterrupt
    monkeypatch.setattr(np, "savetxt", interrupted)
    code, _, err = run(capsys, "sweep", fmu_paths["PassiveQuarterCar"], "--n", "4", "--jobs", "1", "--out", out,
                       "--quiet")
    assert code == 130 and "interrupted" in err
    assert out.read_text() == "an earlier result\n"
    assert [p.name for p in tmp_path.iterdir()] == ["s.csv"]                  # no temporary file left


# =========================================================================== a run that fails part way
def _read_partial(path):
    """The partial note of the sidecar, the CSV's header and rows (the CSV itself is plain: header, numbers)."""
    from airsusp_fmu.host.tables import read_sidecar
    lines = Path(path).read_text().splitlines()
    head = lines[0].split(",")
    data = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    return read_sidecar(path)["partial"], head, data


def test_a_simulation_that_fails_part_way_writes_what_it_has_marked_partial(capsys, tmp_path, fmu_paths):
    out = tmp_path / "p.csv"
    code, _, err = run(capsys, "simulate", fmu_paths["FAVQuarterCar"], *POTHOLE, "--out", out, "--quiet")
    assert code == 1
    first = err.splitlines()[0]
    assert "simulation failed" in first and f"marked partial in {out}.json" in first and str(out) in first
    assert "FMU log" in err and "stroke" in err                     # the FMU's own account follows
    partial, head, data = _read_partial(out)
    note = partial["note"]
    assert "t = 0.96 s" in note and "t = 0.97" in note and "stroke" in partial["reason"]
    assert 0.96 <= partial["stopped_at"] < 0.97
    assert head[:3] == ["time", "u", "du"] and "stroke" in head
    t = data[:, 0]
    assert t[0] == 0.0 and np.all(np.diff(t) > 0) and 0.9 <= t[-1] < 0.97
    stroke = data[:, head.index("stroke")]
    assert np.all(np.abs(stroke) <= 0.1) and np.max(np.abs(stroke)) > 0.05   # within h_S, heading for it


def test_partial_run_through_the_installed_command(tmp_path, fmu_paths):
    exe = shutil.which("airsusp-fmu") or str(Path(sys.executable).with_name("airsusp-fmu"))
    out = tmp_path / "p.csv"
    res = subprocess.run([exe, "simulate", str(fmu_paths["FAVQuarterCar"]), *POTHOLE, "--out", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 1 and "Traceback" not in res.stderr and "partial" in res.stderr
    assert out.read_text().startswith("time,u,du,") and '"partial": {' in Path(f"{out}.json").read_text()
    res = subprocess.run([exe, "sweep", str(fmu_paths["PassiveQuarterCar"]), "--out", "/proc/x.csv"],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1 and "--out" in res.stderr


# =========================================================================== former tracebacks
@pytest.mark.parametrize("content", ["", "time,u\n"], ids=["empty", "header only"])
def test_an_empty_road_csv_is_one_line(capsys, tmp_path, fmu_paths, content):
    road = tmp_path / "r.csv"
    road.write_text(content)
    code, _, err = run(capsys, "simulate", fmu_paths["BPRQuarterCar"], "--road", f"csv:path={road}",
                       "--duration", "1", "--out", tmp_path / "x.csv")
    assert code == 2 and "r.csv" in one_line(err)


@pytest.mark.parametrize("command", ["info", "simulate", "sweep"])
def test_a_corrupt_fmu_is_one_line_naming_it(capsys, tmp_path, command):
    bad = tmp_path / "Broken.fmu"
    bad.write_bytes(b"PK\x03\x04 not really a zip archive")
    extra = {"info": [], "simulate": ["--road", SINE, "--duration", "1", "--out", tmp_path / "x.csv"],
             "sweep": ["--n", "2", "--jobs", "1", "--out", tmp_path / "x.csv"]}[command]
    code, _, err = run(capsys, command, bad, *extra)
    assert code == 2 and "Broken.fmu" in one_line(err)


def test_a_duration_too_large_for_memory_is_refused_with_the_limit(capsys, tmp_path, fmu_paths):
    code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "1e9",
                       "--out", tmp_path / "x.csv")
    line = one_line(err)
    assert code == 2 and "duration" in line and "1e9" in line.replace("1000000000.0", "1e9")
    assert not (tmp_path / "x.csv").exists()


def test_a_wrong_dask_address_is_one_line(capsys, tmp_path, fmu_paths):
    require_module("distributed")
    code, _, err = run(capsys, "sweep", fmu_paths["PassiveQuarterCar"], "--n", "2", "--dask", "notanaddress",
                       "--out", tmp_path / "x.csv")
    assert code == 2 and "--dask" in one_line(err) and "notanaddress" in err


# =========================================================================== the one exit-code table
@pytest.mark.parametrize("exc, code", [
    (ValueError("a plain bad value"), 2), (MemoryError(), 2), (OSError(28, "No space left on device"), 1),
])
def test_error_kinds_map_to_exit_codes(capsys, exc, code):
    from airsusp_fmu.cli.common import report
    assert report(exc, "sweep") == code
    assert capsys.readouterr().err.startswith("airsusp-fmu sweep: ")


def test_a_closed_stdout_is_no_traceback(capsys, monkeypatch):
    """``airsusp-fmu info X | head -1``: the reader left; no traceback, no message, exit 1."""
    import airsusp_fmu.cli.simulate as cli

    def reader_gone(args):
        raise BrokenPipeError(32, "Broken pipe")
    monkeypatch.setattr(cli, "cmd_info", reader_gone)
    code, _, err = run(capsys, "info", "BPRQuarterCar")
    assert code == 1 and err == ""


def test_an_unexpected_exception_is_not_hidden():
    from airsusp_fmu.cli.common import report
    assert report(RuntimeError("a bug"), "sweep") is None       # main re-raises it: a bug keeps its traceback
