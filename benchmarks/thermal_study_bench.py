#!/usr/bin/env python3
"""Benchmark: the thermal study's drive (``airsusp-fmu thermal``), target under 60 s on the native kind.

What is measured (all in this run, on the same ISO 8608 class C road at 20 m/s, seed 1, 1 ms steps):

- **study**: :func:`airsusp_fmu.thermal.warm_drive` of the native BPR and FAV two-mass cars with
  ``thermal = true`` (the road sampled once, :class:`~airsusp_fmu.thermal.drive.SampledRoad`), in
  ``--jobs`` processes (default 2) and in one;
- **baseline**: the same two drives with ``thermal = false`` through ``FMU.simulate`` on the
  road object itself (each run evaluating its 400 cosines at every step).

Wall time (the target's) and, for the runs in this process, CPU time. The sealed FAV stops where its warmed
gas lifts its body past the spring's stroke; its time is up to there (the baseline FAV runs the whole drive).

Run: ``python benchmarks/thermal_study_bench.py [--duration 600] [--jobs 2] [--fmu-dir DIR]``.
"""
from __future__ import annotations

import argparse
import time


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def _isentropic(spec, fmu_dir):
    from airsusp_fmu.host.fmu import FMU, resolve_fmu
    for name in ("BPRQuarterCar2", "FAVQuarterCar2"):
        with FMU(resolve_fmu(name, fmu_dir, kind="native"), build=False) as fmu:
            fmu.simulate(spec.road(), spec.duration, step=spec.step, start_values={"linearized": False},
                         outputs=["stroke", "E_diss"])


def main() -> None:
    from airsusp_fmu.thermal import DriveSpec, warm_drive
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=600.0)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--fmu-dir", default=None)
    a = p.parse_args()
    spec = DriveSpec(duration=a.duration)
    pool, w_pool, _ = _timed(lambda: warm_drive(spec, fmu_dir=a.fmu_dir, kind="native", jobs=a.jobs))
    one, w_one, c_one = _timed(lambda: warm_drive(spec, fmu_dir=a.fmu_dir, kind="native", jobs=1))
    _, w_base, c_base = _timed(lambda: _isentropic(spec, a.fmu_dir))
    print(f"thermal drive: {spec.describe()}, 1 ms steps, native two-mass cars")
    for arch, r in one.items():
        print(f"  {arch}: {r.steps} steps in {r.run_time:6.2f} s" + (f" (stopped: {r.stopped[:90]})" if r.stopped else ""))
    print(f"  baseline (thermal = false, road per run, 1 process): {w_base:7.2f} s wall {c_base:7.2f} s CPU")
    print(f"  study (1 process):                                {w_one:7.2f} s wall {c_one:7.2f} s CPU")
    print(f"  study ({a.jobs} processes):                              {w_pool:7.2f} s wall   target < 60 s: "
          f"{'met' if w_pool < 60.0 else 'NOT met'}")
    same = all(abs(pool[k].mixed_temperature() - one[k].mixed_temperature()) == 0.0 for k in one)
    print(f"  identical results in 1 and {a.jobs} processes: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
