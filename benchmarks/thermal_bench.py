#!/usr/bin/env python3
"""Benchmark: the chambers' energy balance (thermal = true) against the isentropic chambers, both kinds.

The issue's target: the thermal nonlinear step costs at most 1.5 times the isentropic nonlinear step,
in both kinds. Each figure is printed beside its isentropic baseline measured in the same run, for the
one-mass quarter-cars and struts of both architectures and the three resistance laws, at a 1 ms step
on a 1 cm (strut: 5 mm), 1.5 Hz sine, nonlinear (Dormand-Prince, default tolerances), the default
wall heat (h_w, T_w and the wall areas at their defaults):

1. **native**: ``fmi2DoStep`` with ``fmi2SetReal`` of the input and its rate before each step, timed
   in a C loop (a small C program compiled here with gcc loads the binary; 2000 steps of warm-up, then
   ``--c-steps`` steps in blocks of 1000, the isentropic and the thermal instance in turn, the best
   block of each) [us/step];
2. **pythonfmu**: the same steps through fmpy's FMU2Slave (setReal, doStep, getReal of every output),
   the best of ``--repeat`` blocks of ``--steps`` steps, the blocks of the isentropic and the thermal
   instance taken in turn [us/step]; and the Python physics alone
   (``assembly.step``), the part of that step the energy balance changes [us/step].

Run: ``python benchmarks/thermal_bench.py [--fmu-dir DIR] [--steps N] [--repeat N] [--c-steps N]``.
"""
from __future__ import annotations

import argparse
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

from airsusp_fmu.host.locate import extract as extract_once  # noqa: E402
from airsusp_fmu import physics  # noqa: E402
from airsusp_fmu.export.build import build_all  # noqa: E402
from airsusp_fmu.export.native import native_path  # noqa: E402

H = 1e-3
OMEGA = 2 * math.pi * 1.5
#: FMU -> (assembly, parameter class, input amplitude [m])
MODELS = {"BPRQuarterCar": (physics.QuarterCar, physics.BPRParams, 0.01),
          "FAVQuarterCar": (physics.QuarterCar, physics.FAVParams, 0.01),
          "BPRStrut": (physics.Strut, physics.BPRParams, 0.005),
          "FAVStrut": (physics.Strut, physics.FAVParams, 0.005)}
LAWS = (1, 2, 3)
TARGET = 1.5

