"""The executor: sweeps (frequencies, amplitudes, design variants) in this process, a process pool or on dask.

This is the only place that fans out. A batch of :class:`SweepTask` is checked
once in the calling process (method, numerical settings, frequencies, start
values: each problem named before any work is shipped), cut into *units* (a
stepped sweep into interleaved frequency chunks, a multisine whole), measured
by :func:`airsusp_fmu.sweeps.measure.measure` on one open FMU per unit, and
assembled into :class:`~airsusp_fmu.sweeps.result.SweepResult` objects.

Why processes: a pythonfmu FMU runs in the host's interpreter, so all FMU
instances of one process share one GIL, and ``fmpy.simulate_fmu`` is not
thread-safe. Each worker process opens each FMU once and reuses the instance
(``fmi2Reset``) for every unit it gets.

- ``jobs=1``: in this process, no pool; an open FMU passed in is used as it is;
- ``jobs=N`` or ``None`` (one per available CPU): a ``spawn`` process pool. Its
  workers need only this package: they start without importing the caller's
  main module, so a plain script without an ``if __name__ == "__main__":``
  guard, an interactive session and a notebook all work with the defaults;
- ``client=dask.distributed.Client(...)``: the same units on an existing
  cluster. The FMU files are sent to the workers (``client.scatter``) and
  cached there by content hash, so workers need the ``airsusp_fmu`` package
  but not the files.

Results are identical whichever way they run: every frequency starts from a
reset instance, so a point does not depend on its chunk.
"""
from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import threading
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple

import numpy as np

from ..host.instance import FMUDiscard, FMUError, FMUInstance, LogMessage, RefusedStartValueError
from ..host.locate import file_digest, resolve_fmu
from .measure import METHODS, MeasureSettings, RawSweep, ResponseSpec, log_frequencies, measure, response_spec
from ..physics import ParameterError, Violation
from ..physics.rules import raise_all
from .result import SweepResult, assemble
from ..host.settings import DEFAULT_AMPLITUDE, DEFAULT_TOL, check_settings, frequency_problem, setting_violations
from ..host.start_values import CheckedStartValues

__all__ = ["SweepTask", "run_sweeps", "sweep_batch", "available_cpus", "connect"]


def available_cpus() -> int:
    """CPUs this process may use (affinity-aware)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class SweepTask:
    """One sweep to run: an FMU (open, path or name), its frequencies [Hz] and settings.

    See :func:`airsusp_fmu.sweeps.sweep.sweep` for the meaning and :data:`airsusp_fmu.host.settings.SETTINGS`
    for the valid range of each setting.
    """

    fmu: Any
    frequencies: Sequence[float]
    amplitude: float = DEFAULT_AMPLITUDE
    method: str = "stepped"
    start_values: Any = None
    output: Optional[str] = None
    steps_per_period: Optional[int] = None
    tol: float = DEFAULT_TOL
    label: str = ""
    stiffness: bool = False
    max_periods: Optional[int] = None

    @property
    def settings(self) -> MeasureSettings:
        return MeasureSettings(amplitude=self.amplitude, steps_per_period=self.steps_per_period, tol=self.tol,
                               max_periods=self.max_periods)


@dataclass
class _Prepared:
    """A task checked in the calling process: its open FMU, what is measured, checked start values."""

    task: SweepTask
    fmu: FMUInstance
    frequencies: np.ndarray
    spec: ResponseSpec
    start_values: CheckedStartValues


@dataclass
class _Unit:
    """What one worker call measures (picklable: plain data only)."""

    task: int
    chunk: int
    path: str
    name: str
    method: str
    frequencies: np.ndarray
    spec: ResponseSpec
    start_values: CheckedStartValues
    settings: MeasureSettings
    digest: str = ""
    data: Optional[bytes] = None


@dataclass
class _Failure:
    """An exception of a worker as data, rebuilt in the calling process by :func:`_rebuild`."""

    category: str                  # "fmu", "refused", "parameter" or "bug"
    text: str
    fmu: str = ""
    function: str = ""
    status: int = 0
    discard: bool = False
    log: List[Tuple[int, str, str]] = field(default_factory=list)
    context: str = ""
    violations: List[Violation] = field(default_factory=list)


@dataclass
class _Outcome:
    raw: Optional[RawSweep] = None
    failure: Optional[_Failure] = None


# =========================================================================== worker side
_WORKER_FMUS: Dict[Tuple[str, int, int], FMUInstance] = {}


def _cached_fmu(path: str) -> FMUInstance:
    """This process's open instance of the FMU file ``path`` (opened once per file version, reused)."""
    st = os.stat(path)
    key = (str(path), st.st_mtime_ns, st.st_size)   # a rebuilt file is another FMU
    fmu = _WORKER_FMUS.get(key)
    if fmu is None:
        fmu = FMUInstance(path, build=False)
        _WORKER_FMUS[key] = fmu
    return fmu


