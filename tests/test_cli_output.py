"""What the command line writes: `-` for standard output, special files written through or refused, CSV that
pandas and numpy open with their defaults (metadata in a sidecar), one error prefix for every command, the
--step rule said aloud, road keys with units, warnings as one line, the ride's time history."""
from __future__ import annotations

import json
import os
import re
import stat
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest

from airsusp_fmu.cli.main import main
from airsusp_fmu.host.tables import read_sidecar

pytestmark = pytest.mark.fmu

SINE = "sine:amplitude=0.01,frequency=1"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def lines_of(err: str):
    return [ln for ln in err.splitlines() if ln.strip()]


def read_numpy(path):
    """numpy's reader with its defaults, the comma aside (a CSV)."""
    return np.genfromtxt(path, delimiter=",", names=True)


# =========================================================================== `-` is standard output
def test_simulate_out_dash_writes_the_csv_on_stdout_and_no_file(capsys, tmp_path, monkeypatch, fmu_paths):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "0.1",
                         "--step", "0.01", "--out", "-")
    assert code == 0, err
    rows = out.splitlines()
    assert rows[0].startswith("time,u,du,z") and len(rows) == 12                 # header, 11 rows, nothing else
    assert np.allclose([float(r.split(",")[0]) for r in rows[1:]], np.linspace(0, 0.1, 11))
    assert "wrote standard output" in err and list(tmp_path.iterdir()) == []     # no file named '-', no sidecar


def test_sweep_out_dash_writes_the_csv_on_stdout(capsys, tmp_path, monkeypatch, fmu_paths):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "sweep", fmu_paths["PassiveQuarterCar"], "--n", "2", "--jobs", "1", "--out", "-",
                         "--quiet")
    assert code == 0, err
    assert out.splitlines()[0] == "frequency_hz,omega_rad_s,magnitude,phase_deg,analytic_magnitude,analytic_phase_deg"
    assert len(out.splitlines()) == 3 and list(tmp_path.iterdir()) == []


# =========================================================================== special files
def test_simulate_into_a_fifo_writes_through_it(capsys, tmp_path, fmu_paths):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    box = {}

    def reader():
        with open(fifo) as fh:
            box["text"] = fh.read()
    thread = threading.Thread(target=reader, daemon=True)
    thread.start()
    code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "0.1",
                       "--step", "0.01", "--out", fifo, "--quiet")
    thread.join(30)
    assert code == 0, err
    assert box["text"].splitlines()[0].startswith("time,u,du") and len(box["text"].splitlines()) == 12
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and [p.name for p in tmp_path.iterdir()] == ["pipe"]


def test_simulate_onto_a_device_node_keeps_the_node(capsys, tmp_path, fmu_paths):
    null = tmp_path / "null"
    try:
        os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot make a device node here ({exc}); needs root or CAP_MKNOD")
    code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "0.1",
                       "--out", null, "--quiet")
    assert code == 0, err
    assert stat.S_ISCHR(os.lstat(null).st_mode) and [p.name for p in tmp_path.iterdir()] == ["null"]


def test_simulate_onto_a_socket_is_refused_before_any_run(capsys, tmp_path, monkeypatch, fmu_paths):
    import socket
    monkeypatch.chdir(tmp_path)
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind("sock")
        code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "0.1",
                           "--out", "sock")
    assert code == 2 and lines_of(err) == ["airsusp-fmu simulate: error: --out 'sock' cannot be written: it is a "
                                           "socket, not a regular file"]


def test_simulate_through_a_symlink_writes_its_target(capsys, tmp_path, fmu_paths):
    (tmp_path / "runs").mkdir()
    target = tmp_path / "runs" / "r1.csv"
    target.write_text("earlier\n")
    link = tmp_path / "latest.csv"
    link.symlink_to(target)
    code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "0.1",
                       "--out", link, "--quiet")
    assert code == 0, err
    assert link.is_symlink() and target.read_text().startswith("time,u,du")
    assert read_sidecar(link)["rows"] == len(read_numpy(target))              # the sidecar beside the link


# =========================================================================== CSV: default readers, sidecar
def _simulate_csv(capsys, tmp_path, fmu_paths):
    out = tmp_path / "s.csv"
    code, _, err = run(capsys, "simulate", fmu_paths["BPRQuarterCar"], "--road", SINE, "--duration", "0.5",
                       "--out", out, "--quiet")
    assert code == 0, err
    return out