C_LOOP = r"""
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
typedef void *(*inst_t)(const char *, int, const char *, const char *, const void *, int, int);
typedef int (*c_t)(void *);
typedef int (*b_t)(void *, const unsigned *, size_t, const int *);
typedef int (*i_t)(void *, const unsigned *, size_t, const int *);
typedef int (*setup_t)(void *, int, double, double, int, double);
typedef int (*sr_t)(void *, const unsigned *, size_t, const double *);
typedef int (*ds_t)(void *, double, double, int);
typedef void (*free_t)(void *);
struct cb { void *l, *a, *f, *s, *e; };
static double now(void) { struct timespec ts; clock_gettime(CLOCK_MONOTONIC, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }
/* usage: loop <binary> <guid> <vr w> <vr dw> <vr linearized> <vr thermal> <vr resistance> <law> <amplitude> <steps>
   prints the us per step of the isentropic and of the thermal model, nonlinear: blocks of 1000 steps of the two
   instances in turn (after 2000 of warm-up each), the best block of each */
static void *make(inst_t inst, setup_t setup, c_t enter, c_t leave, b_t setb, i_t seti, const char *guid,
                  const unsigned *vb, unsigned vres, int thermal, int law) {
    static struct cb cb = {0, 0, 0, 0, 0};
    int flags[2] = {0, thermal};
    void *c = inst("bench", 1, guid, "", &cb, 0, 0);
    if (!c) return NULL;
    setup(c, 0, 0.0, 0.0, 0, 0.0);
    enter(c);
    setb(c, vb, 2, flags);
    seti(c, &vres, 1, &law);
    leave(c);
    return c;
}
static int run(sr_t setr, ds_t step, void *c, const unsigned *vr, double amp, double *t, int n) {
    double hs = 1e-3, in[2];
    int k;
    for (k = 0; k < n; k++, *t += hs) {
        in[0] = amp * sin(9.42477796076938 * *t);
        in[1] = (amp * sin(9.42477796076938 * (*t + hs)) - in[0]) / hs;
        setr(c, vr, 2, in);
        if (step(c, *t, hs, 1) > 1) return 1;
    }
    return 0;
}
int main(int argc, char **argv) {
    void *h = dlopen(argv[1], RTLD_NOW);
    if (!h || argc != 11) { printf("cannot load\n"); return 2; }
    inst_t inst = (inst_t)dlsym(h, "fmi2Instantiate");
    setup_t setup = (setup_t)dlsym(h, "fmi2SetupExperiment");
    c_t enter = (c_t)dlsym(h, "fmi2EnterInitializationMode"), leave = (c_t)dlsym(h, "fmi2ExitInitializationMode");
    b_t setb = (b_t)dlsym(h, "fmi2SetBoolean");
    i_t seti = (i_t)dlsym(h, "fmi2SetInteger");
    sr_t setr = (sr_t)dlsym(h, "fmi2SetReal");
    ds_t step = (ds_t)dlsym(h, "fmi2DoStep");
    free_t fr = (free_t)dlsym(h, "fmi2FreeInstance");
    unsigned vr[2] = {(unsigned)atoi(argv[3]), (unsigned)atoi(argv[4])}, vb[2] = {(unsigned)atoi(argv[5]),
             (unsigned)atoi(argv[6])}, vres = (unsigned)atoi(argv[7]);
    double amp = atof(argv[9]), t[2] = {0.0, 0.0}, best[2] = {1e300, 1e300};
    int law = atoi(argv[8]), n = atoi(argv[10]), i, b;
    void *c[2];
    for (i = 0; i < 2; i++) {
        c[i] = make(inst, setup, enter, leave, setb, seti, argv[2], vb, vres, i, law);
        if (!c[i] || run(setr, step, c[i], vr, amp, &t[i], 2000)) { printf("failed\n"); return 1; }
    }
    for (b = 0; b < (n + 999) / 1000; b++)
        for (i = 0; i < 2; i++) {
            double t0 = now(), us;
            if (run(setr, step, c[i], vr, amp, &t[i], 1000)) { printf("step failed\n"); return 1; }
            us = (now() - t0) / 1000 * 1e6;
            if (us < best[i]) best[i] = us;
        }
    printf("isentropic_us %.4f\nthermal_us %.4f\n", best[0], best[1]);
    fr(c[0]);
    fr(c[1]);
    return 0;
}
"""


def _vr(path: Path):
    md = read_model_description(str(path))
    return md, {v.name: v.valueReference for v in md.modelVariables}, [v.name for v in md.modelVariables
                                                                          if v.causality == "input"]


