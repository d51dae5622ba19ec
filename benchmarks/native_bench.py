#!/usr/bin/env python3
"""Benchmark: the native FMUs against their pythonfmu twins, every figure beside its baseline in this run.

1. **Per step through fmpy's FMU2Slave** (set the road or extension and its rate,
   ``doStep``, get every output), for each FMU, pythonfmu against native,
   linearized and nonlinear, at a 1 ms step on a 1 cm, 1.5 Hz sine: the median
   over ``--repeat`` runs of ``--steps`` steps, in microseconds per step.
   Targets: the native linearized step at least 3 times cheaper than the
   pythonfmu one; the native nonlinear step within 2 times the native linearized one.
2. **doStep alone, timed in a C loop**: a small C program (compiled here with
   gcc) loads the native binary, runs 2 s of warm-up and then times 100,000
   ``fmi2DoStep`` calls of 1 ms (the road a ramp carried by the FMU itself, so
   nothing else is in the loop), and also the loop with ``fmi2SetReal`` of a sine
   road before each step. Targets: under 1 us linearized, under 10 us nonlinear
   (default tolerances: rtol 1e-9).
3. **The sweep end to end**: ``airsusp-fmu sweep BPRQuarterCar --kind native
   --fmin 0.1 --fmax 10 --n 60 --out CSV`` as a user runs it (a process, the
   FMU found by name in ``--fmu-dir``), with its default jobs (this process, for
   a native FMU) and with ``--jobs 2`` (a process pool); the
   same through the API ``airsusp_fmu.sweeps.sweep.sweep`` in this process, for the
   native and the pythonfmu FMU; all against the naive
   ``fmpy.simulate_fmu`` loop of ``benchmarks/sweep_bench.py`` (60 runs on the
   pythonfmu FMU, in a child process). Accuracy: the largest complex relative
   error against the closed form (Eq. 27). Target: at least 30 times faster at
   the same or better accuracy.

Run: ``python benchmarks/native_bench.py [--fmu-dir DIR] [--steps N] [--repeat N] [--skip-sweep]``.
"""
from __future__ import annotations

import argparse
import math
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "benchmarks"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

from airsusp_fmu.host.locate import extract as extract_once  # noqa: E402
from airsusp_fmu.closed_forms import one_mass  # noqa: E402
from airsusp_fmu.export.build import FMU_NAMES, build_all  # noqa: E402
from airsusp_fmu.export.native import native_path  # noqa: E402
from airsusp_fmu.host.fmu import FMU  # noqa: E402
from airsusp_fmu.sweeps.sweep import log_frequencies, sweep  # noqa: E402

H = 1e-3

