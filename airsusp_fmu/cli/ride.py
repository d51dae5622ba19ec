"""``airsusp-fmu ride`` and ``airsusp-fmu compare``: ride comfort and road holding on ISO 8608 roads.

``airsusp-fmu ride FMU --road-class C --speed M_S --duration S [--seed N] [--json [FILE]]``
drives one quarter-car FMU over a seeded ISO 8608 road and prints its ride
metrics (:class:`~airsusp_fmu.ride.metrics.RideMetrics`); ``--json`` writes them as one
object with the keys ``a_w``, ``vdv``, ``crest_factor``, ``tyre_load_rms_ratio``,
``stroke_rms``, ``stroke_max``, ``lift_off_fraction`` (null tyre keys for a
car without a tyre).

``airsusp-fmu compare --road-class C --speed M_S --out DIR`` runs the BPR,
FAV and passive quarter-cars (two-mass where the build has them) on one road,
sweeping R (and the BPR's P_D0, the passive zeta) about the design, and writes
``DIR/comparison.md``, ``DIR/comparison.csv`` and ``DIR/comparison.png``
(:mod:`airsusp_fmu.ride.compare`).

The main CLI (``airsusp_fmu.cli.main``) calls :func:`register`.

Exit codes: 0 ok; 2 a bad option or input (one line on stderr, before any run);
1 a run that failed (the FMU's reason on stderr).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

from .common import (PROG, Parser, check_outputs, engine_option, integer, one_line, output_path, partial_written,
                     print_error, real, set_options, tolerance_option, write_history, writes_stdout)
from .run import run_parsed

#: a run longer than this [s] of simulated time shows a progress bar (unless --quiet)
PROGRESS_FROM = 5.0
#: the files compare writes into --out
COMPARE_FILES = ("comparison.md", "comparison.csv", "comparison.png")


def _road_options(p: argparse.ArgumentParser, length: bool) -> None:
    g = p.add_argument_group("road (ISO 8608)")
    g.add_argument("--road-class", default="C", metavar="CLASS", help="ISO 8608 road class A to H (C)")
    g.add_argument("--speed", type=real, default=20.0, metavar="M_S", help="vehicle speed [m/s], > 0 (20)")
    g.add_argument("--seed", type=integer, default=1, metavar="N", help="seed of the road's random phases, >= 0 (1)")
    if length:
        g.add_argument("--length", type=real, default=200.0, metavar="M", help="road length [m], > 0 (200)")


def _common(p: argparse.ArgumentParser) -> None:
    from ..catalog import FMU_KINDS
    p.add_argument("--fmu-dir", type=Path, default=None, metavar="DIR",
                   help="folder of built FMUs for a model identifier (default build/fmus; built there if missing)")
    p.add_argument("--kind", choices=FMU_KINDS, default="python",
                   help="which FMU a model identifier means: python (pythonfmu, DIR/NAME.fmu) or native "
                        "(C, DIR/native/NAME.fmu); a .fmu path is used as it is (default python)")
    engine_option(p)
    # SUPPRESS: a --quiet given before the subcommand (airsusp-fmu -q ride ...) is kept
    p.add_argument("--quiet", "-q", action="store_true", default=argparse.SUPPRESS,
                   help="no progress bar or messages")


def add_ride_arguments(p: argparse.ArgumentParser) -> None:
    """The ``ride`` options."""
    p.add_argument("fmu", metavar="FMU", help="a quarter-car .fmu file or model identifier (BPRQuarterCar2, "
                                              "FAVQuarterCar2, PassiveQuarterCar2, or a one-mass BPRQuarterCar ...)")
    _road_options(p, length=False)
    p.add_argument("--duration", type=real, required=True, metavar="S",
                   help="simulated time [s], > 0; the road is speed x duration long")
    set_options(p)
    p.add_argument("--json", nargs="?", const="-", default=None, metavar="FILE",
                   help="write the metrics as one JSON object to FILE (stdout without FILE)")
    p.add_argument("--out", type=output_path, default=None, metavar="CSV",
                   help="also write the time history (time, the road u, du and every output) as CSV, - for "
                        "standard output; a file gets a sidecar CSV.json with the units (as simulate)")
    tolerance_option(p)
    _common(p)
    from .common import interface_options
    interface_options(p)


def add_compare_arguments(p: argparse.ArgumentParser) -> None:
    """The ``compare`` options."""
    _road_options(p, length=True)
    p.add_argument("--factors", default="0.25,0.5,1,2,4", metavar="F,F,...",
                   help="factors on each swept parameter's design value, each > 0 (0.25,0.5,1,2,4; 1 always run)")
    p.add_argument("--jobs", type=integer, default=None, metavar="N",
                   help="worker processes, >= 1 (default: one per CPU; 1: no pool)")
    p.add_argument("--out", type=output_path, required=True, metavar="DIR",
                   help=f"output folder: {', '.join(COMPARE_FILES)}")
    p.add_argument("--set-file", type=Path, default=None, metavar="PATH",
                   help="the designs compared: the JSON of `airsusp-fmu design --json` (BPR and FAV each get their "
                        "entry, the passive reference keeps its own), or NAME=VALUE lines for every suspension; "
                        "each is swept about its values")
    tolerance_option(p)
    _common(p)


RIDE_DESCRIPTION = ("Drive one quarter-car FMU over a seeded ISO 8608 road and print its ride metrics: the "
                    "ISO 2631-1 Wk-weighted RMS acceleration a_w [m/s2], the vibration dose value vdv [m/s1.75], "
                    "the crest factor, the RMS dynamic tyre load over the static load, the RMS and largest "
                    "stroke [m] and the fraction of time the tyre is off the road. --json writes them as one "
                    "object with the keys a_w, vdv, crest_factor, tyre_load_rms_ratio, stroke_rms, stroke_max, "
                    "lift_off_fraction (the tyre keys null for a car without a tyre).")
COMPARE_DESCRIPTION = ("Run the paper's BPR and FAV designs and the passive reference as two-mass quarter-cars "
                       "(one-mass where the build has no two-mass ones) on one seeded ISO 8608 road, sweeping R "
                       "(and the BPR's P_D0, the passive zeta) about each design, and write comparison.md, "
                       "comparison.csv and comparison.png (comfort against road holding against working space) "
                       "to --out.")


def register(subparsers) -> None:
    """Add the ``ride`` and ``compare`` subcommands to an argparse ``subparsers`` object."""
    r = subparsers.add_parser("ride", help="ride comfort, road holding and working space of one FMU on an "
                                           "ISO 8608 road", description=RIDE_DESCRIPTION)
    add_ride_arguments(r)
    r.set_defaults(handler=run_ride)
    c = subparsers.add_parser("compare", help="BPR, FAV and passive quarter-cars on one ISO 8608 road, "
                                              "R swept: table and figure", description=COMPARE_DESCRIPTION)
    add_compare_arguments(c)
    c.set_defaults(handler=run_compare)


# --------------------------------------------------------------------------- checks (before any work)
def _road_problems(args, length: Optional[float]) -> List[Tuple[str, object]]:
    """Every bad road option as (option, violation), through the road's own rules."""
    from ..physics.rules import integer_at_least, violation
    from ..host.roads import iso8608_gd0
    from ..physics.errors import ParameterError
    found = []
    try:
        iso8608_gd0(args.road_class)
    except ParameterError as exc:
        found += [("--road-class", v) for v in exc.violations]
    found.append(("--speed", violation("speed", args.speed, "m/s", "positive")))
    found.append(("--seed", violation("seed", args.seed, "", integer_at_least(0))))
    if length is not None:
        found.append(("--length", violation("length", length, "m", "positive")))
    return [(o, v) for o, v in found if v is not None]


