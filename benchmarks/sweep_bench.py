#!/usr/bin/env python3
"""Benchmark: 60-frequency transmissibility sweeps of the three quarter-car FMUs against a naive fmpy baseline.

What is measured (both in this run, same accuracy measure):

- **airsusp_fmu** (``airsusp_fmu.sweeps.batch.run_sweeps``): stepped sine, 64 steps
  per period, chord-slope road, settled until the estimated transient is
  below 2e-5, one reused FMU instance per worker process; run with
  ``--jobs`` processes (default 2) and, for reference, in one process.
- **baseline**: ``fmpy.simulate_fmu`` once per frequency with
  ``output_interval = T/200``, the road and its analytic derivative given as
  an input table, a fixed 10 s settle, then a least-squares sine fit over the
  next two whole periods.

Frequencies: 60 log-spaced over 0.1-10 Hz; FMUs BPRQuarterCar, FAVQuarterCar,
PassiveQuarterCar (linearized, the default); road amplitude 0.01 m.
Accuracy: against the closed form (Eq. 27, Eq. 34), the largest complex
relative error |H - H_a| / |H_a| over all frequencies and FMUs, and the
largest magnitude (relative) and phase [deg] errors.

Targets: at least 20 times faster than the baseline at equal or
better accuracy, within 0.5 % of the closed form, under 10 s for all three
FMUs together on a 2-core machine.

The airsusp_fmu wall times are the median of ``--repeat`` runs (default 3),
each including the process pool start; the baseline runs once per FMU in a
child process (its time is that of its loop of 60 ``simulate_fmu`` calls).

Run: ``python benchmarks/sweep_bench.py [--jobs 2] [--fmu-dir DIR]``.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from airsusp_fmu.closed_forms import one_mass  # noqa: E402
from airsusp_fmu.sweeps.batch import SweepTask, run_sweeps  # noqa: E402
from airsusp_fmu.export.build import build_all  # noqa: E402
from airsusp_fmu.host.fmu import FMU  # noqa: E402
from airsusp_fmu.sweeps.sweep import log_frequencies  # noqa: E402

NAMES = ("BPRQuarterCar", "FAVQuarterCar", "PassiveQuarterCar")
AMPLITUDE = 0.01
SETTLE = 10.0          # baseline: fixed settle [s]
FIT_PERIODS = 2        # baseline: whole periods fitted after the settle
BASE_STEPS = 200       # baseline: output_interval = T / 200


def errors(H: np.ndarray, Ha: np.ndarray) -> dict:
    """The accuracy measure used for both methods."""
    return {"complex": float(np.max(np.abs(H - Ha) / np.abs(Ha))),
            "magnitude": float(np.max(np.abs(np.abs(H) - np.abs(Ha)) / np.abs(Ha))),
            "phase_deg": float(np.max(np.abs(np.degrees(np.angle(H / Ha)))))}


def baseline_point(path: str, f: float) -> complex:
    """One frequency the naive way: simulate_fmu with an input table, fixed settle, sine fit."""
    from fmpy import simulate_fmu
    T = 1.0 / f
    dt = T / BASE_STEPS
    w = 2 * np.pi * f
    n = int(np.ceil((SETTLE + FIT_PERIODS * T) / dt))
    stop = n * dt
    t = np.arange(n + 1) * dt
    sig = np.zeros(n + 1, dtype=[("time", float), ("u", float), ("du", float)])
    sig["time"], sig["u"], sig["du"] = t, AMPLITUDE * np.sin(w * t), AMPLITUDE * w * np.cos(w * t)
    res = simulate_fmu(path, stop_time=stop, output_interval=dt, input=sig, output=["z"])
    tt, z = res["time"], res["z"]
    m = tt > stop - FIT_PERIODS * T + 0.5 * dt            # the last FIT_PERIODS whole periods
    A = np.column_stack([np.sin(w * tt[m]), np.cos(w * tt[m])])
    a, b = np.linalg.lstsq(A, z[m], rcond=None)[0]
    return complex(a, b) / AMPLITUDE                      # z = Im((a + j b) e^{j w t})


def baseline_child(path: str, n: int) -> None:
    """Child process: the baseline for one FMU; prints one JSON line (time of the loop, H)."""
    freqs = log_frequencies(0.1, 10.0, n)
    t0 = time.perf_counter()
    H = np.array([baseline_point(path, f) for f in freqs])
    seconds = time.perf_counter() - t0
    print(json.dumps({"seconds": seconds, "re": H.real.tolist(), "im": H.imag.tolist()}), flush=True)


def run_baseline(path: str, n: int):
    """The baseline in a child process: 60 fmpy.simulate_fmu runs in one process load 60 copies of the FMU
    library, and such a process has been seen to abort at exit (heap corruption); the child keeps that away
    from the measurement. Returns (seconds of the loop, H, the child's exit code)."""
    res = subprocess.run([sys.executable, __file__, "--baseline-child", path, "--n", str(n)],
                         capture_output=True, text=True)
    line = next((ln for ln in res.stdout.splitlines() if ln.startswith("{")), None)
    if line is None:
        raise RuntimeError(f"the baseline process failed (exit code {res.returncode}):\n{res.stderr}")
    d = json.loads(line)
    return d["seconds"], np.array(d["re"]) + 1j * np.array(d["im"]), res.returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2, help="worker processes for airsusp_fmu (default 2)")
    ap.add_argument("--fmu-dir", type=Path, default=None, help="folder of built FMUs (default: build into a temp dir)")
    ap.add_argument("--n", type=int, default=60, help="frequencies (default 60)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of airsusp_fmu; the median wall time counts (3)")
    ap.add_argument("--baseline-child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.baseline_child:
        baseline_child(args.baseline_child, args.n)
        return 0

    tmp = None
    if args.fmu_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="airsusp_bench_")
        folder = Path(tmp.name)
    else:
        folder = args.fmu_dir
    missing = [n for n in NAMES if not (folder / f"{n}.fmu").is_file()]
    if missing:
        build_all(folder, names=missing, quiet=True)
    paths = {n: str((folder / f"{n}.fmu").resolve()) for n in NAMES}
    freqs = log_frequencies(0.1, 10.0, args.n)
    omega = 2 * np.pi * freqs
    closed = {n: one_mass.transmissibility(FMU(paths[n]).params(), omega) for n in NAMES}
    tasks = [SweepTask(paths[n], freqs, amplitude=AMPLITUDE) for n in NAMES]

    print(f"{args.n} log-spaced frequencies, 0.1-10 Hz, amplitude {AMPLITUDE} m, FMUs: {', '.join(NAMES)}")

    def timed(jobs):
        times, res = [], None
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            res = run_sweeps(tasks, jobs=jobs)
            times.append(time.perf_counter() - t0)
        return statistics.median(times), times, res

    t_ours, times_ours, ours = timed(args.jobs)
    t_serial, times_serial, ours_serial = timed(1)
    print(f"  airsusp_fmu, {args.jobs} processes: " + ", ".join(f"{t:.2f}" for t in times_ours) + " s; "
          "1 process: " + ", ".join(f"{t:.2f}" for t in times_serial) + " s (median counts)", flush=True)
    same = all(np.array_equal(a.response, b.response) for a, b in zip(ours, ours_serial))
    e_ours = {n: errors(r.response, closed[n]) for n, r in zip(NAMES, ours)}

    t_base = 0.0
    base = {}
    for n in NAMES:
        seconds, base[n], code = run_baseline(paths[n], args.n)
        t_base += seconds
        note = f" (its process then exited with code {code})" if code else ""
        print(f"  baseline {n}: {seconds:.1f} s{note}", flush=True)
    e_base = {n: errors(base[n], closed[n]) for n in NAMES}

    def worst(e, key):
        return max(v[key] for v in e.values())

    print()
    print(f"{'method':<44} {'wall [s]':>9} {'max |dH|/|H|':>13} {'max mag err':>12} {'max phase err':>14}")
    rows = [(f"airsusp_fmu stepped sine, {args.jobs} processes", t_ours, e_ours),
            ("airsusp_fmu stepped sine, 1 process", t_serial, e_ours),
            ("baseline fmpy.simulate_fmu, T/200, 10 s settle", t_base, e_base)]
    for label, t, e in rows:
        print(f"{label:<44} {t:9.2f} {worst(e, 'complex'):13.2e} {worst(e, 'magnitude'):12.2e} "
              f"{worst(e, 'phase_deg'):11.2e} deg")
    print()
    print("per FMU (max |dH|/|H|):  " + "; ".join(
        f"{n}: ours {e_ours[n]['complex']:.2e}, baseline {e_base[n]['complex']:.2e}" for n in NAMES))
    speed, speed1 = t_base / t_ours, t_base / t_serial
    print(f"speed-up: {speed:.1f}x with {args.jobs} processes, {speed1:.1f}x in one process")
    print(f"pool results identical to serial: {same}")
    ok_speed = speed >= 20.0
    ok_acc = worst(e_ours, "complex") <= worst(e_base, "complex") and worst(e_ours, "magnitude") <= 0.005
    ok_time = t_ours < 10.0
    print(f"targets: >= 20x faster: {'yes' if ok_speed else 'NO'}; equal or better accuracy and within 0.5 %: "
          f"{'yes' if ok_acc else 'NO'}; under 10 s: {'yes' if ok_time else 'NO'}")
    if tmp is not None:
        tmp.cleanup()
    return 0 if (ok_speed and ok_acc and ok_time) else 1


if __name__ == "__main__":
    sys.exit(main())
