"""``airsusp-fmu sweep`` and ``paper``: transmissibility or dynamic stiffness over frequency, and the paper's
figures.

The main CLI (:mod:`airsusp_fmu.cli.main`) calls :func:`register`.
"""
from __future__ import annotations

from pathlib import Path

from .common import (EXIT_EPILOG, check_output_names, check_outputs, dask_client, engine_option, fmu_input,
                     fmu_options, kind_option, number_option, open_fmu, output_path, parallel_options, progress,
                     quiet_option, result_metadata, save_plot, say, set_options, start_values, tolerance_option,
                     written)

SWEEP_EPILOG = (
    "The CSV column magnitude is |z/u| [1] (transmissibility) for a quarter-car FMU and |F_dyn/x| [N/m] "
    "for a strut; phase_deg is its phase [deg]. A strut's F_dyn/x sits near -180 deg at low frequency: "
    "x > 0 extends the strut, and an extension lowers the force. --stiffness gives the usual dynamic "
    "stiffness K = -F_dyn/x instead (near 0 deg at low frequency; same magnitude). --out - writes the CSV to "
    "standard output; a file gets a sidecar FILE.json with each column's unit, the FMU and the settings. "
    + EXIT_EPILOG)


def register(sub) -> None:
    """Add ``sweep`` and ``paper`` to an argparse ``subparsers`` object (``handler`` set on each)."""
    _add_sweep(sub)
    _add_paper(sub)


def _add_sweep(sub) -> None:
    from ..host.settings import DEFAULT_AMPLITUDE, DEFAULT_TOL
    w = sub.add_parser("sweep", help="transmissibility / dynamic stiffness over frequency, write CSV",
                       epilog=SWEEP_EPILOG,
                       description="Sweep sinusoidal road (quarter-car) or extension (strut) inputs and extract "
                                   "the transmissibility z/u [1] or the strut's F_dyn/x [N/m]. CSV columns: "
                                   "frequency_hz,omega_rad_s,magnitude,phase_deg, plus analytic_magnitude,"
                                   "analytic_phase_deg where a closed form exists (linearized models).")
    fmu_options(w)
    number_option(w, "--fmin", "fmin", float, default=0.1, metavar="HZ")
    number_option(w, "--fmax", "fmax", float, default=10.0, metavar="HZ",
                  extra="; above --fmin (equal only with --n 1)")
    number_option(w, "--n", "n", int, default=30, metavar="N")
    number_option(w, "--amplitude", "amplitude", float, default=DEFAULT_AMPLITUDE, metavar="M",
                  extra="; multisine: RMS-equivalent sine amplitude")
    w.add_argument("--method", choices=("stepped", "multisine"), default="stepped",
                   help="stepped sine (one run per frequency) or one multisine run for all (default stepped)")
    w.add_argument("--output", default=None, metavar="NAME", help="output to measure (default z or F_dyn)")
    w.add_argument("--stiffness", action="store_true",
                   help="strut: the dynamic stiffness K = -F_dyn/x (near 0 deg at low frequency) instead of F_dyn/x")
    number_option(w, "--steps-per-period", "steps_per_period", int, metavar="N")
    number_option(w, "--tol", "tol", float, default=DEFAULT_TOL, metavar="TOL")
    tolerance_option(w)
    set_options(w)
    parallel_options(w)
    errors_option(w)
    engine_option(w)
    w.add_argument("--extrapolate", action="store_true",
                   help="stepped sine: stop each frequency when its phasors extrapolated past the transient modes "
                        "settle (a lightly damped design then costs about what a well-damped one does)")
    w.add_argument("--out", type=output_path, required=True, metavar="CSV",
                   help="CSV file to write (- for standard output), with its sidecar CSV.json")
    w.add_argument("--plot", type=output_path, default=None, metavar="PNG", help="also plot magnitude and phase")
    quiet_option(w)
    w.set_defaults(handler=cmd_sweep)


def errors_option(p) -> None:
    """``--errors raise|record``: what a frequency the FMU fails does (:func:`airsusp_fmu.sweeps.batch.run_sweeps`)."""
    from ..sweeps.measure import ERRORS
    p.add_argument("--errors", choices=ERRORS, default="raise",
                   help="a frequency the FMU fails (a stroke past its end stop): raise stops the sweep and writes "
                        "nothing; record keeps it as a NaN row marked failed=1 with the FMU's reason, measures the "
                        "others and exits 1 (default raise)")