def _partial_csv(capsys, tmp_path, fmu_paths):
    """FAV with the nonlinear orifice over a deep pothole: the stroke passes h_S at t = 0.97 s."""
    out = tmp_path / "p.csv"
    code, _, _ = run(capsys, "simulate", fmu_paths["FAVQuarterCar"], "--set", "linearized=false", "--set",
                     "resistance=3", "--road", "pothole:depth=0.09,length=2,speed=5", "--duration", "3",
                     "--out", out, "--quiet")
    assert code == 1
    return out


def _sweep_csv(capsys, tmp_path, fmu_paths):
    out = tmp_path / "w.csv"
    code, _, err = run(capsys, "sweep", fmu_paths["PassiveQuarterCar"], "--n", "3", "--jobs", "1", "--out", out,
                       "--quiet")
    assert code == 0, err
    return out


def _ride_csv(capsys, tmp_path, fmu_paths):
    out = tmp_path / "r.csv"
    code, _, err = run(capsys, "ride", fmu_paths["BPRQuarterCar2"], "--duration", "0.5", "--out", out, "--quiet")
    assert code == 0, err
    return out


CSV_MAKERS = {"simulate": _simulate_csv, "simulate partial": _partial_csv, "sweep": _sweep_csv,
              "ride": _ride_csv}


@pytest.mark.parametrize("case", list(CSV_MAKERS))
def test_csv_results_open_with_numpy_and_pandas_defaults(capsys, tmp_path, fmu_paths, case):
    out = CSV_MAKERS[case](capsys, tmp_path, fmu_paths)
    header = out.read_text().splitlines()[0].split(",")
    data = read_numpy(out)
    assert data.dtype.names == tuple(header) and len(data) > 2 and np.all(np.isfinite(data[header[0]]))
    side = read_sidecar(out)
    assert [c["name"] for c in side["columns"]] == header and side["rows"] == len(data)
    assert all(c["unit"] for c in side["columns"] if c["name"] != "lift_off"), side["columns"]
    try:
        import pandas as pd
    except ImportError:
        return                                              # numpy's reader made the point; pandas is optional
    frame = pd.read_csv(out)
    assert list(frame.columns) == header and len(frame) == len(data)
    assert np.allclose(frame.to_numpy(float), data.view((float, len(header))), rtol=0, atol=0)


def test_the_sidecar_says_units_fmu_road_step_and_where_a_run_stopped(capsys, tmp_path, fmu_paths):
    side = read_sidecar(_simulate_csv(capsys, tmp_path, fmu_paths))
    units = {c["name"]: c["unit"] for c in side["columns"]}
    assert units["time"] == "s" and units["u"] == "m" and units["du"] == "m/s" and units["P_S"] == "Pa"
    assert side["fmu"]["name"] == "BPRQuarterCar" and side["fmu"]["kind"] == "python"
    assert side["road_spec"] == SINE and side["duration"] == 0.5 and side["partial"] is None
    assert side["step"] == pytest.approx(read_numpy(tmp_path / "s.csv")["time"][1])
    partial = read_sidecar(_partial_csv(capsys, tmp_path, fmu_paths))["partial"]
    assert 0.96 <= partial["stopped_at"] < 0.97 and "stroke" in partial["reason"]
    # a run the FMU stops in its first step has one row, from which the step cannot be read: the sidecar still
    # says it (it had none)
    from fmu_kinds import fmu_of
    code, _, _ = run(capsys, "simulate", fmu_of(fmu_paths, "native", "PassiveQuarterCar"),
                     "--road", "sine:amplitude=10", "--duration", "1", "--step", "0.01", "--out", tmp_path / "f1.csv",
                     "--quiet")
    side = read_sidecar(tmp_path / "f1.csv")
    assert code == 1 and np.atleast_1d(read_numpy(tmp_path / "f1.csv")).size == 1 and side["step"] == 0.01, side


