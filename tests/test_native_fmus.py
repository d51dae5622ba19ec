"""The native FMUs against their pythonfmu twins, through the FMI 2.0 C API as a master calls it.

- the two modelDescriptions agree field by field (only GUID, generation tool, date and
  the native kind's SourceFiles differ);
- trajectories (a bump then a sine road; each resistance law; linearized and nonlinear;
  uniform and uneven steps) agree to 1e-11 (linearized) and 1e-8 (nonlinear) relative;
- one table of bad inputs gives the same statuses and the same messages on both kinds
  (numbers compared as numbers);
- FMU state get/set/serialize is bit-identical, reset, ten instances, the state machine,
  10,000 instantiate/free cycles without memory growth.
"""
from __future__ import annotations

import ctypes
import math
import os
import random
import re
import shutil
import subprocess
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description

from airsusp_fmu.catalog import FMU_NAMES
from airsusp_fmu.compliance.raw import ERROR, OK, WARNING, RawInstance
from airsusp_fmu.export import native as native_build
from airsusp_fmu.export import objects
from airsusp_fmu.export.native import WIN64_CC, native_path
from tools import require_tool

pytestmark = pytest.mark.fmu

QUARTER_CARS = ("BPRQuarterCar", "FAVQuarterCar", "PassiveQuarterCar")


def _raw(path, name="inst"):
    """A raw instance as a master without debug logging gets it; ``calls`` kept (status and messages per call)."""
    return RawInstance(path, name, logging=False, trace=True)


def _step(m, h, w=None, dw=None):
    """Set the value and rate inputs (when given), then fmi2DoStep by ``h`` from the instance's time."""
    if w is not None:
        names = [v.name for v in m.binary.variables if v.causality == "input"]
        status = m.set_real(**{names[0]: w, names[1]: dw})
        if status not in (OK, WARNING):
            return status
    return m.do_step(h)


def _real_outputs(m):
    return [v.name for v in m.binary.variables if v.causality == "output" and v.type == "Real"]


def _get(m, names=None):
    """The Real outputs (or ``names``) as read with fmi2GetReal, which must return fmi2OK."""
    status, values = m.get_reals(names or _real_outputs(m))
    assert status == OK, m.texts()
    return values


def _pair(fmu_dir, name):
    return fmu_dir / f"{name}.fmu", native_path(fmu_dir, name)


# ---------------------------------------------------------------------- the interface
def _strip_model_exchange(root):
    """Take out what the native kind adds for Model Exchange (checked in test_model_exchange.py): the element,
    the event indicator count, the local state and derivative variables, their ModelStructure entries."""
    root.attrib.pop("numberOfEventIndicators", None)
    me = root.find("ModelExchange")
    if me is not None:
        root.remove(me)
    variables = root.find("ModelVariables")
    local = [sv for sv in variables if sv.get("causality") == "local"]
    first = len(variables) - len(local) + 1  # the locals come last: indices from here on are Model Exchange's
    assert all(sv is variables[first - 1 + i] for i, sv in enumerate(local))
    for sv in local:
        variables.remove(sv)
    structure = root.find("ModelStructure")
    if structure.find("Derivatives") is not None:
        structure.remove(structure.find("Derivatives"))
    initial = structure.find("InitialUnknowns")
    for u in [u for u in initial if int(u.get("index")) >= first]:
        initial.remove(u)


