"""Reliability: 1000 instantiate/step/free cycles per FMU in one process, and an FMU touches no file.

Each FMU cycles in a subprocess of its own, so a crash shows as a failed test with its exit status.
A cycle is what a host that loads the FMU per run does: load the shared library (dlopen), instantiate
(logging on), set up, initialize, 5 steps (fmi2SetReal of check.run's excitation, fmi2DoStep, fmi2GetReal
of the outputs), terminate, free, unload (dlclose), each call's status required fmi2OK, through bare
ctypes calls: fmpy wraps each of the library's functions in Python at every load (3 ms a load, most of a
native cycle), which only the host pays; the FMU sees the same calls.
Resident memory is read from /proc/self/statm (resident pages x page size) after a warm-up of 50
cycles and again after 1000 more: it may grow less than 4 MB for the pythonfmu kind (an interpreter
inside; pythonfmu 0.7.0 itself keeps about 2 kB of each instantiation) and less than 1 MB for the native kind.
The pythonfmu bound is below the 5.5 MB a class made anew by each instantiation and never freed gave
(airsusp_slave.first_definition).

Files: the same process runs with its working directory, HOME and TMPDIR in empty temporary folders; after
the cycles it runs 3 instances through check.run, an FMU state and its serialization, and fmi2Reset. When it
has ended those folders are still empty (the extraction folder, made in TMPDIR, is removed at exit), and the
FMU's extraction folder kept exactly the files it was extracted with, through the cycles and those runs.
The FMUs have no String variable (a test asserts it), so no parameter, input or file can carry code
for them to run; the pythonfmu kind runs only the scripts in its own resources/.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from fmu_kinds import CASES, fmu_of

pytestmark = pytest.mark.fmu

CYCLES, WARMUP = 1000, 50
LIMIT_MB = {"python": 4.0, "native": 1.0}

_CYCLER = textwrap.dedent("""
    import ctypes, json, os, sys
    from ctypes import byref, c_double, c_void_p
    from pathlib import Path
    import fmpy
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE, calloc, free)
    from airsusp_fmu import check

    info = check.load(sys.argv[1])
    cycles, warmup = int(sys.argv[2]), int(sys.argv[3])

    def extracted():
        return sorted((os.path.relpath(os.path.join(r, f), info.unzipdir), os.path.getsize(os.path.join(r, f)))
                      for r, _, fs in os.walk(info.unzipdir) for f in fs)
    files = extracted()
    binary = str(Path(info.unzipdir, "binaries", fmpy.platform, info.identifier + fmpy.sharedLibraryExtension))
    guid, uri = info.guid.encode(), Path(info.unzipdir, "resources").as_uri().encode()
    messages = []   # of the current cycle (a host that keeps every message grows itself)
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, text: messages.append((status, text)))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    outs = info.of("output", "Real")
    out_vr, out_buf = (ctypes.c_uint * len(outs))(*[v.vr for v in outs]), (c_double * len(outs))()
    STEPS = 5

    def inputs(k):
        # check.run's excitation at communication point k: the variables' value references and values
        values = check.excitation(info, k)
        return len(values), (ctypes.c_uint * len(values))(*[v.vr for v in values]), (c_double * len(values))(*values.values())
    excitations = [inputs(k) for k in range(warmup + cycles + STEPS)]
    page = os.sysconf("SC_PAGE_SIZE")

    def rss():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * page

    def ok(status, what):
        if status != 0:
            raise RuntimeError(f"{what} returned {status}: {messages}")

    def cycle(k):
        del messages[:]
        dll = ctypes.CDLL(binary)       # dlopen, as a host that loads the FMU per run does
        dll.fmi2Instantiate.restype = c_void_p
        address = dll.fmi2Instantiate(f"cycle{k}".encode(), 1, guid, uri, byref(cb), 0, 1)  # fmi2CoSimulation, logging on
        if not address:
            raise RuntimeError(f"fmi2Instantiate returned NULL: {messages}")
        comp = c_void_p(address)
        ok(dll.fmi2SetupExperiment(comp, 0, c_double(0.0), c_double(info.start), 0, c_double(0.0)), "SetupExperiment")
        ok(dll.fmi2EnterInitializationMode(comp), "EnterInitializationMode")
        ok(dll.fmi2ExitInitializationMode(comp), "ExitInitializationMode")
        for j in range(STEPS):
            n, vr, values = excitations[k + j]
            ok(dll.fmi2SetReal(comp, vr, n, values), "SetReal")
            ok(dll.fmi2DoStep(comp, c_double(info.start + j * info.step), c_double(info.step), 1), "DoStep")
            ok(dll.fmi2GetReal(comp, out_vr, len(outs), out_buf), "GetReal")
        ok(dll.fmi2Terminate(comp), "Terminate")
        dll.fmi2FreeInstance(comp)
        fmpy.freeLibrary(dll._handle)   # dlclose

    for k in range(warmup):
        cycle(k)
    before = rss()
    for k in range(cycles):
        cycle(warmup + k)
    after = rss()
    for k in range(3):   # what else a host does with an instance: check.run, an FMU state, its bytes, fmi2Reset
        inst = check.LoggingInstance(info, f"files{k}")
        inst.initialize()
        check.run(inst, 20, k0=k)
        st, state = inst.get_state()
        st, blob = inst.serialize(state)
        inst.call("Reset")
        inst.free()
    # the interpreter may cache the resources' bytecode only if the FMU lets it: it must not
    new = sorted(set(extracted()) - set(files))
    print(json.dumps({"before": before, "after": after, "cycles": cycles, "new": new, "cwd": sorted(os.listdir("."))}))
