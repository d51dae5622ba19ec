#!/usr/bin/env python3
"""Benchmark: the C stepping engine (``airsusp_fmu.host.engine``), every figure beside its baseline in this run.

1. **Per step of a stepped sine**: the engine (``measure(..., engine="c")``, 400 periods of 64 steps at
   1 Hz: min_periods = max_periods = 400) against a bare C loop on the same native binary doing the same FMI calls
   (fmi2SetReal of the road and its rate, fmi2DoStep, fmi2GetReal of z and v) and against the Python
   path (``engine="python"``), linearized and nonlinear BPR quarter-car [us/step].
   Target: the engine within 2x of the bare C loop.
2. **A 60-frequency 0.1-10 Hz BPR sweep, native, in this process** (``sweep(..., jobs=1)``), engine c
   against python, linearized and nonlinear; best of ``--repeat``. Target: at most 30 ms. Beside it, the
   floor: a bare C loop doing that sweep's own FMI calls (each frequency from fmi2Reset, the periods the
   sweep needed), i.e. what the FMU's fmi2DoStep costs for those steps, which no driver can go below. Then
   the nonlinear sweep at ``relative_tolerance = --loose`` (default 1e-6, given to fmi2SetupExperiment): its
   time against the default tolerance's and how far its transmissibility moved.
3. **Design space**: ``sweep_batch`` of native linearized BPR (R and V_D0 x0.5 to x2) and FAV (R and V_A0
   x0.5 to x2) quarter-cars, ``--variants`` in all (default 10,000, half each) x 30 frequencies on 2
   processes; and ``--nonlinear`` (default 1,000) BPR variants with the ISO 6358 orifice at 10 mm (C and
   V_D0 x0.5 to x2). Baseline: the Python path on a 1 % sample, scaled. Targets: under 60 s and 120 s.
   The orifice variants run again at ``relative_tolerance = --loose-orifice`` (default 5e-9, ten times their
   default), waiting and with ``extrapolate=True``: the time, and how far each moved from the default run.
4. **A 10 s ride run of the native two-mass BPR car at 1 kHz output** (``FMU.simulate``) with both
   engines, and the engine's own C run alone. Target: under 20 ms.
5. **Settling and damping**: the design R and R x0.05, x20 (lightly damped), waiting against
   ``extrapolate=True``. Target: a lightly damped variant at most 3x the design's cost.

Run: ``python benchmarks/engine_bench.py [--fmu-dir DIR] [--variants N] [--nonlinear N] [--loose TOL]
[--loose-orifice TOL] [--skip-design]``.
"""
from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from airsusp_fmu.export.build import build_all  # noqa: E402
from airsusp_fmu.export.native import native_path  # noqa: E402
from airsusp_fmu.host import roads  # noqa: E402
from airsusp_fmu.host.engine import engine_for  # noqa: E402
from airsusp_fmu.host.fmu import FMU  # noqa: E402
from airsusp_fmu.host.settings import DEFAULT_TOL  # noqa: E402
from airsusp_fmu.host.locate import extract  # noqa: E402
from airsusp_fmu.sweeps.batch import sweep_batch  # noqa: E402
from airsusp_fmu.sweeps.measure import MeasureSettings, measure, response_spec  # noqa: E402
from airsusp_fmu.sweeps.sweep import sweep  # noqa: E402