# =========================================================================== ride --out
def test_ride_out_is_the_history_the_metrics_were_measured_on(capsys, tmp_path, fmu_paths):
    """The metrics recomputed from the CSV (printed with 10 digits) match --json's to 1e-8."""
    from airsusp_fmu.ride.metrics import ride_metrics
    out, js = tmp_path / "h.csv", tmp_path / "m.json"
    code, _, err = run(capsys, "ride", fmu_paths["BPRQuarterCar"], "--duration", "2.5", "--out", out, "--json", js,
                       "--quiet")
    assert code == 0 and err == "", err       # 2.5 s: one period of Wk's 0.4 Hz band limit, no ShortRecordWarning
    data = read_numpy(out)
    assert {"time", "u", "du", "a", "stroke", "z", "F"} <= set(data.dtype.names)
    assert data["time"][0] == 0 and data["time"][-1] == pytest.approx(2.5)
    again = ride_metrics(data).to_json()
    metrics = json.loads(js.read_text())
    for key in ("a_w", "vdv", "stroke_rms", "stroke_max"):
        assert again[key] == pytest.approx(metrics[key], rel=1e-8), key
    assert read_sidecar(out)["command"] == "ride"


def test_ride_that_fails_writes_what_it_has_and_joins_the_log_in_one_line(capsys, tmp_path, fmu_paths):
    out = tmp_path / "h.csv"
    code, _, err = run(capsys, "ride", fmu_paths["BPRQuarterCar"], "--road-class", "H", "--speed", "30",
                       "--duration", "2", "--set", "linearized=false", "--out", out, "--quiet")
    assert code == 1
    (line,) = lines_of(err)
    assert line.startswith("airsusp-fmu ride: run failed: ") and "FMU log: [fmi2" in line and ":;" not in line
    assert "np.float64" not in line and f"marked partial in {out}.json" in line
    assert read_sidecar(out)["partial"]["stopped_at"] < 2 and len(read_numpy(out)) > 2


def test_ride_out_and_json_cannot_both_be_stdout(capsys, fmu_paths):
    code, out, err = run(capsys, "ride", fmu_paths["BPRQuarterCar2"], "--duration", "1", "--out", "-", "--json")
    assert code == 2 and out == "" and "both name standard output" in lines_of(err)[0]


# =========================================================================== one error prefix
def _bad_invocations(fmu_paths, tmp_path):
    fmu = str(fmu_paths["BPRQuarterCar"])
    afile = tmp_path / "afile"
    afile.write_text("")
    return {
        "build": ["build", "--out", str(afile)],
        "info": ["info", str(tmp_path / "missing.fmu")],
        "simulate": ["simulate", fmu, "--road", "wave", "--duration", "1", "--out", str(tmp_path / "x.csv")],
        "sweep": ["sweep", fmu, "--n", "0", "--out", str(tmp_path / "x.csv")],
        "paper": ["paper", "--out", str(afile)],
        "design": ["design", "--mass", "-3"],
        "check": ["check", str(tmp_path / "missing.fmu")],
        "cross-check": ["cross-check", "--out", str(afile)],
        "ride": ["ride", fmu, "--duration", "-1"],
        "compare": ["compare", "--speed", "0", "--out", str(tmp_path / "c")],
    }


SUBCOMMANDS = ["build", "info", "simulate", "sweep", "paper", "design", "check", "cross-check", "ride", "compare"]


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_every_command_prefixes_its_error_with_its_name(capsys, tmp_path, fmu_paths, command):
    code, _, err = run(capsys, *_bad_invocations(fmu_paths, tmp_path)[command])
    assert code == 2 and len(lines_of(err)) == 1, err
    assert lines_of(err)[0].startswith(f"airsusp-fmu {command}: error: "), err
    code, _, err = run(capsys, command, "--no-such-option")                 # argparse's own errors too
    assert code == 2 and lines_of(err)[0].startswith(f"airsusp-fmu {command}: error: "), err


def test_an_interrupt_names_the_command(capsys, monkeypatch):
    import airsusp_fmu.cli.simulate as cli_simulate

    def ctrl_c(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(cli_simulate, "cmd_info", ctrl_c)
    code, _, err = run(capsys, "info", "BPRQuarterCar")
    assert code == 130 and lines_of(err) == ["airsusp-fmu info: interrupted"]


# =========================================================================== --step, warnings
def test_a_step_that_does_not_divide_the_duration_is_said_with_both_values(capsys, tmp_path, fmu_paths):
    out = tmp_path / "s.csv"
    code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "1",
                       "--step", "0.3", "--out", out, "--quiet")
    assert code == 0
    assert lines_of(err) == ["airsusp-fmu simulate: warning: --step 0.3 s does not divide --duration 1 s: the run "
                             "steps 0.25 s (4 steps)"]
    assert np.allclose(read_numpy(out)["time"], [0, 0.25, 0.5, 0.75, 1.0])
    code, _, err = run(capsys, "simulate", fmu_paths["PassiveQuarterCar"], "--road", SINE, "--duration", "1",
                       "--step", "0.25", "--out", out, "--quiet")
    assert code == 0 and err == ""                                           # a step that divides: no word


