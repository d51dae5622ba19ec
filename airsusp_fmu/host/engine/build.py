"""Compiling the stepping engine (``engine.c``, ``exchange.c``) with the system C compiler, cached per source hash.

The shared library is built once per user and source: in ``$AIRSUSP_FMU_CACHE`` (else
``$XDG_CACHE_HOME/airsusp-fmu``, else ``~/.cache/airsusp-fmu``), under ``engine/<hash>/``, where
``<hash>`` covers the engine's sources, its header and the FMI headers they include. The compiler writes a temporary
file in that folder which is then renamed into place, so a second process never loads a half-written
library, and two processes compiling at once both end with the same file.

Where no compiler is found (``$CC``, ``cc``, ``gcc``) or the platform has no ``dlopen``, the engine is
unavailable: :func:`engine_library` raises :class:`EngineUnavailableError` saying why, and the driver's
default (``engine=None``) measures in Python instead.
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import Optional

from ...export.common import CACHE_ENV, cache_root, include_dir
from ...physics import AirsuspError

__all__ = ["EngineUnavailableError", "engine_source", "engine_hash", "cache_dir", "engine_library",
           "engine_available", "CACHE_ENV", "WERROR_ENV"]

#: with this environment variable at 1 (tests, CI), compiler warnings are errors
WERROR_ENV = "AIRSUSP_FMU_WERROR"
#: the FMI headers the engine includes (part of its hash)
_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")

_LOCK = threading.Lock()
_LOADED: dict = {}


class EngineUnavailableError(AirsuspError, RuntimeError):
    """The C stepping engine cannot be built or loaded here (no C compiler, no dlopen, a failed compile)."""


def engine_source() -> Path:
    """``engine.c``, beside this module (with its header ``engine.h``)."""
    return Path(__file__).with_name("engine.c")


def engine_sources() -> tuple:
    """The engine's C files: ``engine.c`` (co-simulation), ``exchange.c`` (Model Exchange through CVode) and
    ``sundials.c`` (fmpy's SUNDIALS libraries, bound at run time)."""
    return tuple(engine_source().with_name(n) for n in ("engine.c", "exchange.c", "sundials.c"))


@functools.lru_cache(maxsize=None)
def engine_hash() -> str:
    """First 16 hex digits of the SHA-256 of the engine's source and the FMI headers it includes
    (read once per process: the installed source does not change under a running driver)."""
    h = hashlib.sha256()
    for source in engine_sources():
        h.update(source.read_bytes())
    for header in ("engine.h", "sundials.h"):
        h.update(engine_source().with_name(header).read_bytes())
    for name in _HEADERS:
        h.update((include_dir() / name).read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """The user's cache folder for the compiled engine (``$AIRSUSP_FMU_CACHE``, XDG, or ``~/.cache``)."""
    return cache_root() / "engine"


def _compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is not None and shutil.which(cc) is None:
        raise EngineUnavailableError(f"the C stepping engine needs a C compiler: $CC = {cc!r} is not an "
                                     f"executable; engine='python' measures in Python")
    if cc is None:
        raise EngineUnavailableError("the C stepping engine needs a C compiler (cc or gcc, or $CC) and none was "
                                     "found; engine='python' measures in Python (Debian package gcc)")
    return cc


def _compile(out: Path) -> None:
    """Compile the engine into ``out``: a temporary file in its folder, renamed into place."""
    cc = _compiler()
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".engine-", suffix=".so", dir=str(out.parent))
    os.close(fd)
    strict = ["-Werror"] if os.environ.get(WERROR_ENV) == "1" else []
    # -ffp-contract=off: no fused multiply-adds, so the road's Hermite interpolant rounds as Python's does
    cmd = [cc, "-shared", "-fPIC", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", *strict, "-I", str(include_dir()),
           "-I", str(engine_source().parent), "-o", tmp, *map(str, engine_sources()), "-ldl", "-lm"]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise EngineUnavailableError(f"compiling the C stepping engine failed:\n{' '.join(cmd)}\n{res.stderr}")
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def engine_library(rebuild: bool = False) -> ctypes.CDLL:
    """The compiled engine, loaded (compiled first when its cache has no library of this source hash).

    Raises
    ------
    EngineUnavailableError
        Not on Linux (the engine loads FMU binaries with dlopen from ``binaries/linux64``), no C
        compiler, or the compile failed (the message holds the command and the compiler's output).
    """
    if not sys.platform.startswith("linux"):
        raise EngineUnavailableError(f"the C stepping engine runs on Linux (linux64 FMU binaries); here "
                                     f"{sys.platform!r}: engine='python' measures in Python")
    key = engine_hash()
    with _LOCK:
        lib = _LOADED.get(key)
        if lib is not None and not rebuild:
            return lib
        out = cache_dir() / key / "airsusp_engine.so"
        if rebuild or not out.is_file():
            _compile(out)
        lib = ctypes.CDLL(str(out))
        _LOADED[key] = lib
        return lib


def engine_available() -> Optional[str]:
    """None when the engine is built and loads; else the reason it is not (the error's message)."""
    try:
        engine_library()
    except EngineUnavailableError as exc:
        return str(exc)
    return None