def _md_fields(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    for key in ("guid", "generationTool", "generationDateAndTime"):
        root.attrib.pop(key)
    _strip_model_exchange(root)
    cs = root.find("CoSimulation")
    files = cs.find("SourceFiles")
    sources = [] if files is None else [f.get("name") for f in files]
    if files is not None:
        cs.remove(files)

    def walk(el, where):
        yield where, el.tag, dict(el.attrib), (el.text or "").strip()
        for i, child in enumerate(el):
            yield from walk(child, f"{where}/{child.tag}[{i}]")
    return list(walk(root, "fmiModelDescription")), sources


@pytest.mark.parametrize("name", FMU_NAMES)
def test_model_descriptions_agree_field_by_field(fmu_dir, name):
    py, native = _pair(fmu_dir, name)
    a, no_sources = _md_fields(py)
    b, sources = _md_fields(native)
    assert no_sources == []
    assert "fmi2_cs.c" in sources and "assemblies.c" in sources
    assert len(a) == len(b)
    for ea, eb in zip(a, b):
        assert ea == eb, f"{name}: {ea[0]} differs"
    # and only the GUID and the generation tool really differ
    ma, mb = read_model_description(str(py)), read_model_description(str(native))
    assert ma.guid != mb.guid and ma.generationTool != mb.generationTool


@pytest.mark.parametrize("name", FMU_NAMES)
def test_native_fmu_carries_linux64_and_its_sources(fmu_dir, name):
    with zipfile.ZipFile(native_path(fmu_dir, name)) as z:
        names = set(z.namelist())
    assert f"binaries/linux64/{name}.so" in names
    for f in ("fmi2_cs.c", "airsusp_interface.c", "airsusp_model.h", "airsusp_interface.h", "fmi2_state_machine.h",
              "fmi2Functions.h"):
        assert f"sources/{f}" in names


def test_an_fmu_with_more_variables_than_the_fmi_layer_has_room_for_is_refused(staged_slaves, monkeypatch):
    # the FMI layer, compiled once for every FMU, keeps a table by value reference of AIRSUSP_MAX_VARIABLES entries
    from airsusp_fmu.export.common import BuildError, load_slave
    slave = load_slave("BPRQuarterCar2", staged_slaves)
    assert native_build.max_variables() == 128
    assert "const airsusp_interface airsusp_this_fmu = {" in native_build.interface_source(slave, "{0}")
    monkeypatch.setattr(native_build, "max_variables", lambda: 20)
    with pytest.raises(BuildError, match=r"BPRQuarterCar2 has \d+ variables; the FMI layer has room for 20 "
                                         r"\(AIRSUSP_MAX_VARIABLES in airsusp_interface.h\)"):
        native_build.interface_source(slave, "{0}")


@pytest.mark.parametrize("name", FMU_NAMES)
def test_native_fmu_carries_win64_when_mingw_is_installed(fmu_dir, name):
    require_tool(WIN64_CC)
    with zipfile.ZipFile(native_path(fmu_dir, name)) as z:
        assert f"binaries/win64/{name}.dll" in z.namelist()


def test_a_build_without_mingw_warns_that_it_leaves_out_win64(tmp_path, monkeypatch, capsys):
    # a compiler name no machine has stands for a machine without MinGW-w64
    monkeypatch.setattr(native_build, "WIN64_CC", "x86_64-w64-mingw32-gcc-not-installed")
    with pytest.warns(native_build.MissingPlatformWarning) as caught:
        fmu = native_build.build_native(tmp_path, ["PassiveQuarterCar"])["PassiveQuarterCar"]  # fmpy validates it
    assert [str(w.message) for w in caught] == [
        "the native FMUs have no win64 binary: x86_64-w64-mingw32-gcc, MinGW-w64 (Debian package "
        "gcc-mingw-w64-x86-64) not found; they remain valid FMUs for linux64 and carry their C sources for "
        "other platforms"]
    assert f"note: {caught[0].message}" in capsys.readouterr().out.splitlines()
    with zipfile.ZipFile(fmu) as z:
        assert [n for n in z.namelist() if n.startswith("binaries/")] == ["binaries/linux64/PassiveQuarterCar.so"]


# ---------------------------------------------------------------------- the build by hand the docs give
def _command_in(text, unescape=False):
    """The one build command (a line or ``<code>`` starting ``cc ``) ``text`` states."""
    import html
    found = re.findall(r"<code>(cc .*?)</code>" if unescape else r"^(cc .*)$", text, flags=re.M)
    assert len(found) == 1, found
    return html.unescape(found[0]) if unescape else found[0]


def _page_command(fmu):
    with zipfile.ZipFile(fmu) as z:
        return _command_in(z.read("documentation/index.html").decode(), unescape=True)


def test_the_build_command_of_the_fmu_page_compiles_a_binary_that_runs(fmu_dir, tmp_path):
    # a host without a binary for its platform runs the page's command in the unzipped FMU, as written
    fmu = native_path(fmu_dir, "BPRQuarterCar")
    command = _page_command(fmu)
    if shutil.which("cc") is None:  # the same options to gcc where no cc is installed
        command = require_tool("gcc") + command[len("cc"):]
    unzipped = tmp_path / "unzipped"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipped)
    res = subprocess.run(command, shell=True, cwd=unzipped, capture_output=True, text=True)  # as a user types it
    assert res.returncode == 0, res.stderr[:2000]
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(rebuilt, "w") as out:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "binaries/linux64/BPRQuarterCar.so":
                data = (unzipped / "BPRQuarterCar.so").read_bytes()
            out.writestr(item, data)
    np.testing.assert_allclose(_run(rebuilt), _run(fmu), rtol=1e-9, atol=1e-15)  # another cc may round otherwise


def test_hosts_md_gives_the_build_command_of_the_fmu_page(fmu_dir):
    hosts = (Path(__file__).resolve().parents[1] / "docs" / "hosts.md").read_text()
    assert _command_in(hosts) == _page_command(native_path(fmu_dir, "BPRQuarterCar"))


# ---------------------------------------------------------------------- the object cache
def _compiles(monkeypatch):
    """The object files each run_all of the build compiles (``-c``), recorded while the build runs."""
    compiled, run_all = [], native_build.run_all

    def recording(cmds, what):
        compiled.extend(Path(c[c.index("-c") + 1]).name for c in cmds if "-c" in c)
        return run_all(cmds, what)
    monkeypatch.setattr(native_build, "run_all", recording)
    return compiled


def _binary(fmu):
    with zipfile.ZipFile(fmu) as z:
        return z.read(next(n for n in z.namelist() if n.startswith("binaries/linux64/")))


def _run(fmu, steps=40, h=0.01):
    """z and F of a quarter-car FMU over a 1 cm, 2 Hz road sine."""
    out = []
    with RawInstance(fmu) as f:
        f.initialize()
        for k in range(steps):
            w = 2.0 * math.pi * 2.0
            assert f.set_real(u=0.01 * math.sin(w * k * h), du=0.01 * w * math.cos(w * k * h)) == OK
            assert f.do_step(k * h, h) == OK
            out.append(f.get_reals(["z", "F"])[1])
    return out