def _materialize(name: str, digest: str, data: bytes) -> str:
    """Write a shipped FMU into this worker's cache (by content hash) once; its path."""
    folder = Path(tempfile.gettempdir()) / "airsusp_fmu_cache" / digest
    path = folder / f"{name}.fmu"
    if not path.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{name}.{os.getpid()}.tmp"
        tmp.write_bytes(data)
        tmp.replace(path)
    return str(path)


def _failure(exc: BaseException) -> _Failure:
    log = [(m.status, m.category, m.message) for m in getattr(exc, "log", [])]
    if isinstance(exc, RefusedStartValueError):
        return _Failure("refused", str(exc), exc.fmu, exc.function, exc.status, log=log,
                        violations=list(exc.violations))
    if isinstance(exc, FMUError):
        return _Failure("fmu", str(exc), exc.fmu, exc.function, exc.status, isinstance(exc, FMUDiscard), log,
                        exc.context)
    if isinstance(exc, ParameterError):
        return _Failure("parameter", str(exc), violations=list(exc.violations))
    return _Failure("bug", f"{exc!r}\n{traceback.format_exc()}")


def _run_unit(unit: _Unit, fmu: Optional[FMUInstance] = None, progress: bool = False) -> _Outcome:
    """Measure one unit; an exception comes back as data (FMU and parameter errors are rebuilt by the caller)."""
    try:
        if fmu is None:
            path = _materialize(unit.name, unit.digest, unit.data) if unit.data is not None else unit.path
            fmu = _cached_fmu(path)
        return _Outcome(raw=measure(fmu, unit.method, unit.frequencies, unit.spec, unit.start_values,
                                    unit.settings, progress))
    except Exception as exc:
        return _Outcome(failure=_failure(exc))


def _run_remote(unit: _Unit, data: bytes) -> _Outcome:
    unit.data = data
    return _run_unit(unit)


# =========================================================================== calling side
def _rebuild(f: _Failure, unit: _Unit) -> BaseException:
    """The worker's exception again, naming the FMU and the sweep's frequencies."""
    log = [LogMessage(*m) for m in f.log]
    if f.category == "refused":
        return RefusedStartValueError(f.violations, f.fmu, f.function, f.status, log)
    if f.category == "fmu":
        return (FMUDiscard if f.discard else FMUError)(f.fmu, f.function, f.status, log, f.context)
    if f.category == "parameter":
        return ParameterError(f.violations, unit.name)
    freqs = ", ".join(f"{x:.6g}" for x in unit.frequencies[:6])
    return RuntimeError(f"{unit.name}: the sweep at {freqs} Hz failed in a worker:\n{f.text}")


def _collect(outcome: _Outcome, unit: _Unit) -> RawSweep:
    if outcome.failure is not None:
        raise _rebuild(outcome.failure, unit)
    return outcome.raw


def _chunks_per_task(tasks: int, workers: int) -> int:
    """About four units per worker, and a whole number of rounds when the tasks are alike."""
    if workers <= 1:
        return 1
    per = max(1, math.ceil(4 * workers / tasks))
    while (tasks * per) % workers:
        per += 1
    return per


def _units(prepared: Sequence[_Prepared], workers: int) -> List[_Unit]:
    per = _chunks_per_task(len(prepared), workers)
    units = []
    for i, p in enumerate(prepared):
        f, t = p.frequencies, p.task
        k = min(per, f.size) if t.method == "stepped" else 1
        for c in range(k):  # interleaved: every chunk gets low and high (slow) frequencies alike
            units.append(_Unit(i, c, str(p.fmu.path), p.fmu.name, t.method, f[c::k], p.spec, p.start_values,
                               t.settings))
    return units


def _prepare(task: SweepTask, fmu: FMUInstance) -> _Prepared:
    """Check a task once, collecting every problem of its settings before raising."""
    freqs = np.asarray(task.frequencies, dtype=float).ravel()
    problems = setting_violations({"amplitude": task.amplitude, "steps_per_period": task.steps_per_period,
                                   "tol": task.tol, "max_periods": task.max_periods})
    if task.method not in METHODS:
        problems.append(Violation("method", task.method, "", " or ".join(repr(m) for m in METHODS)))
    problems.append(frequency_problem(freqs))
    raise_all(problems, f"sweep of {fmu.name}")
    values = fmu.check_start_values(task.start_values) if task.start_values is not None else \
        CheckedStartValues(model=fmu.name)
    return _Prepared(task, fmu, freqs, response_spec(fmu, task.output, task.stiffness), values)


def _open(task: SweepTask, fmu_dir) -> FMUInstance:
    if isinstance(task.fmu, FMUInstance):
        return task.fmu
    return _cached_fmu(str(resolve_fmu(task.fmu, fmu_dir)))