def test_a_sweep_warning_is_one_prefixed_line_not_a_python_warning(capsys, tmp_path, fmu_paths):
    """Far above resonance the stepped sine does not settle to tol: the ConvergenceWarning, as one line."""
    code, _, err = run(capsys, "sweep", fmu_paths["BPRQuarterCar"], "--fmin", "1000", "--fmax", "1000", "--n", "1",
                       "--jobs", "1", "--out", tmp_path / "hf.csv", "--quiet")
    assert code == 1                                 # not settled and above the stated accuracy: a failed sweep
    *warned, failed = lines_of(err)
    assert warned and all(ln.startswith("airsusp-fmu sweep: warning: ") for ln in warned), err
    assert failed.startswith("airsusp-fmu sweep: failed: ") and "did not settle" in failed, err
    assert "did not settle" in err and "ConvergenceWarning" not in err and ".py:" not in err


def test_a_comparison_whose_runs_all_stopped_plots_without_a_legend_warning():
    from airsusp_fmu.ride.compare import Comparison, RideCase, RideRun, RoadSpec
    from airsusp_fmu.ride.plots import plot_comparison
    runs = tuple(RideRun(RideCase(s, f"{s}QuarterCar2", p, f, f), None, "stopped: stroke beyond h_S")
                 for s, p in (("BPR", "R"), ("FAV", "R"), ("passive", "zeta")) for f in (0.5, 1.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plot_comparison(Comparison(RoadSpec("H", 30.0, 50.0, 1), runs))


# =========================================================================== help: road keys, display units
def test_simulate_help_lists_every_road_key_with_its_unit(capsys):
    from airsusp_fmu.host.roads import ROAD_KINDS
    code, out, _ = run(capsys, "simulate", "--help")
    text = " ".join(out.split())
    assert code == 0
    for kind, (_, keys) in ROAD_KINDS.items():
        assert f" {kind}: " in text, kind
        for key, (_, _, unit) in keys.items():
            assert f"{key} [{' '.join(unit.split())}]" in text, (kind, key)
    assert "amplitude [m] = 0.01, frequency [Hz] = 1" in text and "speed [m/s] = 10" in text


def test_info_shows_each_variables_display_unit(capsys, fmu_paths):
    code, out, _ = run(capsys, "info", fmu_paths["BPRQuarterCar"])
    assert code == 0
    head = next(ln for ln in out.splitlines() if ln.startswith("name "))
    assert re.search(r"\bunit\s+display\b", head)
    rows = {ln.split()[0]: ln.split() for ln in out.splitlines()[4:] if ln.strip()}
    assert rows["z"][3:5] == ["m", "mm"] and rows["P_S"][3:5] == ["Pa", "bar"] and rows["T_D0"][3:5] == ["K", "degC"]
    assert rows["a"][3:5] == ["m/s2", "-"]                                   # no display unit declared


# =========================================================================== stale counts
def test_the_build_and_its_docs_say_what_the_catalog_makes(capsys):
    from airsusp_fmu.catalog import FMU_NAMES
    root = Path(__file__).resolve().parents[1]
    words = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8, "nine": 9,
             "ten": 10}
    files = [root / "build_fmus.py", root / "tests" / "conftest.py", *sorted((root / "airsusp_fmu" / "cli").glob("*.py"))]
    for f in files:
        for m in re.finditer(r"\b(one|two|three|four|five|six|seven|eight|nine|ten|\d+) (?:airsusp |suspension )?FMUs\b",
                             f.read_text()):
            n = words.get(m.group(1), None) or int(m.group(1))
            assert n == len(FMU_NAMES), f"{f.name}: {m.group(0)!r}, the catalog names {len(FMU_NAMES)}"
    code, out, _ = run(capsys, "build", "--help")
    assert code == 0 and f"default the {len(FMU_NAMES)} suspension FMUs" in " ".join(out.split())
