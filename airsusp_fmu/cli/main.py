"""``airsusp-fmu``: build the FMUs, inspect them, simulate road inputs, sweep transmissibility, reproduce the paper.

Subcommands (``airsusp-fmu SUBCOMMAND --help`` for each):

- ``build [--out DIR]``: build the five FMUs (as ``python build_fmus.py``);
- ``info FMU``: the variables with causality, unit, start and description;
- ``simulate FMU --road SPEC --duration S --out CSV [--plot PNG]``;
- ``sweep FMU [--fmin HZ] [--fmax HZ] [--n N] [--amplitude M] [--method stepped|multisine] [--stiffness]
  --out CSV [--plot PNG]``;
- ``paper --out DIR``: the paper's Figures 4, 5, 7, 9-13 as PNG and CSV, and ``report.md``;
- ``design``: the Section 5 design tool (:mod:`airsusp_fmu.cli.design`);
- ``ride``, ``compare``: ride comfort and road holding on ISO 8608 roads (:mod:`airsusp_fmu.cli.ride`).
- ``check FMU`` and ``cross-check --out DIR``: FMU compliance (:mod:`airsusp_fmu.cli.check`).

``FMU`` is a ``.fmu`` path or a model identifier (``BPRQuarterCar``, ...) of an
FMU in ``--fmu-dir`` (default ``build/fmus``), built there when missing.

Every numerical option, start value and output path is checked before any
work is done; results are written atomically (a temporary file replaces the
target when complete), never over an FMU or one of the run's inputs.

Exit codes (one table, :func:`_exit_codes`, maps every error kind to a code):

- 0 success;
- 2 a usage error, one line on stderr, nothing run or written: an unknown
  FMU, variable or output, a value breaking its rule (an option's range, a
  parameter the FMU refuses), a bad road spec or road CSV, an output path that
  cannot or must not be written or a plot format matplotlib cannot write, a
  corrupt ``.fmu``, a run that cannot fit in memory, an unreachable dask
  scheduler;
- 1 a failure while running: the FMU refused a step (its log on stderr; a
  ``simulate`` that failed part way writes the rows up to the failure, marked
  partial), a build that failed, a result file that could not be written;
- 130 interrupted (Ctrl-C); no result file is left half written.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import re
import sys
import zipfile
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

PROG = "airsusp-fmu"


class UsageError(Exception):
    """A command line that cannot be run as given (exit code 2); the message is the whole line."""


class PartialRunError(Exception):
    """A simulation failed part way; the rows up to the failure were written to ``path`` (exit code 1)."""

    def __init__(self, cause: Exception, path: Path, rows: int, last_time: float):
        self.cause, self.path, self.rows, self.last_time = cause, path, rows, last_time
        super().__init__(str(cause))


def _usage(command: str, message: str) -> UsageError:
    return UsageError(f"{PROG} {command}: error: {message}" if command else f"{PROG}: error: {message}")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (exit 2 through :func:`main`)."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise UsageError(f"{self.prog}: error: {message}")


# =========================================================================== options
def _setting(name: str):
    """``(rule, unit, description)`` of a numerical setting in :data:`airsusp_fmu.host.settings.SETTINGS`."""
    from ..host.settings import SETTINGS
    return SETTINGS[name]


class _Given:
    """A number as typed on the command line: its value, and its text for messages (``0``, not ``0.0``)."""

    def __init__(self, value, text: str):
        self.value, self.text = value, text

    def __repr__(self) -> str:
        return self.text


def _typed(kind):
    """An argparse ``type`` converting with ``kind`` (int, float) and keeping the text as typed."""
    def convert(text: str) -> _Given:
        return _Given(kind(text), text)
    convert.__name__ = kind.__name__            # argparse names it in "invalid float value: 'x'"
    return convert


def _number(p: argparse.ArgumentParser, flag: str, setting: str, type, default=None, metavar: str = "X",
            extra: str = "") -> None:
    """A numerical option whose help states its unit and valid range from the settings table.

    The option's destination is recorded in the parser's ``numbers`` default, so
    :func:`_check_numbers` checks every numerical option of the subcommand.
    """
    from ..host.settings import describe_setting
    shown = "" if default is None else f"; default {default:g}" if isinstance(default, float) else f"; default {default}"
    p.add_argument(flag, type=_typed(type), default=default, metavar=metavar,
                   help=f"{describe_setting(setting)}{shown}{extra}")
    dest = flag.lstrip("-").replace("-", "_")
    p.set_defaults(numbers=(p.get_default("numbers") or ()) + ((dest, flag, setting),))


def _quiet_option(p: argparse.ArgumentParser, top: bool = False) -> None:
    p.add_argument("--quiet", "-q", action="store_true", default=False if top else argparse.SUPPRESS,
                   help="no progress bars or messages")


def _fmu_options(p: argparse.ArgumentParser) -> None:
    from ..catalog import ALL_NAMES
    p.add_argument("fmu", metavar="FMU", help=f"a .fmu file, or the model identifier of a project FMU "
                                              f"({', '.join(ALL_NAMES)})")
    p.add_argument("--fmu-dir", type=Path, default=None, metavar="DIR",
                   help="folder of built FMUs for a model identifier (default build/fmus; built there if missing)")
    _kind_option(p)


def _kind_option(p: argparse.ArgumentParser) -> None:
    from ..catalog import FMU_KINDS
    p.add_argument("--kind", choices=FMU_KINDS, default="python",
                   help="which FMU a model identifier means: python (pythonfmu, DIR/NAME.fmu) or native "
                        "(C, DIR/native/NAME.fmu); a .fmu path is used as it is (default python)")


def _set_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a start value (SI units, see `airsusp-fmu info FMU`); repeat for several")
    p.add_argument("--set-file", type=Path, default=None, metavar="PATH",
                   help="start values from NAME=VALUE lines, a JSON object, or the JSON of "
                        "`airsusp-fmu design --json` (the entry for the FMU's architecture is used); "
                        "--set overrides it")


def _parallel_options(p: argparse.ArgumentParser) -> None:
    _number(p, "--jobs", "jobs", int, metavar="N",
            extra="; 1: in this process; default one per CPU (this process for a native FMU)")
    p.add_argument("--dask", default=None, metavar="ADDR",
                   help="run on an existing dask.distributed scheduler, e.g. tcp://host:8786")


EXIT_EPILOG = ("Exit codes: 0 success; 2 usage error (one line on stderr, nothing run or written); "
               "1 failure while running (the FMU's log on stderr); 130 interrupted.")

SIMULATE_EPILOG = (
    "Road specs: sine:amplitude=0.01,frequency=1.5 | stepped:amplitude=0.01,frequencies=0.5/1/2,cycles=10 | "
    "chirp:amplitude=0.01,f0=0.5,f1=10,duration=20[,method=log] | logchirp:... | "
    "step:height=0.02,t0=0.5,rise=0.05 | bump:height=0.05,length=0.5,speed=10,t0=0.5 | "
    "pothole:depth=0.05,length=0.5,speed=10 | iso8608:class=C,speed=20,length=200,seed=1 | "
    "csv:path=road.csv (columns time,u[,du]; time,x[,dx] for a strut). A run the FMU stops part way "
    "writes the rows up to the failure, with a first line '# partial: ...' naming the time and the "
    "reason, and exits 1. " + EXIT_EPILOG)

SWEEP_EPILOG = (
    "The CSV column magnitude is |z/u| [1] (transmissibility) for a quarter-car FMU and |F_dyn/x| [N/m] "
    "for a strut; phase_deg is its phase [deg]. A strut's F_dyn/x sits near -180 deg at low frequency: "
    "x > 0 extends the strut, and an extension lowers the force. --stiffness gives the usual dynamic "
    "stiffness K = -F_dyn/x instead (near 0 deg at low frequency; same magnitude). " + EXIT_EPILOG)


def _add_build(sub) -> None:
    from ..catalog import ALL_NAMES, DEFAULT_OUT, FMU_NAMES
    b = sub.add_parser("build", help="build the FMUs (same as python build_fmus.py)", epilog=EXIT_EPILOG,
                       description="Build the airsusp FMI 2.0 co-simulation FMUs and validate them with fmpy.")
    b.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR", help="output folder (default build/fmus)")
    b.add_argument("--only", nargs="+", choices=ALL_NAMES, default=list(FMU_NAMES), metavar="NAME",
                   help=f"build only these FMUs (default the {len(FMU_NAMES)} suspension FMUs; also SprungBody, "
                        f"the sprung body of the toolchain example)")
    b.add_argument("--no-validate", action="store_true", help="skip the fmpy validation")
    b.add_argument("--kind", choices=("python", "native", "all"), default="all",
                   help="pythonfmu FMUs (DIR/NAME.fmu), native C FMUs (DIR/native/NAME.fmu) or both (default all)")
    _quiet_option(b)
    b.set_defaults(handler=cmd_build)


def _add_info(sub) -> None:
    i = sub.add_parser("info", help="list an FMU's variables", epilog=EXIT_EPILOG,
                       description="The FMU's variables: name, causality, type, unit, start value, min, max "
                                   "and description.")
    _fmu_options(i)
    _quiet_option(i)
    i.set_defaults(handler=cmd_info)


def _add_simulate(sub) -> None:
    s = sub.add_parser("simulate", help="simulate a road input, write CSV", epilog=SIMULATE_EPILOG,
                       description="Drive the FMU with a road (quarter-car: u [m]) or extension (strut: x [m]) "
                                   "and write time, the input and the outputs as CSV.")
    _fmu_options(s)
    s.add_argument("--road", required=True, metavar="SPEC", help="the road (see below)")
    _number(s, "--duration", "duration", float, metavar="S",
            extra="; default: the road's own length, if it has one")
    _number(s, "--step", "step", float, metavar="S",
            extra="; default: resolves the road's highest frequency")
    _set_options(s)
    s.add_argument("--outputs", default=None, metavar="A,B", help="outputs to record (default all)")
    s.add_argument("--out", type=Path, required=True, metavar="CSV", help="CSV file to write")
    s.add_argument("--plot", type=Path, default=None, metavar="PNG", help="also plot the time histories")
    _quiet_option(s)
    s.set_defaults(handler=cmd_simulate)


def _add_sweep(sub) -> None:
    from ..host.settings import DEFAULT_AMPLITUDE, DEFAULT_TOL
    w = sub.add_parser("sweep", help="transmissibility / dynamic stiffness over frequency, write CSV",
                       epilog=SWEEP_EPILOG,
                       description="Sweep sinusoidal road (quarter-car) or extension (strut) inputs and extract "
                                   "the transmissibility z/u [1] or the strut's F_dyn/x [N/m]. CSV columns: "
                                   "frequency_hz,omega_rad_s,magnitude,phase_deg, plus analytic_magnitude,"
                                   "analytic_phase_deg where a closed form exists (linearized models).")
    _fmu_options(w)
    _number(w, "--fmin", "fmin", float, default=0.1, metavar="HZ")
    _number(w, "--fmax", "fmax", float, default=10.0, metavar="HZ", extra="; above --fmin (equal only with --n 1)")
    _number(w, "--n", "n", int, default=30, metavar="N")
    _number(w, "--amplitude", "amplitude", float, default=DEFAULT_AMPLITUDE, metavar="M",
            extra="; multisine: RMS-equivalent sine amplitude")
    w.add_argument("--method", choices=("stepped", "multisine"), default="stepped",
                   help="stepped sine (one run per frequency) or one multisine run for all (default stepped)")
    w.add_argument("--output", default=None, metavar="NAME", help="output to measure (default z or F_dyn)")
    w.add_argument("--stiffness", action="store_true",
                   help="strut: the dynamic stiffness K = -F_dyn/x (near 0 deg at low frequency) instead of F_dyn/x")
    _number(w, "--steps-per-period", "steps_per_period", int, metavar="N")
    _number(w, "--tol", "tol", float, default=DEFAULT_TOL, metavar="TOL")
    _set_options(w)
    _parallel_options(w)
    w.add_argument("--out", type=Path, required=True, metavar="CSV", help="CSV file to write")
    w.add_argument("--plot", type=Path, default=None, metavar="PNG", help="also plot magnitude and phase")
    _quiet_option(w)
    w.set_defaults(handler=cmd_sweep)


def _add_paper(sub) -> None:
    pp = sub.add_parser("paper", help="reproduce the paper's figures (PNG, CSV, report.md)", epilog=EXIT_EPILOG,
                        description="Reproduce Figures 4, 5, 7, 9, 10, 11, 12 and 13 of the paper: FMU sweep points "
                                    "over the closed forms, a PNG and a CSV per figure and report.md with the "
                                    "largest deviation per figure. Builds the FMUs it needs into --fmu-dir.")
    pp.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    pp.add_argument("--fmu-dir", type=Path, default=None, metavar="DIR",
                    help="FMU folder (default build/fmus); missing FMUs are built there")
    _kind_option(pp)
    _number(pp, "--points", "points", int, default=12, metavar="N")
    pp.add_argument("--figures", nargs="+", default=None, metavar="N",
                    help="only these figures (4 5 7 9 10 11 12 13)")
    _parallel_options(pp)
    _quiet_option(pp)
    pp.set_defaults(handler=cmd_paper)


def _register_design(sub) -> None:
    try:
        from . import design as cli_design
    except ImportError as exc:
        d = sub.add_parser("design", help="Section 5 design tool (unavailable)", add_help=True)
        reason = str(exc)
        d.add_argument("rest", nargs=argparse.REMAINDER)

        def unavailable(args, reason=reason):
            raise _usage("design", f"unavailable in this installation ({reason})")
        d.set_defaults(handler=unavailable)
        return
    cli_design.register(sub)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``airsusp-fmu`` (every subcommand has ``--help``)."""
    p = _Parser(prog=PROG, description="Build the airsusp FMUs, inspect them, simulate road inputs, sweep "
                "transmissibility and dynamic stiffness, reproduce the paper's figures.", epilog=EXIT_EPILOG)
    _quiet_option(p, top=True)
    from ..physics import __version__
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser)
    sub.required = True
    from . import check as cli_check
    from . import ride as cli_ride  # check FMU, cross-check --out DIR; ride, compare
    for add in (_add_build, _add_info, _add_simulate, _add_sweep, _add_paper, _register_design, cli_check.register,
                cli_ride.register):
        add(sub)
    return p