def test_a_second_build_takes_the_cached_objects_and_links_the_same_binary(tmp_path, monkeypatch):
    monkeypatch.setenv("AIRSUSP_FMU_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(native_build, "WIN64_CC", "x86_64-w64-mingw32-gcc-not-installed")  # linux64 alone
    compiled = _compiles(monkeypatch)
    with pytest.warns(native_build.MissingPlatformWarning):
        first = native_build.build_native(tmp_path / "a", ["PassiveQuarterCar"], quiet=True)["PassiveQuarterCar"]
    # the model as one translation unit (it includes every model source) and the FMI 2.0 layer, once
    assert sorted(compiled) == sorted([native_build.MODEL_UNIT, native_build.FMI_LAYER])
    compiled.clear()
    with pytest.warns(native_build.MissingPlatformWarning):
        second = native_build.build_native(tmp_path / "b", ["PassiveQuarterCar"], quiet=True)["PassiveQuarterCar"]
    assert compiled == []                                        # only the FMU's airsusp_interface.c (linked)
    assert _run(second) == _run(first)          # the binaries differ in the GUID their interface holds
    from airsusp_fmu.export import native3
    monkeypatch.setattr(native3, "AARCH64_CC", "aarch64-linux-gnu-gcc-not-installed")
    with pytest.warns(native_build.MissingPlatformWarning):
        native3.build_fmi3(tmp_path / "c", ["PassiveQuarterCar"], quiet=True)
    assert compiled == ["fmi3_cs.c"]                             # the model's objects are the FMI 2.0 build's


def test_the_object_key_follows_the_compiler_options_source_and_headers_not_their_folders(tmp_path):
    cc = native_build.compilers()["linux64"]
    src_dir, inc = tmp_path / "src", tmp_path / "include"
    shutil.copytree(native_build.include_dir(), inc)
    src_dir.mkdir()
    src = src_dir / "linalg.c"
    src.write_bytes(native_build.source_path("linalg.c").read_bytes())
    key = objects.object_key(cc, ["-O2"], src, [inc])
    moved = tmp_path / "elsewhere"
    shutil.copytree(tmp_path / "src", moved / "src")
    shutil.copytree(inc, moved / "include")
    assert objects.object_key(cc, ["-O2"], moved / "src" / "linalg.c", [moved / "include"]) == key
    assert objects.object_key(cc, ["-O1"], src, [inc]) != key
    header = inc / "airsusp_model.h"
    header.write_bytes(header.read_bytes() + b"\n")
    assert objects.object_key(cc, ["-O2"], src, [inc]) != key
    header.write_bytes(header.read_bytes()[:-1])
    src.write_bytes(src.read_bytes() + b"\n")
    assert objects.object_key(cc, ["-O2"], src, [inc]) != key


def test_the_model_unit_includes_every_model_source_in_order_and_its_key_follows_each(tmp_path):
    # the build compiles the model as one translation unit: a model source it left out would be missing from
    # every binary (an undefined symbol at load time), and one whose edit kept the key would reuse a stale object
    unit = native_build.model_unit(tmp_path)
    model = [f for f in native_build.MODEL_SOURCES if f != native_build.FMI_LAYER]
    dirs = [native_build.include_dir(), native_build.model_dir()]
    assert [p.name for p in objects.included_sources(unit, dirs)] == model
    cc = native_build.compilers()["linux64"]
    copy = tmp_path / "model"
    shutil.copytree(native_build.model_dir(), copy)
    key = objects.object_key(cc, ["-O2"], unit, [native_build.include_dir(), copy])
    (copy / "components.c").write_bytes((copy / "components.c").read_bytes() + b"\n")
    assert objects.object_key(cc, ["-O2"], unit, [native_build.include_dir(), copy]) != key


def test_the_object_key_follows_the_sources_a_source_includes(tmp_path):
    # fmi2_cs.c includes fmi2_values.c (and three more) into one translation unit: an edit of fmi2_values.c
    # alone reused the object compiled before it, so a rebuilt FMU ran the old code
    cc = native_build.compilers()["linux64"]
    src = tmp_path / "unit.c"
    src.write_text('#include "part.c"\nint f(void) { return g(); }\n')
    part = tmp_path / "part.c"
    part.write_text('#include "deeper.c"\nstatic int g(void) { return h(); }\n')
    deeper = tmp_path / "deeper.c"
    deeper.write_text("static int h(void) { return 1; }\n")
    assert [p.name for p in objects.included_sources(src, [])] == ["part.c", "deeper.c"]
    key = objects.object_key(cc, ["-O2"], src, [])
    deeper.write_text("static int h(void) { return 2; }\n")
    assert objects.object_key(cc, ["-O2"], src, []) != key
    fmi2 = native_build.source_path("fmi2_cs.c")
    assert {"fmi2_values.c", "fmi2_get_set.c", "fmi2_fmu_state.c", "fmi2_me.c"} <= \
        {p.name for p in objects.included_sources(fmi2, [native_build.include_dir()])}


def test_the_object_cache_drops_objects_unused_for_30_days_and_is_optional(tmp_path, monkeypatch):
    monkeypatch.setenv("AIRSUSP_FMU_CACHE", str(tmp_path / "cache"))
    folder = objects.object_cache()
    old, recent = folder / "old.o", folder / "recent.o"
    for obj, age_days in ((old, 31), (recent, 29)):
        obj.write_bytes(b"")
        os.utime(obj, (time.time() - age_days * 86400,) * 2)
    assert objects.object_cache() == folder and not old.exists() and recent.exists()
    # a cache folder that cannot be made (its parent is a file): every object is compiled into the build's folder
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("AIRSUSP_FMU_CACHE", str(tmp_path / "file" / "cache"))
    assert objects.object_cache() is None
    jobs = []
    monkeypatch.setattr(native_build, "_compile_into", lambda todo, what: jobs.extend(todo))
    built = native_build.compile_model_objects({"linux64": native_build.compilers()["linux64"]}, tmp_path / "work")
    assert [obj for _, obj in jobs] == built["linux64"] and len(jobs) == 2   # the model's unit, the FMI layer
    assert all(obj.parent == tmp_path / "work" / "objects-linux64" for obj in built["linux64"])


# ---------------------------------------------------------------------- trajectories
def road(t):
    """A 2 cm cosine bump over [0.2, 0.4] s, then a 1 cm, 1.5 Hz sine from 0.6 s [m]."""
    bump = 0.01 * (1.0 - math.cos(2.0 * math.pi * (t - 0.2) / 0.2)) if 0.2 <= t <= 0.4 else 0.0
    sine = 0.01 * math.sin(2.0 * math.pi * 1.5 * (t - 0.6)) if t >= 0.6 else 0.0
    return bump + sine


#: sizes of the uneven plan's steps: one in each twentieth of [1e-4, 2e-2] s, more than the 16 propagators
#: expm(A h) either kind keeps
UNEVEN_SIZES = 20


def step_plan(kind, duration=1.5):
    if kind == "uneven":
        # drawn in random order from UNEVEN_SIZES sizes: a size not met before is a fresh propagator in both
        # kinds, a repeated one the cached one, an evicted one computed again (41 fresh ones in 145 steps in the
        # pythonfmu kind; a fresh one at every step, each size drawn from the whole interval, proved nothing
        # more and was 60 % of this test's time)
        rng = random.Random(7)
        sizes = [1e-4 + (2e-2 - 1e-4) * (k + rng.random()) / UNEVEN_SIZES for k in range(UNEVEN_SIZES)]
        hs, t = [], 0.0
        while t < duration:
            hs.append(rng.choice(sizes))
            t += hs[-1]
        return hs
    h = float(kind)
    return [h] * int(round(duration / h))


def run(path, start, plan, strut):
    """Outputs after every step of ``plan`` for the road (a strut gets half the road as extension)."""
    m = _raw(path)
    assert m.start(start) == OK, m.messages
    scale = 0.5 if strut else 1.0
    rows = []
    for h in plan:
        w0, w1 = scale * road(m.time), scale * road(m.time + h)
        assert _step(m, h, w0, (w1 - w0) / h) in (OK, WARNING), m.messages
        rows.append(_get(m))
    m.free()
    return np.array(rows)


CASES = [(name, law, lin) for name in FMU_NAMES if not name.startswith("Passive")
         for law, lin in ((1, True), (2, True), (1, False), (2, False), (3, False))] + \
        [(name, None, True) for name in FMU_NAMES if name.startswith("Passive")]


@pytest.mark.parametrize("plan", ["2e-3", "1e-2", "uneven"])
@pytest.mark.parametrize("name,law,linearized", CASES)
def test_trajectory_equals_the_pythonfmu_twin(fmu_dir, name, law, linearized, plan):
    start = {} if law is None else {"resistance": law, "linearized": linearized}
    hs = step_plan(plan)
    py, native = _pair(fmu_dir, name)
    a = run(py, start, hs, "Strut" in name)
    b = run(native, start, hs, "Strut" in name)
    m = _raw(native)
    names = _real_outputs(m)
    m.free()
    tol = np.full(len(names), 1e-11 if linearized else 1e-8)
    scale = np.max(np.abs(a), axis=0)
    assert np.all(np.isfinite(b))
    err = np.max(np.abs(a - b), axis=0) / np.where(scale > 0, scale, 1.0)
    assert np.all(err <= tol), {n: e for n, e, t in zip(names, err, tol) if not e <= t}


# ---------------------------------------------------------------------- the error contract
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|nan|inf)")


