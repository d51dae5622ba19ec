#!/usr/bin/env python3
"""Benchmark: the native nonlinear BPR quarter-car through Model Exchange (fmpy's CVode) beside co-simulation.

Both runs go through ``fmpy.simulate_fmu`` on the same native FMU (``BPRQuarterCar``,
``linearized = false``) over 10 s of an ISO 8608 class C road (200 m at 20 m/s, seed 0),
sampled every ``--interval`` (default 1 ms) and held over each interval (fmpy's Model
Exchange loop sets inputs at communication points, so both interfaces see the same road):

- ``co-simulation``: ``fmi_type="CoSimulation"``, one ``fmi2DoStep`` per interval (the FMU's
  own Dormand-Prince 5(4), rtol 1e-9);
- ``model exchange``: ``fmi_type="ModelExchange"``, ``solver="CVode"`` (BDF, dense Newton),
  ``relative_tolerance`` ``--rtol`` (default 1e-10), absolute tolerances rtol times the FMU's
  nominals; every held step of the road is an input event (CVode restarts there).

And the same FMU through this package's driver (``airsusp_fmu.FMU(..., interface=...).simulate``), on
the road's exact values and rates at each 1 ms point:

- ``driver co-simulation``: one ``fmi2DoStep`` per point with the chord slope, in the C engine
  (``engine="c"``) and in the Python path (``engine="python"``);
- ``driver model exchange``: fmpy's CVode (BDF, dense Newton, absolute tolerances rtol times the nominals)
  with the inputs set in every right-hand side (the cubic Hermite road through those values and rates), so
  CVode runs through the communication points without restarting: the right-hand side in C (the C engine,
  ``engine="c"``: fmpy's SUNDIALS libraries called from C) and in Python (``MEInstance``, ``engine="python"``,
  left out with ``--skip-python-me``), each at rtol ``--rtol`` (default 1e-10) and ``--rtol2`` (default 1e-8).

Printed: the wall time of each (best of ``--repeat``), the Model Exchange runs' ratios to each co-simulation
run of the same run (the target: model exchange within 3 times co-simulation; the headline is the C engine's
Model Exchange at ``--rtol`` against fmpy's ``simulate_fmu`` co-simulation) and the largest difference of ``z``
relative to its peak.

Run: ``python benchmarks/model_exchange_bench.py [--fmu-dir DIR] [--interval S] [--rtol R] [--rtol2 R]
[--repeat N] [--skip-fmpy-me] [--skip-python-me]`` (``--skip-fmpy-me`` leaves out fmpy's own Model Exchange
run, the slow one).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from fmpy import simulate_fmu  # noqa: E402

from airsusp_fmu.export.native import build_native, native_path  # noqa: E402
from airsusp_fmu.host.roads.iso8608 import ISO8608Road  # noqa: E402

START = {"linearized": False}


def held_road(interval: float, duration: float):
    """(CS input table: u, du = 0 at each sample; ME table: the same steps as repeated times)."""
    road = ISO8608Road("C", speed=20.0, length=20.0 * duration, seed=0)
    n = int(round(duration / interval))
    t = np.arange(n + 1) * interval
    u = road.u(t)
    cs = np.array(list(zip(t, u, np.zeros_like(u))), dtype=[("time", float), ("u", float), ("du", float)])
    rows = []
    for k in range(n + 1):
        if k > 0:
            rows.append((t[k], u[k - 1], 0.0))
        if k < n:
            rows.append((t[k], u[k], 0.0))
    return cs, np.array(rows, dtype=cs.dtype)


def timed(repeat: int, run, cpu=None):
    """(best wall time [s], the result); ``cpu``, a list, gets the CPU time [s] of that best run."""
    best, result, best_cpu = float("inf"), None, float("nan")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        result = run()
        wall = time.perf_counter() - t0
        if wall < best:
            best, best_cpu = wall, time.process_time() - c0
    if cpu is not None:
        cpu.append(best_cpu)
    return best, result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", type=Path, help="a build folder holding native/BPRQuarterCar.fmu (default: build)")
    ap.add_argument("--interval", type=float, default=1e-3, help="road sample and communication interval [s]")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    ap.add_argument("--rtol", type=float, default=1e-10, help="CVode's relative tolerance")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--skip-fmpy-me", action="store_true", help="leave out fmpy's own Model Exchange run")
    ap.add_argument("--rtol2", type=float, default=1e-8, help="the second relative tolerance of the driver's runs")
    ap.add_argument("--skip-python-me", action="store_true", help="leave out the driver's Python Model Exchange")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        if args.fmu_dir is None:
            build_native(Path(tmp) / "native", names=["BPRQuarterCar"], quiet=True)
            path = Path(tmp) / "native" / "BPRQuarterCar.fmu"
        else:
            path = native_path(args.fmu_dir, "BPRQuarterCar")
        cs_in, me_in = held_road(args.interval, args.duration)
        common = dict(start_values=START, output=["z"], output_interval=args.interval, stop_time=args.duration)
        t_cs, cs = timed(args.repeat, lambda: simulate_fmu(str(path), fmi_type="CoSimulation", input=cs_in,
                                                            **common))
        if not args.skip_fmpy_me:
            t_me, me = timed(args.repeat, lambda: simulate_fmu(str(path), fmi_type="ModelExchange",
                                                                solver="CVode", relative_tolerance=args.rtol,
                                                                input=me_in, **common))
        driver = driver_runs(path, args)
    print(f"BPRQuarterCar (nonlinear), {args.duration:g} s of ISO 8608 class C road held every {args.interval:g} s")
    print(f"  co-simulation  (fmpy simulate_fmu, fmi2DoStep, Dormand-Prince rtol 1e-9): {t_cs:8.3f} s")
    if not args.skip_fmpy_me:
        grid = np.round(me["time"] / args.interval).astype(int)
        last = {k: i for i, k in enumerate(grid)}  # the sample after the events at each time
        z_me = np.array([me["z"][last[k]] for k in range(1, len(cs) - 1)])
        err = np.max(np.abs(z_me - cs["z"][1:-1])) / np.max(np.abs(cs["z"]))
        print(f"  model exchange (fmpy simulate_fmu, CVode BDF, rtol {args.rtol:g}):     {t_me:8.3f} s   "
              f"= {t_me / t_cs:.2f} x co-simulation (target <= 3)")
        print(f"  largest |z_ME - z_CS| / max |z|: {err:.2e}")
    print_driver(driver, t_cs, args)
    return 0


def print_driver(driver, t_fmpy_cs: float, args) -> None:
    """The driver's runs and the Model Exchange ratios against each co-simulation run, the headline first."""
    cs_c, cs_py = driver["cs c"][0], driver["cs python"][0]
    print(f"The driver, the road's exact values and rates at every {args.interval:g} s point (each run evaluates "
          f"them: {driver['road'][0]:.3f} s; CPU time in brackets):")
    print(f"  co-simulation  (FMU.simulate, fmi2DoStep per point), C engine:    {cs_c:8.3f} s ({driver['cs c'][2]:.3f})")
    print(f"  co-simulation  (FMU.simulate, fmi2DoStep per point), Python path: {cs_py:8.3f} s "
          f"({driver['cs python'][2]:.3f})")
    for key, (t, err, cpu) in driver.items():
        if not key.startswith("me"):
            continue
        _, engine, rtol = key.split()
        where = "right-hand side in C (C engine)" if engine == "c" else "right-hand side in Python (MEInstance)"
        print(f"  model exchange (interface='me', CVode rtol {rtol}, {where}): {t:8.3f} s ({cpu:.3f})  "
              f"= {t / t_fmpy_cs:.2f} x fmpy's co-simulation, {t / cs_c:.2f} x the driver's C engine's, "
              f"{t / cs_py:.2f} x its Python path's (target <= 3); largest |z_ME - z_CS| / max |z| {err:.1e}")
    head = driver[f"me c {args.rtol:g}"][0] / t_fmpy_cs
    print(f"Headline: Model Exchange through the C engine at rtol {args.rtol:g} = {head:.2f} x fmpy's co-simulation "
          f"(target <= 3: {'met' if head <= 3 else 'missed'})")