def _factors(text: str) -> Tuple[Optional[List[float]], List[Tuple[str, object]]]:
    from ..host.settings import parse_number
    from ..physics.errors import Violation, numbers_and
    from ..physics.rules import violation
    parts = [t.strip() for t in text.split(",")] if text.strip() else []
    empty = [i for i, t in enumerate(parts, 1) if not t]
    if not parts or empty:          # an empty item is a typo (1,,2), never left out unsaid: as a road spec's
        said = f" (item{'s' if len(empty) > 1 else ''} {numbers_and(empty)} of {len(parts)} empty)" if empty else ""
        return None, [("--factors", Violation("factors", text, "1", "a comma-separated list of numbers > 0" + said))]
    values, found = [], []
    for i, t in enumerate(parts):
        try:
            v = parse_number(t)
        except ValueError:
            found.append(("--factors", Violation(f"factors[{i}]", t, "1", "a number > 0")))
            continue
        p = violation(f"factors[{i}]", v, "1", "positive")
        if p is not None:
            found.append(("--factors", p))
        values.append(v)
    return values, found


def _quiet(args: argparse.Namespace) -> bool:
    return bool(getattr(args, "quiet", False))


def _bad(command: str, problems) -> int:
    text = "; ".join(f"{o}: {v}" for o, v in problems)
    print_error(command, text)
    return 2