# =========================================================================== checks before any work
def _check_numbers(args) -> None:
    """Check every numerical option given against its rule, and fmin < fmax; all problems in one usage error.

    Each number as typed (:class:`_Given`) is replaced in ``args`` by its value.
    """
    from ..physics.rules import violation
    problems, shown = [], {}
    for dest, flag, setting in getattr(args, "numbers", ()):
        given = shown[dest] = getattr(args, dest, None)
        if isinstance(given, _Given):
            setattr(args, dest, given.value)
            r, unit, _ = _setting(setting)
            v = violation(flag, given.value, unit, r)
            problems.append(v and type(v)(flag, given, v.unit, v.rule))     # the value as typed
    if not any(problems) and "fmin" in shown:
        problems.append(_frequency_order(args, shown))
    found = [str(v) for v in problems if v is not None]
    if found:
        raise _usage(args.command, "; ".join(found))


def _frequency_order(args, shown):
    """The Violation of --fmax not above --fmin (equal only for one frequency, --n 1), else None."""
    from ..physics.errors import Violation, format_number
    if args.fmin < args.fmax or (args.fmin == args.fmax and args.n == 1):
        return None
    return Violation("--fmax", shown["fmax"], "Hz", f"> --fmin = {format_number(shown['fmin'])} Hz")


