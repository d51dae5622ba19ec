"""Finding an FMU: by path or by model identifier (built or rebuilt when stale), read, extracted once.

:func:`resolve_fmu` is the one way from what a user gives (a path, a model
identifier) to the FMU file: every caller (the instance layer, the batches,
the paper's figures, the command line) goes through it, so a named FMU built
from older sources is rebuilt wherever it is asked for.
"""
from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
import threading
import zipfile
from pathlib import Path
from typing import Dict, Optional, Tuple, Union

from ..catalog import ALL_NAMES, DEFAULT_OUT, FMU_KINDS, fmu_path
from ..physics import AirsuspError
from .archive import check_archive

__all__ = ["FMUNotFoundError", "UnsupportedFMUError", "CorruptFMUError", "resolve_fmu", "read_description",
           "extract", "file_digest"]

PathLike = Union[str, os.PathLike]


class FMUNotFoundError(AirsuspError, ValueError):
    """The FMU named is neither an existing ``.fmu`` file nor one of the FMUs this project builds."""


class UnsupportedFMUError(AirsuspError, ValueError):
    """An FMU that exists but that this driver cannot drive (not FMI 2.0 co-simulation, no value/rate input pair)."""


class CorruptFMUError(AirsuspError, ValueError):
    """A ``.fmu`` file that is not a readable FMU archive (not a zip file, or no valid modelDescription.xml)."""




def resolve_fmu(fmu: PathLike, fmu_dir: Optional[PathLike] = None, build: bool = True,
                quiet: bool = True, kind: str = "python", max_unzipped_size=None) -> Path:
    """The path of an FMU given by path or by model identifier.

    Parameters
    ----------
    fmu : str or path
        A ``.fmu`` file, or the model identifier of one of the project's FMUs
        (``BPRQuarterCar``, ``FAVQuarterCar``, ``PassiveQuarterCar``, ``BPRStrut``, ``FAVStrut``).
    fmu_dir : str or path, optional
        Folder of built FMUs for a name (default ``build/fmus``).
    build : bool
        Build a named FMU into ``fmu_dir`` when it is missing there, or rebuild it when it was
        built from other sources than the installed package's (its stamp does not match).
    quiet : bool
        No build output.
    kind : {"python", "native"}
        Which FMU a model identifier means: the pythonfmu one (``fmu_dir/<Name>.fmu``) or the
        native one (``fmu_dir/native/<Name>.fmu``). A path is used as it is, whatever its kind.
    max_unzipped_size : int or str, optional [bytes]
        The bound of :func:`~airsusp_fmu.host.archive.check_archive` (default ``$AIRSUSP_FMU_MAX_UNZIPPED_SIZE``,
        else 1 GiB): the archive's zip directory is checked before anything reads the FMU.

    Raises
    ------
    FMUNotFoundError
        A path that does not exist, or a name that is not one of the project's FMUs.
    UnsafeArchiveError
        A member name that would unpack outside the folder, a link, a size over the bound (every rule broken).
    """
    text = os.fspath(fmu)
    p = Path(text)
    if p.suffix.lower() == ".fmu" or os.sep in text or (os.altsep and os.altsep in text):
        if not p.is_file():
            raise FMUNotFoundError(f"FMU file {text!r} does not exist")
        return _admitted(p.resolve(), max_unzipped_size)
    if kind not in FMU_KINDS:
        raise FMUNotFoundError(f"kind = {kind!r}: a model identifier means one of the kinds {', '.join(FMU_KINDS)}")
    if text not in ALL_NAMES:
        raise FMUNotFoundError(f"unknown FMU {text!r}: give a path to a .fmu file or one of {', '.join(ALL_NAMES)}")
    folder = Path(fmu_dir) if fmu_dir is not None else DEFAULT_OUT
    path = fmu_path(folder, text, kind)
    if not path.is_file() or (build and not _is_current(path, kind)):
        if not build:
            raise FMUNotFoundError(f"{path} is missing: build it with `airsusp-fmu build --kind {kind} --out {folder}`")
        # the one place the driver reaches into the export layer: a named FMU is built on demand
        from ..export.build import build_all
        build_all(folder, names=[text], quiet=quiet, kind=kind, fmi="2")  # the driver opens FMI 2.0 FMUs
    return _admitted(path.resolve(), max_unzipped_size)


def _admitted(path: Path, max_unzipped_size=None) -> Path:
    """``path``, once its zip directory meets the archive rules (:func:`~airsusp_fmu.host.archive.check_archive`)."""
    try:
        check_archive(path, max_unzipped_size)
    except zipfile.BadZipFile:
        raise CorruptFMUError(f"{path} is not an FMU: the file is not a zip archive") from None
    return path


def _is_current(path: Path, kind: str) -> bool:
    """True when the project FMU at ``path`` was built from the present sources of its kind."""
    if kind == "native":
        from ..export.native import is_current
    else:
        from ..export.build import is_current
    return is_current(path)


def read_description(path: Path, max_unzipped_size=None):
    """The fmpy ModelDescription of an FMU file, checked to be FMI 2.0 co-simulation.

    Raises
    ------
    CorruptFMUError
        Not a zip archive, or no readable modelDescription.xml.
    UnsupportedFMUError
        Another FMI version, or no co-simulation interface.
    UnsafeArchiveError
        The archive breaks a rule of :mod:`airsusp_fmu.host.archive` (checked first).
    """
    from fmpy import read_model_description
    _admitted(path, max_unzipped_size)
    try:
        md = read_model_description(str(path))
    except zipfile.BadZipFile:
        raise CorruptFMUError(f"{path} is not an FMU: the file is not a zip archive") from None
    except KeyError:
        raise CorruptFMUError(f"{path} is not an FMU: the archive has no modelDescription.xml") from None
    except Exception as exc:  # fmpy raises plain exceptions for an unreadable XML
        raise CorruptFMUError(f"{path} is not a readable FMU: {exc}") from None
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise UnsupportedFMUError(f"{path}: an FMI 2.0 co-simulation FMU is required "
                                  f"(found FMI {md.fmiVersion}, co-simulation: {md.coSimulation is not None})")
    return md


_EXTRACTED: Dict[Tuple[str, int, int], str] = {}
_LOCK = threading.Lock()


def extract(path: Path, max_unzipped_size=None) -> str:
    """Unzip ``path`` once per process (same file, same folder: the shared library is loaded once).

    The archive is checked first (:func:`~airsusp_fmu.host.archive.check_archive`, bound ``max_unzipped_size``).
    """
    st = path.stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    with _LOCK:
        d = _EXTRACTED.get(key)
        if d is None or not os.path.isdir(d):
            from fmpy import extract as fmpy_extract
            _admitted(path, max_unzipped_size)
            try:
                d = fmpy_extract(str(path), unzipdir=tempfile.mkdtemp(prefix="airsusp_fmu_"))
            except zipfile.BadZipFile:
                raise CorruptFMUError(f"{path} is not an FMU: the file is not a zip archive") from None
            _EXTRACTED[key] = d
    return d


@atexit.register
def _cleanup_extracted() -> None:
    for d in _EXTRACTED.values():
        shutil.rmtree(d, ignore_errors=True)


def file_digest(path: PathLike) -> str:
    """SHA-256 of a file (to ship an FMU to remote workers and cache it there)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
