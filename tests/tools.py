"""What the tests need beyond Python and gcc, in one table, and the one way a test asks for it.

A test calls :func:`require_tool` (a command or a shared library) or :func:`require_module` (a Python
package of the test extra). When the machine lacks it, the test skips with a reason naming the tool and
the Debian package that brings it; with the environment variable ``AIRSUSP_FMU_STRICT=1`` (CI sets it)
the test fails with the same text instead, so a CI run proves every check.

fmusim and the FMU Compliance Checker have no Debian package: a test finds them through
``AIRSUSP_FMUSIM`` / ``AIRSUSP_FMUCHECK`` (the binary's path) or PATH.

Run as a script (``python tests/tools.py``) it prints, one a line, the Debian packages of the tools
this machine lacks: what ``.ci/run`` installs.
"""
from __future__ import annotations

import ctypes
import importlib
import os
import shutil
from dataclasses import dataclass
from typing import Optional, Tuple

#: set to 1 to turn every skip for a missing tool into a failure
STRICT_VARIABLE = "AIRSUSP_FMU_STRICT"


@dataclass(frozen=True)
class Tool:
    """A tool some tests need: a command (any of ``commands``) or, with ``library``, a shared library."""
    name: str
    package: Optional[str]          # the Debian package that brings it (None: there is none)
    what: str                       # what it is, for the skip reason
    commands: Tuple[str, ...] = ()  # the command names to look for on PATH (default: ``name``)
    library: bool = False           # ``name`` is a shared library's soname, not a command
    variable: Optional[str] = None  # an environment variable that names the binary
    files: Tuple[str, ...] = ()     # a package of files (a cross C library): any of these paths is there

    def where(self) -> str:
        """Where a user gets it, for the skip reason."""
        if self.package:
            return f"Debian package {self.package}"
        return f"no Debian package: set {self.variable} to its path or put it on PATH"


#: every tool a test may need, by name
TOOLS = {t.name: t for t in (
    Tool("gcc", "gcc", "the C compiler every build needs"),
    Tool("make", "make", "make, which fmpy's CMake source build drives"),
    Tool("cmake", "cmake", "CMake, for fmpy's build of an FMU from its sources"),
    Tool("clang", "clang", "the second C compiler the native sources must pass"),
    Tool("x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64", "MinGW-w64, the compiler of the win64 binaries"),
    Tool("wine", "wine", "Wine, to run the win64 binaries", commands=("wine", "wine64")),
    Tool("aarch64-linux-gnu-gcc", "gcc-aarch64-linux-gnu", "the cross compiler of the aarch64-linux binaries"),
    Tool("libc6-dev-arm64-cross", "libc6-dev-arm64-cross", "the aarch64 C library to link a test host against",
         files=("/usr/aarch64-linux-gnu/lib/libc.so.6",)),
    Tool("qemu-aarch64", "qemu-user", "qemu-user, to run aarch64-linux programs on another machine"),
    Tool("valgrind", "valgrind", "valgrind, to find use-after-free at interpreter exit"),
    Tool("libtbb.so.12", "libtbb12", "oneTBB's runtime, which ecospy's engine loads", library=True),
    Tool("fmusim", None, "the Modelica Reference-FMUs' FMI host", variable="AIRSUSP_FMUSIM"),
    Tool("fmuCheck", None, "the FMU Compliance Checker", variable="AIRSUSP_FMUCHECK"),
)}


class ToolError(RuntimeError):
    """A variable names a tool that is not there (a wrong setting, which no test skips over)."""


def strict() -> bool:
    """True when a missing tool fails the test (``AIRSUSP_FMU_STRICT=1``)."""
    return os.environ.get(STRICT_VARIABLE, "") == "1"


def find(name: str) -> Optional[str]:
    """The path of tool ``name`` (a command) or its soname (a library) on this machine, or None."""
    tool = TOOLS[name]
    if tool.files:
        return next((f for f in tool.files if os.path.isfile(f)), None)
    if tool.library:
        try:
            ctypes.CDLL(tool.name)
        except OSError:
            return None
        return tool.name
    if tool.variable and os.environ.get(tool.variable):
        path = os.environ[tool.variable]
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            raise ToolError(f"{tool.variable} = {path!r} is not an executable file ({tool.what})")
        return path
    for command in tool.commands or (tool.name,):
        found = shutil.which(command)
        if found:
            return found
    return None


def missing(reason: str):
    """Skip the calling test for ``reason``, or fail it under ``AIRSUSP_FMU_STRICT=1``."""
    import pytest
    if strict():
        pytest.fail(f"{reason} ({STRICT_VARIABLE}=1: a missing tool is a failure)", pytrace=False)
    pytest.skip(reason)


def require_tool(name: str) -> str:
    """The path (or soname) of tool ``name``; the test skips (strict: fails) when the machine lacks it."""
    found = find(name)
    if found is None:
        tool = TOOLS[name]
        missing(f"{name} not found ({tool.what}; {tool.where()})")
    return found


def require_module(name: str):
    """The imported Python package ``name`` of the test extra; the test skips (strict: fails) without it."""
    try:
        return importlib.import_module(name)
    except ImportError:
        missing(f"Python package {name} not installed (it is in the test extra: pip install -e '.[test]')")


def missing_packages():
    """The Debian packages of the tools this machine lacks, in the table's order."""
    return [t.package for t in TOOLS.values() if t.package and find(t.name) is None]


if __name__ == "__main__":
    for package in missing_packages():
        print(package)
