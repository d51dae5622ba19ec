"""Build the FMUs: stage the slave sources with the physics, run pythonfmu, add the status layer, validate.

``python build_fmus.py [--out DIR] [--kind python|native|all]`` and ``airsusp-fmu build``
both call :func:`build_all`: the pythonfmu FMUs go to ``DIR/<Name>.fmu``, their native
twins (the model in C, :mod:`airsusp_fmu.export.native`) to ``DIR/native/<Name>.fmu``.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Dict, Iterable, List, Optional

from . import fmu_docs
from .common import (DEFAULT_OUT, FMU_NAMES, STAMP, BuildError, build_each, files_hash, include_dir, load_slave,
                     physics_dir, read_stamp, slave_dir, stage)

from ..catalog import ALL_NAMES, BODY_NAMES, FMI3_SUBDIR, NATIVE_SUBDIR  # noqa: F401


def source_hash() -> str:
    """SHA-256 of everything that goes into an FMU: slave sources, status layer and the headers it
    includes, physics, and this packaging code."""
    return files_hash([*slave_dir().glob("*.py"), *slave_dir().glob("*.[ch]"), *status_layer_headers(),
                       *physics_dir().glob("*.py"), *fmu_docs.SOURCES, Path(__file__)])


#: the headers of ``fmu_src/include`` the status layer includes
STATUS_LAYER_HEADERS = ("fmi2_state_machine.h", "fmi2_messages.h", "airsusp_state.h", "fmi2Functions.h",
                        "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")


def status_layer_headers() -> List[Path]:
    return [include_dir() / h for h in STATUS_LAYER_HEADERS]


def is_current(fmu: Path) -> bool:
    """True when ``fmu`` was built from the present sources (its stamp matches :func:`source_hash`)."""
    stamp = read_stamp(fmu)
    return stamp is not None and stamp.get("source_hash") == source_hash()


#: the pythonfmu release whose native library the status layer wraps: it relies on that library's
#: internals (each call flushes the slave's log before it returns, messages reach the layer only with
#: debug logging on, the binary is named after the model identifier)
PYTHONFMU_VERSION = "0.7.0"
#: set to 1 (the tests and CI do) to compile the status layer with warnings as errors
WERROR_ENV = "AIRSUSP_FMU_WERROR"


def check_pythonfmu_version(version: Optional[str] = None) -> None:
    """Raise :class:`BuildError` (one line) unless pythonfmu ``version`` (default: the installed one) is 0.7.0."""
    if version is None:
        from importlib.metadata import PackageNotFoundError, version as installed
        try:
            version = installed("pythonfmu")
        except PackageNotFoundError:
            version = "not installed"
    if version != PYTHONFMU_VERSION:
        raise BuildError(f"pythonfmu {version} found, but the FMU status layer is written for pythonfmu "
                         f"{PYTHONFMU_VERSION}'s native library: pip install pythonfmu=={PYTHONFMU_VERSION}")


def _status_layer_compiler() -> str:
    """The C compiler of the status layer, once pythonfmu's version is checked: both before any FMU is built."""
    check_pythonfmu_version()
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise BuildError("a C compiler (cc or gcc, or $CC) is needed to build the FMU status layer")
    return cc