def _add_paper(sub) -> None:
    pp = sub.add_parser("paper", help="reproduce the paper's figures (PNG, CSV, report.md)", epilog=EXIT_EPILOG,
                        description="Reproduce Figures 4, 5, 7, 9, 10, 11, 12 and 13 of the paper: FMU sweep points "
                                    "over the closed forms, a PNG and a CSV per figure and report.md with the "
                                    "largest deviation per figure. Builds the FMUs it needs into --fmu-dir.")
    pp.add_argument("--out", type=output_path, required=True, metavar="DIR", help="output folder")
    pp.add_argument("--fmu-dir", type=Path, default=None, metavar="DIR",
                    help="FMU folder (default build/fmus); missing FMUs are built there")
    kind_option(pp)
    number_option(pp, "--points", "points", int, default=12, metavar="N")
    pp.add_argument("--figures", nargs="+", default=None, metavar="N",
                    help="only these figures (4 5 7 9 10 11 12 13)")
    parallel_options(pp)
    engine_option(pp)
    quiet_option(pp)
    pp.set_defaults(handler=cmd_paper)


# =========================================================================== sweep
def cmd_sweep(args) -> int:
    check_outputs(args, [args.set_file, fmu_input(args)], sidecar=True)
    from ..sweeps.sweep import log_frequencies, sweep
    with open_fmu(args) as fmu:
        if args.output is not None:
            check_output_names(args, fmu, "--output", [args.output])
        values = start_values(args, fmu)
        about = result_metadata(fmu, {"start_values": dict(values)})
        client = dask_client(args)
        try:
            res = sweep(fmu, log_frequencies(args.fmin, args.fmax, args.n), **_sweep_options(args, values, client))
        finally:
            if client is not None:
                client.close()
    _write_result(args, res, about)
    say(args, _sweep_summary(args, res))
    if args.plot is not None:
        from ..sweeps.plots import plot_sweep
        save_plot(plot_sweep(res, db=(res.unit == "N/m")), args.plot)
        say(args, f"wrote {args.plot}")
    if res.shortfall():                     # written, but not all of it is a measurement: exit 1
        from ..sweeps.measure import MeasurementError
        raise MeasurementError(f"{res.fmu}: {res.shortfall()}; written to {args.out} with them")
    return 0


def _write_result(args, res, metadata: dict) -> None:
    """The sweep's CSV (``-``: standard output) and its sidecar: each column's unit, the FMU, the settings."""
    from ..host.tables import write_csv
    table = res.to_structured(extra=False)
    units = res.units()
    meta = dict(metadata, command="sweep", quantity=res.quantity, method=res.method, amplitude=args.amplitude,
                output=args.output, stiffness=args.stiffness, relative_tolerance=args.relative_tolerance)
    write_csv(table, args.out, units={n: units[n] for n in table.dtype.names}, metadata=meta)


def _sweep_options(args, values, client) -> dict:
    """Keyword arguments of :func:`airsusp_fmu.sweeps.sweep.sweep` from the options given (None: the API default)."""
    given = {"steps_per_period": args.steps_per_period, "tol": args.tol, "output": args.output}
    kw = {k: v for k, v in given.items() if v is not None}
    return dict(kw, amplitude=args.amplitude, method=args.method, stiffness=args.stiffness,
                start_values=values or None, jobs=args.jobs, client=client, progress=progress(args),
                errors=args.errors, engine=args.engine, extrapolate=args.extrapolate,
                relative_tolerance=args.relative_tolerance)


def _sweep_summary(args, res) -> str:
    n = res.frequency_hz.size
    msg = f"wrote {written(args)} ({n} frequenc{'ies' if n != 1 else 'y'}, {res.quantity} [{res.unit}])"
    if res.has_analytic and res.max_deviation():
        d = res.max_deviation()
        msg += f"; largest deviation from the closed form {100 * d['magnitude']:.4f} %, {d['phase_deg']:.4f} deg"
    return msg


# =========================================================================== paper
def cmd_paper(args) -> int:
    from ..paper import reproduce
    check_outputs(args, [], folder=True)
    client = dask_client(args)
    try:
        rep = reproduce(args.out, fmu_dir=args.fmu_dir, jobs=args.jobs, client=client, points=args.points,
                        figures=args.figures, progress=progress(args), kind=args.kind, engine=args.engine)
    finally:
        if client is not None:
            client.close()
    for f in rep.figures:
        say(args, f"Fig. {f.number:>2}: {f.png}  largest deviation {100 * f.max_deviation:.4f} %, "
                  f"{f.max_phase_deviation:.4f} deg")
    say(args, f"wrote {rep.report} ({rep.seconds:.1f} s)")
    return 0
