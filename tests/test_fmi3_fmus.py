"""The FMI 3.0 native FMUs (``<build>/fmi3/<Name>.fmu``) against their FMI 2.0 twins and in the hosts.

The FMI 3.0 FMU of a model must be the FMI 2.0 native FMU in FMI 3.0 terms: the same variables (names,
value references, units, start values, ranges, descriptions), the same trajectories through fmpy at the
same steps (to 1e-12 of each output's largest magnitude; both run one C engine, so the difference seen
is 0), the same messages with the FMI 3.0 names. Hosts: fmpy (validate: 0 problems; FMU3Slave through
simulate_fmu), fmusim, a C master (tests/c_host/master3.c) for x86_64-linux, for x86_64-windows under
Wine and for aarch64-linux under qemu-user (equal to x86_64 within 1e-12), and fmpy's CMake build of
``sources/`` from ``buildDescription.xml``.
"""
from __future__ import annotations

import ctypes
import math
import os
import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from airsusp_fmu.catalog import FMU_NAMES
from airsusp_fmu.export.native import WIN64_CC, native_path
from airsusp_fmu.export.native3 import AARCH64_CC
from fmi3_raw import DISCARD, ERROR, OK, Raw3
from tools import require_tool

pytestmark = pytest.mark.fmu

HERE = Path(__file__).resolve().parent
#: FMI 2.0 variable type -> FMI 3.0 (fmpy's names)
TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def road(name, duration=1.0, h=1e-3):
    """A 2 cm cosine bump over [0.2, 0.4] s, then a 1 cm, 1.5 Hz sine [m] (strut: x, dx), with its rate."""
    t = np.round(np.arange(0.0, duration + h / 2, h), 12)
    bump = np.where((t >= 0.2) & (t <= 0.4), 0.01 * (1.0 - np.cos(2.0 * np.pi * (t - 0.2) / 0.2)), 0.0)
    u = bump + np.where(t >= 0.6, 0.01 * np.sin(2.0 * np.pi * 1.5 * (t - 0.6)), 0.0)
    du = np.append(np.diff(u) / h, 0.0)
    inputs = ("x", "dx") if "Strut" in name else ("u", "du")
    return np.array(list(zip(t, u, du)), dtype=[("time", float), (inputs[0], float), (inputs[1], float)])


# ---------------------------------------------------------------------- the archive and its interface
@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmpy_validate_is_clean(fmi3_paths, name):
    assert validate_fmu(str(fmi3_paths[name])) == []


@pytest.mark.parametrize("name", FMU_NAMES)
def test_interface_is_the_fmi2_fmus(fmu_dir, fmi3_paths, name):
    md2 = read_model_description(str(native_path(fmu_dir, name)))
    md3 = read_model_description(str(fmi3_paths[name]))
    assert (md3.fmiVersion, md3.modelExchange.modelIdentifier, md3.coSimulation.modelIdentifier) == ("3.0", name,
                                                                                                    name)
    with zipfile.ZipFile(fmi3_paths[name]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert root.get("instantiationToken").startswith("{") and root.get("guid") is None
    v3 = {v.name: v for v in md3.modelVariables}
    assert v3.pop("time").causality == "independent"
    for indicator in [n for n in v3 if n.startswith("event_indicator_")]:  # FMI 3.0's (test_fmi3_model_exchange)
        assert v3.pop(indicator).causality == "local"
    assert list(v3) == [v.name for v in md2.modelVariables]
    for v in md2.modelVariables:
        w = v3[v.name]
        assert (w.valueReference, w.type, w.causality, w.variability, w.unit, w.displayUnit, w.start, w.min,
                w.max, w.description) == (v.valueReference, TYPES[v.type], v.causality, v.variability, v.unit,
                                          v.displayUnit, v.start, v.min, v.max, v.description), v.name
    assert len({v.valueReference for v in md3.modelVariables}) == len(md3.modelVariables)  # unique across types
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs]
    assert [u.variable.name for u in md3.initialUnknowns] == [u.variable.name for u in md2.initialUnknowns]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_archive_carries_every_platform_with_a_compiler_and_its_sources(fmi3_paths, name):
    with zipfile.ZipFile(fmi3_paths[name]) as z:
        names = set(z.namelist())
        description = ET.fromstring(z.read("sources/buildDescription.xml"))
        page = z.read("documentation/index.html").decode()
    assert f"binaries/x86_64-linux/{name}.so" in names
    if shutil.which(WIN64_CC):
        assert f"binaries/x86_64-windows/{name}.dll" in names
    if shutil.which(AARCH64_CC):
        assert f"binaries/aarch64-linux/{name}.so" in names
    # the page speaks FMI 3.0 (its functions, its icon's place) and no FMI 2.0 name is left in it
    assert "fmi3DoStep" in page and "fmi2" not in page and "FMI 2.0 co-simulation" not in page
    assert "<img src='../terminalsAndIcons/icon.png'" in page and "terminalsAndIcons/icon.png" in names
    files = [f.get("name") for f in description.iterfind("BuildConfiguration/SourceFileSet/SourceFile")]
    assert files[0] == "fmi3_cs.c" and all(f"sources/{f}" in names for f in files)
    for header in ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h", "fmi3_state_machine.h",
                   "fmi2_cs.c", "airsusp_interface.h"):
        assert f"sources/{header}" in names