def _same_message(a, b):
    """Equal texts once the numbers are taken out, and equal numbers (to 12 digits)."""
    na, nb = _NUMBER.findall(a), _NUMBER.findall(b)
    if _NUMBER.sub("#", a) != _NUMBER.sub("#", b) or len(na) != len(nb):
        return False
    return all(x == y or (float(x) == pytest.approx(float(y), rel=1e-11)) for x, y in zip(na, nb))


def _bad_cases():
    """(name, description, script): a script drives a fresh raw instance and returns its statuses."""
    def set_init(**values):
        def script(m):
            return [m.start(values)]
        return script

    def after_init(start=None, inputs=(), steps=(), late=None):
        def script(m):
            out = [m.start(start or {})]
            for k, v in inputs:
                out.append(m.set(k, v))
            for h, w, dw in steps:
                out.append(_step(m, h, w, dw))
            if late:
                out.append(m.set(*late))
            return out
        return script

    return [
        ("BPRQuarterCar", "non-finite parameter", set_init(R=float("nan"))),
        ("BPRQuarterCar", "negative parameter", set_init(R=-1.0)),
        ("BPRQuarterCar", "several bad parameters at once", set_init(R=-1.0, V_S0=0.0, gamma=0.5)),
        ("BPRQuarterCar", "unknown resistance law", set_init(resistance=5)),
        ("BPRQuarterCar", "linearized orifice", set_init(resistance=3, linearized=True)),
        ("BPRQuarterCar", "linearized energy balance, wall at another temperature",
         set_init(thermal=True, T_w=300.0)),
        ("BPRQuarterCar", "not levelled", set_init(P_S0=7e5)),
        ("BPRQuarterCar", "Table 1 coefficients beyond any range", set_init(R=1e-300)),
        ("FAVQuarterCar", "Table 1 coefficients beyond any range", set_init(R=1e-300)),
        # parameters within their own rules whose derived coefficients leave doubles: refused at initialization
        # (before: a traceback of OverflowError beside a NaN stroke at the first step, '(?)' beside the values, or
        # every step discarded), naming the parameters of the law in use
        ("PassiveQuarterCar2", "passive k beyond doubles", set_init(omega_n=1e300)),
        ("PassiveQuarterCar2", "tyre damping beyond doubles", set_init(c_t=1e300)),
        ("PassiveQuarterCar", "passive damping beyond doubles", set_init(zeta=1e300)),
        ("BPRQuarterCar2", "tyre damping beyond doubles", set_init(c_t=1e300)),
        ("BPRQuarterCar", "laminar pipe of infinite R", set_init(resistance=2, linearized=False, mu=1e300)),
        ("BPRQuarterCar", "laminar pipe of zero R", set_init(resistance=2, linearized=False, D=1e300)),
        ("BPRQuarterCar", "near-zero laminar pipe", set_init(resistance=2, linearized=False, mu=1e-300)),
        ("FAVQuarterCar", "near-zero laminar pipe, linearized", set_init(resistance=2, L=1e-300)),
        ("BPRQuarterCar", "orifice beyond doubles", set_init(resistance=3, linearized=False, C=1e300)),
        ("FAVStrut", "orifice of no flow", set_init(resistance=3, linearized=False, C=1e-300)),
        ("BPRQuarterCar", "stroke beyond the volume", set_init(h_S=0.5)),
        ("BPRQuarterCar", "P below atmospheric", set_init(P_D0=5e4)),
        ("FAVQuarterCar", "not levelled", set_init(M=400.0)),
        ("FAVQuarterCar", "reservoir of no volume", set_init(V_A0=-1e-3)),
        ("FAVStrut", "critical ratio out of range", set_init(b=1.0)),
        ("BPRQuarterCar", "laminar ratio at the critical one", set_init(b_lam=0.5)),
        ("FAVStrut", "laminar ratio of 1", set_init(b_lam=1.0)),
        ("PassiveQuarterCar", "common parameter not used by the model", set_init(gamma=0.5, zeta=-1.0)),
        ("BPRQuarterCar", "non-finite road", after_init(inputs=[("u", float("nan"))])),
        ("BPRQuarterCar", "road beyond the stroke", after_init(inputs=[("u", 0.5)])),
        ("BPRStrut", "extension beyond the stroke", after_init(inputs=[("x", -0.2)])),
        ("PassiveQuarterCar", "road beyond the stroke", after_init(inputs=[("u", 0.3)])),
        ("FAVQuarterCar", "ramp leaves the stroke in the step", after_init(steps=[(0.01, 0.05, 10.0)])),
        ("FAVStrut", "zero step size", after_init(steps=[(0.0, 0.0, 0.0)])),
        # a finite propagator that a rate of 1e300 m/s carries out of doubles: the stroke rule (fmi2Error), not a
        # discard blaming expm(A h) with advice to shorten a step that no length cures
        ("BPRQuarterCar", "huge road rate, linearized", after_init(steps=[(1e-12, 0.0, 1e300)])),
        ("BPRQuarterCar", "negative step size", after_init(steps=[(-1e-3, 0.0, 0.0)])),
        ("BPRQuarterCar", "parameter after initialization", after_init(late=("R", 1e7))),
        ("BPRQuarterCar", "non-finite road rate (nonlinear)",
         after_init(start={"linearized": False}, inputs=[("du", float("inf"))], steps=[(1e-3, 0.0, float("inf"))])),
        ("BPRQuarterCar", "turbulent laminar pipe (warning)",
         after_init(start={"resistance": 2}, steps=[(1e-3, 0.0, 0.0), (1e-3, 0.05, 0.0), (1e-3, 0.05, 0.0)])),
    ]