BARE_LOOP = r"""
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
typedef void *(*inst_t)(const char *, int, const char *, const char *, const void *, int, int);
typedef int (*c_t)(void *);
typedef int (*b_t)(void *, const unsigned *, size_t, const int *);
typedef int (*setup_t)(void *, int, double, double, int, double);
typedef int (*r_t)(void *, const unsigned *, size_t, double *);
typedef int (*ds_t)(void *, double, double, int);
struct cb { void *l, *a, *f, *s, *e; };
static double now(void) { struct timespec ts; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }
/* usage: loop <binary> <guid> <vr u> <vr du> <vr z> <vr v> <vr linearized> <linearized> [tolerance], then lines
   "<frequency [Hz]> <periods> <N>" on stdin: for each, fmi2Reset, initialization, and periods x N steps of a 1 cm
   sine at h = 1 / (f N) (the road precomputed per frequency, as the engine does); prints the CPU time of it all */
int main(int argc, char **argv) {
    void *h = dlopen(argv[1], RTLD_NOW);
    if (!h || argc < 9) { printf("cannot load\n"); return 2; }
    inst_t inst = (inst_t)dlsym(h, "fmi2Instantiate");
    setup_t setup = (setup_t)dlsym(h, "fmi2SetupExperiment");
    c_t enter = (c_t)dlsym(h, "fmi2EnterInitializationMode"), leave = (c_t)dlsym(h, "fmi2ExitInitializationMode");
    c_t reset = (c_t)dlsym(h, "fmi2Reset");
    b_t setb = (b_t)dlsym(h, "fmi2SetBoolean");
    r_t setr = (r_t)dlsym(h, "fmi2SetReal"), getr = (r_t)dlsym(h, "fmi2GetReal");
    ds_t step = (ds_t)dlsym(h, "fmi2DoStep");
    struct cb cb = {0, 0, 0, 0, 0};
    unsigned vin[2] = {(unsigned)atoi(argv[3]), (unsigned)atoi(argv[4])};
    unsigned vout[2] = {(unsigned)atoi(argv[5]), (unsigned)atoi(argv[6])}, vl = (unsigned)atoi(argv[7]);
    int lin = atoi(argv[8]), N, periods, k;
    double tol = argc > 9 ? atof(argv[9]) : 0.0; /* fmi2SetupExperiment's, when given */
    double f, in[2], out[2], acc = 0.0, t0, *road = NULL;
    long steps = 0;
    void *c = inst("bench", 1, argv[2], "", &cb, 0, 0);
    if (!c) { printf("instantiate failed\n"); return 2; }
    t0 = now();
    while (scanf("%lf %d %d", &f, &periods, &N) == 3) {
        double t = 0.0, hs = 1.0 / (f * N);
        free(road);
        if (!(road = malloc(sizeof(double) * (size_t)(N + 1)))) { printf("out of memory\n"); return 2; }
        for (k = 0; k <= N; k++) road[k] = 0.01 * sin(2 * M_PI * k / N);
        reset(c);
        setup(c, tol > 0.0, tol, 0.0, 0, 0.0);
        enter(c);
        setb(c, &vl, 1, &lin);
        leave(c);
        for (k = 0; k < periods * N; k++) {
            in[0] = road[k % N];
            in[1] = (road[k % N + 1] - road[k % N]) / hs;
            setr(c, vin, 2, in);
            if (step(c, t, hs, 1) > 1) { printf("step failed\n"); return 1; }
            t += hs;
            getr(c, vout, 2, out);
            acc += out[0];
        }
        steps += (long)periods * N;
    }
    printf("bare_ms %.5f %ld %g\n", (now() - t0) * 1e3, steps, acc);
    return 0;
}
"""

def cpu_now() -> float:
    """CPU time [s] of this process, its finished children and its live ones with their finished children.

    A pool's workers are forked from a fork server, a child of this process that outlives the pool: they
    are the server's children, so RUSAGE_CHILDREN never counts them; the server's cutime and cstime in
    /proc (Linux) do, once the pool is shut down.
    """
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + ch.ru_utime + ch.ru_stime + _live_children_cpu()


def _live_children_cpu() -> float:
    tick, total = os.sysconf("SC_CLK_TCK"), 0
    for children in Path("/proc/self/task").glob("*/children"):
        for pid in children.read_text().split():
            try:
                fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:                    # ended meanwhile: RUSAGE_CHILDREN has it once reaped
                continue
            total += sum(int(f) for f in fields[11:15])   # utime, stime, cutime, cstime [ticks]
    return total / tick


