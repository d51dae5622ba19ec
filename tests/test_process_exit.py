"""A process that loaded a pythonfmu FMU exits cleanly.

pythonfmu 0.7.0's library keeps its Python state in a static shared_ptr that one of its exit handlers
destroys; its unload hook, which runs after every exit handler, then assigns to the destroyed object.
That use after free corrupted the heap at exit now and then ("corrupted double-linked list", exit
134, after correct results). The status layer releases the state from an exit handler of its own that
runs first. Memcheck sees the use after free on every exit, so the test runs a short session under
valgrind and looks for it.
"""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import pytest
from fmpy import read_model_description

from tools import require_tool

pytestmark = pytest.mark.fmu

#: the session through ctypes alone (the FMU extracted beforehand): the exit path is the FMU library's, and
#: valgrind runs no import of fmpy and numpy (10 s of one core under memcheck, of the test's 24 s)
SESSION = r"""
import ctypes, sys
from pathlib import Path
unzipdir, identifier, guid = sys.argv[1:4]
lib = ctypes.CDLL(str(Path(unzipdir, "binaries", "linux64", identifier + ".so")))
libc = ctypes.CDLL(None)
LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
ALLOC = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)
FREE = ctypes.CFUNCTYPE(None, ctypes.c_void_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]


libc.calloc.restype, libc.calloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t, ctypes.c_size_t]
libc.free.argtypes = [ctypes.c_void_p]
callbacks = Callbacks(LOGGER(lambda *args: None), ALLOC(libc.calloc), FREE(libc.free), None, None)
lib.fmi2Instantiate.restype = ctypes.c_void_p
lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                ctypes.POINTER(Callbacks), ctypes.c_int, ctypes.c_int]
for name in ("SetupExperiment", "EnterInitializationMode", "ExitInitializationMode", "DoStep", "Terminate",
             "FreeInstance"):
    getattr(lib, "fmi2" + name).argtypes = [ctypes.c_void_p] + {
        "SetupExperiment": [ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_int, ctypes.c_double],
        "DoStep": [ctypes.c_double, ctypes.c_double, ctypes.c_int]}.get(name, [])
lib.fmi2FreeInstance.restype = None
c = lib.fmi2Instantiate(b"exit", 1, guid.encode(), Path(unzipdir, "resources").as_uri().encode(),
                        ctypes.byref(callbacks), 0, 0)
assert c, "fmi2Instantiate returned NULL"
assert [lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), lib.fmi2EnterInitializationMode(c),
        lib.fmi2ExitInitializationMode(c), lib.fmi2DoStep(c, 0.0, 1e-3, 1), lib.fmi2Terminate(c)] == [0] * 5
lib.fmi2FreeInstance(c)
libc.dlclose.argtypes = [ctypes.c_void_p]
libc.dlclose(lib._handle)  # as fmpy's freeInstance does: the library stays loaded only if it pins itself
print("done")
"""


def test_no_use_after_free_in_pythonfmu_at_exit(fmu_paths, tmp_path):
    valgrind = require_tool("valgrind")
    md = read_model_description(str(fmu_paths["BPRStrut"]))
    with zipfile.ZipFile(fmu_paths["BPRStrut"]) as z:
        z.extractall(tmp_path / "fmu")
    script = tmp_path / "session.py"
    script.write_text(SESSION)
    env = dict(os.environ, PYTHONMALLOC="malloc")
    res = subprocess.run([valgrind, "--error-limit=no", sys.executable, str(script), str(tmp_path / "fmu"),
                          md.coSimulation.modelIdentifier, md.guid],
                         capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    assert res.returncode == 0 and "done" in res.stdout, res.stderr[-2000:]
    assert "finalizePythonInterpreter" not in res.stderr, res.stderr[-4000:]