@pytest.mark.parametrize("name,what,script", _bad_cases(), ids=[f"{c[0]}-{c[1]}" for c in _bad_cases()])
def test_bad_inputs_give_the_same_statuses_and_messages_on_both_kinds(fmu_dir, name, what, script):
    runs = []
    for path in _pair(fmu_dir, name):
        m = _raw(path)
        script(m)
        runs.append(m.calls)
        m.free()
    py, native = runs
    # up to the first refused call both kinds agree call by call (status and messages); after it a
    # call may meet the state machine of the error state instead of a value check
    first = next(i for i, c in enumerate(py) if c[1] != OK)
    assert [c[:2] for c in native[:first + 1]] == [c[:2] for c in py[:first + 1]], (py, native)
    for (method, _, ma), (_, _, mb) in zip(py[:first + 1], native[:first + 1]):
        assert len(ma) == len(mb), (method, ma, mb)
        for x, y in zip(ma, mb):
            assert _same_message(x, y), (method, x, y)
    assert py[first][2], "a refused call says why"


@pytest.mark.parametrize("name,values,named,absent", [
    ("PassiveQuarterCar2", {"omega_n": 1e300}, ["Eq. 34 coefficients = '(k = inf, ", "omega_n = 1e+300 rad/s"], []),
    ("PassiveQuarterCar2", {"c_t": 1e300}, ["tyre terms = '(c_t/m_u = ", "c_t = 1e+300 N.s/m"], []),
    ("BPRQuarterCar", {"resistance": 2, "linearized": False, "mu": 1e-300},
     ["Table 1 coefficients = '(omega_D = ", "D = ", "L = 0.1 m", "mu = 1e-300 Pa.s",
      "(the laminar pipe's R = 8.97911358694e-289 Pa.s/kg)"], ["R = 16252195.5924"]),
    ("BPRQuarterCar", {"resistance": 2, "linearized": False, "D": 1e300},
     ["the laminar pipe's R = 0.0 Pa.s/kg violates the rule: finite and > 0 (as R)", "D = 1e+300 m"], ["Table 1"]),
    ("BPRQuarterCar", {"resistance": 3, "linearized": False, "C": 1e300},
     ["C = 1e+300 m3/(s.Pa), b = 0.5, b_lam = 0.999 (the orifice's R = "], ["R = 16252195.5924"]),
])
def test_derived_coefficients_are_refused_at_initialization_in_both_kinds(fmu_dir, name, values, named, absent):
    for path in _pair(fmu_dir, name):
        m = _raw(path)
        assert m.start(values) == ERROR, path
        method, _, texts = m.calls[-1]
        assert method == "ExitInitializationMode" and len(texts) == 1, m.calls
        assert all(n in texts[0] for n in named) and not any(n in texts[0] for n in absent), texts[0]
        assert "Traceback" not in texts[0] and len(texts[0]) < 1000, texts[0]   # C's texts end at 1023 characters
        m.free()


