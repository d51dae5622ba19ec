"""Batches of sweeps (frequencies, amplitudes, design variants) in a process pool or on a dask cluster.

Why processes: a pythonfmu FMU runs in the host's interpreter, so all FMU
instances of one process share one GIL, and ``fmpy.simulate_fmu`` is not
thread-safe. A batch is cut into *units* (a stepped sweep into interleaved
frequency chunks, a multisine whole); each worker process opens each FMU once
and reuses the instance (``fmi2Reset``) for every unit it gets.

- ``jobs=1``: in this process, no pool;
- ``jobs=N`` or ``None`` (one per available CPU): a ``spawn`` process pool;
- ``client=dask.distributed.Client(...)``: the same units on an existing
  cluster. The FMU files are sent to the workers (``client.scatter``) and
  cached there by content hash, so workers need the ``airsusp_fmu`` package
  but not the files.

Results are identical whichever way they run: every frequency starts from a
reset instance, so a point does not depend on its chunk.
"""
from __future__ import annotations

import math
import os
import tempfile
import traceback
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from .fmu import FMU, FMUError, LogMessage, file_digest, resolve_fmu
from .physics import ParameterError, Violation
from .sweep import (DEFAULT_AMPLITUDE, DEFAULT_TOL, SweepResult, assemble, log_frequencies, measure_stepped,
                    merge_raw, multisine_sweep)

__all__ = ["SweepTask", "run_sweeps", "sweep_batch", "available_cpus", "connect"]