C_LOOP = r"""
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
typedef void *(*inst_t)(const char *, int, const char *, const char *, const void *, int, int);
typedef int (*c_t)(void *);
typedef int (*b_t)(void *, const unsigned *, size_t, const int *);
typedef int (*setup_t)(void *, int, double, double, int, double);
typedef int (*sr_t)(void *, const unsigned *, size_t, const double *);
typedef int (*ds_t)(void *, double, double, int);
struct cb { void *l, *a, *f, *s, *e; };
static double now(void) { struct timespec ts; clock_gettime(CLOCK_MONOTONIC, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }
/* usage: loop <binary> <guid> <vr w> <vr dw> <vr linearized> <linearized 0/1> <steps> */
int main(int argc, char **argv) {
    void *h = dlopen(argv[1], RTLD_NOW);
    if (!h || argc != 8) { printf("cannot load\n"); return 2; }
    inst_t inst = (inst_t)dlsym(h, "fmi2Instantiate");
    setup_t setup = (setup_t)dlsym(h, "fmi2SetupExperiment");
    c_t enter = (c_t)dlsym(h, "fmi2EnterInitializationMode"), leave = (c_t)dlsym(h, "fmi2ExitInitializationMode");
    b_t setb = (b_t)dlsym(h, "fmi2SetBoolean");
    sr_t setr = (sr_t)dlsym(h, "fmi2SetReal");
    ds_t step = (ds_t)dlsym(h, "fmi2DoStep");
    struct cb cb = {0, 0, 0, 0, 0};
    unsigned vr[2] = {(unsigned)atoi(argv[3]), (unsigned)atoi(argv[4])}, vl = (unsigned)atoi(argv[5]);
    int lin = atoi(argv[6]), n = atoi(argv[7]), k;
    double t = 0.0, hs = 1e-3, t0, ramp[2] = {0.0, 1e-4}, in[2];
    void *c = inst("bench", 1, argv[2], "", &cb, 0, 0);
    if (!c) { printf("instantiate failed\n"); return 2; }
    setup(c, 0, 0.0, 0.0, 0, 0.0);
    enter(c);
    if (vl != 9999) setb(c, &vl, 1, &lin);
    leave(c);
    /* 1: SetReal of a 1 cm, 1.5 Hz sine road (chord slope) and DoStep */
    for (k = 0; k < 2000; k++, t += hs) {
        in[0] = 0.01 * sin(9.42477796076938 * t);
        in[1] = (0.01 * sin(9.42477796076938 * (t + hs)) - in[0]) / hs;
        setr(c, vr, 2, in);
        if (step(c, t, hs, 1) > 1) { printf("step failed\n"); return 1; }
    }
    t0 = now();
    for (k = 0; k < n; k++, t += hs) {
        in[0] = 0.01 * sin(9.42477796076938 * t);
        in[1] = (0.01 * sin(9.42477796076938 * (t + hs)) - in[0]) / hs;
        setr(c, vr, 2, in);
        if (step(c, t, hs, 1) > 1) { printf("step failed\n"); return 1; }
    }
    printf("set_and_step_us %.4f\n", (now() - t0) / n * 1e6);
    /* 2: DoStep alone: the input is a slow ramp the FMU carries from step to step */
    ramp[0] = 0.0;
    setr(c, vr, 2, ramp);
    t0 = now();
    for (k = 0; k < n; k++, t += hs)
        if (step(c, t, hs, 1) > 1) { printf("step failed\n"); return 1; }
    printf("do_step_us %.4f\n", (now() - t0) / n * 1e6);
    return 0;
}
"""


