#!/usr/bin/env python3
"""Benchmark: the ride comparison (``airsusp-fmu compare``) in a process pool against one process.

What is measured (both in this run, on the same road and cases):

- **pool**: :func:`airsusp_fmu.ride.compare.compare` with ``--jobs`` worker
  processes (default 2), the pool start included;
- **baseline**: the same call with ``jobs=1`` (every run in this process).

Road: ISO 8608 class C, ``--length`` m (default 100) at 20 m/s, seed 1;
factors 0.5 and 2 on each swept parameter (11 runs). The results of the two
must be identical (each run starts from the FMU's static equilibrium on the
same road); the script says so.

Run: ``python benchmarks/compare_bench.py [--jobs 2] [--length 100] [--fmu-dir DIR]``.
"""
from __future__ import annotations

import argparse
import time


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main() -> None:
    from airsusp_fmu.ride.compare import RoadSpec, compare

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--length", type=float, default=100.0)
    p.add_argument("--fmu-dir", default=None)
    a = p.parse_args()
    road = RoadSpec("C", 20.0, a.length, 1)
    pool, t_pool = _timed(lambda: compare(road, fmu_dir=a.fmu_dir, factors=(0.5, 2.0), jobs=a.jobs))
    base, t_base = _timed(lambda: compare(road, fmu_dir=a.fmu_dir, factors=(0.5, 2.0), jobs=1))
    same = pool.to_csv() == base.to_csv()
    models = sorted({r["model"] for r in pool.rows()})
    print(f"ride comparison, {len(pool.runs)} runs of {road.duration:g} s on {road.describe()}; "
          f"models {', '.join(models)}")
    print(f"  baseline (1 process): {t_base:7.2f} s")
    print(f"  pool ({a.jobs} processes):   {t_pool:7.2f} s   speed-up {t_base / t_pool:5.2f}x")
    print(f"  identical results: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
