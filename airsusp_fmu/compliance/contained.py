"""The checks that load an FMU, run in a child process: an FMU that crashes or hangs fails its check, not ``check``.

An untrusted FMU's binary runs inside the process that loads it: a segmentation fault there ended
``airsusp-fmu check`` with no report, and an endless loop never returned. :func:`run_contained` runs the
loading checks one after another in a child process, which sends each result back as it finishes. A child
that dies fails the check it was in, naming the signal or the exit code; one that takes longer than
``timeout`` in a check is killed and fails it; the checks after it run in a new child. A child's own start
(the interpreter, the imports, reading the job) is not counted in ``timeout``: it says when it is ready.

The child is this module run by this interpreter (``python -m airsusp_fmu.compliance.contained FD``), not a
``multiprocessing`` process: spawning one would run the caller's main script again in the child (a script that
calls :func:`~airsusp_fmu.compliance.check.run_checks` without ``if __name__ == "__main__"``), and forking one
would copy the caller's threads' locks. It reads the job (the caller's ``sys.path``, then the checks and their
argument, pickled) from its standard input and writes the results to the pipe ``FD``, so that what the FMU
prints on standard output goes where the caller's does and cannot break the results.
"""
from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
from multiprocessing.connection import Connection
from typing import Any, Callable, Dict, List, Sequence, Tuple

from .results import CheckResult, guarded

__all__ = ["run_contained", "CHECK_TIMEOUT", "STARTUP_TIMEOUT"]

#: longest a loading check may take [s] before it is failed as a hang: generous for a slow FMU of another tool
#: (the slowest of ours, many-instances of the pythonfmu BPRQuarterCar2, took 0.9 s on a loaded 2-core machine)
CHECK_TIMEOUT = 600.0

#: longest a child may take to start and read its job [s] (an interpreter and this package's imports): not counted
#: in a check's ``timeout``, so that a loaded machine's slow start is not taken for a hanging FMU
STARTUP_TIMEOUT = 300.0

#: what a child sends once it has read its job, before its first check
_READY = ("", "ready")

#: (name, check function): the function takes the argument every check of a run takes (an FMUInfo, ...)
Check = Tuple[str, Callable[[Any], CheckResult]]


def _death(exitcode) -> str:
    """How a child ended, as a check's failure says it."""
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"ended with exit code {exitcode} before it reported"


def _start(info: Any, checks: Sequence[Check]) -> Tuple[subprocess.Popen, Connection]:
    """A child running ``checks`` on ``info``, and the end of the pipe its results come through."""
    read, write = os.pipe()
    # the caller's path finds this package (and the checks' modules) whether installed or not
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    try:
        proc = subprocess.Popen([sys.executable, "-m", __name__, str(write)], stdin=subprocess.PIPE,
                                pass_fds=(write,), env=env)
    finally:
        os.close(write)               # the child holds the writing end: its death ends the pipe
    results = Connection(read, writable=False)
    try:
        proc.stdin.write(pickle.dumps(list(sys.path)) + pickle.dumps((info, list(checks))))
        proc.stdin.close()
    except BrokenPipeError:           # it died before it read the job: the first check says how
        pass
    return proc, results


def _one_child(info: Any, checks: Sequence[Check], timeout: float, done: Dict[str, CheckResult]) -> None:
    """Run ``checks`` in one child until it finishes them, dies or hangs; the results go into ``done``, the check
    it died or hung in as failed."""
    proc, results = _start(info, checks)
    try:
        if not _started(proc, results, checks[0][0], done):
            return
        for name, _ in checks:
            if not results.poll(timeout):
                proc.kill()
                done[name] = CheckResult(name, "fail", f"the FMU did not finish this check within {timeout:g} s "
                                                       "(the process running it was killed)")
                return
            try:
                got, result = results.recv()
            except EOFError:          # the child died in this check
                done[name] = CheckResult(name, "fail", f"the FMU crashed the process running this check "
                                                       f"({_death(proc.wait())})")
                return
            done[got] = result
    except BaseException:             # an interrupt: the child goes with it
        proc.kill()
        raise
    finally:
        results.close()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _started(proc: subprocess.Popen, results: Connection, first: str, done: Dict[str, CheckResult]) -> bool:
    """Whether the child read its job within :data:`STARTUP_TIMEOUT`; if not, the check it would have run first
    fails, saying why."""
    if not results.poll(STARTUP_TIMEOUT):
        proc.kill()
        done[first] = CheckResult(first, "fail", f"the process to run this check did not start within "
                                                 f"{STARTUP_TIMEOUT:g} s (it was killed)")
        return False
    try:
        results.recv()
    except EOFError:                  # it died reading the job (the checks' argument could not be unpickled)
        done[first] = CheckResult(first, "fail", f"the process to run this check ended before it started "
                                                 f"({_death(proc.wait())})")
        return False
    return True


def run_contained(info: Any, checks: Sequence[Check], timeout: float = CHECK_TIMEOUT) -> List[CheckResult]:
    """The results of ``checks`` (``(name, check function)``, each function picklable: a module's own) on
    ``info`` (their argument, picklable: an :class:`~airsusp_fmu.compliance.description.FMUInfo`, ...), in their
    order, run in child processes (see :mod:`airsusp_fmu.compliance.contained`).

    ``timeout`` [s]: the longest one check may take before it is failed as a hang (a child's start, within
    :data:`STARTUP_TIMEOUT`, not counted).
    """
    done: Dict[str, CheckResult] = {}
    while len(done) < len(checks):
        _one_child(info, [c for c in checks if c[0] not in done], timeout, done)
    return [done[name] for name, _ in checks]


def _serve(fd: int) -> None:
    """The child: the job from standard input, each check's ``(name, result)`` to the pipe ``fd`` as it ends."""
    results = Connection(fd, readable=False)
    job = sys.stdin.buffer
    sys.path[:] = pickle.load(job)    # the caller's: its check functions import as they did there
    info, checks = pickle.load(job)
    results.send(_READY)
    for name, f in checks:
        results.send((name, guarded(name, lambda f=f: f(info))))
    results.close()


if __name__ == "__main__":
    _serve(int(sys.argv[1]))
