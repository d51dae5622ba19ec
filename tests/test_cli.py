"""The ``airsusp-fmu`` command line: every subcommand, CSV contents against the closed forms, exit codes."""
from __future__ import annotations

import csv
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from airsusp_fmu.closed_forms import one_mass
from airsusp_fmu.cli.main import main
from airsusp_fmu.physics import BPRParams, FAVParams, PassiveParams
from tools import require_module

pytestmark = pytest.mark.fmu

SUBCOMMANDS = ["build", "info", "simulate", "sweep", "paper", "design"]


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# =========================================================================== help, usage errors
def test_help_at_every_level(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and all(s in out for s in SUBCOMMANDS)
    for sub in SUBCOMMANDS:
        code, out, _ = run(capsys, sub, "--help")
        assert code == 0 and out.startswith(f"usage: airsusp-fmu {sub}"), sub


@pytest.mark.parametrize("argv, needle", [
    ([], "required: SUBCOMMAND"),
    (["sweep", "BPRQuarterCar"], "required: --out"),
    (["sweep", "NoSuchFMU", "--out", "x.csv"], "unknown FMU 'NoSuchFMU'"),
    (["sweep", "{fmu}", "--set", "Rr=1", "--out", "x.csv"], "valid names: M, A_S"),
    (["sweep", "{fmu}", "--set", "M=-5", "--out", "x.csv"], "M >= 0 kg"),
    (["sweep", "{fmu}", "--set", "M=-5", "--set", "R=-1", "--out", "x.csv"], "2 invalid parameters: M = -5"),
    (["sweep", "{fmu}", "--set", "R", "--out", "x.csv"], "expected NAME=VALUE"),
    (["sweep", "{fmu}", "--method", "chirp", "--out", "x.csv"], "invalid choice: 'chirp'"),
    (["sweep", "{fmu}", "--fmin", "-1", "--out", "x.csv"], "--fmin = -1 Hz violates the rule: finite and > 0"),
    (["sweep", "{fmu}", "--set", "M=300", "--jobs", "1", "--out", "x.csv"], "levelled"),  # refused at init
    (["sweep", "{fmu}", "--output", "bogus", "--out", "x.csv"], "bogus is not an output of BPRQuarterCar; its "
                                                                 "outputs are z, v, a, F, stroke"),
    (["simulate", "{fmu}", "--road", "sine", "--duration", "1", "--outputs", "z,v,z", "--out", "x.csv"],
     "--outputs: outputs of BPRQuarterCar: outputs = 'z' violates the rule: each output named once (here 2 times)"),
    (["simulate", "{fmu}", "--road", "stepped:amplitude=0.01", "--duration", "1", "--out", "x.csv"],
     "road stepped needs frequencies"),
    (["sweep", "{fmu}", "--stiffness", "--jobs", "1", "--out", "x.csv"], "only for a strut's F_dyn"),
    (["info", "BPRQuarterCar", "--fmu-dir", "{fmu}"], "is a file, not a folder of FMUs"),
    (["simulate", "{fmu}", "--road", "wave:a=1", "--duration", "1", "--out", "x.csv"], "road kind 'wave'"),
    (["simulate", "{fmu}", "--road", "sine", "--out", "x.csv"], "--duration is required"),
    (["simulate", "{fmu}", "--road", "sine", "--duration", "1", "--outputs", ",", "--out", "x.csv"],
     "--outputs ',' names no output"),
    (["paper", "--out", "{tmp}", "--figures", "6"], "figure numbers among 4, 5, 7"),
    (["sweep", "{fmu}", "--out", ""], "argument --out: an empty path names no file or folder"),   # it said '.'
    (["thermal", "--out", " "], "argument --out: an empty path names no file or folder"),
    (["design", "--mass", "-3"], "mass"),
])
def test_usage_errors_exit_2_with_one_line(capsys, fmu_paths, tmp_path, argv, needle):
    argv = [a.format(fmu=fmu_paths["BPRQuarterCar"], tmp=tmp_path) for a in argv]
    code, out, err = run(capsys, *argv)
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0], err
    if argv and argv[0] != "design":            # design words its own messages (airsusp_fmu.cli.design)
        assert lines[0].startswith("airsusp-fmu") and "error" in lines[0]


def test_simulation_failure_exits_1_with_the_fmu_log(capsys, fmu_paths, tmp_path):
    code, out, err = run(capsys, "simulate", fmu_paths["BPRQuarterCar"], "--road", "sine:amplitude=0.3,frequency=1",
                         "--duration", "2", "--out", tmp_path / "x.csv")
    assert code == 1
    assert "simulation failed" in err and "FMU log" in err and "semi-stroke" in err
    code, _, err = run(capsys, "sweep", fmu_paths["FAVQuarterCar"], "--set", "linearized=false", "--amplitude",
                       "0.08", "--n", "2", "--jobs", "1", "--out", tmp_path / "y.csv", "--quiet")
    assert code == 1 and "simulation failed" in err and "FMU log" in err and "semi-stroke" in err