# --------------------------------------------------------------------------- ride
def _ride_table(name: str, road, m) -> str:
    from ..ride.metrics import KEYS, UNITS
    lines = [f"{name} on {road.describe()}"]
    for k in KEYS:
        v = getattr(m, k)
        lines.append(f"  {k:<20} {'-' if v is None else format(v, '.5g'):>12} {UNITS[k]}")
    return "\n".join(lines)


def run_ride(args: argparse.Namespace) -> int:
    """Run ``ride`` with parsed ``args``; the exit code (0 ok, 2 bad input, 1 a failed run)."""
    from ..physics.rules import violation
    problems = _road_problems(args, None)
    d = violation("duration", args.duration, "s", "positive")
    if d is not None:
        problems.append(("--duration", d))
    if problems:
        return _bad("ride", problems)
    from ..ride.run import ride_history
    from ..ride.metrics import quarter_car_problem
    from ..host.files import OutputPathError, atomic_write, check_output
    from ..host.fmu import FMU, FMUError
    from ..physics.errors import AirsuspError, ParameterError
    from .common import refuse_body, start_values
    from ..host.roads import ISO8608Road
    to_file = args.json not in (None, "-")
    refuse_body(args)
    try:
        road = ISO8608Road(args.road_class, args.speed, args.speed * args.duration, args.seed)
        fmu = FMU(args.fmu, fmu_dir=args.fmu_dir, kind=args.kind, fmi=args.fmi, interface=args.interface)
    except AirsuspError as exc:
        print_error("ride", one_line(exc))
        return 2
    with fmu:
        try:
            if to_file:
                check_output(args.json, "--json", inputs=[p for p in (fmu.path, args.set_file) if p is not None])
            _check_history_output(args, fmu)
            values = start_values(args, fmu)            # --set-file, then --set, as simulate and sweep
            if quarter_car_problem(fmu) is not None:    # a strut: no body to ride on
                print_error("ride", quarter_car_problem(fmu))
                return 2
        except (OutputPathError, AirsuspError) as exc:
            print_error("ride", one_line(exc))
            return 2
        try:
            data, m = ride_history(fmu, road, args.duration, values, outputs=fmu.outputs if args.out else (),
                                   progress=not _quiet(args) and args.duration >= PROGRESS_FROM, engine=args.engine,
                                   relative_tolerance=args.relative_tolerance)
        except (FMUError, AirsuspError) as exc:
            if isinstance(exc, ParameterError):   # a setting's rule, refused before the run: a usage error
                print_error("ride", one_line(exc))
                return 2
            print_error("ride", one_line(exc) + _write_partial(args, fmu, road, values, exc), "run failed")
            return 1
        if args.out is not None:
            write_history(args.out, data, fmu, _history_metadata(args, road, values))
    text = json.dumps(m.to_json(), indent=2, allow_nan=False)
    if args.json == "-":
        print(text)
        return 0
    if to_file:
        with atomic_write(args.json) as fh:
            fh.write(text + "\n")
    shown = sys.stderr if writes_stdout(args) else sys.stdout     # the CSV on stdout: the rest beside it
    if not _quiet(args) or not to_file:
        print(_ride_table(fmu.name, road, m), file=shown)
    for path in (args.json if to_file else None, args.out):
        if path is not None and not _quiet(args) and str(path) != "-":
            print(f"wrote {path}", file=shown)
    return 0


