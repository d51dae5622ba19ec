"""The rules an FMU archive must meet before anything unpacks it: its zip directory, read and judged.

An FMU is a zip archive, and the tools that open one (fmpy, the FMU Compliance
Checker, fmusim) unpack it into a folder. A member named ``../../x`` or ``/x``
lands outside that folder with some of them (the Compliance Checker writes it
there), a link member points anywhere, and a small archive can declare
gigabytes. :func:`check_archive` reads only the zip directory (nothing is
unpacked) and raises :class:`UnsafeArchiveError` listing every member that
breaks a rule of :data:`RULES`; every way this package opens an FMU calls it
first.

The size bound is the sum of the uncompressed sizes the directory declares
(Python's zipfile, which fmpy unpacks with, stops at a member's declared size
and fails its CRC when the data would run on). Default 1 GiB; set it with the
keyword ``max_unzipped_size`` [bytes] or the environment variable
``AIRSUSP_FMU_MAX_UNZIPPED_SIZE`` (bytes, or a number with a unit: ``2GiB``,
``500MB``, ``64KiB``).
"""
from __future__ import annotations

import os
import re
import stat
import threading
import zipfile
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple, Union

from ..physics import AirsuspError

__all__ = ["UnsafeArchiveError", "ArchiveLimitError", "ArchiveSummary", "check_archive", "unzipped_size_bound",
           "size_text", "RULES", "DEFAULT_MAX_UNZIPPED_SIZE", "MAX_UNZIPPED_SIZE_VARIABLE"]

PathLike = Union[str, os.PathLike]

#: the default bound on the members' total uncompressed size [bytes]: 1 GiB
DEFAULT_MAX_UNZIPPED_SIZE = 1 << 30
#: the environment variable that sets the bound (bytes, or a number with a unit)
MAX_UNZIPPED_SIZE_VARIABLE = "AIRSUSP_FMU_MAX_UNZIPPED_SIZE"

#: every rule, by key: what a member (or the archive) must be
RULES: Dict[str, str] = {
    "absolute": "a member name must be relative (no leading '/' or drive letter)",
    "parent": "a member name must have no '..' component",
    "backslash": "a member name must use '/' only (no backslash)",
    "link": "a member must be a regular file or a folder (no symbolic link, device or FIFO)",
    "encrypted": "a member must not be encrypted",
    "duplicate": "a member name must appear once",
    "size": "the members' total uncompressed size must be at most the bound",
}

_UNITS = {"": 1, "b": 1, "k": 1000, "kb": 1000, "m": 1000 ** 2, "mb": 1000 ** 2, "g": 1000 ** 3, "gb": 1000 ** 3,
          "kib": 1 << 10, "mib": 1 << 20, "gib": 1 << 30, "tib": 1 << 40, "t": 1000 ** 4, "tb": 1000 ** 4}
_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*$")
_LINK_KINDS = {stat.S_IFLNK: "a symbolic link", stat.S_IFCHR: "a character device", stat.S_IFBLK: "a block device",
               stat.S_IFIFO: "a FIFO", stat.S_IFSOCK: "a socket"}


class UnsafeArchiveError(AirsuspError, ValueError):
    """An FMU archive whose zip directory breaks a rule of :data:`RULES`; refused before anything unpacks it.

    Attributes
    ----------
    path : str
        The archive.
    problems : list of str
        One entry per member that breaks a rule (naming the member and the rule), and one for the size.
    """

    def __init__(self, path: PathLike, problems: List[str]):
        self.path, self.problems = os.fspath(path), list(problems)
        super().__init__(f"{self.path}: refused before unpacking, the archive breaks the rules for an FMU "
                         f"({len(self.problems)} problem{'s' if len(self.problems) != 1 else ''}): "
                         + "; ".join(self.problems))


class ArchiveLimitError(AirsuspError, ValueError):
    """A size bound that is not a positive number of bytes (the keyword or the environment variable)."""


@dataclass(frozen=True)
class ArchiveSummary:
    """An archive that meets the rules: ``members`` entries, ``unzipped`` [bytes] in total, under ``limit`` [bytes]."""

    members: int
    unzipped: int
    limit: int


def _parse_size(text: str, where: str) -> int:
    m = _SIZE.match(text)
    unit = m.group(2).lower() if m else ""
    if m is None or unit not in _UNITS:
        raise ArchiveLimitError(f"{where} = {text!r} violates the rule: a size in bytes, or a number with a unit "
                                f"(B, kB, MB, GB, KiB, MiB, GiB)")
    return _positive(float(m.group(1)) * _UNITS[unit], where, text)


def _positive(value: float, where: str, shown: object) -> int:
    if not value >= 1 or value != value or value == float("inf"):
        raise ArchiveLimitError(f"{where} = {shown!r} bytes violates the rule: finite and >= 1")
    return int(value)