def test_messages_name_variable_value_unit_and_rule(fmu_dir):
    m = _raw(native_path(fmu_dir, "BPRQuarterCar"))
    assert m.start({"R": -1.0, "h_D": -0.5}) == ERROR
    texts = m.texts()
    # every problem is collected before refusing
    assert "R = -1.0 Pa.s/kg violates the rule: finite and > 0" in texts
    assert "h_D = -0.5 m violates the rule: finite and > 0" in texts
    m.free()
    m = _raw(native_path(fmu_dir, "BPRQuarterCar"))
    m.enter_init(0.0)
    assert m.set("h_D", float("nan")) == ERROR
    assert "h_D = nan m violates the rule: a finite number" in m.texts()
    m.free()


# ---------------------------------------------------------------------- state, reset, instances
def _drive(m, n, t0=0.0, h=1e-3):
    out = []
    for k in range(n):
        t = t0 + k * h
        w0, w1 = road(t), road(t + h)
        assert _step(m, h, w0, (w1 - w0) / h) == OK, m.messages
        out.append(_get(m))
    return out


@pytest.mark.parametrize("linearized", [True, False])
@pytest.mark.parametrize("name", ["BPRQuarterCar", "FAVStrut"])
def test_state_get_set_serialize_is_bit_identical(fmu_dir, name, linearized):
    m = _raw(native_path(fmu_dir, name))
    m.start({"linearized": linearized})
    _drive(m, 250)
    st, state = m.get_state()
    assert st == OK
    t_saved = m.time
    first = _drive(m, 200, t_saved)
    assert m.set_state(state) == OK
    m.time = t_saved
    again = _drive(m, 200, t_saved)
    assert np.array_equal(np.array(first), np.array(again))
    st, blob = m.serialize(state)
    assert st == OK and m.free_state(state) == OK
    other = _raw(native_path(fmu_dir, name), "other")
    other.start({})
    st, restored = other.deserialize(blob)
    assert st == OK and other.set_state(restored) == OK
    other.time = t_saved
    third = _drive(other, 200, t_saved)
    assert np.array_equal(np.array(first), np.array(third))
    assert other.free_state(restored) == OK
    m.free()
    other.free()


def test_reset_gives_the_fresh_run_again(fmu_dir):
    m = _raw(native_path(fmu_dir, "FAVQuarterCar"))
    m.start({"linearized": False, "R": 2e7})
    fresh = _drive(m, 300)
    assert m.reset() == OK and m.time == 0.0
    m.start({"linearized": False})
    assert _get(m, ["R"]) == [m.variables["R"].start]       # reset restores the start values
    assert m.reset() == OK
    m.start({"linearized": False, "R": 2e7})
    assert np.array_equal(np.array(fresh), np.array(_drive(m, 300)))
    m.free()


def test_ten_instances_at_once_each_give_their_own_run(fmu_dir):
    path = native_path(fmu_dir, "BPRQuarterCar")
    Rs = [1e7 * (1 + 0.2 * i) for i in range(10)]
    alone = []
    for R in Rs:
        m = _raw(path)
        m.start({"R": R, "linearized": False})
        alone.append(_drive(m, 400))
        m.free()
    many = [_raw(path, f"i{i}") for i in range(10)]
    for m, R in zip(many, Rs):
        m.start({"R": R, "linearized": False})
    together = [[] for _ in many]
    for k in range(400):
        t, h = k * 1e-3, 1e-3
        for i, m in enumerate(many):
            w0, w1 = road(t), road(t + h)
            assert _step(m, h, w0, (w1 - w0) / h) == OK
            together[i].append(_get(m))
    for a, b in zip(alone, together):
        assert np.array_equal(np.array(a), np.array(b))
    assert not np.array_equal(np.array(together[0]), np.array(together[9]))
    for m in many:
        m.free()


# ---------------------------------------------------------------------- the FMI contract
def test_unknown_value_reference_is_an_error_with_a_message(fmu_dir):
    m = _raw(native_path(fmu_dir, "BPRQuarterCar"))
    m.start()
    assert m.get_values("Real", [9999])[0] == ERROR
    assert any("9999 is not a value reference of this FMU" in t for t in m.texts())
    assert m.reset() == OK and m.start() == OK and _step(m, 1e-3, 0.0, 0.0) == OK
    m.free()


def test_do_step_after_terminate_is_refused(fmu_dir):
    m = _raw(native_path(fmu_dir, "FAVStrut"))
    m.start()
    assert m.terminate() == OK
    assert m.do_step(0.0, 1e-3) == ERROR
    assert any("fmi2DoStep: not allowed in state terminated (allowed in: stepComplete)" in t for t in m.texts())
    m.free()


def test_do_step_at_another_time_is_refused_naming_both(fmu_dir):
    m = _raw(native_path(fmu_dir, "BPRQuarterCar"))
    m.start()
    assert m.do_step(5.0, 1e-3) == ERROR
    assert any("currentCommunicationPoint = 5.0 s is not the instance's time 0.0 s" in t for t in m.texts())
    m.free()
    m = _raw(native_path(fmu_dir, "BPRQuarterCar"))
    m.start()
    # a master's accumulated rounding is accepted: 1000 steps of 1e-3 from a running sum
    t = 0.0
    for k in range(1000):
        assert m.do_step(t, 1e-3) == OK
        t += 1e-3
    assert t != 1.0 and m.do_step(1.0, 1e-3) == OK
    m.free()


def test_garbage_state_bytes_are_an_error(fmu_dir):
    m = _raw(native_path(fmu_dir, "PassiveQuarterCar"))
    m.start()
    st, state = m.get_state()
    st, blob = m.serialize(state)
    assert st == OK
    blob = bytearray(blob)
    blob[-3] ^= 0xFF
    assert m.deserialize(bytes(blob))[0] == ERROR
    assert any("are not a serialized state of this FMU: its checksum does not match (corrupted)" in t
               for t in m.texts())
    assert m.free_state(state) == OK
    m.free()