@pytest.mark.parametrize("compiler", ["gcc", "clang", WIN64_CC, AARCH64_CC])
def test_the_fmi3_layer_compiles_without_a_warning(fmi3_paths, tmp_path, compiler):
    cc = require_tool(compiler)
    with zipfile.ZipFile(fmi3_paths["BPRQuarterCar2"]) as z:
        z.extractall(tmp_path, [n for n in z.namelist() if n.startswith("sources/")])
    res = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2", "-c", "-I",
                          str(tmp_path / "sources"), str(tmp_path / "sources" / "fmi3_cs.c"), "-o",
                          str(tmp_path / "fmi3_cs.o")], capture_output=True, text=True)
    assert res.returncode == 0 and not res.stderr.strip(), res.stderr


# ---------------------------------------------------------------------- trajectories
def _start(md2):
    """Run the nonlinear model where the FMU has both (the linearized one is the default of some)."""
    return {"linearized": False} if any(v.name == "linearized" for v in md2.modelVariables) else {}


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmpy_runs_the_fmi3_fmu_as_the_fmi2_one(fmu_dir, fmi3_paths, name):
    fmi2 = native_path(fmu_dir, name)
    md2 = read_model_description(str(fmi2))
    outs = [v.name for v in md2.modelVariables if v.causality == "output"]
    kw = dict(start_values=_start(md2), output_interval=1e-3, stop_time=1.0, input=road(name), output=outs)
    a = simulate_fmu(str(fmi2), **kw)
    b = simulate_fmu(str(fmi3_paths[name]), **kw)
    assert len(a) == len(b) == 1001
    for k in outs:
        x, y = a[k].astype(float), b[k].astype(float)
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(x)), k
    assert np.max(np.abs(a[outs[0]])) > 0


def _write_csv(path, table):
    with open(path, "w") as f:
        f.write(",".join(table.dtype.names) + "\n")
        for row in table:
            f.write(",".join(repr(float(v)) for v in row) + "\n")


