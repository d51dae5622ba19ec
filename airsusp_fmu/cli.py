"""``airsusp-fmu``: build the FMUs, inspect them, simulate road inputs, sweep transmissibility, reproduce the paper.

Subcommands (``airsusp-fmu SUBCOMMAND --help`` for each):

- ``build [--out DIR]``: build the five FMUs (as ``python build_fmus.py``);
- ``info FMU``: the variables with causality, unit, start and description;
- ``simulate FMU --road SPEC --duration S --out CSV [--plot PNG]``;
- ``sweep FMU [--fmin HZ] [--fmax HZ] [--n N] [--amplitude M] [--method stepped|multisine] --out CSV [--plot PNG]``;
- ``paper --out DIR``: the paper's Figures 4, 5, 7, 9-13 as PNG and CSV, and ``report.md``;
- ``design``: the Section 5 design tool (:mod:`airsusp_fmu.cli_design`).

``FMU`` is a ``.fmu`` path or a model identifier (``BPRQuarterCar``, ...) of an
FMU in ``--fmu-dir`` (default ``build/fmus``), built there when missing.

Exit codes: 0 success; 2 a usage error (one line on stderr); 1 a simulation
failure (the FMU's log on stderr).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

PROG = "airsusp-fmu"


class UsageError(Exception):
    """A command line that cannot be run as given (exit code 2); the message is the whole line."""


def _usage(command: str, message: str) -> UsageError:
    return UsageError(f"{PROG} {command}: error: {message}" if command else f"{PROG}: error: {message}")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (exit 2 through :func:`main`)."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise UsageError(f"{self.prog}: error: {message}")


def _quiet_option(p: argparse.ArgumentParser, top: bool = False) -> None:
    p.add_argument("--quiet", "-q", action="store_true", default=False if top else argparse.SUPPRESS,
                   help="no progress bars or messages")


def _fmu_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("fmu", metavar="FMU", help="a .fmu file, or the model identifier of a project FMU "
                                              "(BPRQuarterCar, FAVQuarterCar, PassiveQuarterCar, BPRStrut, FAVStrut)")
    p.add_argument("--fmu-dir", type=Path, default=None, metavar="DIR",
                   help="folder of built FMUs for a model identifier (default build/fmus; built there if missing)")


def _set_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a start value (SI units, see `airsusp-fmu info FMU`); repeat for several")
    p.add_argument("--set-file", type=Path, default=None, metavar="PATH",
                   help="start values from NAME=VALUE lines, a JSON object, or the JSON of "
                        "`airsusp-fmu design --json` (the entry for the FMU's architecture is used); "
                        "--set overrides it")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``airsusp-fmu`` (every subcommand has ``--help``)."""
    p = _Parser(prog=PROG, description="Build the airsusp FMUs, inspect them, simulate road inputs, sweep "
                "transmissibility and dynamic stiffness, reproduce the paper's figures.",
                epilog="Exit codes: 0 success, 2 usage error, 1 simulation failure (with the FMU log).")
    _quiet_option(p, top=True)
    from .physics import __version__
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser)
    sub.required = True

    b = sub.add_parser("build", help="build the FMUs (same as python build_fmus.py)",
                       description="Build the airsusp FMI 2.0 co-simulation FMUs and validate them with fmpy.")
    from .build import DEFAULT_OUT, FMU_NAMES
    b.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR", help="output folder (default build/fmus)")
    b.add_argument("--only", nargs="+", choices=FMU_NAMES, default=list(FMU_NAMES), metavar="NAME",
                   help="build only these FMUs")
    b.add_argument("--no-validate", action="store_true", help="skip the fmpy validation")
    _quiet_option(b)
    b.set_defaults(handler=cmd_build)

    i = sub.add_parser("info", help="list an FMU's variables", description="The FMU's variables: name, "
                       "causality, type, unit, start value, min, max and description.")
    _fmu_options(i)
    _quiet_option(i)
    i.set_defaults(handler=cmd_info)

    s = sub.add_parser("simulate", help="simulate a road input, write CSV",
                       description="Drive the FMU with a road (quarter-car: u [m]) or extension (strut: x [m]) "
                                   "and write time, the input and the outputs as CSV.",
                       epilog="Road specs: sine:amplitude=0.01,frequency=1.5 | stepped:amplitude=0.01,"
                              "frequencies=0.5/1/2,cycles=10 | chirp:amplitude=0.01,f0=0.5,f1=10,duration=20"
                              "[,method=log] | logchirp:... | step:height=0.02,t0=0.5,rise=0.05 | "
                              "bump:height=0.05,length=0.5,speed=10,t0=0.5 | pothole:depth=0.05,length=0.5,speed=10 | "
                              "iso8608:class=C,speed=20,length=200,seed=1 | csv:path=road.csv (columns time,u[,du]).")
    _fmu_options(s)
    s.add_argument("--road", required=True, metavar="SPEC", help="the road (see below)")
    s.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated time [s] (default: the road's own length, if it has one)")
    s.add_argument("--step", type=float, default=None, metavar="S",
                   help="communication step [s] (default: resolves the road's highest frequency)")
    _set_options(s)
    s.add_argument("--outputs", default=None, metavar="A,B", help="outputs to record (default all)")
    s.add_argument("--out", type=Path, required=True, metavar="CSV", help="CSV file to write")
    s.add_argument("--plot", type=Path, default=None, metavar="PNG", help="also plot the time histories")
    _quiet_option(s)
    s.set_defaults(handler=cmd_simulate)

    w = sub.add_parser("sweep", help="transmissibility / dynamic stiffness over frequency, write CSV",
                       description="Sweep sinusoidal road (quarter-car) or extension (strut) inputs and extract "
                                   "the transmissibility z/u or the dynamic stiffness F_dyn/x. CSV columns: "
                                   "frequency_hz,omega_rad_s,magnitude,phase_deg, plus analytic_magnitude,"
                                   "analytic_phase_deg where a closed form exists (linearized models).")
    _fmu_options(w)
    w.add_argument("--fmin", type=float, default=0.1, metavar="HZ", help="lowest frequency [Hz] (0.1)")
    w.add_argument("--fmax", type=float, default=10.0, metavar="HZ", help="highest frequency [Hz] (10)")
    w.add_argument("--n", type=int, default=30, metavar="N", help="number of log-spaced frequencies (30)")
    w.add_argument("--amplitude", type=float, default=0.01, metavar="M",
                   help="road / extension amplitude [m] (0.01); multisine: RMS-equivalent sine amplitude")
    w.add_argument("--method", choices=("stepped", "multisine"), default="stepped",
                   help="stepped sine (one run per frequency) or one multisine run for all (default stepped)")
    w.add_argument("--output", default=None, metavar="NAME", help="output to measure (default z or F_dyn)")
    w.add_argument("--steps-per-period", type=int, default=None, metavar="N",
                   help="steps per period (default 64 for z, 256 for F_dyn)")
    w.add_argument("--tol", type=float, default=None, metavar="TOL",
                   help="settle tolerance: estimated remaining transient, relative (2e-5)")
    _set_options(w)
    _parallel_options(w)
    w.add_argument("--out", type=Path, required=True, metavar="CSV", help="CSV file to write")
    w.add_argument("--plot", type=Path, default=None, metavar="PNG", help="also plot magnitude and phase")
    _quiet_option(w)
    w.set_defaults(handler=cmd_sweep)

    pp = sub.add_parser("paper", help="reproduce the paper's figures (PNG, CSV, report.md)",
                        description="Reproduce Figures 4, 5, 7, 9, 10, 11, 12 and 13 of the paper: FMU sweep points "
                                    "over the closed forms, a PNG and a CSV per figure and report.md with the "
                                    "largest deviation per figure. Builds the FMUs it needs into --fmu-dir.")
    pp.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    pp.add_argument("--fmu-dir", type=Path, default=None, metavar="DIR",
                    help="FMU folder (default build/fmus); missing FMUs are built there")
    pp.add_argument("--points", type=int, default=12, metavar="N", help="FMU points per curve (12)")
    pp.add_argument("--figures", nargs="+", default=None, metavar="N",
                    help="only these figures (4 5 7 9 10 11 12 13)")
    _parallel_options(pp)
    _quiet_option(pp)
    pp.set_defaults(handler=cmd_paper)

    _register_design(sub)
    return p


def _parallel_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="worker processes (default: one per CPU; 1: no pool)")
    p.add_argument("--dask", default=None, metavar="ADDR",
                   help="run on an existing dask.distributed scheduler, e.g. tcp://host:8786")