# =========================================================================== subcommands
def test_build(capsys, tmp_path):
    code, out, _ = run(capsys, "build", "--out", tmp_path / "fmus", "--only", "PassiveQuarterCar")
    assert code == 0 and (tmp_path / "fmus" / "PassiveQuarterCar.fmu").is_file()
    assert "PassiveQuarterCar.fmu" in out
    # the default builds both FMI versions: FMI 2.0 (pythonfmu, native) and FMI 3.0 (native)
    for sub in ("native", "fmi3"):
        assert (tmp_path / "fmus" / sub / "PassiveQuarterCar.fmu").is_file(), sub
    code, _, err = run(capsys, "build", "--out", tmp_path / "py3", "--kind", "python", "--fmi", "3")
    assert code == 1 and "the pythonfmu FMUs are FMI 2.0 only" in err and not (tmp_path / "py3" / "fmi3").exists()


def test_info(capsys, fmu_paths):
    code, out, _ = run(capsys, "info", fmu_paths["FAVQuarterCar"])
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("FAVQuarterCar")
    header = next(ln for ln in lines if ln.startswith("name"))
    assert header.split()[:8] == ["name", "causality", "type", "unit", "display", "start", "min", "max"]
    v_a0 = next(ln for ln in lines if ln.startswith("V_A0 "))
    assert "parameter" in v_a0 and "m3" in v_a0 and "reservoir" in v_a0
    assert any(ln.startswith("z ") and "output" in ln for ln in lines)


def test_info_by_name_builds_into_the_folder(capsys, tmp_path):
    code, out, _ = run(capsys, "info", "PassiveQuarterCar", "--fmu-dir", tmp_path / "cache")
    assert code == 0 and (tmp_path / "cache" / "PassiveQuarterCar.fmu").is_file() and "omega_n" in out


def test_simulate(capsys, fmu_paths, tmp_path):
    out_csv, png = tmp_path / "sim.csv", tmp_path / "sim.png"
    code, out, _ = run(capsys, "simulate", fmu_paths["BPRQuarterCar"], "--road",
                       "iso8608:class=C,speed=20,length=40,seed=2", "--step", "0.002", "--set", "R=2e7",
                       "--out", out_csv, "--plot", png)
    assert code == 0 and png.stat().st_size > 10000
    head, data = read_csv(out_csv)
    assert head[:5] == ["time", "u", "du", "z", "v"] and "P_DA" in head
    assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(2.0) and len(data) == 1001
    stroke = data[:, head.index("stroke")]
    assert np.allclose(stroke, data[:, head.index("z")] - data[:, 1], atol=1e-12)


def test_simulate_strut_with_design_set_file(capsys, fmu_paths, tmp_path):
    js = tmp_path / "design.json"
    code, _, _ = run(capsys, "design", "--mass", "450", "--json", js)
    assert code == 0 and js.is_file()
    out_csv = tmp_path / "strut.csv"
    code, _, err = run(capsys, "simulate", fmu_paths["FAVStrut"], "--road", "chirp:amplitude=0.01,f0=0.5,f1=5,duration=3",
                       "--set-file", js, "--outputs", "F,F_dyn", "--out", out_csv, "--quiet")
    assert code == 0, err
    head, data = read_csv(out_csv)
    assert head == ["time", "x", "dx", "F", "F_dyn"]
    assert data[0, 3] == pytest.approx(450 * 9.81, rel=1e-9)        # the designed static force carries 450 kg


@pytest.mark.parametrize("name, cls", [("BPRQuarterCar", BPRParams), ("FAVQuarterCar", FAVParams),
                                       ("PassiveQuarterCar", PassiveParams)])
def test_sweep_csv_against_closed_form(capsys, fmu_paths, tmp_path, name, cls):
    out_csv = tmp_path / "s.csv"
    code, out, err = run(capsys, "sweep", fmu_paths[name], "--fmin", "0.2", "--fmax", "8", "--n", "6", "--jobs", "1",
                         "--out", out_csv, "--quiet")
    assert code == 0, err
    head, d = read_csv(out_csv)
    assert head == ["frequency_hz", "omega_rad_s", "magnitude", "phase_deg", "analytic_magnitude",
                    "analytic_phase_deg"]
    assert np.allclose(d[:, 0], np.geomspace(0.2, 8, 6)) and np.allclose(d[:, 1], 2 * np.pi * d[:, 0])
    Ha = one_mass.transmissibility(cls(), d[:, 1])                      # computed here, independently
    assert np.allclose(d[:, 4], np.abs(Ha), rtol=1e-9)
    assert np.max(np.abs(d[:, 2] - np.abs(Ha)) / np.abs(Ha)) < 0.005
    assert np.max(np.abs(d[:, 3] - np.degrees(np.unwrap(np.angle(Ha))))) < 0.5
    assert np.max(np.abs(d[:, 3] - d[:, 5])) < 0.5