def run_sweeps(tasks: Sequence[SweepTask], jobs: Optional[int] = None, client=None, fmu_dir=None,
               progress: bool = False) -> List[SweepResult]:
    """Run sweeps, in parallel; results in the order of ``tasks``.

    Parameters
    ----------
    tasks : sequence of SweepTask
    jobs : int or None
        Worker processes, >= 1 (1: in this process; None: one per available CPU, or this process
        when every task's FMU is native, whose sweeps are faster than a pool's start). Ignored with ``client``.
    client : dask.distributed.Client, optional
        Run on this cluster.
    fmu_dir : path, optional
        Folder of built FMUs for tasks that name an FMU (built there if missing or stale).
    progress : bool
        A tqdm bar over the units (over the frequencies of a single unit run here).

    Raises
    ------
    ParameterError, StartValueError
        A setting or a start value out of its range: all of a task's problems, before any work.
    FMUError
        The first failing unit's error, naming the FMU and the frequency, with the FMU's log.
    """
    tasks = list(tasks)
    check_settings("sweep", {"jobs": jobs})
    if not tasks:
        return []
    prepared = [_prepare(t, _open(t, fmu_dir)) for t in tasks]
    workers = _dask_workers(client) if client is not None else (jobs or _default_workers(prepared))
    units = _units(prepared, workers)
    local = {str(p.fmu.path): p.fmu for p in prepared}
    raws = execute(units, workers, client, progress, local)
    out = []
    for i, p in enumerate(prepared):
        raw = RawSweep.concat([r for u, r in zip(units, raws) if u.task == i])
        out.append(assemble(p.fmu, raw, p.spec, p.task.method, p.task.amplitude, p.start_values, p.task.label,
                            p.task.tol))
    return out


def _default_workers(prepared) -> int:
    """Workers when the caller chose none: one per available CPU, but one (this process) for native FMUs.

    A native FMU steps in about a microsecond, so a whole sweep takes less time in this process
    than starting a pool of workers costs (measured in benchmarks/native_bench.py: 0.33 s in one
    process against 1.14 s with two workers for 60 frequencies).
    """
    if all(p.fmu.kind == "native" for p in prepared):
        return 1
    return available_cpus()


def execute(units: Sequence[_Unit], workers: int, client=None, progress: bool = False,
            local: Optional[Dict[str, FMUInstance]] = None) -> List[RawSweep]:
    """Measure every unit, here (one worker or one unit), in a process pool, or on a dask cluster."""
    if client is not None:
        outcomes = _run_dask(units, client, progress)
    elif workers <= 1 or len(units) <= 1:
        outcomes = _run_serial(units, progress, local or {})
    else:
        outcomes = _run_pool(units, min(workers, len(units)), progress)
    raws: List[Optional[RawSweep]] = [None] * len(units)
    with contextlib.closing(outcomes):  # on the first failure: cancel what has not started, then raise
        for i, outcome in outcomes:
            raws[i] = _collect(outcome, units[i])
    return raws


def _bar(total: int, enabled: bool, desc: str):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="unit")


def _counted(items: Iterator[Tuple[int, _Outcome]], bar) -> Iterator[Tuple[int, _Outcome]]:
    try:
        for item in items:
            if bar is not None:
                bar.update(1)
            yield item
    finally:
        if bar is not None:
            bar.close()


def _run_serial(units, progress, local) -> Iterator[Tuple[int, _Outcome]]:
    inner = progress and len(units) == 1
    bar = _bar(len(units), progress and not inner, "sweeps")
    return _counted(((i, _run_unit(u, local.get(u.path), inner)) for i, u in enumerate(units)), bar)


_MAIN_LOCK = threading.Lock()


@contextlib.contextmanager
def _without_main_module() -> Iterator[None]:
    """Start spawn workers that do not import the caller's ``__main__``.

    A spawn worker normally re-imports the main script (or ``-m`` module); an
    unguarded script would then run its sweep again in every worker. The
    workers need only ``airsusp_fmu`` (every unit is plain data), so the main
    module's file and spec are hidden while the workers start.
    """
    main = sys.modules.get("__main__")
    with _MAIN_LOCK:
        saved = {a: getattr(main, a) for a in ("__file__", "__spec__") if main is not None and hasattr(main, a)}
        try:
            for a in saved:
                if a == "__file__":
                    delattr(main, a)
                else:
                    setattr(main, a, None)
            yield
        finally:
            for a, v in saved.items():
                setattr(main, a, v)