def driver_runs(path: Path, args):
    """{"road" | "cs c" | "cs python" | "me <engine> <rtol>": (best wall time [s], z difference to the C
    engine's co-simulation, CPU time [s] of that run)}."""
    from airsusp_fmu.host.fmu import FMU
    from airsusp_fmu.host.exchange import MEInstance
    road = ISO8608Road("C", speed=20.0, length=20.0 * args.duration, seed=0)
    grid = np.arange(int(round(args.duration / args.interval)) + 1) * args.interval
    cpu: list = []
    runs = {"road": (timed(args.repeat, lambda: (road.u(grid), road.du(grid)), cpu)[0], 0.0, cpu[-1])}
    with FMU(path, build=False) as cs, FMU(path, build=False, interface="me") as me:
        assert isinstance(me, MEInstance)
        run = dict(duration=args.duration, step=args.interval, start_values=START, outputs=["z"])
        t, ref = timed(args.repeat, lambda: cs.simulate(road, engine="c", **run), cpu)
        runs["cs c"] = (t, 0.0, cpu[-1])
        runs["cs python"] = (timed(args.repeat, lambda: cs.simulate(road, engine="python", **run), cpu)[0], 0.0,
                             cpu[-1])
        for engine in ("c",) if args.skip_python_me else ("c", "python"):
            for rtol in (args.rtol, args.rtol2):
                me.rtol = rtol
                t, b = timed(args.repeat, lambda: me.simulate(road, engine=engine, **run), cpu)
                runs[f"me {engine} {rtol:g}"] = (t, float(np.max(np.abs(ref["z"] - b["z"])) / np.max(np.abs(ref["z"]))),
                                                 cpu[-1])
    return runs


if __name__ == "__main__":
    sys.exit(main())