""")


def _env(**extra):
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, **extra)
    env["PYTHONPATH"] = str(root) + os.pathsep + env.get("PYTHONPATH", "")
    return env


class Cycler:
    """The cycling process of one FMU, its working directory, HOME and TMPDIR each an empty folder of its own."""

    def __init__(self, path: Path, folder: Path):
        self.home, self.work, self.tmp = (folder / part for part in ("home", "work", "tmp"))
        for part in (self.home, self.work, self.tmp):
            part.mkdir(parents=True)
        self.proc = subprocess.Popen([sys.executable, "-c", _CYCLER, str(path), str(CYCLES), str(WARMUP)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=self.work,
                                     env=_env(HOME=str(self.home), TMPDIR=str(self.tmp)))
        self._ended = None

    def result(self) -> dict:
        """The process's report (it must have ended with status 0); waits for it the first time."""
        if self._ended is None:
            self._ended = self.proc.communicate(timeout=900)
        out, err = self._ended
        assert self.proc.returncode == 0, f"the cycling process ended with status {self.proc.returncode}: {err[-3000:]}"
        return json.loads(out.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def cyclers(fmu_paths, tmp_path_factory):
    """One cycling process per FMU, all started at once (the machine's cores work on them together)."""
    procs = {}
    for kind, name in CASES:
        try:
            path = fmu_of(fmu_paths, kind, name)
        except pytest.skip.Exception:
            continue
        procs[kind, name] = Cycler(path, tmp_path_factory.mktemp(f"cycle-{kind}-{name}"))
    yield procs
    for c in procs.values():
        if c.proc.poll() is None:
            c.proc.kill()
            c.proc.wait()


@pytest.mark.parametrize("kind,name", CASES)
def test_1000_cycles_no_crash_bounded_memory(fmu_paths, cyclers, kind, name):
    fmu_of(fmu_paths, kind, name)
    m = cyclers[kind, name].result()
    growth_mb = (m["after"] - m["before"]) / 2**20
    print(f"\n{kind} {name}: {m['cycles']} instantiate/step/free cycles, resident memory "
          f"{m['before'] / 2**20:.1f} MB -> {m['after'] / 2**20:.1f} MB ({growth_mb:+.2f} MB)")
    assert growth_mb < LIMIT_MB[kind]


@pytest.mark.parametrize("kind,name", CASES)
def test_writes_no_file(fmu_paths, cyclers, kind, name):
    fmu_of(fmu_paths, kind, name)
    cycler = cyclers[kind, name]
    m = cycler.result()
    assert m["new"] == [], f"files appeared in the FMU's extraction folder: {m['new']}"
    assert m["cwd"] == []
    assert list(cycler.home.iterdir()) == [], "the FMU wrote into HOME"
    assert list(cycler.work.iterdir()) == [], "the FMU wrote into the working directory"
    # the extraction folder was made in TMPDIR and removed at exit: anything left there the FMU wrote
    assert list(cycler.tmp.iterdir()) == [], "a file was left in TMPDIR"


@pytest.mark.parametrize("kind,name", CASES)
def test_no_string_variable_carries_code(fmu_paths, kind, name):
    """No String variable: no parameter or input can hand the FMU a text (code, a path) to run or read."""
    from fmpy import read_model_description
    md = read_model_description(str(fmu_of(fmu_paths, kind, name)))
    assert [v.name for v in md.modelVariables if v.type == "String"] == []
    assert {v.type for v in md.modelVariables} <= {"Real", "Integer", "Boolean"}


def test_instantiating_keeps_the_hosts_bytecode_setting(fmu_paths):
    """The status layer turns sys.dont_write_bytecode on only while pythonfmu imports the slave (so the
    FMU's extraction folder gets no __pycache__) and puts the host's own value back."""
    import sys
    from airsusp_fmu.compliance.raw import RawInstance
    before = sys.dont_write_bytecode
    try:
        for setting in (False, True):
            sys.dont_write_bytecode = setting
            with RawInstance(fmu_paths["FAVStrut"]) as inst:
                inst.initialize()
                assert sys.dont_write_bytecode is setting
    finally:
        sys.dont_write_bytecode = before