def unzipped_size_bound(explicit: Optional[Union[int, float, str]] = None) -> int:
    """The size bound [bytes]: ``explicit``, else ``$AIRSUSP_FMU_MAX_UNZIPPED_SIZE``, else 1 GiB.

    Raises
    ------
    ArchiveLimitError
        A bound that is not a positive size.
    """
    if explicit is not None:
        if isinstance(explicit, str):
            return _parse_size(explicit, "max_unzipped_size")
        if isinstance(explicit, bool) or not isinstance(explicit, (int, float)):
            raise ArchiveLimitError(f"max_unzipped_size = {explicit!r} violates the rule: a number of bytes")
        return _positive(float(explicit), "max_unzipped_size", explicit)
    text = os.environ.get(MAX_UNZIPPED_SIZE_VARIABLE, "").strip()
    return _parse_size(text, MAX_UNZIPPED_SIZE_VARIABLE) if text else DEFAULT_MAX_UNZIPPED_SIZE


def _name_problems(name: str) -> List[str]:
    """The rules of :data:`RULES` a member name breaks (keys)."""
    found = []
    if name.startswith("/") or re.match(r"^[A-Za-z]:", name):
        found.append("absolute")
    if ".." in re.split(r"[/\\]", name):
        found.append("parent")
    if "\\" in name:
        found.append("backslash")
    return found


def _member_problems(info: zipfile.ZipInfo) -> List[str]:
    """What is wrong with one member, as text naming it (empty when it meets every member rule)."""
    keys = _name_problems(info.filename)
    kind = stat.S_IFMT(info.external_attr >> 16)
    if kind in _LINK_KINDS:
        keys.append("link")
    if info.flag_bits & 0x1:
        keys.append("encrypted")
    if not keys:
        return []
    what = f" (it is {_LINK_KINDS[kind]})" if "link" in keys else ""
    return [f"member {info.filename!r}{what}: " + "; ".join(RULES[k] for k in keys)]


def size_text(n: float) -> str:
    """A byte count for people: ``1 GiB``, ``578.4 KiB``, ``12 B``."""
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.4g} {unit}"
    return f"{int(n)} B"


def _problems(infos: List[zipfile.ZipInfo], limit: int) -> Tuple[List[str], int]:
    """Every problem of the directory ``infos`` under the bound ``limit``, and the total uncompressed size."""
    problems = [p for info in infos for p in _member_problems(info)]
    seen: Dict[str, int] = {}
    for info in infos:
        seen[info.filename] = seen.get(info.filename, 0) + 1
    problems += [f"member {name!r} appears {n} times: {RULES['duplicate']}" for name, n in seen.items() if n > 1]
    total = sum(info.file_size for info in infos)
    if total > limit:
        largest = max(infos, key=lambda i: i.file_size)
        problems.append(f"the members declare {size_text(total)} ({total} bytes) uncompressed, the largest "
                        f"{largest.filename!r} {size_text(largest.file_size)}: {RULES['size']} of "
                        f"{size_text(limit)} ({limit} bytes; set by the keyword max_unzipped_size or "
                        f"{MAX_UNZIPPED_SIZE_VARIABLE})")
    return problems, total


_PASSED: Dict[Tuple[str, int, int, int], ArchiveSummary] = {}
_LOCK = threading.Lock()


def check_archive(path: PathLike, max_unzipped_size: Optional[Union[int, float, str]] = None) -> ArchiveSummary:
    """Read the zip directory of ``path`` (nothing is unpacked) and check it against every rule of :data:`RULES`.

    Parameters
    ----------
    path : str or path
        The FMU archive.
    max_unzipped_size : int, float or str, optional [bytes]
        The bound on the members' total uncompressed size (default ``$AIRSUSP_FMU_MAX_UNZIPPED_SIZE``, else 1 GiB).

    Returns
    -------
    ArchiveSummary
        The member count and total size of an archive that meets the rules (cached per file, size and time).

    Raises
    ------
    UnsafeArchiveError
        Every member that breaks a rule, and a total size over the bound, in one message.
    ArchiveLimitError
        A bound that is not a positive size.
    zipfile.BadZipFile, OSError
        The file is not a zip archive, or cannot be read.
    """
    limit = unzipped_size_bound(max_unzipped_size)
    st = os.stat(path)
    key = (os.path.realpath(path), st.st_mtime_ns, st.st_size, limit)
    with _LOCK:
        if key in _PASSED:
            return _PASSED[key]
    with zipfile.ZipFile(path) as z:
        infos = z.infolist()
    problems, total = _problems(infos, limit)
    if problems:
        raise UnsafeArchiveError(path, problems)
    summary = ArchiveSummary(len(infos), total, limit)
    with _LOCK:
        _PASSED[key] = summary
    return summary