def test_error_latches_until_reset(fmu_dir):
    m = _raw(native_path(fmu_dir, "BPRQuarterCar"))
    m.start()
    assert m.set("u", 0.5) == ERROR
    assert _step(m, 1e-3, 0.0, 0.0) == ERROR   # refused by the state machine: the instance is in error
    assert m.reset() == OK
    assert m.start() == OK and _step(m, 1e-3, 0.0, 0.0) == OK
    m.free()


# ---------------------------------------------------------------------- memory
class _Callbacks(ctypes.Structure):
    _fields_ = [("logger", ctypes.c_void_p), ("allocateMemory", ctypes.c_void_p), ("freeMemory", ctypes.c_void_p),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]


def _rss_kib():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4


def test_ten_thousand_instantiate_free_cycles_do_not_grow_memory(fmu_dir, tmp_path):
    path = native_path(fmu_dir, "BPRQuarterCar")
    md = read_model_description(str(path))
    lib = ctypes.CDLL(str(Path(extract(str(path), unzipdir=str(tmp_path)), "binaries", "linux64", "BPRQuarterCar.so")))
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                    ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
    for f in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2FreeInstance"):
        getattr(lib, f).argtypes = [ctypes.c_void_p]
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    lib.fmi2GetFMUstate.argtypes = lib.fmi2FreeFMUstate.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    cb = _Callbacks(None, None, None, None, None)
    guid = md.guid.encode()
    state = ctypes.c_void_p()

    def cycles(n):
        for _ in range(n):
            c = lib.fmi2Instantiate(b"leak", 1, guid, b"", ctypes.byref(cb), 0, 0)
            assert c
            lib.fmi2EnterInitializationMode(c)
            lib.fmi2ExitInitializationMode(c)
            assert lib.fmi2DoStep(c, 0.0, 1e-3, 1) == 0
            state.value = None
            lib.fmi2GetFMUstate(c, ctypes.byref(state))
            lib.fmi2FreeFMUstate(c, ctypes.byref(state))
            lib.fmi2FreeInstance(c)
    cycles(1000)
    before = _rss_kib()
    cycles(10000)
    grown = _rss_kib() - before
    # one instance is about 40 KiB: a leak of any part of it per cycle would be hundreds of MiB
    assert grown < 256, f"RSS grew by {grown} KiB over 10,000 cycles"


# ---------------------------------------------------------------------- the calling sequence, at random
from hypothesis import settings as _settings  # noqa: E402
from hypothesis import strategies as _st  # noqa: E402
from hypothesis.stateful import RuleBasedStateMachine, initialize, precondition, rule  # noqa: E402

# The FMI 2.0 co-simulation calling sequence (the standard's state table), written here apart from
# the FMUs' shared header: the states in which each call is allowed.
_ALL = {"instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated", "error"}
_ALLOWED = {
    "setupExperiment": {"instantiated"},
    "enterInitializationMode": {"instantiated"},
    "exitInitializationMode": {"initializationMode"},
    "terminate": {"stepComplete", "stepFailed"},
    "reset": _ALL,
    "getReal": {"initializationMode", "stepComplete", "stepFailed", "terminated", "error"},
    "setReal": {"instantiated", "initializationMode", "stepComplete"},
    "getFMUstate": _ALL, "setFMUstate": _ALL,
    "doStep": {"stepComplete"},
}


class CallingSequence(RuleBasedStateMachine):
    """Random FMI call sequences on a native FMU against a model of the standard's state machine."""

    path = None

    @initialize()
    def start(self):
        self.m = _raw(self.path, "sm")
        self.state, self.time, self.saved = "instantiated", 0.0, None

    def teardown(self):
        if getattr(self, "m", None) is not None:
            if self.saved is not None:
                self.m.free_state(self.saved[0])
            self.m.free()

    def _expect(self, call, status, ok_status=OK, after=None):
        if self.state not in _ALLOWED[call]:
            assert status == ERROR, (call, self.state, status)
            assert f"fmi2{call[0].upper()}{call[1:]}: not allowed in state {self.state}" in self.m.messages[-1].text
            self.state = "error"             # a refused call returned fmi2Error: the instance is in state error
            return False
        assert status == ok_status, (call, self.state, status, self.m.messages[-3:])
        if ok_status == ERROR:
            self.state = "error"
        elif after:
            self.state = after
        return True

    @rule()
    def setup_experiment(self):
        self._expect("setupExperiment", self.m.setup(0.0))

    @rule()
    def enter(self):
        self._expect("enterInitializationMode", self.m.call("EnterInitializationMode"), after="initializationMode")

    @rule()
    def exit(self):
        self._expect("exitInitializationMode", self.m.exit_init(), after="stepComplete")

    @rule()
    def terminate(self):
        self._expect("terminate", self.m.terminate(), after="terminated")

    @rule()
    def reset(self):
        if self._expect("reset", self.m.call("Reset"), after="instantiated"):
            self.time = 0.0

    @rule()
    def get_output(self):
        self._expect("getReal", self.m.call("fmi2GetReal", (ctypes.c_uint * 1)(self.m.vr["F"]), 1,
                                            (ctypes.c_double * 1)()))

    @rule(x=_st.sampled_from([0.0, 0.01, -0.02]))
    def set_input(self, x):
        self._expect("setReal", self.m.set("x", x))

    @rule()
    def set_parameter(self):
        # a parameter is refused once initialized: fmi2Error, and the instance is in error
        fixed = self.state == "stepComplete"
        self._expect("setReal", self.m.set("R", 1e7), ok_status=ERROR if fixed else OK)

    @rule()
    def set_bad_value(self):
        self._expect("setReal", self.m.set("R", float("nan")), ok_status=ERROR)

    @rule(h=_st.sampled_from([1e-3, 0.05]))
    def do_step(self, h):
        if self._expect("doStep", self.m.call("fmi2DoStep", self.time, h, 1)):
            self.time += h

    @rule()
    def do_step_at_another_time(self):
        self._expect("doStep", self.m.call("fmi2DoStep", self.time + 1.0, 1e-3, 1), ok_status=ERROR)

    @rule()
    def get_state(self):
        if self.saved is not None:
            self.m.free_state(self.saved[0])
            self.saved = None
        state = ctypes.c_void_p()
        if self._expect("getFMUstate", self.m.call("fmi2GetFMUstate", ctypes.byref(state))):
            self.saved = (state, self.time, self.state)

    @precondition(lambda self: self.saved is not None)
    @rule()
    def set_state(self):
        if self._expect("setFMUstate", self.m.set_state(self.saved[0])):
            # the FMU state carries its calling-sequence state: the saved one comes back
            self.time, self.state = self.saved[1], self.saved[2]