def available_cpus() -> int:
    """CPUs this process may use (affinity-aware)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class SweepTask:
    """One sweep to run: an FMU (path or name), its frequencies [Hz] and settings (see :func:`airsusp_fmu.sweep.sweep`)."""

    fmu: Any
    frequencies: Sequence[float]
    amplitude: float = DEFAULT_AMPLITUDE
    method: str = "stepped"
    start_values: Optional[Dict[str, Any]] = None
    output: Optional[str] = None
    steps_per_period: Optional[int] = None
    tol: float = DEFAULT_TOL
    label: str = ""


# =========================================================================== worker side
_WORKER_FMUS: Dict[str, FMU] = {}


def _worker_fmu(path: str) -> FMU:
    fmu = _WORKER_FMUS.get(path)
    if fmu is None:
        fmu = FMU(path, build=False)
        _WORKER_FMUS[path] = fmu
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


def _run_unit(unit: Dict[str, Any]) -> Dict[str, Any]:
    """Run one unit; exceptions come back as data (FMU and parameter errors are rebuilt by the parent)."""
    try:
        path = unit["path"]
        if unit.get("data") is not None:
            path = _materialize(unit["name"], unit["digest"], unit["data"])
        fmu = _worker_fmu(path)
        if unit["method"] == "stepped":
            raw = measure_stepped(fmu, unit["frequencies"], unit["amplitude"], unit["start_values"], unit["output"],
                                  unit["steps_per_period"], unit["tol"])
        else:
            raw = multisine_sweep(fmu, unit["frequencies"], unit["amplitude"], unit["start_values"], unit["output"],
                                  unit["steps_per_period"], unit["tol"])
            raw.pop("plan", None)
        return {"ok": True, "raw": raw, "pid": os.getpid()}
    except FMUError as exc:
        return {"ok": False, "kind": "fmu", "fmu": exc.fmu, "function": exc.function, "status": exc.status,
                "log": [(m.status, m.category, m.message) for m in exc.log], "text": str(exc)}
    except ParameterError as exc:
        return {"ok": False, "kind": "parameter", "violations": list(exc.violations), "text": str(exc)}
    except Exception as exc:  # a bug: keep its traceback
        return {"ok": False, "kind": "other", "text": f"{exc!r}\n{traceback.format_exc()}"}


def _reraise(res: Dict[str, Any], label: str) -> None:
    if res["kind"] == "fmu":
        raise FMUError(res["fmu"], res["function"], res["status"], [LogMessage(*m) for m in res["log"]],
                       f"in the batch unit {label}" if label else "")
    if res["kind"] == "parameter":
        raise ParameterError(res["violations"], label or "batch")
    raise RuntimeError(f"batch unit {label} failed in a worker:\n{res['text']}")


# =========================================================================== parent side
def _units(tasks: Sequence[SweepTask], paths: List[Path], workers: int) -> List[Dict[str, Any]]:
    per = 1
    if workers > 1:
        # about four units per worker, and a whole number of rounds when the tasks are alike
        per = max(1, math.ceil(4 * workers / len(tasks)))
        while (len(tasks) * per) % workers:
            per += 1
    units = []
    for i, (t, p) in enumerate(zip(tasks, paths)):
        f = np.asarray(t.frequencies, dtype=float).ravel()
        base = {"task": i, "path": str(p), "name": p.stem, "amplitude": float(t.amplitude), "method": t.method,
                "start_values": t.start_values, "output": t.output, "steps_per_period": t.steps_per_period,
                "tol": t.tol, "data": None}
        if t.method == "stepped":
            k = min(per, f.size)
            # interleave so every chunk gets low and high (slow) frequencies alike
            for c in range(k):
                units.append(dict(base, frequencies=f[c::k], chunk=c))
        else:
            units.append(dict(base, frequencies=f, chunk=0))
    return units


def _progress(total: int, enabled: bool, desc: str):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="unit")


def run_sweeps(tasks: Sequence[SweepTask], jobs: Optional[int] = None, client=None, fmu_dir=None,
               progress: bool = False) -> List[SweepResult]:
    """Run sweeps, in parallel; results in the order of ``tasks``.

    Parameters
    ----------
    tasks : sequence of SweepTask
    jobs : int or None
        Worker processes (None: one per available CPU; 1: in this process).
        Ignored with ``client``.
    client : dask.distributed.Client, optional
        Run on this cluster.
    fmu_dir : path, optional
        Folder of built FMUs for tasks that name an FMU (built there if missing).
    progress : bool
        A tqdm bar over the units.

    Raises
    ------
    FMUError, ParameterError
        The first failing unit's error, with the FMU log.
    """
    tasks = list(tasks)
    if not tasks:
        return []
    paths = [resolve_fmu(t.fmu, fmu_dir) for t in tasks]
    heads = [FMU(p, build=False) for p in paths]
    checked = []
    for t, h in zip(tasks, heads):  # check start values here, before any work is shipped
        if t.method not in ("stepped", "multisine"):
            raise ParameterError([Violation("method", t.method, "", "'stepped' or 'multisine'")], "sweep")
        sv = h.check_start_values(t.start_values) if t.start_values is not None else None
        checked.append(replace(t, start_values=sv))
    tasks = checked
    workers = 1 if (client is None and jobs == 1) else (
        _dask_workers(client) if client is not None else (jobs or available_cpus()))
    units = _units(tasks, paths, workers)
    if client is None and (workers <= 1 or len(units) <= 1):
        results = _run_serial(units, progress)
    elif client is not None:
        results = _run_dask(units, client, progress)
    else:
        results = _run_pool(units, min(workers, len(units)), progress)
    out = []
    for i, (t, h) in enumerate(zip(tasks, heads)):
        parts = [r["raw"] for u, r in zip(units, results) if u["task"] == i]
        raw = merge_raw(parts)
        out.append(assemble(h, raw, t.method, t.amplitude, t.start_values, t.output, t.label, t.tol))
    return out


def _check(res, unit):
    if not res["ok"]:
        _reraise(res, f"{unit['name']} chunk {unit['chunk']}")
    return res


def _run_serial(units, progress):
    bar = _progress(len(units), progress, "sweeps")
    out = []
    for u in units:
        out.append(_check(_run_unit(u), u))
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return out


def _run_pool(units, workers, progress):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    # longest units first (highest total frequency: they settle over the most periods)
    order = sorted(range(len(units)), key=lambda i: -float(np.sum(units[i]["frequencies"])))
    results: List[Optional[Dict[str, Any]]] = [None] * len(units)
    bar = _progress(len(units), progress, f"sweeps ({workers} processes)")
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        futs = {pool.submit(_run_unit, units[i]): i for i in order}
        try:
            for fut in as_completed(futs):
                i = futs[fut]
                results[i] = _check(fut.result(), units[i])
                if bar is not None:
                    bar.update(1)
        except BaseException:
            for f in futs:
                f.cancel()
            raise
        finally:
            if bar is not None:
                bar.close()
    return results


def _dask_workers(client) -> int:
    try:
        return max(1, sum(client.nthreads().values()))
    except Exception:  # pragma: no cover
        return 2


def _run_dask(units, client, progress):
    from distributed import as_completed
    shipped: Dict[str, Any] = {}
    for u in units:
        if u["path"] not in shipped:
            data = Path(u["path"]).read_bytes()
            shipped[u["path"]] = (file_digest(u["path"]), client.scatter(data, broadcast=True))
    futs = {}
    for i, u in enumerate(units):
        digest, data_future = shipped[u["path"]]
        spec = dict(u, digest=digest, data=None)
        futs[client.submit(_run_remote, spec, data_future, pure=False)] = i
    results: List[Optional[Dict[str, Any]]] = [None] * len(units)
    bar = _progress(len(units), progress, "sweeps (dask)")
    try:
        for fut in as_completed(list(futs)):
            i = futs[fut]
            results[i] = _check(fut.result(), units[i])
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return results


def _run_remote(spec: Dict[str, Any], data: bytes) -> Dict[str, Any]:
    spec = dict(spec, data=data)
    return _run_unit(spec)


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
                client=None, fmu_dir=None, progress: bool = False) -> List[SweepResult]:
    """Sweeps of one FMU over design variants x road amplitudes, in parallel.

    Parameters
    ----------
    fmu : path or model identifier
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
    from .sweep import _plain
    name = fmu.path if isinstance(fmu, FMU) else fmu
    tasks = []
    for i, v in enumerate(variants):
        for a in amplitudes:
            lab = labels[i] if labels is not None else (f"variant {i}" if len(variants) > 1 else "")
            if len(amplitudes) > 1:
                lab = (lab + " " if lab else "") + f"A = {a:g} m"
            tasks.append(SweepTask(fmu=name, frequencies=freqs, amplitude=a, method=method,
                                   start_values=_plain(fmu, v), output=output, steps_per_period=steps_per_period,
                                   tol=tol, label=lab))
    return run_sweeps(tasks, jobs=jobs, client=client, fmu_dir=fmu_dir, progress=progress)
