"""Every FMU of each kind in real importers, each reproducing fmpy's trajectory of the same road.

The road is the Cross-Check road (:func:`airsusp_fmu.compliance.crosscheck.input_table`: a 20 mm cosine bump on a
5 mm, 1.5 Hz sine, 0 to 2 s at 1 ms, with its exact rate), set at every communication point. "To 1e-9
relative" means: for each output, max |host - fmpy| <= 1e-9 max |fmpy| over the run. fmusim and the FMU
Compliance Checker are C hosts: the pythonfmu kind runs in them with libpython preloaded (LD_PRELOAD),
the native kind without. A host that is not installed skips its test with the reason.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from airsusp_fmu.compliance import check
from airsusp_fmu.compliance import crosscheck as xc
from fmu_kinds import CASES, fmu_of
from tools import require_module, require_tool

pytestmark = pytest.mark.fmu

REL = 1e-9
_FMPY = {}


def _names(path):
    info = check.load(path)
    return info, [v.name for v in info.of("input", "Real")], [v.name for v in info.of("output", "Real")]


def fmpy_run(path):
    """``(inputs table, outputs at every communication point)`` from fmpy.simulate_fmu (cached per FMU)."""
    if path not in _FMPY:
        from fmpy import simulate_fmu
        info, ins, outs = _names(path)
        table = xc.input_table(ins)
        signals = np.array([tuple(r) for r in table], dtype=[("time", float)] + [(n, float) for n in ins])
        res = simulate_fmu(str(path), start_time=0.0, stop_time=xc.STOP, output_interval=xc.STEP, input=signals,
                           output=outs)
        assert np.allclose(res["time"], table[:, 0], rtol=0, atol=1e-9)
        _FMPY[path] = table, np.column_stack([res[n] for n in outs])
    return _FMPY[path]


def assert_same(host, ref, what):
    """Every output column of ``host`` equals ``ref`` to REL of the column's largest magnitude."""
    assert host.shape == ref.shape, (what, host.shape, ref.shape)
    scale = np.maximum(np.max(np.abs(ref), axis=0), np.finfo(float).tiny)
    rel = np.max(np.abs(host - ref), axis=0) / scale
    assert np.all(rel <= REL), f"{what}: worst {rel.max():.3g} relative"
    assert np.max(np.abs(ref)) > 0


@pytest.mark.parametrize("kind,name", CASES)
def test_fmpy_validates_and_equals_the_driver(fmu_paths, kind, name):
    from fmpy.validation import validate_fmu
    path = fmu_of(fmu_paths, kind, name)
    assert validate_fmu(str(path)) == []
    table, ref = fmpy_run(path)
    names, rows = xc.reference(path, table)  # the package's own driver, independent of simulate_fmu
    assert_same(rows[:, 1:], ref, f"driver vs fmpy, {kind} {name}")


