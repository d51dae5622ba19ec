"""``airsusp-fmu design``: the Section 5 design tool on the command line.

``airsusp-fmu design --mass KG --pressure PA --stroke M --omega-chi RAD_S --h-star H
[--temperature K] [--json [FILE]] [--what-if]`` prints, for BPR and FAV, the
FMU parameter set, the derived Table 1 quantities, the Section 5 constraints
with their margins and the resistance geometry; ``--json`` gives the same as
``{"BPR": {"parameters", "derived", "constraints", ...}, "FAV": {...}}`` whose
"parameters" can be passed to the FMUs as start values. ``--what-if`` adds the
studies of Sections 4.2 and 5.3 (temperature, damper pressure, mass).

The main CLI (``airsusp_fmu.cli.main``) calls :func:`register`; until then run
``python -m airsusp_fmu.cli.design [design] OPTIONS``.

Exit codes: 0 ok, 2 usage error or bad requirement (one line on stderr), 1 failure.
"""
from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Dict, List, Optional, Sequence, Tuple

from .common import PROG as COMMON_PROG
from .common import one_line, print_error, real

PROG = f"{COMMON_PROG} design"
DESCRIPTION = ("Section 5 design tool: for BPR and FAV, the FMU parameter set, the derived Table 1 quantities, "
               "the Section 5 constraints with their margins and the resistance geometry. --json writes "
               "{\"BPR\": {\"parameters\", \"derived\", \"constraints\", ...}, \"FAV\": {...}}; its \"parameters\" "
               "are FMU start values (SI). --what-if adds the studies of Sections 4.2 and 5.3. "
               "Exit codes: 0 ok, 2 usage error or bad requirement, 1 failure.")

#: requirement / option names in errors -> the option a user typed
_OPTION = {"mass": "--mass", "pressure": "--pressure", "stroke": "--stroke", "omega_chi": "--omega-chi",
           "h_star": "--h-star", "temperature": "--temperature", "pipe_length": "--pipe-length",
           "road_amplitude": "--road-amplitude", "road_omega": "--road-omega", "T": "--what-if-temperature",
           "M": "--what-if-mass"}