@pytest.mark.parametrize("name", ["BPRQuarterCar2", "FAVStrut"])
def test_fmusim_runs_the_fmi3_fmu_as_fmpy(fmi3_paths, tmp_path, name):
    fmusim = require_tool("fmusim")
    path, table = fmi3_paths[name], road(name, duration=2.0)
    _write_csv(tmp_path / "in.csv", table)
    res = subprocess.run([fmusim, "--interface-type", "cs", "--stop-time", "2", "--output-interval", "1e-3",
                          "--input-file", str(tmp_path / "in.csv"), "--output-file", str(tmp_path / "out.csv"),
                          str(path)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    out = np.genfromtxt(tmp_path / "out.csv", delimiter=",", names=True)
    ref = simulate_fmu(str(path), output_interval=1e-3, stop_time=2.0, input=table)
    col = "F" if "Strut" in name else "z"
    n = min(len(out), len(ref))
    assert n >= 2000
    assert np.allclose(out["time"][:n], ref["time"][:n], rtol=0, atol=1e-9)
    assert np.max(np.abs(out[col][:n] - ref[col][:n])) <= 1e-12 * np.max(np.abs(ref[col][:n]))


# ---------------------------------------------------------------------- messages
@pytest.fixture(scope="module")
def strut3(fmi3_paths, tmp_path_factory):
    return Path(extract(str(fmi3_paths["FAVStrut"]), unzipdir=str(tmp_path_factory.mktemp("fmi3_strut"))))


def test_messages_are_the_fmi2_ones_in_fmi3_names(strut3):
    f = Raw3(strut3)
    assert f.set_float64(h_S=float("nan")) == ERROR
    assert f.last() == "h_S = nan m violates the rule: a finite number"
    assert f.call("Reset") == OK and f.enter() == OK and f.call("ExitInitializationMode") == OK
    assert f.do_step(1.0, 1e-3)[0] == ERROR
    assert f.last() == ("fmi3DoStep: currentCommunicationPoint = 1.0 s is not the instance's time 0.0 s (they may "
                        "differ by 1e-09 s of rounding); to go back, restore a state saved at that time with "
                        "fmi3SetFMUState")
    assert f.do_step(0.0, 1e-3)[0] == ERROR
    assert f.last() == ("fmi3DoStep: not allowed in state error (allowed in: stepMode); after fmi3Error restore a "
                        "state saved before it with fmi3SetFMUState, or call fmi3Reset")
    assert f.get_values("Float64", [f.vr["linearized"]])[0] == ERROR
    assert f.last().startswith(f"fmi3GetFloat64: {f.vr['linearized']} (linearized) is a Boolean, not a Float64")
    assert f.get_values("Float32", [0])[0] == ERROR
    assert f.last() == "fmi3GetFloat32: this FMU has no Float32 variable (valueReferences[0] = 0)"
    f.free()


def test_instantiation_refuses_another_token_and_event_mode(strut3):
    own = read_model_description(str(strut3)).instantiationToken
    for kw, text in ((dict(token="{not-its-token}"), 'FAVStrut was given instantiationToken = "{not-its-token}", '
                      f'which is not its own instantiationToken "{own}" (the instantiationToken of its '
                      "modelDescription.xml)"),
                     (dict(event_mode=True), "eventModeUsed = true")):
        f = Raw3(strut3, **kw)
        assert f.instance is None
        assert f.messages[-1][0] == ERROR and text in f.last(), f.messages
    f = Raw3(strut3)
    assert f.instance is not None and f.enter() == OK and f.call("ExitInitializationMode") == OK
    status, event, terminate, early, last = f.do_step(0.0, 0.01)
    assert (status, event, terminate, early, last) == (OK, False, False, False, 0.01)
    assert f.get_values("Float64", [f.vr["time"]]) == (OK, [0.01])
    assert f.set_float64(time=1.0) == ERROR and "time" in f.last()
    assert f.get_values("Boolean", [f.vr["time"]])[0] == ERROR
    assert f.last() == f"fmi3GetBoolean: {f.vr['time']} (time) is a Float64, not a Boolean"
    f.free()


def test_a_percent_of_a_hosts_string_reaches_an_fmi3_host_as_given(strut3):
    # an FMI 3.0 logger takes the message as text, not as a format: the FMI 2.0 engine's doubled '%' is undone
    f = Raw3(strut3)
    categories = (ctypes.c_char_p * 1)(b"my%cat%%d")
    assert f.call("SetDebugLogging", ctypes.c_bool(True), ctypes.c_size_t(1), categories) == ERROR
    assert f.last().startswith('fmi3SetDebugLogging: categories[0] = "my%cat%%d" is not a log category'), f.last()
    f.free()


def test_a_discarded_step_leaves_step_discarded_until_a_state_is_restored(strut3):
    # the FMI 2.0 contract test's case (tests/test_fmi_contract.py): the nonlinear FAV strut with R = 300
    # Pa.s/kg needs about 65000 sub-steps for 0.4 s, above the 50000 a step may take; 0.2 s halves complete
    f = Raw3(strut3)
    assert f.set_values("Boolean", [f.vr["linearized"]], [False]) == OK
    assert f.set_values("Int32", [f.vr["resistance"]], [1]) == OK and f.set_float64(R=300.0) == OK
    assert f.enter() == OK and f.call("ExitInitializationMode") == OK
    assert f.set_float64(x=0.0, dx=0.05) == OK
    status, before = f.get_state()
    assert status == OK
    assert f.do_step(0.0, 0.4) == (DISCARD, False, False, False, 0.0)  # lastSuccessfulTime: the step's start
    assert "retry with a smaller communication step" in f.last()
    assert f.do_step(0.0, 0.2)[0] == ERROR
    assert f.last().startswith("fmi3DoStep: not allowed in state stepDiscarded (allowed in: stepMode); after "
                               "fmi3Discard restore a state saved before the step with fmi3SetFMUState")
    assert f.set_state(before) == OK
    assert f.do_step(0.0, 0.2) == (OK, False, False, False, 0.2)
    assert f.do_step(0.2, 0.2) == (OK, False, False, False, 0.4)
    assert f.free_state(before) == OK
    f.free()


# ---------------------------------------------------------------------- the C master on three platforms
def _master_args(unzipped, name="BPRQuarterCar2"):
    md = read_model_description(str(unzipped))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return [name, md.instantiationToken, *(str(vr[k]) for k in ("u", "du", "R", "linearized", "z", "F", "P_S",
                                                               "z_u", "F_tyre"))]


def _parse(stdout):
    return {k: float(v) for k, v in (line.split(" ", 1) for line in stdout.splitlines())}


@pytest.fixture(scope="module")
def car3(fmi3_paths, tmp_path_factory):
    return Path(extract(str(fmi3_paths["BPRQuarterCar2"]), unzipdir=str(tmp_path_factory.mktemp("fmi3_car"))))


@pytest.fixture(scope="module")
def x86_64_run(car3, tmp_path_factory):
    exe = tmp_path_factory.mktemp("master3") / "master3"
    subprocess.run([shutil.which("gcc") or "cc", "-O1", "-o", str(exe), str(HERE / "c_host" / "master3.c"), "-ldl",
                    "-lm"], check=True)
    res = subprocess.run([str(exe), str(car3), *_master_args(car3)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    return _parse(res.stdout)


def _same_run(other, reference):
    assert other["bad_R_status"] == reference["bad_R_status"] == 3
    keys = [k for k in reference if k.startswith("y")]
    assert len(keys) == 50 and set(keys) <= set(other) and other["last"] == reference["last"] == 2.0
    for i in range(5):
        scale = max(abs(reference[k]) for k in keys if k.startswith(f"y{i}@"))
        for k in (k for k in keys if k.startswith(f"y{i}@")):
            assert abs(other[k] - reference[k]) <= 1e-12 * scale, k


def test_x86_64_linux_master_gives_fmpys_trajectory(car3, x86_64_run):
    kw = dict(start_values={"linearized": False}, output_interval=0.002, stop_time=2.0, output=["z"])
    t = np.round(np.arange(0.0, 2.0 + 1e-3, 0.002), 12)
    u = 1e-3 * np.sin(8.8 * t)
    du = np.append(np.diff(u) / 0.002, 0.0)
    table = np.array(list(zip(t, u, du)), dtype=[("time", float), ("u", float), ("du", float)])
    ref = simulate_fmu(str(car3), input=table, **kw)
    scale = np.max(np.abs(ref["z"]))
    for k in range(100, 1001, 100):
        assert abs(x86_64_run[f"y0@{k}"] - ref["z"][k]) <= 1e-12 * scale, k


def test_aarch64_linux_binary_under_qemu_equals_x86_64(car3, x86_64_run, tmp_path):
    cc, qemu = require_tool(AARCH64_CC), require_tool("qemu-aarch64")
    require_tool("libc6-dev-arm64-cross")
    exe = tmp_path / "master3-aarch64"
    subprocess.run([cc, "-O1", "-o", str(exe), str(HERE / "c_host" / "master3.c"), "-ldl", "-lm"], check=True)
    res = subprocess.run([qemu, "-L", "/usr/aarch64-linux-gnu", str(exe), str(car3), *_master_args(car3)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    _same_run(_parse(res.stdout), x86_64_run)


def test_x86_64_windows_binary_under_wine_equals_x86_64_linux(car3, x86_64_run, tmp_path):
    cc, wine = require_tool(WIN64_CC), require_tool("wine")
    exe = tmp_path / "master3.exe"
    subprocess.run([cc, "-O1", "-o", str(exe), str(HERE / "c_host" / "master3.c")], check=True)
    env = dict(os.environ, WINEDEBUG="-all")
    subprocess.run([wine, "cmd", "/c", "exit"], env=env, capture_output=True, timeout=300)  # first start: slow
    res = subprocess.run([wine, str(exe), "Z:" + str(car3).replace("/", "\\"), *_master_args(car3)],
                         capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    _same_run(_parse(res.stdout), x86_64_run)


# ---------------------------------------------------------------------- another platform
def test_sources_build_from_the_build_description_into_a_working_fmu(fmi3_paths, tmp_path):
    require_tool("cmake")
    require_tool("make")
    from fmpy.build import build_platform_binary
    path = fmi3_paths["FAVQuarterCar"]
    unzipped = Path(extract(str(path), unzipdir=str(tmp_path / "src_fmu")))
    shutil.rmtree(unzipped / "binaries")
    (tmp_path / "cmake_build").mkdir()
    build_platform_binary(unzipped, build_dir=tmp_path / "cmake_build")
    assert (unzipped / "binaries" / "x86_64-linux" / "FAVQuarterCar.so").is_file()
    kw = dict(start_values={"linearized": False}, output_interval=1e-3, stop_time=1.0, input=road("FAVQuarterCar"))
    a = simulate_fmu(str(path), **kw)
    b = simulate_fmu(str(unzipped), **kw)
    for k in ("z", "F", "P_S", "P_A"):
        assert np.max(np.abs(a[k] - b[k])) <= 1e-12 * np.max(np.abs(a[k])), k
    assert not math.isnan(float(b["z"][-1]))


def test_a_build_without_the_cross_compilers_warns_that_it_leaves_their_binaries_out(tmp_path, monkeypatch):
    from airsusp_fmu.export import native, native3
    # compiler names no machine has stand for a machine without MinGW-w64 and the aarch64 cross compiler
    monkeypatch.setattr(native, "WIN64_CC", "x86_64-w64-mingw32-gcc-not-installed")
    monkeypatch.setattr(native3, "AARCH64_CC", "aarch64-linux-gnu-gcc-not-installed")
    with pytest.warns(native.MissingPlatformWarning) as caught:
        fmu = native3.build_fmi3(tmp_path, ["PassiveQuarterCar"], quiet=True)["PassiveQuarterCar"]  # validated
    assert [str(w.message) for w in caught] == [
        f"the FMI 3.0 FMUs have no {p} binary: {native3.CC_SOURCE[p]} not found; they remain valid FMUs for "
        f"x86_64-linux and carry their C sources for other platforms" for p in ("x86_64-windows", "aarch64-linux")]
    assert "aarch64-linux-gnu-gcc (Debian package gcc-aarch64-linux-gnu)" in str(caught[1].message)
    with zipfile.ZipFile(fmu) as z:
        assert [n for n in z.namelist() if n.startswith("binaries/")] == ["binaries/x86_64-linux/PassiveQuarterCar.so"]
