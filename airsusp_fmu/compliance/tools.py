"""The C hosts a check hands an FMU to (fmusim, the FMU Compliance Checker): finding them and running them.

A tool is found by, in this order: the explicit option (``--fmucheck PATH``,
``--fmusim PATH``), the environment variable (:data:`TOOL_VARIABLES`:
``AIRSUSP_FMUCHECK``, ``AIRSUSP_FMUSIM``), then ``PATH``. A tool named by the
option or the variable that does not exist or cannot be run is an error
(:class:`ToolNotFoundError`), never a silent skip; only a tool that nothing
names and that is not on ``PATH`` is absent (the check then says so).
Every path handed to a tool is absolute: the tools run in a folder of their own.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sysconfig
import tempfile
from pathlib import Path
from typing import Dict, Optional, Tuple

from ..physics import AirsuspError
from .description import FMUInfo

__all__ = ["TOOL_VARIABLES", "ToolNotFoundError", "find_tool", "libpython", "host_environment", "run_fmucheck"]

#: the environment variable naming each tool
TOOL_VARIABLES: Dict[str, str] = {"fmuCheck": "AIRSUSP_FMUCHECK", "fmusim": "AIRSUSP_FMUSIM"}


class ToolNotFoundError(AirsuspError, ValueError):
    """A tool named by an option or an environment variable that does not exist or cannot be run."""


def _named(given: str, where: str) -> str:
    """The absolute path of the tool ``given`` by ``where`` (an option or a variable), or ToolNotFoundError."""
    if os.sep not in given and not os.path.isfile(given):
        found = shutil.which(given)
        if found:
            return os.path.abspath(found)
    path = os.path.abspath(given)
    if not os.path.isfile(path):
        raise ToolNotFoundError(f"{where} {given!r}: no such file ({path})")
    if not os.access(path, os.X_OK):
        raise ToolNotFoundError(f"{where} {given!r}: not executable ({path})")
    return path


def find_tool(name: str, explicit: Optional[str] = None, option: Optional[str] = None) -> Optional[str]:
    """The absolute path of the host ``name``: ``explicit``, else ``$AIRSUSP_<NAME>``, else on PATH; None if absent.

    Raises
    ------
    ToolNotFoundError
        ``explicit`` or the environment variable names a file that does not exist or is not executable.
    """
    if explicit:
        return _named(os.fspath(explicit), option or f"--{name.lower()}")
    variable = TOOL_VARIABLES.get(name)
    if variable and os.environ.get(variable):
        return _named(os.environ[variable], f"${variable} =")
    found = shutil.which(name)
    return os.path.abspath(found) if found else None


def libpython() -> Optional[str]:
    """This interpreter's shared libpython (what a C host must preload to run a pythonfmu FMU)."""
    name, libdir = sysconfig.get_config_var("LDLIBRARY"), sysconfig.get_config_var("LIBDIR")
    if name and libdir and name.endswith(".so") or (name or "").count(".so."):
        path = Path(libdir) / name
        return str(path) if path.is_file() else None
    return None


def host_environment(generation_tool: str) -> Dict[str, str]:
    """The environment a C host needs for an FMU made by ``generation_tool`` (libpython for pythonfmu)."""
    env = dict(os.environ)
    if generation_tool.lower().startswith("pythonfmu"):
        lib = libpython()
        if lib:
            env["LD_PRELOAD"] = lib
    return env


_CHECKER_SUMMARY = re.compile(r"Checker reported:\s*(\d+)\s*Warning\(s\),?\s*(\d+)\s*Error\(s\)", re.I)
_FMU_SUMMARY = re.compile(r"FMU reported:\s*(\d+)\s*warning\(s\) and error\(s\)", re.I)


def run_fmucheck(info: FMUInfo, exe: str, work: Path, input_csv: Optional[Path] = None,
                 stop: Optional[float] = None, step: Optional[float] = None,
                 interface: Optional[str] = None, outputs: int = 0) -> Tuple[int, int, int, str]:
    """Run fmuCheck in ``work``; ``(exit code, warnings (the checker's plus what the FMU logged), errors, log)``.

    -1 warnings and errors: no summary was printed. The FMU unpacks into ``work`` (``-t``); every path is
    made absolute first, since the tool runs with ``work`` as its folder. ``interface``: ``-k cs`` or ``-k me``, that
    interface only (None: the XML and every interface the FMU declares; the checker's ``-m`` mangles names).
    ``outputs``: the checker's ``-n``, at most that many output rows over the run (0: one per ``step``).
    """
    work = Path(work).resolve()
    unpack = Path(tempfile.mkdtemp(prefix="unpack_", dir=work))
    cmd = [os.path.abspath(exe), "-l", "3", "-t", str(unpack), "-e", str(work / "fmucheck.log"),
           "-o", str(work / "fmucheck_out.csv")] + (["-k", interface] if interface else [])
    if stop is not None:
        cmd += ["-s", repr(stop)]
    if step is not None:
        cmd += ["-h", repr(step), "-n", str(int(outputs))]
    if input_csv is not None:
        cmd += ["-i", str(Path(input_csv).resolve())]
    res = subprocess.run(cmd + [str(Path(info.path).resolve())], capture_output=True, text=True, timeout=600,
                         env=host_environment(info.generation_tool), cwd=work)
    log = (work / "fmucheck.log").read_text(errors="replace") if (work / "fmucheck.log").is_file() else ""
    text = res.stdout + res.stderr + log
    m, f = _CHECKER_SUMMARY.search(text), _FMU_SUMMARY.search(text)
    warnings, errors = (int(m.group(1)), int(m.group(2))) if m else (-1, -1)
    if f and int(f.group(1)) and warnings >= 0:  # what the FMU itself logged as a warning or error counts too
        warnings += int(f.group(1))
    return res.returncode, warnings, errors, text