@pytest.mark.parametrize("kind,name", CASES)
def test_libcosimpy(fmu_paths, kind, name):
    require_module("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    log_output_level(CosimLogLevel.ERROR)
    path = fmu_of(fmu_paths, kind, name)
    table, ref = fmpy_run(path)
    info, ins, outs = _names(path)
    vr = {v.name: v.vr for v in info.variables}
    ex = CosimExecution.from_step_size(step_size=int(round(xc.STEP * 1e9)))
    slave = ex.add_local_slave(CosimLocalSlave(fmu_path=str(path), instance_name="car"))
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    ex.add_manipulator(manipulator)
    rows = []
    for k in range(len(table) - 1):
        manipulator.slave_real_values(slave, [vr[n] for n in ins], [float(x) for x in table[k, 1:]])
        assert ex.step()
        rows.append(observer.last_real_values(slave, [vr[n] for n in outs]))
    assert_same(np.array(rows), ref[1:], f"libcosimpy, {kind} {name}")


@pytest.mark.parametrize("kind,name", CASES)
def test_ecospy(fmu_paths, kind, name):
    require_tool("libtbb.so.12")  # without it ecospy's engine does not load
    ecospy = require_module("ecospy")
    path = fmu_of(fmu_paths, kind, name)
    table, ref = fmpy_run(path)
    info, ins, outs = _names(path)
    structure = ecospy.EcosSimulationStructure()
    structure.add_model("car", str(path))
    sim = ecospy.EcosSimulation(structure=structure, step_size=xc.STEP)
    try:
        sim.init()
        rows = []
        for k in range(len(table) - 1):
            for n, x in zip(ins, table[k, 1:]):
                sim.set_real(f"car::{n}", float(x))
            sim.step()
            rows.append([sim.get_real(f"car::{n}") for n in outs])
    finally:
        sim.terminate()
        sim.free()
    assert_same(np.array(rows), ref[1:], f"ecospy, {kind} {name}")


@pytest.mark.parametrize("kind,name", CASES)
def test_fmusim_with_a_csv_road(fmu_paths, kind, name, tmp_path):
    exe = require_tool("fmusim")
    path = fmu_of(fmu_paths, kind, name)
    table, ref = fmpy_run(path)
    info, ins, outs = _names(path)
    xc.write_csv(tmp_path / "road.csv", ["time"] + ins, table)
    env = check.host_environment(info.generation_tool)
    assert ("LD_PRELOAD" in env) == (kind == "python") or "LD_PRELOAD" in os.environ
    res = subprocess.run([exe, "--interface-type", "cs", "--stop-time", repr(xc.STOP), "--output-interval",
                          repr(xc.STEP), "--input-file", str(tmp_path / "road.csv"), "--output-file",
                          str(tmp_path / "out.csv"), str(path)], capture_output=True, text=True, env=env,
                         timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    names, rows = xc.read_csv(tmp_path / "out.csv")
    assert_same(rows[:, [names.index(n) for n in outs]], ref, f"fmusim, {kind} {name}")


@pytest.mark.parametrize("kind,name", CASES)
def test_compliance_checker_0_warnings_0_errors(fmu_paths, kind, name, tmp_path):
    exe = require_tool("fmuCheck")
    path = fmu_of(fmu_paths, kind, name)
    table, ref = fmpy_run(path)
    info, ins, outs = _names(path)
    xc.write_csv(tmp_path / "road.csv", ["time"] + ins, table)
    # -k cs: the native FMUs declare Model Exchange too, and without it the checker runs both into one file
    code, warnings, errors, text = check.run_fmucheck(info, exe, tmp_path, tmp_path / "road.csv", xc.STOP, xc.STEP,
                                                      "cs")
    assert (code, warnings, errors) == (0, 0, 0), text[-2000:]
    names, rows = xc.read_csv(tmp_path / "fmucheck_out.csv")
    assert_same(rows[:, [names.index(n) for n in outs]], ref, f"fmuCheck, {kind} {name}")


#: fmutool's command (``fmutool -input FMU -check``, its console script's function) on each FMU given, in one
#: process: a run of the console script per FMU cost 0.6 s, most of it the interpreter's start and imports
_FMUTOOL = r"""
import sys, traceback
from fmu_manipulation_toolbox.cli.fmutool import fmutool
for path in sys.argv[1:]:
    print("=== " + path, flush=True)
    sys.argv = ["fmutool", "-input", path, "-check"]
    try:
        code = fmutool()
    except SystemExit as stop:
        code = stop.code
    except Exception:
        traceback.print_exc(file=sys.stdout)
        code = "exception"
    print(f"=== exit {code or 0}", flush=True)
"""


def _fmutool_exe() -> str:
    # its console script, beside this interpreter when the environment is not activated
    exe = shutil.which("fmutool") or shutil.which("fmutool", path=str(Path(sys.executable).parent))
    assert exe, "fmu-manipulation-toolbox is installed without its fmutool command"
    return exe


@pytest.fixture(scope="module")
def fmutool_reports(fmu_paths):
    """``{FMU path: (exit code, what fmutool printed)}`` for every FMU of each kind (one process)."""
    require_module("fmu_manipulation_toolbox")
    _fmutool_exe()
    paths = [str(fmu_of(fmu_paths, kind, name)) for kind, name in CASES]
    res = subprocess.run([sys.executable, "-c", _FMUTOOL, *paths], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, timeout=600)   # one stream: each FMU's lines stay between its markers
    assert res.returncode == 0, res.stdout[-4000:]
    reports, path, lines = {}, None, []
    for line in res.stdout.splitlines():
        if line.startswith("=== exit ") and path is not None:
            reports[path] = (line[len("=== exit "):], "\n".join(lines))
            path, lines = None, []
        elif line.startswith("=== "):
            path, lines = line[4:], []
        else:
            lines.append(line)
    assert sorted(reports) == sorted(paths), res.stdout[-2000:]
    return reports


def _assert_no_error(code, text):
    assert code == "0", text
    assert "No semantic error" in text and "compliant with FMI-2.0" in text, text
    assert "ERROR" not in text.upper().replace("NO SEMANTIC ERROR", ""), text


@pytest.mark.parametrize("kind,name", CASES)
def test_fmutool_check_reports_no_error(fmutool_reports, fmu_paths, kind, name):
    _assert_no_error(*fmutool_reports[str(fmu_of(fmu_paths, kind, name))])


def test_the_fmutool_command_checks_an_fmu(fmu_paths):
    # the console script itself, as a user runs it, on one FMU of each kind
    require_module("fmu_manipulation_toolbox")
    for kind, name in (CASES[0], CASES[-1]):
        res = subprocess.run([_fmutool_exe(), "-input", str(fmu_of(fmu_paths, kind, name)), "-check"],
                             capture_output=True, text=True, timeout=120)
        _assert_no_error(str(res.returncode), res.stdout + res.stderr)
