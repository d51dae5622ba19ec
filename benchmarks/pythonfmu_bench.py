#!/usr/bin/env python3
"""Benchmark: the cost of the pythonfmu kind per step and per instance, every figure beside its baseline in this run.

1. **Per step through fmpy's FMU2Slave** (setReal of the road u and its rate du,
   ``doStep`` of 1 ms, getReal of z and v) of the BPRQuarterCar FMU, linearized
   and nonlinear, pythonfmu against its native twin (the baseline): the best of
   ``--repeat`` runs of ``--steps`` steps on a 1 cm, 1.5 Hz sine, in
   microseconds per step. No target: the figures show what a pythonfmu step costs
   beside the native one (the slave's per-step work was trimmed with every result
   kept bit for bit; most of what is left is the step's own arithmetic in Python
   and the FMI call layers).
2. **An instance's life cycle** as ``tests/test_reliability.py`` runs it 1000
   times (``airsusp_fmu.compliance.check.LoggingInstance``: instantiate,
   initialize, 5 steps of the check's excitation, terminate, free), in
   milliseconds per cycle, with the process-wide memo of the exact steps'
   propagators expm(A h) and quadrature Gramians W(h) (``physics.integrators.MEMO``,
   which the FMU's own copy of the physics keeps in this process) against the
   same cycle with the memo cleared before each cycle (the baseline: every new
   instance computes its matrices, as it did before the memo). Target: at
   least 2 times cheaper with the memo (about 20 ms a cycle before).

An FMU folder from an older build (``--fmu-dir``) can be timed too: an FMU without the memo
shows its cycle once, as its own baseline.

Run: ``python benchmarks/pythonfmu_bench.py [--fmu-dir DIR] [--steps N] [--repeat N] [--cycles N]``.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from fmpy import read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

from airsusp_fmu.host.locate import extract as extract_once  # noqa: E402
from airsusp_fmu.compliance import check  # noqa: E402
from airsusp_fmu.export.build import build_all  # noqa: E402
from airsusp_fmu.export.native import native_path  # noqa: E402

NAME = "BPRQuarterCar"
H = 1e-3


# ---------------------------------------------------------------------- 1. per step through fmpy
def step_us(path: Path, linearized: bool, steps: int, repeat: int) -> float:
    """Best time of ``repeat`` runs of ``steps`` steps (setReal u, du; doStep; getReal z, v) [us/step]."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract_once(Path(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setBoolean([vr["linearized"]], [linearized])
    fmu.exitInitializationMode()
    vin, vout = [vr["u"], vr["du"]], [vr["z"], vr["v"]]
    w, t = 2 * math.pi * 1.5, 0.0
    best = math.inf
    for _ in range(repeat + 1):   # the first run warms up
        t0 = time.perf_counter()
        for _ in range(steps):
            u0, u1 = 0.01 * math.sin(w * t), 0.01 * math.sin(w * (t + H))
            fmu.setReal(vin, [u0, (u1 - u0) / H])
            fmu.doStep(t, H)
            fmu.getReal(vout)
            t += H
        best = min(best, (time.perf_counter() - t0) / steps * 1e6)
    fmu.terminate()
    fmu.freeInstance()
    return best


def per_step(folder: Path, steps: int, repeat: int) -> None:
    print(f"1. {NAME} per step through fmpy (setReal u, du; doStep {H:g} s; getReal z, v), best of {repeat} x "
          f"{steps} steps [us/step]")
    print(f"   {'model':<11} {'pythonfmu':>10} {'native (baseline)':>18} {'python/native':>14}")
    for lin in (True, False):
        steps_here = steps if lin else max(1, steps // 4)
        py = step_us(folder / f"{NAME}.fmu", lin, steps_here, repeat)
        nat = step_us(native_path(folder, NAME), lin, steps_here, repeat)
        print(f"   {'linearized' if lin else 'nonlinear':<11} {py:10.1f} {nat:18.2f} {py / nat:13.1f}x", flush=True)


# ---------------------------------------------------------------------- 2. the instance's life cycle
def _memos():
    """The memos of the FMUs' own physics packages loaded in this process (pythonfmu runs them here)."""
    return [m.MEMO for name, m in list(sys.modules.items())
            if name.startswith("airsusp_physics") and name.endswith(".integrators") and hasattr(m, "MEMO")]


def cycle_ms(info, cycles: int, clear: bool) -> float:
    """Mean time of ``cycles`` life cycles [ms/cycle] after 5 of warm-up, the memo cleared before each when ``clear``."""
    def cycle(k: int) -> None:
        if clear:
            for memo in _memos():
                memo.clear()
        inst = check.LoggingInstance(info, f"cycle{k}")
        inst.initialize()
        check.run(inst, 5, k0=k)
        assert inst.call("Terminate") == check.OK
        inst.free()
    for k in range(5):
        cycle(k)
    t0 = time.perf_counter()
    for k in range(cycles):
        cycle(k)
    return (time.perf_counter() - t0) / cycles * 1e3


def life_cycle(folder: Path, cycles: int, repeat: int) -> bool:
    info = check.load(str(folder / f"{NAME}.fmu"))
    print(f"\n2. {NAME} life cycle (LoggingInstance: instantiate, initialize, 5 steps, terminate, free), best of "
          f"{repeat} x {cycles} cycles [ms/cycle]")
    memo = min(cycle_ms(info, cycles, False) for _ in range(repeat))
    if not _memos():
        print(f"   this build has no memo of the exact steps: {memo:.2f} ms a cycle")
        return True
    cleared = min(cycle_ms(info, cycles, True) for _ in range(repeat))
    ok = cleared / memo >= 2.0
    print(f"   {'with the memo':<34} {memo:8.2f}\n   {'memo cleared before each (baseline)':<34} {cleared:8.2f}\n"
          f"   {cleared / memo:.1f}x cheaper with the memo (target 2x): {'yes' if ok else 'NO'}")
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir", type=Path, default=None,
                    help=f"folder with {NAME}.fmu and native/{NAME}.fmu (default: build both)")
    ap.add_argument("--steps", type=int, default=2000, help="steps per timing run, a quarter of them nonlinear (2000)")
    ap.add_argument("--repeat", type=int, default=3, help="timing runs per figure, the best counts (3)")
    ap.add_argument("--cycles", type=int, default=100, help="life cycles per timing run (100)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="airsusp_pythonfmu_bench_") as tmp:
        folder = args.fmu_dir
        if folder is None:
            folder = Path(tmp)
            build_all(folder, names=[NAME], quiet=True, kind="all", fmi="2")
        per_step(folder, args.steps, args.repeat)
        ok = life_cycle(folder, args.cycles, args.repeat)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
