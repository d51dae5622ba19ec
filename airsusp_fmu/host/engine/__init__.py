"""The C stepping engine: whole measurement units (stepped-sine frequency lists, road runs) of one FMI 2.0
co-simulation FMU, run in C (``engine.c``, compiled once per user with the system C compiler), and the same
units of an FMI 2.0 Model Exchange FMU, integrated by fmpy's CVode with the right-hand side in C
(``exchange.c``, :mod:`.model_exchange`).

:func:`resolve_engine` is the one place that decides which engine a driver call uses:
``"c"`` (an :class:`EngineUnavailableError` where it does not build), ``"python"``, or None (the
default: ``"c"`` where the engine builds, else ``"python"``).
"""
from __future__ import annotations

from typing import Optional

from ...physics import Violation
from ...physics.rules import raise_all
from .build import EngineUnavailableError, cache_dir, engine_available, engine_hash, engine_library
from .runner import Engine, engine_for
from ..instance import FMUInstance

__all__ = ["ENGINES", "EngineUnavailableError", "Engine", "engine_for", "engine_library", "engine_available",
           "engine_hash", "cache_dir", "resolve_engine", "engine_violation", "chosen_engine"]

#: the engines a driver call may choose (None: "c" where it builds, else "python")
ENGINES = ("c", "python")


def engine_violation(engine: Optional[str]) -> Optional[Violation]:
    """The problem of an ``engine`` setting, or None."""
    if engine is None or engine in ENGINES:
        return None
    return Violation("engine", engine, "", " or ".join(repr(e) for e in ENGINES) + " or None")


def resolve_engine(engine: Optional[str]) -> str:
    """``"c"`` or ``"python"``: the engine a call uses.

    Raises
    ------
    ParameterError
        ``engine`` is none of :data:`ENGINES` nor None.
    EngineUnavailableError
        ``engine="c"`` where the engine does not build (no C compiler: the message says so).
    """
    raise_all([engine_violation(engine)], "engine")
    if engine == "python":
        return "python"
    if engine == "c":
        engine_library()
        return "c"
    return "c" if engine_available() is None else "python"


def runs_in_engine(fmu: FMUInstance) -> bool:
    """True for an FMI 2.0 instance, co-simulation or Model Exchange (integrated by fmpy's CVode from C): FMI 3.0
    runs in the Python path, whatever ``engine`` says."""
    return getattr(fmu, "fmi_version", "2.0") == "2.0" and getattr(fmu, "interface", "cs") in ("cs", "me")


def chosen_engine(fmu: FMUInstance, engine: Optional[str]) -> Optional[Engine]:
    """The C engine of ``fmu`` when a call with ``engine`` runs in C, else None (the Python path).

    ``engine="c"`` where the engine does not build or cannot load the FMU's binary raises its
    :class:`EngineUnavailableError`; the default None falls back to the Python path there.
    """
    if resolve_engine(engine) != "c" or not runs_in_engine(fmu):
        return None
    try:
        return engine_for(fmu)
    except EngineUnavailableError:
        if engine == "c":
            raise
        return None