def best(fn, repeat):
    """(best wall time [s], last result, best CPU time [s]) of ``repeat`` calls.

    On a shared machine the wall time grows with the other load; the CPU time is what the work costs.
    """
    times, cpus, out = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), cpu_now()
        out = fn()
        times.append(time.perf_counter() - t0)
        cpus.append(cpu_now() - c0)
    return min(times), out, min(cpus)


# ---------------------------------------------------------------------- 1. per step
def _bare_program(tmp: Path, cc: str) -> Path:
    """The bare C loop (:data:`BARE_LOOP`), compiled once into ``tmp``."""
    exe = tmp / "loop"
    if not exe.is_file():
        (tmp / "loop.c").write_text(BARE_LOOP)
        subprocess.run([cc, "-O2", "-o", str(exe), str(tmp / "loop.c"), "-ldl", "-lm"], check=True)
    return exe


def _bare_arguments(path: Path, linearized: bool, tolerance=None) -> list:
    """The bare programs' arguments: the FMU's binary, GUID, value references, linearized, the tolerance if any."""
    with FMU(path) as fmu:
        vr = {n: v.valueReference for n, v in fmu.variables.items()}
        so = Path(extract(path)) / "binaries" / "linux64" / f"{fmu.name}.so"
        guid = fmu.model_description.guid
    return [str(so), guid, *(str(vr[n]) for n in ("u", "du", "z", "v", "linearized")), "1" if linearized else "0",
            *([repr(float(tolerance))] if tolerance is not None else [])]


