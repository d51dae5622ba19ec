"""The native build's cache of compiled objects: the model's and the FMI layers' object files, which every
native FMU of a platform shares, kept by content in the user's cache (:func:`.common.cache_root`).

An object is named by :func:`object_key`, the SHA-256 of everything it is compiled from, so a build links an
earlier build's object only where the compiler, its options, the source and every header it can include are
the same; an object unused for :data:`OBJECT_CACHE_DAYS` days is removed by the next build
(:func:`object_cache`).
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import time
from pathlib import Path
from typing import List, Optional, Sequence

from .common import cache_root

__all__ = ["OBJECT_CACHE_SUBDIR", "OBJECT_CACHE_DAYS", "object_key", "object_cache", "touch"]

#: the shared objects (model and FMI layer) are kept in this folder of the user's cache (:func:`.common.cache_root`),
#: named by :func:`object_key`; one unused for OBJECT_CACHE_DAYS days is removed by the next build
OBJECT_CACHE_SUBDIR = "objects"
OBJECT_CACHE_DAYS = 30


def object_key(cc: str, options: Sequence[str], source: Path, include_dirs: Sequence[Path]) -> str:
    """SHA-256 of what an object compiled from ``source`` depends on: the compiler (its resolved path, size and
    modification time: an upgrade changes them), the ``options``, and the source and every header it can
    include (those in ``include_dirs`` and beside it), by name and content; not the folders they are in."""
    h = hashlib.sha256()
    exe = os.path.realpath(shutil.which(cc) or cc)
    st = os.stat(exe)
    h.update(f"{exe}\0{st.st_size}\0{st.st_mtime_ns}\0{chr(0).join(options)}\0".encode())
    h.update(source.name.encode() + b"\0" + source.read_bytes() + b"\0")
    # folder by folder, in a fixed order (not common.files_hash, which sorts by path: the generated
    # header's folder is a new temporary one in every build)
    for folder in (*include_dirs, source.parent):
        for header in sorted(Path(folder).glob("*.h")):
            h.update(header.name.encode() + b"\0" + header.read_bytes() + b"\0")
    # and the sources it includes that are not headers (fmi2_cs.c includes fmi2_values.c, ...): an edit of one
    # of them must not reuse the object compiled before it
    for part in included_sources(source, include_dirs):
        h.update(part.name.encode() + b"\0" + part.read_bytes() + b"\0")
    return h.hexdigest()


_INCLUDE = re.compile(rb'^[ \t]*#[ \t]*include[ \t]*"([^"]+)"', re.MULTILINE)


def included_sources(source: Path, include_dirs: Sequence[Path]) -> List[Path]:
    """Every file other than a ``.h`` that ``source`` includes with ``#include "..."``, directly or through
    another, found beside the including file or in ``include_dirs`` (as the compiler searches), in the order
    first included."""
    found: List[Path] = []
    seen = {source.resolve()}
    todo = [source]
    while todo:
        current = todo.pop(0)
        for name in _INCLUDE.findall(current.read_bytes()):
            name = name.decode("utf-8", "replace")
            path = next((d / name for d in (current.parent, *include_dirs) if (d / name).is_file()), None)
            if path is None or path.resolve() in seen:
                continue
            seen.add(path.resolve())
            todo.append(path)
            if path.suffix != ".h":
                found.append(path)
    return found


def object_cache() -> Optional[Path]:
    """The folder of the cached objects (made if missing, objects unused for :data:`OBJECT_CACHE_DAYS` removed),
    or None where it cannot be made or written (a read-only home): the build then compiles every object into
    its own temporary folder."""
    folder = cache_root() / OBJECT_CACHE_SUBDIR
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    if not os.access(folder, os.W_OK | os.X_OK):
        return None
    old = time.time() - OBJECT_CACHE_DAYS * 86400.0
    for obj in folder.glob("*.o"):
        try:
            if obj.stat().st_mtime < old:
                obj.unlink()
        except OSError:   # removed meanwhile by another build
            pass
    return folder


def touch(path: Path) -> None:
    """Mark a cached object as used now (so it is not old); a cache that cannot be written is left as it is."""
    try:
        os.utime(path)
    except OSError:
        pass
