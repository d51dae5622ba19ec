#!/usr/bin/env python3
"""Benchmark: the README's test command on a fresh clone, beside a baseline revision timed in the same run.

For each revision (``--rev``, and ``--baseline`` when given; taken in turn, ``--repeat`` times, so both see
the same hours of a shared machine), as a user on a fresh machine:

1. ``git clone`` of this repository's committed tree into a temporary folder, at that revision;
2. the README's test command (its line in ``README.md`` with ``pip install -e ".[test]"`` and
   ``pytest``): its steps up to the install run first and are timed apart; then the tests, whose wall
   time and CPU time (user + system of every process they start) are the figures;
3. with ``--python-and-gcc``, PATH is a folder of links to every command on PATH but the tools of
   ``tests/tools.py`` beyond gcc (clang, MinGW-w64, Wine, cmake, make, valgrind, qemu, the aarch64 cross
   compiler, fmusim, fmuCheck): the machine the README promises a passing run on, where the tests
   that need them skip. Shared libraries (libtbb12) cannot be hidden this way.

The environment is HOME, LANG, TMPDIR, proxies and PIP_* only. A shared machine's speed changes by tens of
percent from hour to hour, so a figure is compared with its baseline from the same run, not with one
measured another day. The time of a fixed CPU loop printed before each run is a rough, one-shot sign of
that speed only (seen: 0.76 s to 1.40 s before runs of about the same speed).
Target: the tests' wall time at most 240 s on the 2-core reference machine, no check dropped.

Run: ``python benchmarks/suite_bench.py [--rev REV] [--baseline REV] [--repeat N] [--python-and-gcc]
[--keep DIR]``.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from tools import TOOLS  # noqa: E402  (the table of what the tests need beyond Python)

#: the tool a fresh machine has beside Python: the README's promise is a passing run with Python and gcc
KEPT_TOOLS = ("gcc",)
TARGET_WALL_S = 240.0


def readme_test_command(readme: Path) -> str:
    """The README's test command: its one line that installs the test extra and runs pytest."""
    for line in readme.read_text().splitlines():
        if 'pip install -e ".[test]"' in line and "pytest" in line:
            return line.strip()
    raise SystemExit(f"{readme} has no line with pip install -e \".[test]\" and pytest")


def split_command(command: str):
    """The install part and the tests part of the README's command (split before its pytest step)."""
    steps = [s.strip() for s in command.split("&&")]
    k = next(i for i, s in enumerate(steps) if "pytest" in s)
    return " && ".join(steps[:k]), " && ".join(steps[k:])


def hidden(name: str) -> bool:
    """True for a command of a tool beyond Python and gcc: its name, a variant of it (``clang-14``,
    ``clang++``, ``fmuCheck.linux64``) or, for a cross compiler, any command of its target prefix."""
    for tool in TOOLS.values():
        if tool.name in KEPT_TOOLS or tool.library or tool.files:
            continue
        for command in tool.commands or (tool.name,):
            if command.endswith("-gcc") and name.startswith(command[:-3]):   # x86_64-w64-mingw32-*, ...
                return True
            if name.startswith(command) and name[len(command):][:1] in ("", "-", ".", "+"):
                return True
    return False


def python_and_gcc_path(folder: Path) -> str:
    """A PATH of one folder linking every command on this PATH except the hidden ones (first one wins)."""
    folder.mkdir(parents=True, exist_ok=True)
    for directory in [Path(sys.executable).parent] + [Path(p) for p in os.environ.get("PATH", "").split(os.pathsep)]:
        if not directory.is_dir():
            continue
        for entry in directory.iterdir():
            link = folder / entry.name
            if not hidden(entry.name) and not link.exists() and os.access(entry, os.X_OK):
                link.symlink_to(entry)
    return str(folder)