def parameter_display(params) -> Dict[str, Tuple[str, str, float, float]]:
    """``{name: (unit, display unit, factor, offset)}`` of a parameter set, display = factor * value + offset.

    The unit and display unit are the parameter metadata's (the FMU's declared
    units), the factor and offset the FMI unit table's (:data:`~airsusp_fmu.physics.units.UNITS`);
    a parameter without a display unit shows in its own unit (factor 1, offset 0).
    """
    from ..physics.units import UNITS

    out = {}
    for f in type(params).parameter_fields():
        unit, disp = f.metadata.get("unit", ""), f.metadata.get("display")
        conv = UNITS.get(unit, ({}, {}))[1].get(disp) if disp else None
        out[f.name] = (unit, disp, conv[0], conv[1]) if conv else (unit, unit, 1.0, 0.0)
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``design`` options (defaults: the paper's Section 5 requirements)."""
    req = p.add_argument_group("requirements (defaults: the paper's Section 5)")
    req.add_argument("--mass", type=real, default=500.0, metavar="KG", help="sprung mass on one wheel [kg] (500)")
    req.add_argument("--pressure", type=real, default=6e5, metavar="PA",
                     help="static absolute pressure P0 [Pa] (6e5), > P_atm = 1e5")
    req.add_argument("--stroke", type=real, default=0.1, metavar="M", help="semi-stroke h_S = h_D [m] (0.1)")
    req.add_argument("--omega-chi", type=real, default=8.8, metavar="RAD_S",
                     help="frequency omega_chi* of the transmissibility peak [rad/s] (8.8)")
    req.add_argument("--h-star", type=real, default=1.4, metavar="H", help="peak transmissibility H* > 1 (1.4)")
    req.add_argument("--temperature", type=real, default=293.0, metavar="K", help="static temperature T0 [K] (293)")
    res = p.add_argument_group("resistance geometry")
    res.add_argument("--pipe-length", type=real, default=None, metavar="M",
                     help="laminar pipe length L [m] (0.1); D follows from R")
    res.add_argument("--road-amplitude", type=real, default=None, metavar="M",
                     help="road amplitude [m] at which the orifice C matches R by equal energy per cycle "
                          "(0.1 x --stroke)")
    res.add_argument("--road-omega", type=real, default=None, metavar="RAD_S",
                     help="road frequency [rad/s] of the orifice match (each design's omega_chi*)")
    out = p.add_argument_group("output")
    out.add_argument("--json", nargs="?", const="-", default=None, metavar="FILE",
                     help="write JSON {\"BPR\": ..., \"FAV\": ...} to FILE (stdout without FILE); its "
                          "\"parameters\" are FMU start values (SI)")
    out.add_argument("--what-if", action="store_true",
                     help="add the what-if studies: temperature rise, P_D0 doubled/halved, mass change")
    out.add_argument("--what-if-temperature", type=real, default=None, metavar="K",
                     help="temperature of the heating study [K] (393), above T0 P_atm / P_D0 (where the BPR "
                          "damper, heated at constant volume, would reach P_atm); with --what-if")
    out.add_argument("--what-if-mass", type=real, default=None, metavar="KG",
                     help="sprung mass of the mass study [kg] (1.5 x --mass); with --what-if")


#: the temperature of the heating study unless --what-if-temperature [K] (the paper's Fig. 12)
WHAT_IF_TEMPERATURE = 393.0


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``design`` subcommand to an argparse ``subparsers`` object (``handler=run``)."""
    p = subparsers.add_parser(
        "design", help="Section 5 design tool: BPR and FAV parameters from a vehicle's requirements",
        description=DESCRIPTION)
    add_arguments(p)
    p.set_defaults(handler=run)
    return p


def _message(exc: Exception) -> str:
    """A bad requirement names the option typed (``--mass: ...``); any other error is :func:`one_line`'s."""
    from ..physics.errors import ParameterError

    if isinstance(exc, ParameterError):
        parts = [f"{_OPTION.get(v.name, v.name)}: {v}" for v in exc.violations]
        return "bad requirement " + "; ".join(parts)
    return one_line(exc)


def _compute(args: argparse.Namespace):
    """The design and, with ``--what-if``, the rows of the studies (None without)."""
    from ..design import PIPE_LENGTH, design, what_if_table

    res = design(args.mass, args.pressure, args.stroke, args.omega_chi, args.h_star, args.temperature,
                 pipe_length=PIPE_LENGTH if args.pipe_length is None else args.pipe_length,
                 road_amplitude=args.road_amplitude, road_omega=args.road_omega)
    rows = None
    if args.what_if:
        M = 1.5 * args.mass if args.what_if_mass is None else args.what_if_mass
        T = WHAT_IF_TEMPERATURE if args.what_if_temperature is None else args.what_if_temperature
        rows = what_if_table(res.bpr.parameters, res.fav.parameters, T=T, M=M)
    return res, rows


def _json_text(res, rows) -> str:
    from ..design import what_if_row_json

    doc = res.to_json()
    if rows is not None:
        doc["what_if"] = [what_if_row_json(r) for r in rows]
    return json.dumps(doc, indent=2, allow_nan=False)


def run(args: argparse.Namespace) -> int:
    """Run ``design`` with parsed ``args``; returns the exit code (0 ok, 2 bad requirement, 1 failure).

    A ``--json FILE`` is checked before the design runs and written atomically
    (:mod:`airsusp_fmu.host.files`): a failed run leaves an earlier file intact.
    """
    from ..host.files import OutputPathError, atomic_write, check_output
    from ..physics.errors import ParameterError

    alone = [flag for flag, v in (("--what-if-temperature", args.what_if_temperature),
                                  ("--what-if-mass", args.what_if_mass)) if v is not None and not args.what_if]
    if alone:          # it would be ignored without a word
        print_error("design", f"{' and '.join(alone)} set{'s' if len(alone) == 1 else ''} a what-if study: add "
                              f"--what-if to run the studies")
        return 2
    to_file = args.json not in (None, "-")
    try:
        if to_file:
            check_output(args.json, "--json")
        res, rows = _compute(args)
    except OutputPathError as exc:
        print_error("design", _message(exc))
        return 2
    except ParameterError as exc:  # RequirementError and the dataclasses' own checks
        print_error("design", _message(exc))
        return 2
    except Exception as exc:  # pragma: no cover - a bug, reported in one line
        print_error("design", _message(exc), "failed")
        return 1
    if args.json == "-":
        print(_json_text(res, rows))
    else:
        if to_file:
            try:
                with atomic_write(args.json) as fh:
                    fh.write(_json_text(res, rows) + "\n")
            except OSError as exc:
                print_error("design", f"cannot write {args.json}: {exc.strerror}", "failed")
                return 1
        print(format_design(res))
        if rows is not None:
            print()
            print(format_what_if(rows))
    bad = [f"{d.architecture} {k.name}" for d in (res.bpr, res.fav) for k in d.constraints if not k.ok]
    if bad:
        print_error("design", f"constraint not met: {', '.join(bad)}", "failed")
        return 1
    return 0


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    return f"{v:.4g}"


def format_design(res) -> str:
    """Human-readable report of a :class:`~airsusp_fmu.design.DesignResult`."""
    from ..design import DERIVED_UNITS

    q = res.requirements
    lines = [f"Design for M = {q['mass']:g} kg, P0 = {q['pressure']:g} Pa, stroke = {q['stroke']:g} m, "
             f"omega_chi* = {q['omega_chi']:g} rad/s, H* = {q['h_star']:g}, T0 = {q['temperature']:g} K"]
    for d in (res.bpr, res.fav):
        lines += ["", f"== {d.architecture} ==", "parameters (FMU start values, SI; display unit in brackets):"]
        show = parameter_display(d.parameters)
        for k, v in d.start_values().items():
            unit, disp, fac, off = show[k]
            extra = f"   [{v * fac + off:.4g} {disp}]" if disp != unit else ""
            lines.append(f"  {k:<6} = {v:<12.6g} {unit}{extra}")
        lines.append("derived:")
        for k, v in d.derived.items():
            lines.append(f"  {k:<28} {_fmt(v):>12} {DERIVED_UNITS.get(k, '')}")
        lines.append("constraints (margin > 0: room left; 0: met with equality):")
        for k in d.constraints:
            margin = 0.0 if abs(k.margin) <= 1e-9 * abs(k.limit) else k.margin  # met with equality, to rounding
            lines.append(f"  [{'ok' if k.ok else 'FAIL'}] {k.name:<26} value {_fmt(k.value):>10}  limit "
                         f"{_fmt(k.limit):>10}  margin {_fmt(margin):>10} {k.unit}")
            lines.append(f"        {k.text}")
        g = d.resistance
        lines += ["resistance geometry:",
                  f"  laminar pipe: D = {g.D * 1e3:.4g} mm for L = {g.L * 1e3:.4g} mm (mu = {g.mu:.4g} Pa.s by "
                  f"Sutherland at {g.T:g} K, rho = {g.rho:.4g} kg/m3); Re = {g.reynolds:.3g} at the flow amplitude "
                  f"{g.flow_amplitude * 1e3:.3g} g/s: {'laminar' if g.laminar else 'NOT laminar'}; laminar "
                  f"alternative: {g.n_capillaries} capillaries of {g.d_capillary * 1e3:.3g} mm, {g.L * 1e3:.4g} mm long",
                  f"  ISO 6358 orifice: C = {g.C:.4g} m3/(s.Pa), b = {g.b:g}, b_lam = {g.b_lam:g}, same energy per "
                  f"cycle ({g.energy_per_cycle:.4g} J) as R at road amplitude {g.road_amplitude:g} m, "
                  f"{g.omega:.4g} rad/s (describing function)"]
        lines.append("notes:")
        lines += [f"  - {n}" for n in d.notes]
    return "\n".join(lines)


#: the what-if table's columns: (heading, row key, numeric); numbers right-aligned, text left-aligned
_WHAT_IF_COLUMNS = (("case", "case", False), ("arch", "architecture", False), ("omega_n", "omega_n", True),
                    ("psi", "psi", True), ("lambda", "lambda", True), ("H*", "H_star", True),
                    ("max|H|", "H_peak", True), ("at rad/s", "omega_peak", True))


def format_what_if(rows: List[Dict[str, Any]]) -> str:
    """The what-if studies as a table (Sections 4.2 and 5.3).

    Each column is as wide as its widest entry, and columns are two spaces
    apart, so no value runs into the next whatever its size.
    """
    cells = [[h for h, _, _ in _WHAT_IF_COLUMNS]]
    for r in rows:
        cells.append([_fmt(r[k]) if num else str(r[k]) for _, k, num in _WHAT_IF_COLUMNS])
    widths = [max(len(line[i]) for line in cells) for i in range(len(_WHAT_IF_COLUMNS))]

    def line(values: Sequence[str], tail: str) -> str:
        parts = [v.rjust(w) if num else v.ljust(w) for v, w, (_, _, num) in zip(values, widths, _WHAT_IF_COLUMNS)]
        return "  ".join(parts) + "  " + tail

    head = line(cells[0], "changed parameters / Table 1 quantities unchanged")
    lines = ["What-if studies (R and the volumes kept; H* is the invariant point, max|H| the actual peak):", head,
             "-" * len(head)]
    for r, values in zip(rows, cells[1:]):
        ch = ", ".join(f"{k} {_fmt(a)}->{_fmt(b)}" for k, (a, b) in r["changed"].items()) or "-"
        const = ", ".join(r["constant"]) if r["case"] != "nominal" else ""
        lines.append(line(values, ch + (f" | same: {const}" if const else "")))
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Stand-alone entry point: ``python -m airsusp_fmu.cli.design [design] OPTIONS``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["design"]:
        argv = argv[1:]
    parser = argparse.ArgumentParser(prog=PROG, description=DESCRIPTION)
    add_arguments(parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: 2 for a usage error, 0 for --help
        return int(exc.code or 0)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