def _check_outputs(args, inputs: Sequence[Optional[Path]], folder: bool = False) -> None:
    """``--out`` (and ``--plot``) can be written, are not an FMU, an input or each other; before any work."""
    from ..host.files import check_output
    inputs = [p for p in inputs if p is not None]
    check_output(args.out, "--out", inputs=inputs, folder=folder)
    plot = getattr(args, "plot", None)
    if plot is not None:
        check_output(plot, "--plot", inputs=inputs)
        if Path(plot).resolve() == Path(args.out).resolve():
            raise _usage(args.command, f"--plot and --out name the same file ({plot})")
        _check_plot_format(args, Path(plot))


def _check_plot_format(args, plot: Path) -> None:
    """The suffix of ``--plot`` names an image format matplotlib writes (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    formats = FigureCanvasAgg.get_supported_filetypes()
    if plot.suffix.lstrip(".").lower() not in formats:
        raise _usage(args.command, f"--plot {str(plot)!r}: the suffix {plot.suffix or '(none)'!r} is not an image "
                                   f"format; use one of {', '.join('.' + f for f in sorted(formats))}")


def _fmu_input(args) -> Optional[Path]:
    """The FMU file the run reads, when given by path (a model identifier resolves into --fmu-dir)."""
    p = Path(args.fmu)
    return p if p.suffix.lower() == ".fmu" or len(p.parts) > 1 else None


# =========================================================================== handlers
def _progress(args) -> bool:
    return not getattr(args, "quiet", False)


def _say(args, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text)


def _open(args):
    """The FMU of ``args.fmu``; a file that is not an FMU archive is a usage error naming it."""
    from ..host.fmu import FMU
    if args.fmu_dir is not None and args.fmu_dir.exists() and not args.fmu_dir.is_dir():
        raise _usage(args.command, f"--fmu-dir {str(args.fmu_dir)!r} is a file, not a folder of FMUs")
    try:
        return FMU(args.fmu, fmu_dir=args.fmu_dir, kind=args.kind)
    except zipfile.BadZipFile:
        raise _usage(args.command, f"FMU {args.fmu!r} is not an FMU: the file is not a zip archive") from None


def _start_values(args, fmu) -> dict:
    """``--set-file`` then ``--set``, checked against the modelDescription and by the FMU itself."""
    from ..host.fmu import load_set_file, parse_assignments
    values = {}
    if getattr(args, "set_file", None) is not None:
        values.update(load_set_file(args.set_file, fmu.name, fmu.variables))
    values.update(parse_assignments(getattr(args, "set", []) or []))
    if not values:
        return {}
    values = fmu.check_start_values(values)
    fmu.initialize(values)          # a value the FMU refuses (R = 0, an unlevelled P_0) fails before any run
    return values


def _outputs(args, fmu) -> Optional[List[str]]:
    """``--outputs A,B`` as a list, each an output of the FMU (else a usage error listing them)."""
    if args.outputs is None:
        return None
    names = [o.strip() for o in args.outputs.split(",") if o.strip()]
    if not names:
        raise _usage(args.command, f"--outputs {args.outputs!r} names no output; its outputs: {', '.join(fmu.outputs)}")
    return _check_output_names(args, fmu, "--outputs", names)


def _check_output_names(args, fmu, option: str, names: List[str]) -> List[str]:
    bad = [o for o in names if o not in fmu.outputs]
    if bad:
        what = "is not an output" if len(bad) == 1 else "are not outputs"
        raise _usage(args.command, f"{option}: {', '.join(bad)} {what} of {fmu.name}; "
                                   f"its outputs: {', '.join(fmu.outputs)}")
    return names


def _save_plot(fig, path: Path) -> None:
    """Save a figure atomically (to a temporary file beside ``path``, which then replaces it)."""
    from ..host.files import atomic_write
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format=path.suffix.lstrip(".").lower(), dpi=130)


def cmd_build(args) -> int:
    from ..export.build import build_all
    from ..host.files import check_output
    check_output(args.out, "--out", folder=True)
    build_all(args.out, args.only, check=not args.no_validate, quiet=args.quiet, kind=args.kind)
    return 0


def cmd_info(args) -> int:
    fmu = _open(args)
    md = fmu.model_description
    print(f"{fmu.name}  ({fmu.path})")
    print(f"  {md.description or ''}")
    print(f"  FMI {md.fmiVersion} co-simulation, generated by {md.generationTool or '?'}; "
          f"assembly: {fmu.assembly}; kind: {fmu.kind}; {len(md.modelVariables)} variables")
    head = ("name", "causality", "type", "unit", "start", "min", "max", "description")
    table = [[str(r["name"]), r["causality"], r["type"], r["unit"] or "-", _show(r["start"]), _show(r["min"]),
              _show(r["max"]), r["description"]] for r in fmu.describe()]
    widths = [max(len(head[i]), *(len(t[i]) for t in table)) for i in range(len(head) - 1)]
    for cells in [list(head)] + table:
        print("  ".join(c.ljust(w) for c, w in zip(cells[:-1], widths)) + "  " + cells[-1])
    return 0


def _show(v) -> str:
    if v is None or v == "":
        return "-"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _road(args):
    """The road of ``--road`` and the duration to run (``--duration`` or the road's own)."""
    from ..host.roads import parse_road
    road = parse_road(args.road)
    duration = args.duration if args.duration is not None else road.duration
    if duration is None:
        raise _usage("simulate", f"--duration is required for a road without its own length ({road.describe()})")
    return road, duration


def cmd_simulate(args) -> int:
    road, duration = _road(args)
    _check_outputs(args, [getattr(road, "path", None), args.set_file, _fmu_input(args)])
    with _open(args) as fmu:
        values = _start_values(args, fmu)
        outputs = _outputs(args, fmu)
        data = _simulate_to_file(args, fmu, road, duration, values, outputs)
        units = {n: fmu.unit(n) for n in data.dtype.names if n in fmu.variables}
        name = fmu.name
    _say(args, f"wrote {args.out} ({len(data)} rows: {', '.join(data.dtype.names)})")
    if args.plot is not None:
        from ..sweeps.plots import plot_simulation
        _save_plot(plot_simulation(data, units=units, title=f"{name}: {road.describe()}"), args.plot)
        _say(args, f"wrote {args.plot}")
    return 0


def _simulate_to_file(args, fmu, road, duration, values, outputs):
    """Run and write ``--out``; a run that fails part way writes the rows it has, marked partial, and raises."""
    from ..host.fmu import FMUError, write_csv
    try:
        data = fmu.simulate(road, duration, step=args.step, start_values=values, outputs=outputs,
                            progress=_progress(args))
    except FMUError as exc:
        partial = getattr(exc, "partial", None)
        if partial is None or len(partial) == 0:
            raise
        write_csv(partial, args.out, comment=_partial_note(exc))
        raise PartialRunError(exc, args.out, len(partial), float(partial["time"][-1])) from exc
    write_csv(data, args.out)
    return data


def _partial_note(exc) -> str:
    """The first line of a partial result: where the run stopped and why (the FMU's own message)."""
    from ..physics.errors import format_number
    at = getattr(exc, "failed_at", None)
    when = f" at t = {format_number(float(at))} s" if at is not None else ""
    reason = next((m.message for m in reversed(getattr(exc, "log", [])) if m.status >= 2), "")
    reason = " ".join(reason.split()) or str(exc).splitlines()[0]
    return f"partial: the run stopped{when}, where {exc.fmu} refused the next step: {reason}"


def _client(args):
    """A dask client for ``--dask``, or None; an address that is wrong or unreachable is a usage error."""
    if not getattr(args, "dask", None):
        return None
    from ..sweeps.batch import connect
    try:
        return connect(args.dask)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise _usage(args.command, f"--dask {args.dask!r}: cannot reach a dask scheduler there ({exc})") from None


def cmd_sweep(args) -> int:
    _check_outputs(args, [args.set_file, _fmu_input(args)])
    from ..sweeps.sweep import log_frequencies, sweep
    with _open(args) as fmu:
        if args.output is not None:
            _check_output_names(args, fmu, "--output", [args.output])
        values = _start_values(args, fmu)
        client = _client(args)
        try:
            res = sweep(fmu, log_frequencies(args.fmin, args.fmax, args.n), **_sweep_options(args, values, client))
        finally:
            if client is not None:
                client.close()
    res.to_csv(args.out)
    _say(args, _sweep_summary(args, res))
    if args.plot is not None:
        from ..sweeps.plots import plot_sweep
        _save_plot(plot_sweep(res, db=(res.unit == "N/m")), args.plot)
        _say(args, f"wrote {args.plot}")
    return 0


def _sweep_options(args, values, client) -> dict:
    """Keyword arguments of :func:`airsusp_fmu.sweeps.sweep.sweep` from the options given (None: the API default)."""
    given = {"steps_per_period": args.steps_per_period, "tol": args.tol, "output": args.output}
    kw = {k: v for k, v in given.items() if v is not None}
    return dict(kw, amplitude=args.amplitude, method=args.method, stiffness=args.stiffness,
                start_values=values or None, jobs=args.jobs, client=client, progress=_progress(args))


def _sweep_summary(args, res) -> str:
    msg = f"wrote {args.out} ({res.frequency_hz.size} frequencies, {res.quantity} [{res.unit}])"
    if res.has_analytic:
        d = res.max_deviation()
        msg += f"; largest deviation from the closed form {100 * d['magnitude']:.4f} %, {d['phase_deg']:.4f} deg"
    return msg


def cmd_paper(args) -> int:
    from ..paper import reproduce
    _check_outputs(args, [], folder=True)
    client = _client(args)
    try:
        rep = reproduce(args.out, fmu_dir=args.fmu_dir, jobs=args.jobs, client=client, points=args.points,
                        figures=args.figures, progress=_progress(args), kind=args.kind)
    finally:
        if client is not None:
            client.close()
    for f in rep.figures:
        _say(args, f"Fig. {f.number:>2}: {f.png}  largest deviation {100 * f.max_deviation:.4f} %, "
                   f"{f.max_phase_deviation:.4f} deg")
    _say(args, f"wrote {rep.report} ({rep.seconds:.1f} s)")
    return 0


# =========================================================================== errors -> exit codes
def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line: its lines joined by "; ", list bullets dropped."""
    parts = [re.sub(r"^-\s+", "", s.strip()) for s in str(exc).splitlines() if s.strip()]
    if not parts:
        return type(exc).__name__
    text = parts[0]
    for part in parts[1:]:                  # "2 invalid parameters: M = ...; R = ..."
        text += (" " if text.endswith(":") else "; ") + part
    return text


def _exit_codes() -> Tuple[Tuple[type, int, str], ...]:
    """(exception kind, exit code, what the message says first), the first matching kind wins.

    A bad parameter is a usage error wherever it is caught (before the run, or
    refused by the FMU at initialization); a refused step is a failure.
    """
    from ..export.build import BuildError
    from ..host.fmu import FMUError
    from ..physics import AirsuspError, ParameterError
    return ((UsageError, 2, ""), (PartialRunError, 1, "simulation failed"), (ParameterError, 2, "error"),
            (FMUError, 1, "simulation failed"), (BuildError, 1, "build failed"),
            (ValueError, 2, "error"),            # AirsuspError kinds of bad input; a plain ValueError too
            (MemoryError, 2, "error: not enough memory for this run"),
            (AirsuspError, 1, "failed"), (OSError, 1, "failed"))


def _message(exc: BaseException, command: str, kind: str) -> str:
    """The text on stderr: one line for a usage error; the FMU log after the first line for a failure."""
    if isinstance(exc, UsageError):
        return _one_line(exc)
    where = f"{PROG} {command}" if command else PROG
    if isinstance(exc, PartialRunError):
        from ..physics.errors import format_number
        return (f"{where}: {kind}; wrote the {exc.rows} rows up to t = {format_number(exc.last_time)} s to "
                f"{exc.path}, marked partial: {exc.cause}")
    if kind.startswith("error"):            # a usage error: one line (a refusal's FMU log only repeats it)
        from ..host.fmu import FMUError
        text = str(exc).splitlines()[0] if isinstance(exc, FMUError) else _one_line(exc)
        return f"{where}: {kind}: {text}" if str(exc) else f"{where}: {kind}"
    return f"{where}: {kind}: {exc}"


def _report(exc: BaseException, command: str) -> Optional[int]:
    """Print the message of ``exc`` and return its exit code, or None for an exception that is a bug."""
    for kind, code, label in _exit_codes():
        if isinstance(exc, kind):
            print(_message(exc, command, label), file=sys.stderr)
            return code
    return None


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the CLI; returns the exit code (0 success, 2 usage error, 1 failure while running, 130 interrupted)."""
    command = ""
    try:
        args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
        command = args.command
        _check_numbers(args)
        return int(args.handler(args) or 0)
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if isinstance(exc.code, int) else 0
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:                 # the reader of stdout left (`| head`): nothing more to say
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:  # noqa: BLE001 - mapped by the exit-code table; anything else is a bug
        code = _report(exc, command)
        if code is None:
            raise
        return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
