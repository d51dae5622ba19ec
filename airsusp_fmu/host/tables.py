"""Result tables as CSV, written atomically (a failed run leaves an earlier file intact)."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Optional, Union

import numpy as np

from .files import atomic_write

__all__ = ["write_csv"]


def write_csv(data: np.ndarray, path: Union[str, os.PathLike], fmt: str = "%.10g",
              comment: Optional[str] = None) -> Path:
    """Write a structured array as CSV with a header of its field names (``time`` first).

    Parameters
    ----------
    data : ndarray
        Structured array of numeric fields.
    path : path
        Target file; written through :func:`airsusp_fmu.host.files.atomic_write`, so it is
        replaced only by a complete file.
    fmt : str
        Number format of each cell.
    comment : str, optional
        Written first, each of its lines as a ``# `` line (e.g. that a trajectory is partial).

    Returns
    -------
    Path
    """
    path = Path(path)
    names = data.dtype.names
    cols = (np.column_stack([np.asarray(data[n], dtype=float) for n in names]) if len(data)
            else np.empty((0, len(names))))
    with atomic_write(path, "w") as fh:
        if comment:
            for line in str(comment).splitlines() or [""]:
                fh.write(f"# {line}\n")
        np.savetxt(fh, cols, delimiter=",", header=",".join(names), comments="", fmt=fmt)
    return path
