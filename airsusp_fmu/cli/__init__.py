"""The ``airsusp-fmu`` command line: one module per command group (:mod:`.main` holds the parser and the
FMU commands; :mod:`.design`, :mod:`.ride`, :mod:`.check` register theirs)."""
from .main import main

__all__ = ["main"]
