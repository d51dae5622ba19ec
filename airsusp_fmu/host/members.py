"""What loading an FMU needs from its archive, checked from the zip before anything loads it.

An FMU runs here through the shared library of this platform's folder,
``binaries/<platform>/<modelIdentifier><ext>`` (FMI 2.0: ``linux64``; FMI 3.0:
``x86_64-linux``). A pythonfmu FMU's library is pythonfmu's loader: it appends
``resources/`` to ``sys.path``, reads the module name from the first line of
``resources/slavemodule.txt`` and imports that module; when the file or the
module is missing, the loader crashes the process that loads it (SIGSEGV, no
message). :func:`airsusp_fmu.host.locate.check_members` reads the zip (nothing is unpacked) and raises
:class:`~airsusp_fmu.host.locate.IncompleteFMUError` naming the missing member
and the rule of :data:`RULES` it breaks; :func:`~airsusp_fmu.host.locate.extract`,
the way every loader of the driver and of the checks gets an FMU's folder,
calls it first.

A pythonfmu FMU is recognised by what pythonfmu's builder puts in it, any one of:
``resources/slavemodule.txt``; pythonfmu's own package, ``resources/pythonfmu/``
(the builder embeds it); a library in ``binaries/<platform>/`` that carries the
loader's ``slavemodule.txt`` name; a ``generationTool`` of ``PythonFMU ...``
(pythonfmu's ``Fmi2Slave`` writes it).
"""
from __future__ import annotations

import os
import re
import zipfile
from typing import Dict, List, Optional, Sequence, Tuple, Union


__all__ = ["member_problems", "loader_of", "is_pythonfmu", "platform_folder", "RULES",
           "SLAVE_MODULE_FILE"]

PathLike = Union[str, os.PathLike]

#: the file pythonfmu's loader reads its module name from
SLAVE_MODULE_FILE = "resources/slavemodule.txt"
#: what pythonfmu's loader library holds, found in no other FMU's binary
_LOADER_MARK = b"/slavemodule.txt"

#: every rule, by key
RULES: Dict[str, str] = {
    "binary": "an FMU runs here only with its shared library for this platform, binaries/{platform}/{library}",
    "slavemodule": f"a pythonfmu FMU must have {SLAVE_MODULE_FILE}, whose first line names the module "
                   f"pythonfmu's loader imports (without it the loader crashes the process)",
    "module-name": f"the first line of {SLAVE_MODULE_FILE} must be a Python module name (letters, digits, _ "
                   f"and dots, not starting with a digit)",
    "module": f"the module {SLAVE_MODULE_FILE} names must be in resources/, as NAME.py or NAME/__init__.py "
              f"(without it pythonfmu's loader crashes the process)",
}

_MODULE_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


def platform_folder(fmi_version: str) -> str:
    """The ``binaries/`` folder this platform loads from: fmpy's ``linux64`` (FMI 2.0) or ``x86_64-linux`` (3.0)."""
    import fmpy
    return fmpy.platform_tuple if str(fmi_version).startswith("3") else fmpy.platform


def _description(z: zipfile.ZipFile) -> Tuple[str, str, List[str]]:
    """(fmiVersion, generationTool, the interfaces' model identifiers) of the archive's modelDescription."""
    import xml.etree.ElementTree as ET
    try:
        root = ET.fromstring(z.read("modelDescription.xml"))
    except (KeyError, ET.ParseError):
        return "", "", []           # read_description, before every load, refuses such an archive
    identifiers = [e.get("modelIdentifier") for e in root
                   if e.tag in ("CoSimulation", "ModelExchange", "ScheduledExecution") and e.get("modelIdentifier")]
    return root.get("fmiVersion", ""), root.get("generationTool", "") or "", identifiers


def is_pythonfmu(z: zipfile.ZipFile, generation_tool: str, platform: str) -> bool:
    """True when the archive has what pythonfmu's builder puts in an FMU (see the module docs)."""
    names = set(z.namelist())
    if SLAVE_MODULE_FILE in names or any(n.startswith("resources/pythonfmu/") for n in names):
        return True
    if generation_tool.lower().startswith("pythonfmu"):
        return True
    folder = f"binaries/{platform}/"
    for info in z.infolist():
        if info.filename.startswith(folder) and not info.is_dir():
            with z.open(info) as fh:
                if _contains(fh, _LOADER_MARK):
                    return True
    return False


def loader_of(path: PathLike) -> Tuple[str, bool]:
    """(the ``binaries/`` folder this platform loads the FMU at ``path`` from, whether it is a pythonfmu FMU)."""
    with zipfile.ZipFile(path) as z:
        version, tool, _ = _description(z)
        platform = platform_folder(version)
        return platform, is_pythonfmu(z, tool, platform)


def _contains(fh, mark: bytes, chunk: int = 1 << 20) -> bool:
    """True when the stream ``fh`` holds ``mark`` (read in chunks, across their seams)."""
    tail = b""
    while True:
        block = fh.read(chunk)
        if not block:
            return False
        if mark in tail + block:
            return True
        tail = block[-len(mark):]


def _slave_problems(z: zipfile.ZipFile, names: set) -> List[str]:
    """What pythonfmu's loader would miss: its module file, the module name in it, the module."""
    if SLAVE_MODULE_FILE not in names:
        return [f"no member {SLAVE_MODULE_FILE!r}: {RULES['slavemodule']}"]
    text = z.read(SLAVE_MODULE_FILE).decode("utf-8", "replace")
    module = text.split("\n", 1)[0]          # the loader reads the first line as it is
    if not _MODULE_NAME.match(module):
        return [f"{SLAVE_MODULE_FILE!r} begins with {module!r}: {RULES['module-name']}"]
    stem = "resources/" + module.replace(".", "/")
    if f"{stem}.py" in names or f"{stem}/__init__.py" in names:
        return []
    return [f"{SLAVE_MODULE_FILE!r} names the module {module!r} and there is no member {stem + '.py'!r} "
            f"(nor {stem + '/__init__.py'!r}): {RULES['module']}"]


def member_problems(path: PathLike, identifiers: Optional[Sequence[str]] = None) -> List[str]:
    """Every member loading the FMU at ``path`` here needs and its archive lacks, each naming the member and the rule.

    ``identifiers``: the model identifiers whose library must be there (default: every interface's).
    """
    import fmpy
    with zipfile.ZipFile(path) as z:
        version, tool, declared = _description(z)
        names = set(z.namelist())
        platform = platform_folder(version)
        problems = []
        have = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2
                       and n.split("/")[1] and not n.endswith("/")})
        for identifier in dict.fromkeys(identifiers if identifiers is not None else declared):
            library = f"{identifier}{fmpy.sharedLibraryExtension}"
            member = f"binaries/{platform}/{library}"
            if member not in names:
                others = (f"it has binaries for {', '.join(have)} only" if have
                          else "it has no binaries at all")
                problems.append(f"no member {member!r} ({platform} is this platform; {others}): "
                                + RULES["binary"].format(platform=platform, library=library))
        if is_pythonfmu(z, tool, platform):
            problems += _slave_problems(z, names)
    return problems