def _register_design(sub) -> None:
    try:
        from . import cli_design
    except ImportError as exc:
        d = sub.add_parser("design", help="Section 5 design tool (unavailable)", add_help=True)
        reason = str(exc)
        d.add_argument("rest", nargs=argparse.REMAINDER)

        def unavailable(args, reason=reason):
            raise _usage("design", f"unavailable in this installation ({reason})")
        d.set_defaults(handler=unavailable)
        return
    cli_design.register(sub)


# =========================================================================== handlers
def _progress(args) -> bool:
    return not getattr(args, "quiet", False)


def _start_values(args, fmu) -> dict:
    from .fmu import load_set_file, parse_assignments
    values = {}
    if getattr(args, "set_file", None) is not None:
        values.update(load_set_file(args.set_file, fmu.name))
    values.update(parse_assignments(getattr(args, "set", []) or []))
    return fmu.check_start_values(values) if values else {}


def _open(args):
    from .fmu import FMU
    return FMU(args.fmu, fmu_dir=args.fmu_dir)


def _say(args, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text)


def cmd_build(args) -> int:
    from .build import build_all
    build_all(args.out, args.only, check=not args.no_validate, quiet=args.quiet)
    return 0


def cmd_info(args) -> int:
    fmu = _open(args)
    md = fmu.model_description
    print(f"{fmu.name}  ({fmu.path})")
    print(f"  {md.description or ''}")
    print(f"  FMI {md.fmiVersion} co-simulation, generated by {md.generationTool or '?'}; "
          f"kind: {fmu.kind}; {len(md.modelVariables)} variables")
    rows = fmu.describe()
    head = ("name", "causality", "type", "unit", "start", "min", "max", "description")
    table = [[str(r["name"]), r["causality"], r["type"], r["unit"] or "-", _show(r["start"]), _show(r["min"]),
              _show(r["max"]), r["description"]] for r in rows]
    widths = [max(len(head[i]), *(len(t[i]) for t in table)) for i in range(len(head) - 1)]
    line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells[:-1], widths)) + "  " + cells[-1]
    print(line(list(head)))
    for t in table:
        print(line(t))
    return 0