@pytest.mark.parametrize("name", ["BPRStrut", "FAVStrut"])
def test_random_call_sequences_follow_the_fmi_state_machine(fmu_dir, name):
    CallingSequence.path = native_path(fmu_dir, name)
    runner = CallingSequence.TestCase
    runner.settings = _settings(max_examples=40, stateful_step_count=25, deadline=None)
    runner().runTest()


def test_stamp_tells_a_current_native_fmu_from_a_stale_one(fmu_dir, tmp_path):
    from airsusp_fmu.export.build import STAMP
    from airsusp_fmu.export.native import is_current
    path = native_path(fmu_dir, "FAVStrut")
    assert is_current(path)
    assert not is_current(fmu_dir / "FAVStrut.fmu")          # the pythonfmu kind is not a native FMU
    stale = tmp_path / "FAVStrut.fmu"
    with zipfile.ZipFile(path) as zin, zipfile.ZipFile(stale, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == STAMP:
                data = data.replace(b'"source_hash": "', b'"source_hash": "0')
            zout.writestr(item, data)
    assert not is_current(stale)


@pytest.mark.parametrize("h", [1.0, 100.0])
def test_a_long_step_after_a_jump_of_the_input_is_sub_stepped_not_discarded(fmu_dir, h):
    """A held extension of 9 cm in one step of h: a first trial sub-step of h would empty reservoir A.

    Such a trial is rejected like one that misses the tolerance (the Python integrator this follows
    discarded the whole step instead). The result equals the same second in 1 ms steps.
    """
    path = native_path(fmu_dir, "FAVStrut")
    one = _raw(path)
    one.start({"linearized": False})
    assert _step(one, h, 0.09, 0.0) == OK, one.messages
    many = _raw(path)
    many.start({"linearized": False})
    n = int(round(h / 1e-2))
    for _ in range(n):
        assert _step(many, 1e-2, 0.09, 0.0) == OK
    a, b = dict(zip(_real_outputs(one), _get(one))), dict(zip(_real_outputs(many), _get(many)))
    for k in ("F", "P_S", "P_A"):                 # both to the integrator's tolerance (rtol 1e-9)
        assert a[k] == pytest.approx(b[k], rel=1e-8), k
    assert a["F_dyn"] == pytest.approx(b["F_dyn"], abs=1e-8 * abs(b["F"]))
    assert a["m_flow"] == pytest.approx(b["m_flow"], abs=1e-9)   # the flow started near 1e-2 kg/s
    one.free()
    many.free()


@pytest.mark.parametrize("name", ["BPRQuarterCar", "FAVQuarterCar"])
@pytest.mark.parametrize("h", [0.5, 2.0])
def test_a_long_step_whose_trial_stage_passes_a_cylinders_end_is_sub_stepped(fmu_dir, name, h):
    """A held 1 cm road from rest in one step of h: a trial stage of the first sub-step puts the stroke past
    the end of a cylinder (a chamber volume <= 0, the stroke rule's error in the model).

    The native kind ended the whole step there with fmi2Error ("x = -0.785 m violates the rule: the volume
    of chamber S stays > 0") where the Python physics rejects the sub-step and retries it smaller, as it
    does for a stage that empties a chamber. Now both take the physics' sub-steps.
    """
    from airsusp_fmu.physics import BPRParams, FAVParams, QuarterCar
    m = _raw(native_path(fmu_dir, name))
    assert m.start({"linearized": False}) == OK, m.messages
    assert _step(m, h, 0.01, 0.0) == OK, m.messages
    z = dict(zip(_real_outputs(m), _get(m)))["z"]
    m.free()
    model = QuarterCar((BPRParams if name.startswith("BPR") else FAVParams)(linearized=False))
    model.step(h, 0.01, 0.0)
    assert z == pytest.approx(model.y[0], rel=1e-12)
    assert abs(z - 0.01) < 0.01           # the body settles towards the held road; the stroke is well inside


@pytest.mark.parametrize("name", ["BPRQuarterCar", "BPRStrut"])
def test_a_refused_input_is_not_taken(fmu_dir, name):
    """fmi2SetReal of a road (or extension) past the stroke rule is fmi2Error, and the input keeps its value.

    Both kinds stored the refused value: fmi2GetReal then gave u = 0.5 m and, computed from it, P_DB = -3.6 MPa
    and T_DB = -293 K with fmi2OK.
    """
    for path in _pair(fmu_dir, name):
        m = _raw(path)
        assert m.start() == OK, m.messages
        value = [v.name for v in m.binary.variables if v.causality == "input"][0]
        assert m.set_real(**{value: 0.002}) == OK
        assert m.set_real(**{value: 0.5}) == ERROR
        assert any("violates the rule" in t for t in m.texts(ERROR)), m.texts()
        status, (kept, P) = m.get_reals([value, "P_DB"])
        assert kept == 0.002 and P > 0.0, (path, kept, P)
        m.free()
