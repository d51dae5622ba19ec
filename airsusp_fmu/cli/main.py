"""``airsusp-fmu``: build the FMUs, inspect them, simulate road inputs, sweep transmissibility, reproduce the paper.

Subcommands (``airsusp-fmu SUBCOMMAND --help`` for each), one module per command group:

- ``build [--out DIR]``, ``info FMU``, ``simulate FMU --road SPEC --duration S --out CSV [--plot PNG]``
  (:mod:`airsusp_fmu.cli.simulate`);
- ``sweep FMU [--fmin HZ] [--fmax HZ] [--n N] [--amplitude M] [--method stepped|multisine] [--stiffness]
  --out CSV [--plot PNG]`` and ``paper --out DIR`` (:mod:`airsusp_fmu.cli.sweep`);
- ``design``: the Section 5 design tool (:mod:`airsusp_fmu.cli.design`);
- ``ride``, ``compare``: ride comfort and road holding on ISO 8608 roads (:mod:`airsusp_fmu.cli.ride`);
- ``check FMU`` and ``cross-check --out DIR``: FMU compliance (:mod:`airsusp_fmu.cli.check`);
- ``thermal --out DIR``: the heat in the chambers (:mod:`airsusp_fmu.cli.thermal`).

``FMU`` is a ``.fmu`` path or a model identifier (``BPRQuarterCar``, ...) of an
FMU in ``--fmu-dir`` (default ``build/fmus``), built there when missing.

Every numerical option, start value and output path is checked before any
work is done; results are written atomically (a temporary file replaces the
target when complete), never over an FMU or one of the run's inputs. The exit
codes come from one table (:func:`airsusp_fmu.cli.common.exit_codes`): 0
success, 2 usage error, 1 failure while running, 130 interrupted, 143 terminated (SIGTERM).
"""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from .common import EXIT_EPILOG, PROG, Parser, quiet_option, usage
from .run import run_parsed


def _register_design(sub) -> None:
    try:
        from . import design as cli_design
    except ImportError as exc:
        d = sub.add_parser("design", help="Section 5 design tool (unavailable)", add_help=True)
        reason = str(exc)
        d.add_argument("rest", nargs=argparse.REMAINDER)

        def unavailable(args, reason=reason):
            raise usage("design", f"unavailable in this installation ({reason})")
        d.set_defaults(handler=unavailable)
        return
    cli_design.register(sub)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``airsusp-fmu`` (every subcommand has ``--help``)."""
    p = Parser(prog=PROG, description="Build the airsusp FMUs, inspect them, simulate road inputs, sweep "
               "transmissibility and dynamic stiffness, reproduce the paper's figures.", epilog=EXIT_EPILOG)
    quiet_option(p, top=True)
    from ..physics import __version__
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=Parser)
    sub.required = True
    from . import check as cli_check
    from . import ride as cli_ride
    from . import simulate as cli_simulate
    from . import sweep as cli_sweep
    from . import thermal as cli_thermal
    for add in (cli_simulate.register, cli_sweep.register, _register_design, cli_check.register,
                cli_ride.register, cli_thermal.register):
        add(sub)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the CLI; returns the exit code (0 success, 2 usage error, 1 failure while running, 130 interrupted,
    143 terminated)."""
    return run_parsed(build_parser(), argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