# ---------------------------------------------------------------------- 1. per step through fmpy
def fmpy_step_us(path: Path, linearized, steps: int, repeat: int) -> float:
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outs = [vr[v.name] for v in md.modelVariables if v.causality == "output"]
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract_once(Path(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    if linearized is not None:
        fmu.setBoolean([vr["linearized"]], [linearized])
    fmu.exitInitializationMode()
    vin = [vr[inputs[0]], vr[inputs[1]]]
    scale = 0.5 if "Strut" in md.coSimulation.modelIdentifier else 1.0
    w = 2 * math.pi * 1.5
    t = 0.0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(steps):
            u0, u1 = scale * 0.01 * math.sin(w * t), scale * 0.01 * math.sin(w * (t + H))
            fmu.setReal(vin, [u0, (u1 - u0) / H])
            fmu.doStep(t, H)
            fmu.getReal(outs)
            t += H
        times.append((time.perf_counter() - t0) / steps * 1e6)
    fmu.terminate()
    fmu.freeInstance()
    return min(times)


def per_step(folder: Path, steps: int, repeat: int):
    print(f"1. per step through fmpy's FMU2Slave (setReal of the input and its rate, doStep of {H:g} s, getReal of "
          f"every output), best of {repeat} x {steps} steps [us/step]")
    print(f"   {'FMU':<18} {'model':<11} {'pythonfmu':>10} {'native':>9} {'python/native':>14}")
    rows = []
    for name in FMU_NAMES:
        for lin in ([None] if name == "PassiveQuarterCar" else [True, False]):
            py = fmpy_step_us(folder / f"{name}.fmu", lin, steps, repeat)
            nat = fmpy_step_us(native_path(folder, name), lin, steps, repeat)
            label = "linear" if lin in (None, True) else "nonlinear"
            rows.append((name, label, py, nat))
            print(f"   {name:<18} {label:<11} {py:10.2f} {nat:9.2f} {py / nat:13.1f}x", flush=True)
    ok = True
    for name in FMU_NAMES:
        r = {label: (py, nat) for n, label, py, nat in rows if n == name}
        py_lin, nat_lin = r["linear"]
        ok &= py_lin / nat_lin >= 3.0
        if "nonlinear" in r:
            ok &= r["nonlinear"][1] / nat_lin <= 2.0
    worst_ratio = min(py / nat for n, label, py, nat in rows if label == "linear")
    worst_nl = max(r[3] / next(x[3] for x in rows if x[0] == r[0] and x[1] == "linear")
                   for r in rows if r[1] == "nonlinear")
    print(f"   native linearized at least {worst_ratio:.1f}x cheaper than pythonfmu (target 3x); native nonlinear "
          f"at most {worst_nl:.2f}x the native linearized (target 2x): {'yes' if ok else 'NO'}")
    return ok


# ---------------------------------------------------------------------- 2. doStep in a C loop
def c_loop(folder: Path, steps: int):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        print("2. doStep in a C loop: skipped (no C compiler)")
        return True
    with tempfile.TemporaryDirectory(prefix="airsusp_cloop_") as tmp:
        src, exe = Path(tmp) / "loop.c", Path(tmp) / "loop"
        src.write_text(C_LOOP)
        subprocess.run([cc, "-O2", "-o", str(exe), str(src), "-ldl", "-lm"], check=True)
        print(f"\n2. fmi2DoStep of {H:g} s timed in a C loop ({steps} steps after 2000 of warm-up; default "
              f"tolerances) [us/step]")
        print(f"   {'FMU':<18} {'model':<11} {'doStep':>8} {'setReal+doStep':>15}")
        ok = True
        for name in FMU_NAMES:
            path = native_path(folder, name)
            md = read_model_description(str(path))
            vr = {v.name: v.valueReference for v in md.modelVariables}
            inputs = [v.name for v in md.modelVariables if v.causality == "input"]
            so = Path(extract(str(path), unzipdir=str(Path(tmp) / name))) / "binaries" / "linux64" / f"{name}.so"
            for lin in ([1] if name == "PassiveQuarterCar" else [1, 0]):
                res = subprocess.run([str(exe), str(so), md.guid, str(vr[inputs[0]]), str(vr[inputs[1]]),
                                      str(vr.get("linearized", 9999)), str(lin), str(steps)],
                                     capture_output=True, text=True)
                d = dict(line.split() for line in res.stdout.splitlines() if line.count(" ") == 1)
                if "do_step_us" not in d:
                    print(f"   {name}: failed: {res.stdout} {res.stderr}")
                    ok = False
                    continue
                us = float(d["do_step_us"])
                ok &= us < (1.0 if lin else 10.0)
                print(f"   {name:<18} {'linear' if lin else 'nonlinear':<11} {us:8.3f} {float(d['set_and_step_us']):15.3f}")
        print(f"   targets: under 1 us linearized, under 10 us nonlinear: {'yes' if ok else 'NO'}")
        return ok


# ---------------------------------------------------------------------- 3. the sweep
def _timed(fn, repeat):
    times, out = [], None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _cli_sweep(folder: Path, n: int, extra, repeat: int):
    """Median wall time of the sweep command as a process, and its H from the CSV."""
    with tempfile.TemporaryDirectory(prefix="airsusp_sweep_") as tmp:
        exe = Path(sys.executable).with_name("airsusp-fmu")
        cmd = ([str(exe)] if exe.exists() else [sys.executable, "-m", "airsusp_fmu.cli.main"]) + [
            "sweep", "BPRQuarterCar", "--kind", "native", "--fmu-dir", str(folder), "--fmin", "0.1", "--fmax", "10",
            "--n", str(n), "--out", str(Path(tmp) / "s.csv"), "--quiet", *extra]

        def once():
            res = subprocess.run(cmd, capture_output=True, text=True)
            if res.returncode != 0:
                raise RuntimeError(f"the sweep command failed: {res.stderr}")
        seconds, _ = _timed(once, repeat)
        data = np.genfromtxt(Path(tmp) / "s.csv", delimiter=",", names=True)
    return seconds, data["magnitude"] * np.exp(1j * np.radians(data["phase_deg"]))


def sweep_figures(folder: Path, n: int, repeat: int):
    import sweep_bench
    name = "BPRQuarterCar"
    native, py = native_path(folder, name), folder / f"{name}.fmu"
    freqs = log_frequencies(0.1, 10.0, n)
    Ha = one_mass.transmissibility(FMU(str(py)).params(), 2 * np.pi * freqs)

    def err(H):
        return float(np.max(np.abs(H - Ha) / np.abs(Ha)))
    print(f"\n3. {name} transmissibility sweep, {n} frequencies 0.1-10 Hz, end to end (median of {repeat}); "
          "accuracy: max |H - H_a|/|H_a| against Eq. 27")
    rows = []
    for label, extra in (("airsusp-fmu sweep BPRQuarterCar --kind native", []),
                         ("the same with --jobs 2 (a process pool)", ["--jobs", "2"])):
        t, H = _cli_sweep(folder, n, extra, repeat)
        rows.append((label, t, err(H)))
    for label, path, jobs in (("sweep() API, native, default jobs", native, None),
                              ("sweep() API, native, jobs=1", native, 1),
                              ("sweep() API, pythonfmu, default jobs", py, None),
                              ("sweep() API, pythonfmu, jobs=1", py, 1)):
        t, r = _timed(lambda: sweep(str(path), fmin=0.1, fmax=10.0, n=n, jobs=jobs), repeat)
        rows.append((label, t, err(r.response)))
    t_base, H_base, _ = sweep_bench.run_baseline(str(py.resolve()), n)
    e_base = err(H_base)
    print(f"   {'method':<52} {'wall [s]':>9} {'speed-up':>9} {'max |dH|/|H|':>13}")
    for label, t, e in rows:
        print(f"   {label:<52} {t:9.2f} {t_base / t:8.1f}x {e:13.2e}")
    print(f"   {'baseline: 60 x fmpy.simulate_fmu (sweep_bench.py)':<52} {t_base:9.2f} {1.0:8.1f}x {e_base:13.2e}")
    ok = t_base / rows[0][1] >= 30.0 and rows[0][2] <= e_base
    print(f"   target: the command >= 30x faster than the baseline at the same or better accuracy: "
          f"{'yes' if ok else 'NO'} (a pool of 2 costs more to start than 60 native points take)")
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir", type=Path, default=None, help="folder of built FMUs, both kinds (default: build)")
    ap.add_argument("--steps", type=int, default=5000, help="steps per fmpy timing run (5000)")
    ap.add_argument("--repeat", type=int, default=5,
                    help="timing runs per figure: the best counts per step, the median for the sweep (5)")
    ap.add_argument("--c-steps", type=int, default=100000, help="steps of the C loop (100000)")
    ap.add_argument("--n", type=int, default=60, help="sweep frequencies (60)")
    ap.add_argument("--skip-sweep", action="store_true", help="skip part 3 (the sweep and its slow baseline)")
    args = ap.parse_args()
    tmp = None
    folder = args.fmu_dir
    if folder is None:
        tmp = tempfile.TemporaryDirectory(prefix="airsusp_native_bench_")
        folder = Path(tmp.name)
        build_all(folder, quiet=True, kind="all")
    ok = per_step(folder, args.steps, args.repeat)
    ok &= c_loop(folder, args.c_steps)
    if not args.skip_sweep:
        ok &= sweep_figures(folder, args.n, args.repeat)
    if tmp is not None:
        tmp.cleanup()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