def environment(path: str) -> dict:
    keep = {k: v for k, v in os.environ.items()
            if k in ("HOME", "LANG", "TMPDIR") or k.startswith("PIP_") or k.lower().endswith("_proxy")}
    return dict(keep, PATH=path)


def reference_loop_s() -> float:
    """CPU seconds of a fixed loop: a rough sign of this machine's speed at this moment."""
    t = time.process_time()
    sum(i * i for i in range(10 ** 7))
    return time.process_time() - t


def children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_revision(rev: str, work: Path, env: dict, command: str) -> dict:
    """Clone at ``rev``, install, run the tests; the figures of this run."""
    install, tests = split_command(command)
    if work.exists():
        raise SystemExit(f"{work} exists already: --keep takes a new or empty folder")
    repo = work / "repo"
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(repo)], check=True)
    subprocess.run(["git", "-C", str(repo), "checkout", "--quiet", rev], check=True)
    t = time.monotonic()
    done = subprocess.run(["bash", "-c", install], cwd=repo, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{rev}: the install failed:\n{done.stdout[-2000:]}{done.stderr[-2000:]}")
    install_s = time.monotonic() - t
    activate = ". .venv/bin/activate && " if ".venv/bin/activate" in install else ""
    cpu, t = children_cpu_s(), time.monotonic()
    done = subprocess.run(["bash", "-c", activate + tests], cwd=repo, env=env, capture_output=True, text=True)
    wall, cpu = time.monotonic() - t, children_cpu_s() - cpu
    summary = next((line for line in reversed(done.stdout.splitlines()) if re.search(r"\d+ (passed|failed)", line)),
                   done.stdout.strip().splitlines()[-1] if done.stdout.strip() else "(no output)")
    (work / "pytest.txt").write_text(done.stdout + done.stderr)
    return dict(rev=rev, install=install_s, wall=wall, cpu=cpu, rc=done.returncode, summary=summary.strip("= "))


def short_revision(rev: str) -> str:
    done = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", "--short", f"{rev}^{{commit}}"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"suite_bench: {rev!r} is not a commit of this repository")
    return done.stdout.strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", default="HEAD", help="the revision measured (default HEAD)")
    ap.add_argument("--baseline", help="a revision timed in turn with --rev")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each revision (default 1)")
    ap.add_argument("--python-and-gcc", action="store_true",
                    help="hide the tools beyond Python and gcc from PATH (the README's fresh machine)")
    ap.add_argument("--keep", type=Path, help="keep the clones and pytest's output in this folder")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error(f"--repeat = {args.repeat} violates the rule: at least 1")
    revs = [short_revision(r) for r in [args.rev] + ([args.baseline] if args.baseline else [])]
    command = readme_test_command(ROOT / "README.md")
    print(f"the README's test command: {command}")
    work = Path(args.keep or tempfile.mkdtemp(prefix="airsusp_suite_bench_")).resolve()
    path = (python_and_gcc_path(work / "bin") if args.python_and_gcc else os.environ.get("PATH", ""))
    env = environment(path)
    rows = []
    try:
        for k in range(args.repeat):
            for rev in revs:
                loop = reference_loop_s()
                row = run_revision(rev, work / f"{rev}-{k}", env, command)
                rows.append(dict(row, loop=loop))
                print(f"{rev}: install {row['install']:.0f} s, tests {row['wall']:.1f} s wall, {row['cpu']:.0f} s "
                      f"CPU (reference loop {loop:.2f} s): {row['summary']}", flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    print(f"\n{'revision':10} {'tests wall [s]':>15} {'CPU [s]':>9} {'loop [s]':>9}  result")
    for row in rows:
        print(f"{row['rev']:10} {row['wall']:15.1f} {row['cpu']:9.0f} {row['loop']:9.2f}  {row['summary']}")
    print(f"target: the tests' wall time at most {TARGET_WALL_S:.0f} s on the 2-core reference machine")
    return 0 if all(row["rc"] == 0 for row in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
