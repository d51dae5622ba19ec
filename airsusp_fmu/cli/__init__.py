"""The ``airsusp-fmu`` command line, one module per command group: :mod:`.main` assembles the parser and runs
it; :mod:`.common` holds what every command shares (options, checks, the one message helper, the exit-code
table); :mod:`.simulate` (build, info, simulate), :mod:`.sweep` (sweep, paper), :mod:`.design`, :mod:`.ride`
(ride, compare), :mod:`.check` (check, cross-check) and :mod:`.thermal` register theirs."""
from .main import main

__all__ = ["main"]