def bare_loop_us(path: Path, linearized: bool, steps: int, tmp: Path, cc: str) -> float:
    """CPU time [us per step] of the bare C loop doing ``steps`` steps of a 1 Hz, 1 cm sine at 64 steps per period."""
    plan = f"1.0 {steps // 64} 64\n"
    return _bare_run(path, linearized, plan, tmp, cc, steps // 64 * 64) * 1e3 / (steps // 64 * 64)


def _bare_run(path: Path, linearized: bool, plan: str, tmp: Path, cc: str, steps: int, tolerance=None) -> float:
    """CPU time [ms] of the bare C loop over ``plan`` (lines "frequency periods N"), which makes ``steps`` steps."""
    exe = _bare_program(tmp, cc)
    out = subprocess.run([str(exe), *_bare_arguments(path, linearized, tolerance)], input=plan, capture_output=True, text=True,
                         check=True)
    fields = out.stdout.split()
    assert fields[0] == "bare_ms" and int(fields[2]) == steps, out.stdout
    return float(fields[1])


def bare_sweep_ms(path: Path, linearized: bool, result, tmp: Path, cc: str, tolerance=None) -> float:
    """CPU time [ms] of a bare C loop doing the FMI calls of ``result``'s stepped sine (each frequency from
    fmi2Reset, its periods x steps per period): what the FMU's own doStep costs, below which no driver goes."""
    plan = "".join(f"{float(f)!r} {int(p)} {int(n)}\n" for f, p, n in zip(result.frequency_hz, result.periods,
                                                                            result.steps_per_period))
    return _bare_run(path, linearized, plan, tmp, cc, int(np.sum(result.periods * result.steps_per_period)),
                     tolerance)


def per_step(folder: Path, repeat: int) -> None:
    cc = shutil.which("gcc") or shutil.which("cc")
    path = native_path(folder, "BPRQuarterCar")
    settings = MeasureSettings(min_periods=400, max_periods=400)       # 400 periods x 64 steps, settled or not
    print("1. per step of a stepped sine on the native BPRQuarterCar (set u, du; doStep; get z, v), h = 1/64 s, "
          "CPU time [us/step]")
    print(f"   {'model':<10} {'bare C loop':>12} {'engine c':>9} {'c/bare':>7} {'python':>8} {'python/c':>9}")
    with tempfile.TemporaryDirectory(prefix="airsusp_engine_bench_") as tmp, FMU(path) as fmu:
        spec = response_spec(fmu)
        for lin in (True, False):
            values = fmu.check_start_values({"linearized": lin})
            steps = 400 * 64 * 4
            _, raw, tc = best(lambda: measure(fmu, "stepped", [1.0, 1.1, 1.2, 1.3], spec, values, settings,
                                              engine="c"), repeat)
            assert int(raw.periods.sum()) * 64 == steps
            _, _, tp = best(lambda: measure(fmu, "stepped", [1.0], spec, values, settings, engine="python"), 1)
            bare = bare_loop_us(path, lin, steps, Path(tmp), cc)
            c_us, py_us = tc / steps * 1e6, tp / (steps / 4) * 1e6
            print(f"   {'linear' if lin else 'nonlinear':<10} {bare:12.3f} {c_us:9.3f} {c_us / bare:6.2f}x "
                  f"{py_us:8.2f} {py_us / c_us:8.1f}x   (target: c within 2x of bare)", flush=True)


# ---------------------------------------------------------------------- 2. a 60-frequency sweep
def sweep60(folder: Path, repeat: int, loose: float) -> None:
    path = native_path(folder, "BPRQuarterCar")
    cc = shutil.which("gcc") or shutil.which("cc")
    print("\n2. 60-frequency 0.1-10 Hz sweep of the native BPRQuarterCar in this process (jobs=1), best of "
          f"{repeat} [ms]; floor: a bare C loop of the sweep's own FMI calls (its periods at 64 steps per period); "
          f"last, the nonlinear model at relative_tolerance = {loose:g} (fmi2SetupExperiment) against its default")
    with tempfile.TemporaryDirectory(prefix="airsusp_engine_bench_") as tmp:
        default = None
        for lin, tol in ((True, None), (False, None), (False, loose)):
            t = {e: best(lambda: sweep(path, fmin=0.1, fmax=10.0, n=60, jobs=1, engine=e, relative_tolerance=tol,
                                       start_values={"linearized": lin}), repeat if e == "c" else 1)
                 for e in ("c", "python")}
            result = t["c"][1]
            floor = min(bare_sweep_ms(path, lin, result, Path(tmp), cc, tol) for _ in range(repeat))
            dev = np.max(np.abs(result.response - t["python"][1].response) / np.abs(t["python"][1].response))
            label = "linear" if lin else ("nonlinear" if tol is None else f"nl {tol:g}")
            print(f"   {label:<10} engine c {t['c'][0] * 1e3:7.1f} wall "
                  f"{t['c'][2] * 1e3:7.1f} CPU   python {t['python'][0] * 1e3:7.1f} wall {t['python'][2] * 1e3:7.1f} "
                  f"CPU   ({t['python'][2] / t['c'][2]:.1f}x CPU; largest difference {dev:.1e} relative; target c <= "
                  f"30 ms)", flush=True)
            print(f"   {'':<10} floor: bare C loop {floor:7.1f} CPU for the same {int(np.sum(result.periods))} periods "
                  f"({int(np.sum(result.periods * result.steps_per_period))} steps; engine c / bare "
                  f"{t['c'][2] * 1e3 / floor:.2f}x)", flush=True)
            if not lin and tol is None:
                default = (result, t["c"][2])
            elif not lin:
                change = moved(default[0], result)
                print(f"   {'':<10} against the default tolerance: {t['c'][2] / default[1]:.2f}x its CPU time, the "
                      f"transmissibility moved by at most {np.max(change, initial=0.0):.1e} relative where both "
                      f"settled, against tol = {DEFAULT_TOL:g}", flush=True)


# ---------------------------------------------------------------------- 3. design space
def grid(n: int, a: str, b: str, base) -> list:
    """``n`` variants on a log grid of ``a`` and ``b`` x0.5 to x2. A smaller damper chamber (V_D0) gets
    its stroke h_D scaled with it: the design sits at the rule A_D h_D <= V_D0, which the FMU enforces."""
    k = max(1, int(round(np.sqrt(n))))
    fa, fb = np.geomspace(0.5, 2.0, k), np.geomspace(0.5, 2.0, max(1, int(np.ceil(n / k))))
    out = []
    for x in fa:
        for y in fb:
            v = {a: base[a] * x, b: base[b] * y}
            if b == "V_D0" and y < 1.0:
                v["h_D"] = base["h_D"] * y
            out.append(v)
    return out[:n]


def design(folder: Path, variants: int, nonlinear: int, loose_orifice: float) -> None:
    print("\n3. design space: sweep_batch x 30 frequencies (0.1-10 Hz) on 2 processes, engine c; baseline: "
          "the Python path on 1 % of the variants, scaled [s]")
    plans = [("BPRQuarterCar", "R", "V_D0", {}, variants // 2, 60.0),
             ("FAVQuarterCar", "R", "V_A0", {}, variants - variants // 2, 60.0),
             ("BPRQuarterCar", "C", "V_D0", {"linearized": False, "resistance": 3}, nonlinear, 120.0)]
    for name, a, b, extra, n, target in plans:
        if n <= 0:
            continue
        path = native_path(folder, name)
        with FMU(path) as fmu:
            base = dict(fmu.default_start_values())
        vs = [dict(extra, **v) for v in grid(n, a, b, base)]
        tc, res, cc = best(lambda: sweep_batch(path, variants=vs, n=30, jobs=2, engine="c", errors="record"), 1)
        tx, resx, cx = best(lambda: sweep_batch(path, variants=vs, n=30, jobs=2, engine="c", errors="record",
                                                extrapolate=True), 1)
        sample = vs[::100] or vs[:1]
        tp, _, cp = best(lambda: sweep_batch(path, variants=sample, n=30, jobs=2, engine="python",
                                             errors="record"), 1)
        tp, cp = tp * len(vs) / len(sample), cp * len(vs) / len(sample)
        label = f"{name} {'nonlinear orifice' if extra else 'linearized'} ({a}, {b})"
        print(f"   {label:<44} {len(vs):6d} variants: engine c {tc:7.1f} wall {cc:7.1f} CPU   python ~{tp:8.1f} "
              f"wall ~{cp:8.1f} CPU ({cp / cc:.0f}x CPU); {len(res.failed)} failed; target < {target:g} s wall "
              f"on 2 cores", flush=True)
        print(f"   {'':<44} {'':6} extrapolate=True: {tx:7.1f} wall {cx:7.1f} CPU; {len(resx.failed)} failed",
              flush=True)
        if extra:
            loose_run(path, vs, res, loose_orifice)


def moved(default, loose) -> np.ndarray:
    """Relative change of the response [1] from ``default`` to ``loose`` (two SweepResults) at each frequency that
    settled in both."""
    both = np.asarray(default.converged) & np.asarray(loose.converged)
    return (np.abs(loose.response - default.response) / np.abs(default.response))[both]


def loose_run(path: Path, vs: list, res, loose: float) -> None:
    """The nonlinear variants again at ``relative_tolerance = loose``, waiting and with ``extrapolate=True``: the
    time, and how far each variant's transmissibility moved from the default run's (``res``: the default tolerance,
    waiting) where both settled, against the settle tolerance."""
    for ex in (False, True):
        tl, resl, cl = best(lambda: sweep_batch(path, variants=vs, n=30, jobs=2, engine="c", errors="record",
                                                relative_tolerance=loose, extrapolate=ex), 1)
        change = np.concatenate([moved(a, b) for a, b in zip(res, resl)] or [np.zeros(0)])
        label = f"relative_tolerance={loose:g}" + (", extrapolate=True" if ex else "")
        print(f"   {'':<44} {'':6} {label}: {tl:7.1f} wall {cl:7.1f} CPU; {len(resl.failed)} failed; the "
              f"transmissibility moved by at most {np.max(change, initial=0.0):.1e} relative (median "
              f"{np.median(change) if change.size else 0.0:.1e}) where both settled, against tol = {DEFAULT_TOL:g}",
              flush=True)


# ---------------------------------------------------------------------- 4. a ride run
def ride(folder: Path, repeat: int) -> None:
    path = native_path(folder, "BPRQuarterCar2")
    road = roads.Sine(0.01, 1.5)
    print(f"\n4. 10 s ride run of the native BPRQuarterCar2 at 1 kHz output (FMU.simulate, every output), best of "
          f"{repeat} [ms]")
    with FMU(path) as fmu:
        tc, dc, cc = best(lambda: fmu.simulate(road, 10.0, step=1e-3, engine="c"), repeat)
        tp, dp, cp = best(lambda: fmu.simulate(road, 10.0, step=1e-3, engine="python"), 1)
        eng = engine_for(fmu)
        t = np.arange(10001) * 1e-3
        w = road.u(t)
        slope = np.diff(w) / 1e-3
        te, _, ce = best(lambda: eng.simulate({}, ["u", "du"], fmu.outputs, 1e-3, w, slope), repeat)
    same = all(np.array_equal(dc[n], dp[n]) for n in dc.dtype.names)
    print(f"   engine c {tc * 1e3:7.1f} wall {cc * 1e3:7.1f} CPU (the C run alone {ce * 1e3:.1f} CPU)   python "
          f"{tp * 1e3:7.1f} wall {cp * 1e3:7.1f} CPU ({cp / cc:.1f}x CPU); rows identical: {same}; target < 20 ms")


# ---------------------------------------------------------------------- 5. settling and damping
def settling(folder: Path, repeat: int) -> None:
    path = native_path(folder, "BPRQuarterCar")
    print("\n5. settling of the native linearized BPRQuarterCar, 30 frequencies 0.1-10 Hz at 1 mm, engine c: the "
          "design R and two lightly damped variants, waiting vs extrapolate=True, best of "
          f"{repeat} [CPU ms, steps]")
    with FMU(path) as fmu:
        spec, R = response_spec(fmu), fmu.default_start_values()["R"]
        freqs = np.geomspace(0.1, 10.0, 30)
        for factor in (1.0, 0.05, 20.0):
            values = fmu.check_start_values({"R": R * factor})
            row = []
            for ex in (False, True):
                st = MeasureSettings(amplitude=1e-3, extrapolate=ex)
                _, raw, cpu = best(lambda: measure(fmu, "stepped", freqs, spec, values, st, engine="c"), repeat)
                row.append(f"{cpu * 1e3:7.1f} ms {int((raw.periods * raw.N).sum()):7d} steps "
                           f"{'settled' if raw.converged.all() else 'NOT settled':<11}")
            print(f"   R x{factor:<5g} waiting {row[0]}  extrapolating {row[1]}", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir", type=Path, default=None, help="folder of built FMUs, both kinds (default: build)")
    ap.add_argument("--repeat", type=int, default=3, help="timing repeats (3)")
    ap.add_argument("--variants", type=int, default=10000, help="linearized design variants, BPR and FAV (10000)")
    ap.add_argument("--nonlinear", type=int, default=1000, help="nonlinear orifice BPR variants (1000)")
    ap.add_argument("--skip-design", action="store_true", help="skip part 3")
    ap.add_argument("--loose", type=float, default=1e-6,
                    help="the looser relative_tolerance part 2 also runs the nonlinear sweep at (1e-6)")
    ap.add_argument("--loose-orifice", type=float, default=5e-9,
                    help="the looser relative_tolerance part 3 also runs the orifice variants at (5e-9: ten times "
                         "the orifice's default)")
    args = ap.parse_args()
    folder = args.fmu_dir or ROOT / "build" / "fmus"
    if not native_path(folder, "BPRQuarterCar2").is_file():
        build_all(folder, quiet=True, kind="all")
    per_step(folder, args.repeat)
    sweep60(folder, args.repeat, args.loose)
    ride(folder, args.repeat)
    settling(folder, args.repeat)
    if not args.skip_design:
        design(folder, args.variants, args.nonlinear, args.loose_orifice)
    return 0


if __name__ == "__main__":
    sys.exit(main())
