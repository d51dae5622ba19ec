"""``airsusp-fmu build``, ``info`` and ``simulate``: build the FMUs, list an FMU's variables, drive one over a
road and write its time history as CSV.

The main CLI (:mod:`airsusp_fmu.cli.main`) calls :func:`register`.
"""
from __future__ import annotations

from .common import (EXIT_EPILOG, LinesHelpFormatter, PartialRunError, check_output_names, check_outputs,
                     engine_option, fmu_input, fmu_options, number_option, open_fmu, output_path, progress,
                     quiet_option, save_plot, say, set_options, start_values, tolerance_option, usage, warn,
                     write_history, written)

#: what a run the FMU stops part way writes (the sidecar rule of airsusp_fmu.host.tables)
PARTIAL_TEXT = ("A run the FMU stops part way writes the rows up to the failure, its sidecar saying where and why "
                "(\"partial\"), and exits 1.")


def road_keys_help() -> str:
    """One line per road kind: its keys with their units [in brackets] and defaults, from the road table."""
    import inspect
    from ..host.roads import ROAD_ALIASES, ROAD_KINDS
    lines = []
    for kind, (factory, keys) in ROAD_KINDS.items():
        params = inspect.signature(factory).parameters
        cells = []
        for key, (name, _, unit) in keys.items():
            default = params[name].default if name in params else inspect.Parameter.empty
            shown = "" if default is inspect.Parameter.empty else f" = {_show(default)}"
            cells.append(f"{key} [{unit}]{shown}")
        lines.append(f"  {kind}: {', '.join(cells)}")
    for alias, (kind, preset) in ROAD_ALIASES.items():
        lines.append(f"  {alias}: {kind}" + "".join(f" with {k}={v}" for k, v in preset.items()))
    return "\n".join(lines)


def _simulate_epilog() -> str:
    return ("Road specs: KIND:key=value,key=value (a key left out takes its default, a key given twice or an "
            "empty item is an error; SI units):\n"
            + road_keys_help() + "\n"
            "e.g. sine:amplitude=0.01,frequency=1.5 | stepped:amplitude=0.01,frequencies=0.5/1/2 | "
            "iso8608:class=C,speed=20,length=200,seed=1 | csv:path=road.csv (columns time,u[,du]; time,x[,dx] "
            "for a strut; a bare path ending in .csv too).\n"
            "--out - writes the CSV to standard output; a file gets a sidecar FILE.json with each column's unit, "
            "the FMU, the road and the step. A --step that does not divide --duration is shortened to the "
            "largest step that does, with a warning naming both. " + PARTIAL_TEXT + "\n" + EXIT_EPILOG)


def register(sub) -> None:
    """Add ``build``, ``info`` and ``simulate`` to an argparse ``subparsers`` object (``handler`` set on each)."""
    for add in (_add_build, _add_info, _add_simulate):
        add(sub)


def _add_build(sub) -> None:
    from ..catalog import ALL_NAMES, DEFAULT_OUT, FMU_NAMES
    b = sub.add_parser("build", help="build the FMUs (same as python build_fmus.py)", epilog=EXIT_EPILOG,
                       description="Build the airsusp co-simulation FMUs (FMI 2.0: pythonfmu and native; FMI 3.0: "
                                   "native) and validate them with fmpy.")
    b.add_argument("--out", type=output_path, default=DEFAULT_OUT, metavar="DIR",
                   help="output folder (default build/fmus)")
    b.add_argument("--only", nargs="+", choices=ALL_NAMES, default=list(FMU_NAMES), metavar="NAME",
                   help=f"build only these FMUs (default the {len(FMU_NAMES)} suspension FMUs; also SprungBody, "
                        f"the sprung body of the toolchain example)")
    b.add_argument("--no-validate", action="store_true", help="skip the fmpy validation")
    b.add_argument("--kind", choices=("python", "native", "all"), default="all",
                   help="pythonfmu FMUs (DIR/NAME.fmu), native C FMUs (DIR/native/NAME.fmu) or both (default all)")
    b.add_argument("--fmi", choices=("2", "3", "all"), default="all",
                   help="FMUs of FMI 2.0, of FMI 3.0 (native kind, DIR/fmi3/NAME.fmu) or both (default all)")
    quiet_option(b)
    b.set_defaults(handler=cmd_build)


def _add_info(sub) -> None:
    i = sub.add_parser("info", help="list an FMU's variables", epilog=EXIT_EPILOG,
                       description="The FMU's variables: name, causality, type, unit, start value, min, max "
                                   "and description.")
    fmu_options(i)
    quiet_option(i)
    i.set_defaults(handler=cmd_info)


def _add_simulate(sub) -> None:
    s = sub.add_parser("simulate", help="simulate a road input, write CSV", epilog=_simulate_epilog(),
                       formatter_class=LinesHelpFormatter, description="Drive the FMU with a road (quarter-car: u [m]) or extension (strut: x [m]) "
                                   "and write time, the input and the outputs as CSV.")
    fmu_options(s)
    s.add_argument("--road", required=True, metavar="SPEC", help="the road (see below)")
    number_option(s, "--duration", "duration", float, metavar="S",
                  extra="; default: the road's own length, if it has one")
    number_option(s, "--step", "step", float, metavar="S",
                  extra="; shortened, with a warning, to divide --duration; default: resolves the road's "
                        "highest frequency (a CSV road: puts every sample on the grid, or warns of those missed)")
    set_options(s)
    s.add_argument("--outputs", default=None, metavar="A,B", help="outputs to record (default all)")
    s.add_argument("--out", type=output_path, required=True, metavar="CSV",
                   help="CSV file to write (- for standard output), with its sidecar CSV.json")
    s.add_argument("--plot", type=output_path, default=None, metavar="PNG", help="also plot the time histories")
    engine_option(s)
    tolerance_option(s)
    quiet_option(s)
    s.set_defaults(handler=cmd_simulate)