def _show(v) -> str:
    if v is None or v == "":
        return "-"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def cmd_simulate(args) -> int:
    from .fmu import write_csv
    from .roads import parse_road
    road = parse_road(args.road)
    duration = args.duration if args.duration is not None else road.duration
    if duration is None:
        raise _usage("simulate", f"--duration is required for a road without its own length ({road.describe()})")
    fmu = _open(args)
    values = _start_values(args, fmu)
    outputs = [o.strip() for o in args.outputs.split(",") if o.strip()] if args.outputs else None
    try:
        data = fmu.simulate(road, duration, step=args.step, start_values=values, outputs=outputs,
                            progress=_progress(args))
    finally:
        fmu.close()
    write_csv(data, args.out)
    _say(args, f"wrote {args.out} ({len(data)} rows: {', '.join(data.dtype.names)})")
    if args.plot is not None:
        from .plots import plot_simulation, save
        units = {n: fmu.unit(n) for n in data.dtype.names if n in fmu.variables}
        save(plot_simulation(data, units=units, title=f"{fmu.name}: {road.describe()}"), args.plot)
        _say(args, f"wrote {args.plot}")
    return 0


def _client(args):
    if getattr(args, "dask", None):
        from .batch import connect
        try:
            return connect(args.dask)
        except (OSError, TimeoutError) as exc:
            raise _usage(args.command, f"cannot reach the dask scheduler at {args.dask}: {exc}") from None
    return None


def cmd_sweep(args) -> int:
    from .sweep import DEFAULT_TOL, log_frequencies, sweep
    fmu = _open(args)
    values = _start_values(args, fmu)
    freqs = log_frequencies(args.fmin, args.fmax, args.n)
    if args.jobs is not None and args.jobs < 1:
        raise _usage("sweep", "--jobs must be >= 1")
    client = _client(args)
    try:
        res = sweep(fmu, freqs, amplitude=args.amplitude, method=args.method, start_values=values or None,
                    output=args.output, steps_per_period=args.steps_per_period, tol=args.tol or DEFAULT_TOL,
                    jobs=args.jobs, client=client, progress=_progress(args))
    finally:
        if client is not None:
            client.close()
        fmu.close()
    res.to_csv(args.out)
    msg = f"wrote {args.out} ({res.frequency_hz.size} frequencies, {res.quantity} [{res.unit}])"
    if res.has_analytic:
        d = res.max_deviation()
        msg += f"; largest deviation from the closed form {100 * d['magnitude']:.4f} %, {d['phase_deg']:.4f} deg"
    _say(args, msg)
    if args.plot is not None:
        from .plots import plot_sweep, save
        save(plot_sweep(res, db=(res.unit == "N/m")), args.plot)
        _say(args, f"wrote {args.plot}")
    return 0


def cmd_paper(args) -> int:
    from .paper import reproduce
    if args.jobs is not None and args.jobs < 1:
        raise _usage("paper", "--jobs must be >= 1")
    client = _client(args)
    try:
        rep = reproduce(args.out, fmu_dir=args.fmu_dir, jobs=args.jobs, client=client, points=args.points,
                        figures=args.figures, progress=_progress(args))
    finally:
        if client is not None:
            client.close()
    for f in rep.figures:
        _say(args, f"Fig. {f.number:>2}: {f.png}  largest deviation {100 * f.max_deviation:.4f} %, "
                   f"{f.max_phase_deviation:.4f} deg")
    _say(args, f"wrote {rep.report} ({rep.seconds:.1f} s)")
    return 0


# =========================================================================== main
def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    parts = [s.strip(" -") for s in text.splitlines() if s.strip()]
    return "; ".join(parts) if parts else type(exc).__name__


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the CLI; returns the exit code (0 success, 2 usage error, 1 simulation failure)."""
    from .build import BuildError
    from .fmu import FMUError
    from .physics import AirsuspError
    try:
        parser = build_parser()
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
        return int(args.handler(args) or 0)
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if isinstance(exc.code, int) else 0
    except UsageError as exc:
        print(_one_line(exc), file=sys.stderr)
        return 2
    except FMUError as exc:
        print(f"{PROG}: simulation failed: {exc}", file=sys.stderr)
        return 1
    except BuildError as exc:
        print(f"{PROG}: build failed: {exc}", file=sys.stderr)
        return 1
    except AirsuspError as exc:
        if isinstance(exc, ValueError):  # bad user input: names, values, roads, set files, requirements
            print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
            return 2
        print(f"{PROG}: failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