def test_sweep_strut_multisine_plot_and_pool(capsys, fmu_paths, tmp_path):
    out_csv, png = tmp_path / "m.csv", tmp_path / "m.png"
    code, out, err = run(capsys, "sweep", fmu_paths["BPRStrut"], "--method", "multisine", "--fmin", "0.3",
                         "--fmax", "5", "--n", "6", "--out", out_csv, "--plot", png)
    assert code == 0 and png.is_file() and "largest deviation" in out
    head, m = read_csv(out_csv)
    Ha = one_mass.dynamic_stiffness(BPRParams(), m[:, 1])
    assert np.max(np.abs(m[:, 2] - np.abs(Ha)) / np.abs(Ha)) < 0.005
    # the stepped sine at the multisine's own frequencies, in a 2-process pool, agrees with it
    step_csv = tmp_path / "s.csv"
    freqs = m[:, 0]
    code, _, _ = run(capsys, "sweep", fmu_paths["BPRStrut"], "--fmin", freqs[0], "--fmax", freqs[-1], "--n", 2,
                     "--jobs", "2", "--out", step_csv, "--quiet")
    assert code == 0
    _, s = read_csv(step_csv)
    for row in s:
        j = int(np.argmin(np.abs(freqs - row[0])))
        assert abs(row[2] - m[j, 2]) / m[j, 2] < 1e-3 and abs(row[3] - m[j, 3]) < 0.05


def test_sweep_nonlinear_has_no_closed_form_columns(capsys, fmu_paths, tmp_path):
    out_csv = tmp_path / "nl.csv"
    code, _, _ = run(capsys, "sweep", fmu_paths["FAVQuarterCar"], "--set", "linearized=false", "--n", "2",
                     "--amplitude", "0.02", "--jobs", "1", "--out", out_csv, "--quiet")
    assert code == 0
    head, _ = read_csv(out_csv)
    assert head == ["frequency_hz", "omega_rad_s", "magnitude", "phase_deg"]


def test_sweep_on_a_dask_cluster(capsys, fmu_paths, tmp_path):
    distributed = require_module("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        out_csv = tmp_path / "d.csv"
        code, _, err = run(capsys, "sweep", fmu_paths["PassiveQuarterCar"], "--n", "4", "--dask",
                           cluster.scheduler_address, "--out", out_csv, "--quiet")
    assert code == 0, err
    head, d = read_csv(out_csv)
    Ha = one_mass.transmissibility(PassiveParams(), d[:, 1])
    assert np.max(np.abs(d[:, 2] - np.abs(Ha)) / np.abs(Ha)) < 0.005


def test_paper(capsys, fmu_paths, tmp_path):
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    for name, p in fmu_paths.items():
        if name != "FAVStrut":                      # one missing: paper builds it into the folder
            shutil.copy(p, fmus / p.name)
    out = tmp_path / "results"
    code, text, err = run(capsys, "paper", "--out", out, "--fmu-dir", fmus, "--points", "4", "--quiet")
    assert code == 0, err
    assert (fmus / "FAVStrut.fmu").is_file()
    for n in ("4", "5", "7", "9", "10", "11", "12", "13"):
        assert (out / f"fig{n}.png").stat().st_size > 10000
        head, _ = _read_paper_csv(out / f"fig{n}.csv")
        assert head[:2] == ["curve", "source"] and "analytic_magnitude" in head
    report = (out / "report.md").read_text()
    assert report.count("| [") == 8 and "largest magnitude deviation" in report
    head, rows = _read_paper_csv(out / "fig11.csv")
    fmu_rows = [r for r in rows if r[1] == "fmu"]
    dev = [abs(float(r[head.index("deviation")])) for r in fmu_rows]
    assert len(fmu_rows) == 12 and max(dev) < 0.005


def _read_paper_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_design_subcommand_is_dispatched(capsys):
    code, out, _ = run(capsys, "design", "--json")
    assert code == 0 and '"BPR"' in out and '"parameters"' in out


def test_console_script(fmu_paths, tmp_path):
    """The installed ``airsusp-fmu`` entry point runs the same main."""
    exe = shutil.which("airsusp-fmu") or str(Path(sys.executable).with_name("airsusp-fmu"))
    assert Path(exe).is_file(), "the console script is not installed: pip install -e ."
    res = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "simulate" in res.stdout
    out_csv = tmp_path / "c.csv"
    res = subprocess.run([exe, "sweep", str(fmu_paths["PassiveQuarterCar"]), "--n", "3", "--jobs", "1",
                          "--out", str(out_csv), "--quiet"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert out_csv.read_text().startswith("frequency_hz,omega_rad_s,magnitude,phase_deg,analytic_magnitude")
    res = subprocess.run([exe, "sweep", "Nope", "--out", str(out_csv)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("command", [["sweep", "--n", "3", "--out", "x.csv"], ["simulate", "--road", "sine",
                                                                                "--duration", "1", "--out", "x.csv"],
                                     ["ride", "--duration", "1"]])
def test_a_body_given_to_a_road_command_is_refused_before_it_is_built(capsys, tmp_path, command):
    # the usage error came after SprungBody was built into --fmu-dir: exit 2 had written a file
    argv = [command[0], "SprungBody", "--fmu-dir", str(tmp_path / "fmus"), "--kind", "native", *command[1:]]
    code, _, err = run(capsys, *argv)
    assert code == 2 and "SprungBody is driven by a force, not a road" in err, err
    assert not (tmp_path / "fmus").exists()