def _check_history_output(args, fmu) -> None:
    """``--out`` (and its sidecar) can be written, is not the FMU nor ``--json``; stdout holds one of them."""
    if args.out is None:
        return
    from ..host.files import OutputPathError, sidecar_path
    if str(args.out) == "-" and args.json == "-":
        raise OutputPathError("--out - and --json without FILE both name standard output; give one a file")
    check_outputs(args, [fmu.path], sidecar=True)
    side = sidecar_path(args.out)
    if args.json not in (None, "-") and Path(args.json).resolve() in {Path(args.out).resolve(), side and side.resolve()}:
        raise OutputPathError(f"--json and --out name the same file ({args.json})")


def _history_metadata(args, road, values) -> dict:
    return {"command": "ride", "road": road.describe(), "road_class": road.road_class, "speed": args.speed,
            "seed": args.seed, "duration": args.duration, "start_values": dict(values)}


def _write_partial(args, fmu, road, values, exc) -> str:
    """With ``--out``, the rows a failed run completed, marked partial; what was written, for the message."""
    partial = getattr(exc, "partial", None)
    if args.out is None or partial is None or len(partial) == 0:
        return ""
    write_history(args.out, partial, fmu, _history_metadata(args, road, values), stopped=exc)
    return "; " + partial_written(args.out, len(partial), float(partial["time"][-1]))


# --------------------------------------------------------------------------- compare
def run_compare(args: argparse.Namespace) -> int:
    """Run ``compare`` with parsed ``args``; the exit code (0 ok, 2 bad input, 1 a failure)."""
    from ..physics.rules import integer_at_least, violation
    problems = _road_problems(args, args.length)
    factors, bad = _factors(args.factors)
    problems += bad
    if args.jobs is not None:
        j = violation("jobs", args.jobs, "", integer_at_least(1))
        if j is not None:
            problems.append(("--jobs", j))
    if problems:
        return _bad("compare", problems)
    from ..ride.compare import RoadSpec, compare
    from ..host.files import OutputPathError, atomic_write, check_output
    from ..physics.errors import AirsuspError
    try:
        inputs = [args.set_file] if args.set_file is not None else []
        check_output(args.out, "--out", folder=True, inputs=inputs)
        paths = [check_output(args.out / f, "--out", inputs=inputs) for f in COMPARE_FILES]
    except OutputPathError as exc:
        print_error("compare", one_line(exc))
        return 2
    road = RoadSpec(args.road_class.strip().upper(), args.speed, args.length, args.seed)
    try:
        res = compare(road, fmu_dir=args.fmu_dir, factors=factors, jobs=args.jobs, progress=not _quiet(args),
                      kind=args.kind, set_file=args.set_file, engine=args.engine,
                      relative_tolerance=args.relative_tolerance)
    except AirsuspError as exc:
        code = 2 if isinstance(exc, ValueError) else 1
        print_error("compare", one_line(exc), "error" if code == 2 else "failed")
        return code
    from ..ride.plots import plot_comparison
    fig = plot_comparison(res)
    with atomic_write(paths[0]) as fh:
        fh.write(res.to_markdown())
    with atomic_write(paths[1]) as fh:
        fh.write(res.to_csv())
    with atomic_write(paths[2], "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    if not _quiet(args):
        print(res.to_markdown())
        print(f"wrote {', '.join(str(p) for p in paths)}")
    if res.failure_summary():               # written, with the runs that have metrics: exit 1
        print_error("compare", f"{res.failure_summary()} (each run's reason is in the tables)", "failed")
        return 1
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Stand-alone entry point: ``python -m airsusp_fmu.cli.ride ride|compare OPTIONS``, run as ``airsusp-fmu``
    runs a subcommand (:func:`~airsusp_fmu.cli.run.run_parsed`: every numerical option checked,
    ``--relative-tolerance`` included, one table of exit codes)."""
    parser = Parser(prog=PROG)
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=Parser)
    sub.required = True
    register(sub)
    return run_parsed(parser, argv)


if __name__ == "__main__":
    sys.exit(main())
