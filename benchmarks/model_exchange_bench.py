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

- ``driver co-simulation``: one ``fmi2DoStep`` per point with the chord slope (the Python path);
- ``driver model exchange``: fmpy's CVode (``fmpy.sundials.CVodeSolver``, BDF, rtol 1e-10) with the
  inputs set in every right-hand side (the cubic Hermite road through those values and rates), so
  CVode runs through the communication points without restarting.

Printed: the wall time of each (best of ``--repeat``), their ratios (target: model exchange
within 3 times co-simulation) and the largest difference of ``z`` relative to its peak.

Run: ``python benchmarks/model_exchange_bench.py [--fmu-dir DIR] [--interval S] [--rtol R] [--repeat N]
[--skip-fmpy-me]`` (``--skip-fmpy-me`` leaves out fmpy's own Model Exchange run, the slow one).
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


def timed(repeat: int, run):
    best, result = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - t0)
    return best, result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", type=Path, help="a build folder holding native/BPRQuarterCar.fmu (default: build)")
    ap.add_argument("--interval", type=float, default=1e-3, help="road sample and communication interval [s]")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    ap.add_argument("--rtol", type=float, default=1e-10, help="CVode's relative tolerance")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--skip-fmpy-me", action="store_true", help="leave out fmpy's own Model Exchange run")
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
        d_cs, d_me, d_err = driver_runs(path, args)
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
    print(f"The driver, the road's exact values and rates at every {args.interval:g} s point:")
    print(f"  co-simulation  (FMU.simulate, fmi2DoStep per point, Python path):  {d_cs:8.3f} s")
    print(f"  model exchange (FMU.simulate, interface='me', CVode rtol {args.rtol:g}, inputs in the "
          f"right-hand side): {d_me:8.3f} s   = {d_me / d_cs:.2f} x the driver's co-simulation, "
          f"{d_me / t_cs:.2f} x fmpy's (target <= 3)")
    print(f"  largest |z_ME - z_CS| / max |z| (the chord's road error included): {d_err:.2e}")
    return 0


def driver_runs(path: Path, args):
    """(co-simulation time, Model Exchange time, z difference) through the driver, best of ``--repeat``."""
    from airsusp_fmu.host.fmu import FMU
    from airsusp_fmu.host.exchange import MEInstance
    road = ISO8608Road("C", speed=20.0, length=20.0 * args.duration, seed=0)
    with FMU(path, build=False) as cs, FMU(path, build=False, interface="me") as me:
        assert isinstance(me, MEInstance)
        me.rtol = args.rtol
        run = dict(duration=args.duration, step=args.interval, start_values=START, outputs=["z"])
        t_cs, a = timed(args.repeat, lambda: cs.simulate(road, engine="python", **run))
        t_me, b = timed(args.repeat, lambda: me.simulate(road, **run))
    return t_cs, t_me, float(np.max(np.abs(a["z"] - b["z"])) / np.max(np.abs(a["z"])))


if __name__ == "__main__":
    sys.exit(main())
