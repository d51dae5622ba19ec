"""The checks that load an FMU, run in a child process: an FMU that crashes or hangs fails its check, not ``check``.

An untrusted FMU's binary runs inside the process that loads it: a segmentation fault there ended
``airsusp-fmu check`` with no report, and an endless loop never returned. :func:`run_contained` runs the
loading checks one after another in a child process (``multiprocessing``'s spawn: a fresh interpreter, nothing of
this one's state), which sends each result back as it finishes. A child that dies fails the check it was in,
naming the signal or the exit code; one that takes longer than ``timeout`` is killed and fails it too; the
checks after it run in a new child.
"""
from __future__ import annotations

import multiprocessing
import signal
from typing import Any, Callable, Dict, List, Sequence, Tuple

from .results import CheckResult, guarded

__all__ = ["run_contained", "CHECK_TIMEOUT"]

#: longest a loading check may take [s] before it is failed as a hang (the slowest of ours, many-instances of a
#: pythonfmu FMU on a loaded 2-core machine, takes about 20 s)
CHECK_TIMEOUT = 600.0

#: (name, check function): the function takes the argument every check of a run takes (an FMUInfo, ...)
Check = Tuple[str, Callable[[Any], CheckResult]]


def _child(info: Any, checks: Sequence[Check], conn) -> None:
    """Run ``checks`` on ``info`` in order, sending ``(name, result)`` after each."""
    for name, f in checks:
        conn.send((name, guarded(name, lambda f=f: f(info))))
    conn.close()


def _death(exitcode) -> str:
    """How a child ended, as a check's failure says it."""
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"ended with exit code {exitcode} before it reported"


def _one_child(info: Any, checks: Sequence[Check], timeout: float, done: Dict[str, CheckResult]) -> None:
    """Run ``checks`` in one child until it finishes them, dies or hangs; the results go into ``done``, the check
    it died or hung in as failed."""
    ctx = multiprocessing.get_context("spawn")
    receive, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(info, list(checks), send), daemon=True)
    proc.start()
    send.close()                                  # the child holds the sending end: its death ends the pipe
    try:
        for name, _ in checks:
            if not receive.poll(timeout):
                proc.kill()
                done[name] = CheckResult(name, "fail", f"the FMU did not finish this check within {timeout:g} s "
                                                       "(the process running it was killed)")
                return
            try:
                got, result = receive.recv()
            except EOFError:                      # the child died in this check
                proc.join()
                done[name] = CheckResult(name, "fail", f"the FMU crashed the process running this check "
                                                       f"({_death(proc.exitcode)})")
                return
            done[got] = result
    finally:
        receive.close()
        proc.join(timeout=10)
        if proc.is_alive():
            proc.kill()
            proc.join()


def run_contained(info: Any, checks: Sequence[Check], timeout: float = CHECK_TIMEOUT) -> List[CheckResult]:
    """The results of ``checks`` (``(name, check function)``, each function picklable: a module's own) on
    ``info`` (their argument, picklable: an :class:`~airsusp_fmu.compliance.description.FMUInfo`, ...), in their
    order, run in child processes (see :mod:`airsusp_fmu.compliance.contained`).

    ``timeout`` [s]: the longest one check may take before it is failed as a hang.
    """
    done: Dict[str, CheckResult] = {}
    while len(done) < len(checks):
        _one_child(info, [c for c in checks if c[0] not in done], timeout, done)
    return [done[name] for name, _ in checks]