def _c_literal(text: str) -> str:
    """``text`` as a C string literal (a ``-D`` value)."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _model_guid(fmu: Path) -> str:
    """The guid of the modelDescription.xml in ``fmu``; BuildError (one line) when there is none, or one the
    status layer cannot hold as a C string literal of printable ASCII."""
    with zipfile.ZipFile(fmu) as z:
        guid = ET.fromstring(z.read("modelDescription.xml")).get("guid")
    if not guid or not (guid.isascii() and guid.isprintable()):
        raise BuildError(f"{fmu.name}: the modelDescription.xml has guid = {guid!r}; the status layer compiles the "
                         f"GUID in to check fmuGUID against and needs one of printable ASCII")
    return guid


def _compile_status_layer(cc: str, work: Path, identifier: str, guid: str) -> Path:
    """Compile the native status layer (``fmu_src/pythonfmu/status_shim.c``) for this platform and one FMU: its
    model ``identifier`` and ``guid`` go into the binary, so that fmi2Instantiate refuses another GUID.

    Warnings are errors only when the environment variable ``AIRSUSP_FMU_WERROR`` is 1 (tests, CI):
    a newer compiler's new warning must not break a user's build.
    """
    src = slave_dir() / "status_shim.c"
    out = work / f"{identifier}.so"
    strict = ["-std=c99", "-Wextra", "-pedantic", "-Werror"] if os.environ.get(WERROR_ENV) == "1" else []
    cmd = [cc, "-shared", "-fPIC", "-O2", "-Wall", *strict, "-I", str(include_dir()),
           f"-DAIRSUSP_GUID={_c_literal(guid)}", f"-DAIRSUSP_MODEL_IDENTIFIER={_c_literal(identifier)}",
           "-o", str(out), str(src), "-ldl", "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise BuildError(f"compiling {src.name} failed:\n{' '.join(cmd)}\n{res.stderr}")
    return out


def _platform_dir() -> str:
    if not sys.platform.startswith("linux"):
        raise BuildError(f"building on {sys.platform!r} is not supported: the status layer targets linux64")
    return "linux64"


# Every pythonfmu FMU in a host shares that host's one Python interpreter, and Python imports a
# module name once per process: a second FMU whose resources hold another ``airsusp_physics``
# (or ``airsusp_slave``, ``airsusp_variables``, or the same slave module name) silently runs the
# first one's code (seen: a newer strut in libcosim beside an older body ran the older base, which
# refused the newer strut's value references). Inside the FMU the project's modules therefore carry
# the build's source hash in their names; FMUs of one build share them, FMUs of different builds cannot.
_PRIVATE_PACKAGE = "airsusp_physics"
#: the project's single-file modules in the FMU's resources (beside the FMU's own script)
_PRIVATE_FILES = ("airsusp_slave", "airsusp_variables")
_PRIVATE_MODULES = (_PRIVATE_PACKAGE, *_PRIVATE_FILES)
_IMPORT = re.compile(rf"^(\s*(?:import|from)\s+)({'|'.join(_PRIVATE_MODULES)})\b", re.M)


def module_suffix() -> str:
    """The suffix of the FMU's private module names: ``_`` and the first 12 hex digits of the source hash."""
    return "_" + source_hash()[:12]


def _private_names(zin: zipfile.ZipFile, suffix: str) -> Dict[str, str]:
    """Archive name -> name in the FMU for the slave module, the base, the variables and the physics package."""
    module = zin.read("resources/slavemodule.txt").decode().strip()
    renames = {f"resources/{name}.py": f"resources/{name}{suffix}.py" for name in (module, *_PRIVATE_FILES)}
    package = f"resources/{_PRIVATE_PACKAGE}/"
    for n in zin.namelist():
        if n.startswith(package):
            renames[n] = n.replace(package, f"resources/{_PRIVATE_PACKAGE}{suffix}/", 1)
    return renames


def _private_source(data: bytes, suffix: str) -> bytes:
    """A Python file of the resources with its imports of the project's modules renamed (see above)."""
    return _IMPORT.sub(lambda m: m.group(1) + m.group(2) + suffix, data.decode()).encode()


def _rewrite_binaries(fmu: Path, name: str, shim: Path, extra: Dict[str, bytes]) -> None:
    """Put the status layer in as ``binaries/linux64/<name>.so`` and pythonfmu's library beside it,
    the project's modules under their private names (:func:`module_suffix`), and the ``extra``
    entries (the documentation page and the icon)."""
    tmp = fmu.with_suffix(".tmp")
    plat = _platform_dir()
    suffix = module_suffix()
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        renames = _private_names(zin, suffix)
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename.startswith("binaries/"):
                if item.filename == f"binaries/{plat}/{name}.so":
                    zout.writestr(f"binaries/{plat}/pythonfmu-export.so", data)
                continue  # drop other platforms: their binaries would lack the status layer
            if item.filename == "resources/slavemodule.txt":
                data = (data.decode().strip() + suffix).encode()
            elif item.filename.startswith("resources/") and item.filename.endswith(".py"):
                data = _private_source(data, suffix)
            if item.filename in renames:
                info = zipfile.ZipInfo(renames[item.filename], item.date_time)
                info.external_attr, info.compress_type = item.external_attr, zipfile.ZIP_DEFLATED
                item = info
            zout.writestr(item, data)
        zout.write(shim, f"binaries/{plat}/{name}.so")
        for entry, data in extra.items():
            zout.writestr(entry, data)
        from .. import __version__
        zout.writestr(STAMP, json.dumps({"source_hash": source_hash(), "package_version": __version__}))
    tmp.replace(fmu)


def build_one(name: str, out: Path, staged: Path, cc: str) -> Path:
    """Build the pythonfmu FMU ``name`` into ``out`` from the ``staged`` resources, its status layer compiled
    with ``cc`` (:func:`_status_layer_compiler`)."""
    from pythonfmu.builder import FmuBuilder

    script = staged / f"{name}.py"
    # made beside its place and moved there once complete: the status layer is compiled after pythonfmu has
    # written the archive (it holds the GUID pythonfmu drew), and a failed compile must not leave pythonfmu's
    # archive, without the layer, where a host would take it for the FMU
    with tempfile.TemporaryDirectory(prefix=f".{name}_", dir=out) as work:
        work = Path(work)
        fmu = Path(FmuBuilder.build_FMU(
            script, dest=work,
            project_files=[*(staged / f"{m}.py" for m in _PRIVATE_FILES), staged / _PRIVATE_PACKAGE],
            needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True,
            canHandleVariableCommunicationStepSize=True, canInterpolateInputs=False,
        ))
        shim = _compile_status_layer(cc, work, name, _model_guid(fmu))
        _rewrite_binaries(fmu, name, shim, fmu_docs.fmu_files(load_slave(name, staged, "doc"), "python"))
        return fmu.replace(out / fmu.name)


