"""What both builds share (the pythonfmu FMUs of :mod:`airsusp_fmu.export.build`, the native ones of
:mod:`airsusp_fmu.export.native`): the model identifiers, where the sources are, the staged FMU
resources, the build stamp and the fmpy validation.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import shutil
import sys
import zipfile
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional

from ..catalog import DEFAULT_OUT, FMU_NAMES  # noqa: F401 (the builders' defaults)

_PKG = Path(__file__).resolve().parents[1]  # the airsusp_fmu package


def physics_dir() -> Path:
    """The physics package, copied into every FMU as ``airsusp_physics``."""
    return _PKG / "physics"


class BuildError(RuntimeError):
    """An FMU could not be built or does not validate."""


def fmu_source_dir() -> Path:
    """The FMU sources: ``fmu_src/`` of a checkout, or the copy installed with the package.

    Laid out like the Reference-FMUs: ``include/`` (the model header, the FMI 2.0 state machine and
    the FMI 2.0 standard headers, shared by both kinds' C), ``model/`` (the C physics), ``fmi2/`` (the
    native FMI layer) and ``pythonfmu/`` (the slave base, the status layer and the one-file slaves).
    """
    for cand in (_PKG.parent / "fmu_src", _PKG / "_fmu_src"):
        if (cand / "pythonfmu" / "airsusp_slave.py").is_file():
            return cand
    raise BuildError("FMU sources not found: expected fmu_src/pythonfmu/airsusp_slave.py beside the package "
                     "or airsusp_fmu/_fmu_src/pythonfmu/airsusp_slave.py in it")


#: environment variable naming the user's cache folder (the compiled engine, the native build's objects)
CACHE_ENV = "AIRSUSP_FMU_CACHE"


def cache_root() -> Path:
    """The user's cache folder: ``$AIRSUSP_FMU_CACHE``, else ``$XDG_CACHE_HOME/airsusp-fmu``, else
    ``~/.cache/airsusp-fmu``."""
    return Path(os.environ.get(CACHE_ENV) or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "airsusp-fmu"))


def include_dir() -> Path:
    """``fmu_src/include``: the headers both kinds' C compile against (model, state machine, FMI 2.0)."""
    return fmu_source_dir() / "include"


def slave_dir() -> Path:
    """``fmu_src/pythonfmu``: the slave base, the one-file slaves and the status layer of the pythonfmu kind."""
    return fmu_source_dir() / "pythonfmu"


def stage(dest: Path) -> Path:
    """Lay out the FMU resources as the FMUs hold them: slave scripts, base, variables, ``airsusp_physics/``
    (the pythonfmu archive renames them to private names, ``build.module_suffix``).

    Tests import slaves from a staged folder to run the same files in-process.
    """
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    for f in slave_dir().glob("*.py"):
        shutil.copy2(f, dest / f.name)
    phys = dest / "airsusp_physics"
    if phys.exists():
        shutil.rmtree(phys)
    shutil.copytree(physics_dir(), phys, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return dest


def load_slave(name: str, staged: Path, instance_name: str = "build"):
    """An instance of the slave ``name`` from the staged FMU resources (:func:`stage`): the same script,
    base and physics the FMU holds, for its variable specs, ``to_xml`` and documentation.

    The script is imported as the module ``_staged_<name>`` (registered in ``sys.modules``, so that its
    physics is found from the instance, ``sys.modules[type(slave).__module__].physics``).
    """
    staged = Path(staged)
    spec = importlib.util.spec_from_file_location(f"_staged_{name}", staged / f"{name}.py")
    sys.path.insert(0, str(staged))
    try:
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        return getattr(module, name)(instance_name=instance_name)
    finally:
        sys.path.remove(str(staged))


#: name, inside an FMU, of the stamp that records which sources it was built from
STAMP = "resources/airsusp_build.json"


def files_hash(files) -> str:
    """SHA-256 of the named files, by name and content, in a sorted order (what an FMU's stamp records)."""
    h = hashlib.sha256()
    for f in sorted(files):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def read_stamp(fmu: Path) -> Optional[Dict[str, Any]]:
    """The build stamp (``STAMP``) of an FMU file, or None for a file that is not one of ours or not readable."""
    try:
        with zipfile.ZipFile(fmu) as z:
            stamp = json.loads(z.read(STAMP))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    return stamp if isinstance(stamp, dict) else None


def stamp_kind(fmu: Path) -> Optional[str]:
    """The kind of FMU this project built at ``fmu`` by its build stamp: ``"python"`` (pythonfmu; its stamp names
    no kind), ``"native"`` or another kind the stamp names, or None for a file that is not one of ours."""
    stamp = read_stamp(fmu)
    if stamp is None or "source_hash" not in stamp:
        return None
    return str(stamp.get("kind", "python"))


def build_each(names, make: Callable[[str], Path], check: bool, quiet: bool, label: str = "") -> Dict[str, Path]:
    """``{name: make(name)}`` for each name, each validated with fmpy when ``check``; one BuildError lists
    every problem of every FMU (``label`` marks the kind in it) once all are built."""
    built: Dict[str, Path] = {}
    problems: List[str] = []
    for name in names:
        path = built[name] = make(name)
        if check:
            problems += [f"{name}{label}: {p}" for p in validate(path)]
        if not quiet:
            print(f"built {path}")
    if problems:
        raise BuildError("fmpy validate reports problems:\n" + "\n".join(problems))
    return built


def validate(fmu: Path) -> List[str]:
    """Problems ``fmpy validate`` reports for ``fmu`` (empty when clean)."""
    from fmpy.validation import validate_fmu
    return list(validate_fmu(str(fmu)))