def _run_pool(units, workers, progress) -> Iterator[Tuple[int, _Outcome]]:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    # longest units first (highest total frequency: they settle over the most periods)
    order = sorted(range(len(units)), key=lambda i: -float(np.sum(units[i].frequencies)))
    bar = _bar(len(units), progress, f"sweeps ({workers} processes)")
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        with _without_main_module():  # a spawn pool starts all its workers at the first submit
            futs = {pool.submit(_run_unit, units[i]): i for i in order}
        try:
            yield from _counted(((futs[f], f.result()) for f in as_completed(futs)), bar)
        finally:
            for f in futs:
                f.cancel()


def process_map(fn: Callable[..., Any], calls: Sequence[Tuple[Any, ...]], workers: int,
                bar=None) -> List[Any]:
    """``[fn(*args) for args in calls]`` in a spawn pool of ``workers`` processes, in the order of ``calls``.

    The one way this package fans plain work out to processes besides the sweeps: the workers do not
    import the caller's ``__main__`` (a script without an ``if __name__ == "__main__":`` guard works),
    and the first failure cancels what has not started and is raised. ``fn`` and the arguments must be
    picklable (module-level functions, plain data). ``bar``, a tqdm bar, is advanced per finished call.
    """
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    out: List[Any] = [None] * len(calls)
    size = max(1, min(workers, len(calls)))
    with ProcessPoolExecutor(max_workers=size, mp_context=mp.get_context("spawn")) as pool:
        with _without_main_module():  # a spawn pool starts all its workers at the first submit
            futs = {pool.submit(fn, *args): i for i, args in enumerate(calls)}
        try:
            for f in as_completed(futs):
                out[futs[f]] = f.result()
                if bar is not None:
                    bar.update(1)
        finally:
            for f in futs:
                f.cancel()
    return out


def _dask_workers(client) -> int:
    try:
        return max(1, sum(client.nthreads().values()))
    except Exception:  # pragma: no cover
        return 2


def _run_dask(units, client, progress) -> Iterator[Tuple[int, _Outcome]]:
    from distributed import as_completed
    shipped: Dict[str, Tuple[str, Any]] = {}
    for u in units:
        if u.path not in shipped:
            shipped[u.path] = (file_digest(u.path), client.scatter(Path(u.path).read_bytes(), broadcast=True))
    futs = {}
    for i, u in enumerate(units):
        digest, data_future = shipped[u.path]
        remote = _Unit(**{**u.__dict__, "digest": digest, "data": None})
        futs[client.submit(_run_remote, remote, data_future, pure=False)] = i
    bar = _bar(len(units), progress, "sweeps (dask)")
    return _counted(((futs[f], f.result()) for f in as_completed(list(futs))), bar)


def connect(address: str):
    """A dask.distributed Client for a running scheduler at ``address`` (``tcp://host:port``)."""
    try:
        from distributed import Client
    except ImportError:
        raise ImportError("--dask needs dask.distributed: pip install 'airsusp-fmu[dask]'") from None
    return Client(address, timeout="10s")


def sweep_batch(fmu, frequencies: Optional[Sequence[float]] = None, *, variants: Optional[Sequence[Any]] = None,
                amplitudes: Optional[Sequence[float]] = None, fmin: float = 0.1, fmax: float = 10.0, n: int = 30,
                method: str = "stepped", output: Optional[str] = None, steps_per_period: Optional[int] = None,
                tol: float = DEFAULT_TOL, labels: Optional[Sequence[str]] = None, jobs: Optional[int] = None,
                client=None, fmu_dir=None, progress: bool = False, stiffness: bool = False) -> List[SweepResult]:
    """Sweeps of one FMU over design variants x road amplitudes, in parallel.

    Parameters
    ----------
    fmu : FMU, path or model identifier
    variants : sequence of mappings or parameter dataclasses, optional
        Start values of each design variant (default: the FMU's own).
    amplitudes : sequence of float [m], optional
        Road amplitudes (default: 0.01 m).
    labels : sequence of str, optional
        One per variant.

    Returns
    -------
    list of SweepResult
        Variant-major: ``[v0 a0, v0 a1, ..., v1 a0, ...]``.
    """
    freqs = log_frequencies(fmin, fmax, n) if frequencies is None else np.asarray(frequencies, dtype=float)
    variants = list(variants) if variants is not None else [None]
    amplitudes = list(amplitudes) if amplitudes is not None else [DEFAULT_AMPLITUDE]
    tasks = []
    for i, v in enumerate(variants):
        for a in amplitudes:
            lab = labels[i] if labels is not None else (f"variant {i}" if len(variants) > 1 else "")
            if len(amplitudes) > 1:
                lab = (lab + " " if lab else "") + f"A = {a:g} m"
            tasks.append(SweepTask(fmu=fmu, frequencies=freqs, amplitude=a, method=method, start_values=v,
                                   output=output, steps_per_period=steps_per_period, tol=tol, label=lab,
                                   stiffness=stiffness))
    return run_sweeps(tasks, jobs=jobs, client=client, fmu_dir=fmu_dir, progress=progress)