# =========================================================================== build, info
def cmd_build(args) -> int:
    from ..export.build import build_all
    from ..host.files import check_output
    check_output(args.out, "--out", folder=True)
    build_all(args.out, args.only, check=not args.no_validate, quiet=args.quiet, kind=args.kind,
              fmi=args.fmi)
    return 0


def cmd_info(args) -> int:
    fmu = open_fmu(args, road=False)
    md = fmu.model_description
    print(f"{fmu.name}  ({fmu.path})")
    print(f"  {md.description or ''}")
    print(f"  FMI {md.fmiVersion} co-simulation, generated by {md.generationTool or '?'}; "
          f"assembly: {fmu.assembly}; kind: {fmu.kind}; {len(md.modelVariables)} variables")
    head = ("name", "causality", "type", "unit", "display", "start", "min", "max", "description")
    display = _display_units(md)
    table = [[str(r["name"]), r["causality"], r["type"], r["unit"] or "-", display.get(r["name"], "-"),
              _show(r["start"]), _show(r["min"]), _show(r["max"]), r["description"]] for r in fmu.describe()]
    widths = [max(len(head[i]), *(len(t[i]) for t in table)) for i in range(len(head) - 1)]
    for cells in [list(head)] + table:
        print("  ".join(c.ljust(w) for c, w in zip(cells[:-1], widths)) + "  " + cells[-1])
    return 0


def _display_units(md) -> dict:
    """name -> the display unit the modelDescription gives a variable (its own, else its declared type's),
    where it differs from the unit (``mm`` for ``m``, ``bar`` for ``Pa``, ``degC`` for ``K``)."""
    out = {}
    for v in md.modelVariables:
        typ = v.declaredType
        unit = v.unit or (typ.unit if typ is not None else None)
        shown = getattr(v, "displayUnit", None) or (typ.displayUnit if typ is not None else None)
        if shown and shown != unit:
            out[v.name] = shown
    return out


def _show(v) -> str:
    if v is None or v == "":
        return "-"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


# =========================================================================== simulate
def _road(args):
    """The road of ``--road`` and the duration to run (``--duration`` or the road's own)."""
    from ..host.roads import parse_road
    road = parse_road(args.road)
    duration = args.duration if args.duration is not None else road.duration
    if duration is None:
        raise usage("simulate", f"--duration is required for a road without its own length ({road.describe()})")
    return road, duration


def _outputs(args, fmu):
    """``--outputs A,B`` as a list, each an output of the FMU (else a usage error listing them)."""
    if args.outputs is None:
        return None
    names = [o.strip() for o in args.outputs.split(",") if o.strip()]
    if not names:
        raise usage(args.command, f"--outputs {args.outputs!r} names no output; its outputs: {', '.join(fmu.outputs)}")
    return check_output_names(args, fmu, "--outputs", names)


def cmd_simulate(args) -> int:
    road, duration = _road(args)
    check_outputs(args, [getattr(road, "path", None), args.set_file, fmu_input(args)], sidecar=True)
    _note_step(args, duration)
    with open_fmu(args) as fmu:
        values = start_values(args, fmu)
        outputs = _outputs(args, fmu)
        data = _simulate_to_file(args, fmu, road, duration, values, outputs)
        units = {n: fmu.unit(n) for n in data.dtype.names if n in fmu.variables}
        name = fmu.name
    say(args, f"wrote {written(args)} ({len(data)} rows: {', '.join(data.dtype.names)})")
    if args.plot is not None:
        from ..sweeps.plots import plot_simulation
        save_plot(plot_simulation(data, units=units, title=f"{name}: {road.describe()}"), args.plot)
        say(args, f"wrote {args.plot}")
    return 0


def _note_step(args, duration: float) -> None:
    """A ``--step`` that does not divide ``--duration`` runs shortened (the host's grid): say so, with both."""
    from ..host.simulation import grid_steps
    from ..physics.errors import format_number
    if args.step is None:
        return
    n = grid_steps(duration, args.step)
    used = duration / n
    if abs(used - args.step) > 1e-9 * args.step:
        warn(args.command, f"--step {args.step:g} s does not divide --duration {duration:g} s: the run steps "
                           f"{format_number(used)} s ({n} step{'s' if n != 1 else ''})")


def _simulate_to_file(args, fmu, road, duration, values, outputs):
    """Run and write ``--out``; a run that fails part way writes the rows it has, marked partial, and raises."""
    from ..host.fmu import FMUError
    meta = {"command": "simulate", "road": road.describe(), "road_spec": args.road, "duration": duration,
            "relative_tolerance": args.relative_tolerance,
            "start_values": dict(values)}
    try:
        data = fmu.simulate(road, duration, step=args.step, start_values=values, outputs=outputs,
                            progress=progress(args), engine=args.engine,
                            relative_tolerance=args.relative_tolerance)
    except FMUError as exc:
        partial = getattr(exc, "partial", None)
        if partial is None or len(partial) == 0:
            raise
        write_history(args.out, partial, fmu, meta, stopped=exc)
        raise PartialRunError(exc, args.out, len(partial), float(partial["time"][-1])) from exc
    write_history(args.out, data, fmu, meta)
    return data