#: which FMUs build_all makes: the pythonfmu kind, the native kind, or both
KINDS = ("python", "native", "all")
#: which FMI versions build_all makes: 2.0 (both kinds), 3.0 (the native kind only) or both
FMI_VERSIONS = ("2", "3", "all")


def build_all(out: Path = DEFAULT_OUT, names: Iterable[str] = FMU_NAMES, check: bool = True,
              quiet: bool = False, kind: str = "all", fmi: str = "all") -> Dict[str, Path]:
    """Build the FMUs into ``out`` and (by default) validate each with fmpy.

    ``kind`` is ``"python"`` (``out/<Name>.fmu``), ``"native"`` (``out/native/<Name>.fmu``)
    or ``"all"`` (both); ``fmi`` is ``"2"``, ``"3"`` or ``"all"`` (both): FMI 3.0 FMUs are of the
    native kind (``out/fmi3/<Name>.fmu``), the pythonfmu FMUs are FMI 2.0 only.

    Returns
    -------
    dict
        model identifier -> path of the ``.fmu``: the pythonfmu one, else the FMI 2.0 native one, else
        (``fmi="3"``) the FMI 3.0 one.

    Raises
    ------
    BuildError
        When a build step fails or an FMU does not validate (all problems listed).
    """
    missing = [m for m in ("pythonfmu", "fmpy") if importlib.util.find_spec(m) is None]
    if missing:
        raise BuildError(f"{' and '.join(missing)} not installed in this Python ({sys.executable}): "
                         f"install the project first, e.g. `pip install -e .` (see the README)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = list(names)
    unknown = [n for n in names if n not in ALL_NAMES]
    if unknown:
        raise BuildError(f"unknown FMU name(s) {unknown}: choose from {', '.join(ALL_NAMES)}")
    if kind not in KINDS:
        raise BuildError(f"kind = {kind!r}: choose from {', '.join(KINDS)}")
    if fmi not in FMI_VERSIONS:
        raise BuildError(f"fmi = {fmi!r}: choose from {', '.join(FMI_VERSIONS)}")
    if kind == "python" and fmi == "3":
        raise BuildError("kind = 'python' with fmi = '3': the pythonfmu FMUs are FMI 2.0 only; FMI 3.0 FMUs are "
                         "of the native kind (kind 'native' or 'all')")
    built = {}
    if kind in ("native", "all") and fmi in ("3", "all"):
        from .native3 import build_fmi3
        built = build_fmi3(out / FMI3_SUBDIR, names, check=check, quiet=quiet)
    if kind in ("native", "all") and fmi in ("2", "all"):
        from .native import build_native
        built = build_native(out / NATIVE_SUBDIR, names, check=check, quiet=quiet)
    if kind == "native" or fmi == "3":
        return built
    with tempfile.TemporaryDirectory(prefix="airsusp_build_") as tmp:
        tmp = Path(tmp)
        cc = _status_layer_compiler()
        staged = stage(tmp / "stage")
        return build_each(names, lambda name: build_one(name, out, staged, cc), check, quiet)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="build_fmus.py", description=(
        f"Build the airsusp co-simulation FMUs: the {len(FMU_NAMES)} suspension FMUs "
        f"({', '.join(FMU_NAMES)}), each as a pythonfmu and a native FMI 2.0 FMU and a native FMI 3.0 FMU "
        f"unless --kind or --fmi says which."))
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default: build/fmus)")
    ap.add_argument("--only", nargs="+", choices=ALL_NAMES, default=list(FMU_NAMES), help="build only these FMUs")
    ap.add_argument("--no-validate", action="store_true", help="skip the fmpy validation of each FMU")
    ap.add_argument("--quiet", action="store_true", help="print nothing on success")
    ap.add_argument("--kind", choices=KINDS, default="all",
                    help="pythonfmu FMUs (DIR/<Name>.fmu), native ones (DIR/native/<Name>.fmu) or all (default)")
    ap.add_argument("--fmi", choices=FMI_VERSIONS, default="all",
                    help="FMUs of FMI 2.0, of FMI 3.0 (native kind: DIR/fmi3/<Name>.fmu) or all (default)")
    args = ap.parse_args(argv)
    try:
        build_all(args.out, args.only, check=not args.no_validate, quiet=args.quiet, kind=args.kind, fmi=args.fmi)
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0
