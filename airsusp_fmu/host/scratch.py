"""Folders a process makes for itself (an FMU's extraction) and removes when it ends.

``atexit`` alone is not enough: a multiprocessing worker (every process pool here) ends with ``os._exit``, which
runs no ``atexit`` handler, so each parallel sweep would leave one extraction per worker in the temporary folder.
multiprocessing runs its own finalizers in a worker before that exit, and in the main process from ``atexit``;
:func:`remove_at_exit` registers one there. A folder belongs to the process that made it: a forked child, which
inherits the list, never removes its parent's folders.
"""
from __future__ import annotations

import os
import shutil
import threading
from typing import List, Tuple

__all__ = ["remove_at_exit"]

#: (the pid of the process that made it, folder), removed by that process when it ends
_FOLDERS: List[Tuple[int, str]] = []
_LOCK = threading.Lock()
#: the pid whose multiprocessing finalizer is registered (a forked child starts without one)
_registered_in = [0]


def _remove_own() -> None:
    pid = os.getpid()
    with _LOCK:
        mine = [folder for owner, folder in _FOLDERS if owner == pid]
        _FOLDERS[:] = [(owner, folder) for owner, folder in _FOLDERS if owner != pid]
    for folder in mine:
        shutil.rmtree(folder, ignore_errors=True)


def remove_at_exit(folder: str) -> str:
    """Remove ``folder`` (and what it holds) when this process ends, a pool worker too; returns ``folder``.

    A library loaded from it stays mapped until then, so the folder is kept for the process's life.
    """
    from multiprocessing import util
    pid = os.getpid()
    with _LOCK:
        _FOLDERS.append((pid, os.fspath(folder)))
        if _registered_in[0] != pid:
            util.Finalize(None, _remove_own, exitpriority=0)   # run by the main process's atexit, and by a worker
            _registered_in[0] = pid
    return folder