def native_figures(folder: Path, steps: int):
    """(FMU, law) -> (isentropic, thermal) us per native step, timed in the C loop."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        print("1. native: skipped (no C compiler)")
        return {}
    out = {}
    with tempfile.TemporaryDirectory(prefix="airsusp_thermal_bench_") as tmp:
        src, exe = Path(tmp) / "loop.c", Path(tmp) / "loop"
        src.write_text(C_LOOP)
        subprocess.run([cc, "-O2", "-o", str(exe), str(src), "-ldl", "-lm"], check=True)
        for name, (_, _, amp) in MODELS.items():
            path = native_path(folder, name)
            md, vr, inputs = _vr(path)
            so = Path(extract(str(path), unzipdir=str(Path(tmp) / name))) / "binaries" / "linux64" / f"{name}.so"
            for law in LAWS:
                res = subprocess.run([str(exe), str(so), md.guid, str(vr[inputs[0]]), str(vr[inputs[1]]),
                                      str(vr["linearized"]), str(vr["thermal"]), str(vr["resistance"]), str(law),
                                      repr(amp), str(steps)], capture_output=True, text=True)
                d = dict(line.split() for line in res.stdout.splitlines() if line.count(" ") == 1)
                if "thermal_us" not in d:
                    raise RuntimeError(f"{name} law {law}: {res.stdout} {res.stderr}")
                out[name, law] = (float(d["isentropic_us"]), float(d["thermal_us"]))
    return out


class _FMPYRun:
    """One nonlinear FMU instance through fmpy, driven on by blocks of steps (setReal, doStep, getReal)."""

    def __init__(self, path: Path, start, amp: float):
        md, vr, inputs = _vr(path)
        self.outs = [vr[v.name] for v in md.modelVariables if v.causality == "output"]
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract_once(Path(path)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.setBoolean([vr["linearized"], vr["thermal"]], [False, start["thermal"]])
        self.fmu.setInteger([vr["resistance"]], [start["resistance"]])
        self.fmu.exitInitializationMode()
        self.vin, self.amp, self.t = [vr[inputs[0]], vr[inputs[1]]], amp, 0.0

    def block_us(self, steps: int) -> float:
        t0 = time.perf_counter()
        for _ in range(steps):
            u0, u1 = self.amp * math.sin(OMEGA * self.t), self.amp * math.sin(OMEGA * (self.t + H))
            self.fmu.setReal(self.vin, [u0, (u1 - u0) / H])
            self.fmu.doStep(self.t, H)
            self.fmu.getReal(self.outs)
            self.t += H
        return (time.perf_counter() - t0) / steps * 1e6

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


class _PhysicsRun:
    """The Python physics alone (``assembly.step``), driven on by blocks of steps."""

    def __init__(self, assembly, cls, start, amp: float):
        self.model, self.amp, self.t = assembly(cls().replace(linearized=False, **start)), amp, 0.0

    def block_us(self, steps: int) -> float:
        t0 = time.perf_counter()
        for _ in range(steps):
            u0, u1 = self.amp * math.sin(OMEGA * self.t), self.amp * math.sin(OMEGA * (self.t + H))
            self.model.step(H, u0, (u1 - u0) / H)
            self.t += H
        return (time.perf_counter() - t0) / steps * 1e6

    def close(self):
        pass


def interleaved(iso, th, steps: int, repeat: int):
    """(isentropic, thermal) us per step: blocks of the two runs taken in turn, the best block of each (a
    load that comes and goes on the machine hits both alike)."""
    a, b = math.inf, math.inf
    for _ in range(repeat):
        a = min(a, iso.block_us(steps))
        b = min(b, th.block_us(steps))
    iso.close()
    th.close()
    return a, b


def report(title, rows):
    """Print rows of (label, isentropic, thermal); True when every ratio is within TARGET."""
    print(title)
    print(f"   {'model':<28} {'isentropic':>11} {'thermal':>9} {'thermal/isentropic':>19}")
    worst = 0.0
    for label, iso, th in rows:
        worst = max(worst, th / iso)
        print(f"   {label:<28} {iso:11.2f} {th:9.2f} {th / iso:18.2f}x", flush=True)
    ok = worst <= TARGET
    print(f"   worst {worst:.2f}x (target <= {TARGET}x): {'yes' if ok else 'NO'}\n")
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir", type=Path, default=None, help="folder of built FMUs, both kinds (default: build)")
    ap.add_argument("--steps", type=int, default=200, help="steps per pythonfmu timing block (200)")
    ap.add_argument("--repeat", type=int, default=7, help="pythonfmu timing blocks of each model, the best counts (7)")
    ap.add_argument("--c-steps", type=int, default=20000, help="steps of the native C loop (20000)")
    args = ap.parse_args()
    tmp = None
    folder = args.fmu_dir
    if folder is None:
        tmp = tempfile.TemporaryDirectory(prefix="airsusp_thermal_bench_")
        folder = Path(tmp.name)
        build_all(folder, quiet=True, kind="all")
    native = native_figures(folder, args.c_steps)
    ok = report(f"1. native: setReal + fmi2DoStep of {H:g} s in a C loop, the best of blocks of 1000 steps "
                f"({args.c_steps} in all, the two instances in turn), nonlinear [us/step]",
                [(f"{name} R{law}", *native[name, law]) for name, law in native])
    rows_fmu, rows_py = [], []
    for name, (assembly, cls, amp) in MODELS.items():
        for law in LAWS:
            iso, th = ({"thermal": False, "resistance": law}, {"thermal": True, "resistance": law})
            path = folder / f"{name}.fmu"
            rows_fmu.append((f"{name} R{law}", *interleaved(_FMPYRun(path, iso, amp), _FMPYRun(path, th, amp),
                                                           args.steps, args.repeat)))
            rows_py.append((f"{assembly.__name__}({cls.__name__}) R{law}",
                            *interleaved(_PhysicsRun(assembly, cls, iso, amp), _PhysicsRun(assembly, cls, th, amp),
                                         args.steps, args.repeat)))
    ok &= report(f"2. pythonfmu: setReal, doStep of {H:g} s, getReal of every output through fmpy, best of "
                 f"{args.repeat} blocks of {args.steps} steps taken in turn with the isentropic twin, nonlinear "
                 f"[us/step]", rows_fmu)
    ok &= report("   the Python physics alone (assembly.step), the same drive [us/step]", rows_py)
    if tmp is not None:
        tmp.cleanup()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
