"""Reliability: 1000 instantiate/step/free cycles per FMU in one process, and an FMU touches no file.

Each FMU cycles in a subprocess of its own, so a crash shows as a failed test with its exit status.
A cycle is what a host that loads the FMU per run does: load the shared library (dlopen), instantiate,
initialize, step, terminate, free, unload (dlclose), through the package's raw instance with a lean
ctypes stand-in for fmpy's FMU2Slave: fmpy wraps each of the library's functions in Python at every load
(3 ms a load, most of a native cycle), which only the host pays; the FMU sees the same calls.
Resident memory is read from /proc/self/statm (resident pages x page size) after a warm-up of 50
cycles and again after 1000 more: it may grow less than 4 MB for the pythonfmu kind (an interpreter
inside; pythonfmu 0.7.0 itself keeps about 2 kB of each instantiation) and less than 1 MB for the native kind.
The pythonfmu bound is below the 5.5 MB a class made anew by each instantiation and never freed gave
(airsusp_slave.first_definition).

Files: an FMU runs with its working directory, HOME and TMPDIR in empty temporary folders; afterwards
they are still empty (the extraction folder, made in TMPDIR, is removed at exit) and while it ran, the
FMU's extraction folder kept exactly the files it was extracted with.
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
    from pathlib import Path
    import fmpy, fmpy.fmi2
    from airsusp_fmu import check

    class LeanSlave:
        # what RawInstance uses of fmpy's FMU2Slave: dll, component, instantiate, freeInstance
        def __init__(self, guid, unzipDirectory, modelIdentifier, instanceName):
            self.guid, self.unzipDirectory, self.instanceName = guid, unzipDirectory, instanceName
            binary = Path(unzipDirectory, "binaries", fmpy.platform, modelIdentifier + fmpy.sharedLibraryExtension)
            self.dll = ctypes.CDLL(str(binary))
            self.dll.fmi2Instantiate.restype = ctypes.c_void_p
            self.dll.fmi2FreeInstance.restype = None
            self.component = None

        def instantiate(self, loggingOn, callbacks):
            address = self.dll.fmi2Instantiate(self.instanceName.encode(), fmpy.fmi2.fmi2CoSimulation,
                                               self.guid.encode(), Path(self.unzipDirectory, "resources").as_uri().encode(),
                                               ctypes.byref(callbacks), 0, int(loggingOn))
            self.component = ctypes.c_void_p(address) if address else None  # passed as a pointer, argtypes unset

        def freeInstance(self):
            self.dll.fmi2FreeInstance(self.component)
            fmpy.freeLibrary(self.dll._handle)

    fmpy.fmi2.FMU2Slave = LeanSlave
    info = check.load(sys.argv[1])
    cycles, warmup = int(sys.argv[2]), int(sys.argv[3])
    page = os.sysconf("SC_PAGE_SIZE")

    def rss():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * page

    def cycle(k):
        inst = check.LoggingInstance(info, f"cycle{k}")
        inst.initialize()
        check.run(inst, 5, k0=k)
        assert inst.call("Terminate") == check.OK
        inst.free()

    for k in range(warmup):
        cycle(k)
    before = rss()
    for k in range(cycles):
        cycle(k)
    print(json.dumps({"before": before, "after": rss(), "cycles": cycles}))
""")


def _env(env=None):
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ if env is None else env)
    env["PYTHONPATH"] = str(root) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _run_python(code: str, *args, cwd=None, env=None, timeout=600):
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=_env(env), timeout=timeout)


@pytest.fixture(scope="module")
def cyclers(fmu_paths):
    """One cycling process per FMU, all started at once (the machine's cores work on them together)."""
    procs = {}
    for kind, name in CASES:
        try:
            path = fmu_of(fmu_paths, kind, name)
        except pytest.skip.Exception:
            continue
        procs[kind, name] = subprocess.Popen([sys.executable, "-c", _CYCLER, str(path), str(CYCLES), str(WARMUP)],
                                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    yield procs
    for p in procs.values():
        if p.poll() is None:
            p.kill()
            p.wait()


@pytest.mark.parametrize("kind,name", CASES)
def test_1000_cycles_no_crash_bounded_memory(fmu_paths, cyclers, kind, name):
    fmu_of(fmu_paths, kind, name)
    proc = cyclers[kind, name]
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, f"the cycling process ended with status {proc.returncode}: {err[-3000:]}"
    m = json.loads(out.strip().splitlines()[-1])
    growth_mb = (m["after"] - m["before"]) / 2**20
    print(f"\n{kind} {name}: {m['cycles']} instantiate/step/free cycles, resident memory "
          f"{m['before'] / 2**20:.1f} MB -> {m['after'] / 2**20:.1f} MB ({growth_mb:+.2f} MB)")
    assert growth_mb < LIMIT_MB[kind]


_TOUCH = textwrap.dedent("""
    import os, sys
    from airsusp_fmu import check
    info = check.load(sys.argv[1])
    before = sorted((os.path.relpath(os.path.join(r, f), info.unzipdir), os.path.getsize(os.path.join(r, f)))
                    for r, _, fs in os.walk(info.unzipdir) for f in fs)
    for k in range(3):
        inst = check.LoggingInstance(info, f"files{k}")
        inst.initialize()
        check.run(inst, 20, k0=k)
        st, state = inst.get_state()
        st, blob = inst.serialize(state)
        inst.call("Reset")
        inst.free()
    after = sorted((os.path.relpath(os.path.join(r, f), info.unzipdir), os.path.getsize(os.path.join(r, f)))
                   for r, _, fs in os.walk(info.unzipdir) for f in fs)
    new = sorted(set(after) - set(before))
    # the interpreter may cache the resources' bytecode only if the FMU lets it: it must not
    print("NEW", new)
    print("CWD", sorted(os.listdir(".")))
""")


@pytest.mark.parametrize("kind,name", CASES)
def test_writes_no_file(fmu_paths, kind, name, tmp_path):
    path = fmu_of(fmu_paths, kind, name)
    home = tmp_path / "home"
    work = tmp_path / "work"
    home.mkdir()
    work.mkdir()
    env = dict(os.environ, HOME=str(home), TMPDIR=str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    res = _run_python(_TOUCH, path, cwd=work, env=env)
    assert res.returncode == 0, res.stderr[-3000:]
    lines = dict(line.split(" ", 1) for line in res.stdout.splitlines() if line[:3] in ("NEW", "CWD"))
    assert lines["NEW"] == "[]", f"files appeared in the FMU's extraction folder: {lines['NEW']}"
    assert lines["CWD"] == "[]"
    assert list(home.iterdir()) == [], "the FMU wrote into HOME"
    assert list(work.iterdir()) == [], "the FMU wrote into the working directory"
    # the extraction folder was made in TMPDIR and removed at exit: anything left there the FMU wrote
    assert list((tmp_path / "tmp").iterdir()) == [], "a file was left in TMPDIR"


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
