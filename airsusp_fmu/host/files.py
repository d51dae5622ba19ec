"""Output files: checked before the work starts, written atomically, never over an input or an FMU.

Every command and API function that writes a result goes through these two:

- :func:`check_output` before any simulation runs: the folder exists or can be
  made, the path is not a folder, not an FMU and not one of the run's inputs;
- :func:`atomic_write` to write: the data goes to a temporary file beside the
  target, which replaces the target only once it is complete, so a failed or
  interrupted run leaves an earlier file intact and never a truncated one.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import IO, Iterable, Iterator, Optional, Union

from ..physics import AirsuspError

PathLike = Union[str, "os.PathLike[str]"]


class OutputPathError(AirsuspError, ValueError):
    """An output path that cannot or must not be written; the message names the option and the rule."""


def _same(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_output(path: PathLike, option: str = "--out", inputs: Iterable[Optional[PathLike]] = (),
                 allow_fmu: bool = False, folder: bool = False) -> Path:
    """Check that ``path`` can be written as a result before any work is done; return it as a Path.

    Parameters
    ----------
    path : path
        The output file (or folder, with ``folder=True``).
    option : str
        The option or argument that gave it, for the message (``"--out"``, ``"--plot"``).
    inputs : paths
        Files the run reads (a road CSV, a set-file, the FMU): the output must be none of them.
    allow_fmu : bool
        Allow a ``.fmu`` path (only the FMU builder writes FMUs).
    folder : bool
        ``path`` is a folder to create (or reuse) rather than a file.

    Raises
    ------
    OutputPathError
        Naming ``option``, the path and the rule it breaks.
    """
    p = Path(path)

    def bad(rule: str) -> OutputPathError:
        return OutputPathError(f"{option} {str(path)!r} cannot be written: {rule}")

    if str(path) == "":
        raise bad("an empty path")
    if not allow_fmu and not folder and p.suffix.lower() == ".fmu":
        raise bad("it names an FMU (.fmu); results are never written over an FMU")
    for inp in inputs:
        if inp is not None and (_same(p, Path(inp)) or p.resolve() == Path(inp).resolve()):
            raise bad(f"it is one of this run's inputs ({inp}); a run never overwrites what it reads")
    target_dir = p if folder else p.parent
    if p.exists() and not folder and p.is_dir():
        raise bad("it is a folder")
    if folder and p.exists() and not p.is_dir():
        raise bad("it is a file, not a folder")
    existing = target_dir
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise bad(f"{existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise bad(f"the folder {existing} is not writable")
    if p.exists() and not folder and not os.access(p, os.W_OK):
        raise bad("the file is not writable")
    if not _writable_here(existing):
        raise bad(f"files cannot be created in {existing}")
    return p


def _writable_here(folder: Path) -> bool:
    """True when a file can really be created in ``folder`` (``os.access`` trusts /proc and root too much)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".airsusp-check-")
    except OSError:
        return False
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)
    return True


def _new_file_mode(target: Path) -> int:
    """The mode of an existing ``target`` (it is replaced, not changed), else 0666 less the umask."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextlib.contextmanager
def atomic_write(path: PathLike, mode: str = "w", **open_kwargs) -> Iterator[IO]:
    """Open a temporary file beside ``path``; on success it replaces ``path``, on any error it is removed.

    ``mode`` is ``"w"`` (text, UTF-8 by default) or ``"wb"``. Missing parent folders are created.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode = {mode!r}: atomic_write writes whole files, mode 'w' or 'wb'")
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".part")
    if mode == "w":
        open_kwargs.setdefault("encoding", "utf-8")
        open_kwargs.setdefault("newline", "")
    try:
        with os.fdopen(fd, mode, **open_kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _new_file_mode(target))   # mkstemp makes 0600: give the mode a plain open would
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
