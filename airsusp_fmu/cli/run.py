"""How every command line runs: parse, check the numbers, run the handler, map the outcome to an exit code.

Both ``airsusp-fmu`` (:mod:`airsusp_fmu.cli.main`) and a command group's stand-alone entry point
(``python -m airsusp_fmu.cli.ride``) run through :func:`run_parsed`, so they check and report alike.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import sys
from typing import Optional, Sequence

from .common import check_numbers, print_error, report, warnings_as_lines

__all__ = ["run_parsed"]


def run_parsed(parser: argparse.ArgumentParser, argv: Optional[Sequence[str]] = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``) with ``parser``, check every numerical option
    (:func:`.common.check_numbers`) and run the subcommand's handler; the exit code from the one table
    (:func:`.common.exit_codes`): 0 success, 2 usage error, 1 failure while running, 130 interrupted.
    """
    command = ""
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
        command = args.command
        check_numbers(args)
        with warnings_as_lines(command):
            return int(args.handler(args) or 0)
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if isinstance(exc.code, int) else 0
    except KeyboardInterrupt:
        print_error(command, "interrupted", "")
        return 130
    except BrokenPipeError:                 # the reader of stdout left (`| head`): nothing more to say
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:  # noqa: BLE001 - mapped by the exit-code table; anything else is a bug
        code = report(exc, command)
        if code is None:
            raise
        return code
