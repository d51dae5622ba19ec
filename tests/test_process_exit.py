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

import pytest

from tools import require_tool

pytestmark = pytest.mark.fmu

SESSION = r"""
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path = sys.argv[1]
md = read_model_description(path)
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier)
slave.instantiate()
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
slave.doStep(0.0, 1e-3)
slave.terminate()
slave.freeInstance()
print("done")
"""


def test_no_use_after_free_in_pythonfmu_at_exit(fmu_paths, tmp_path):
    valgrind = require_tool("valgrind")
    script = tmp_path / "session.py"
    script.write_text(SESSION)
    env = dict(os.environ, PYTHONMALLOC="malloc")
    res = subprocess.run([valgrind, "--error-limit=no", sys.executable, str(script), str(fmu_paths["BPRStrut"])],
                         capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    assert res.returncode == 0 and "done" in res.stdout, res.stderr[-2000:]
    assert "finalizePythonInterpreter" not in res.stderr, res.stderr[-4000:]
