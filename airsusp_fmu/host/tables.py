"""Result tables as CSV, written atomically (a failed run leaves an earlier file intact), with their metadata
in a JSON sidecar.

The CSV is one header line of column names, then one row of numbers per line,
comma-separated: ``pandas.read_csv(path)`` and
``numpy.genfromtxt(path, delimiter=",", names=True)`` read it with their
default options. What a bare CSV cannot say (each column's unit, the FMU, the
road, that a run stopped part way) goes to the sidecar ``<path>.json``, written
atomically after the CSV and naming it with its row count and SHA-256, so a
reader can tell that the two belong together. A result written to standard
output, a device or a FIFO has no sidecar.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any, Mapping, Optional, Union

import numpy as np

from .files import SIDECAR_FORMAT, atomic_write, output_target, sidecar_path

__all__ = ["write_csv", "read_sidecar", "csv_text", "SIDECAR_FORMAT"]


#: the ``time`` column's format: every double read back as written. At 10 digits a 1 ms grid read back from a
#: 2.5 s record spread by 2e-6 of its step, more than the ride metrics' uniform grid allows (1e-6)
TIME_FORMAT = "%.17g"


def write_csv(data: np.ndarray, path: Union[str, os.PathLike], fmt: str = "%.10g",
              comment: Optional[str] = None, units: Optional[Mapping[str, str]] = None,
              metadata: Optional[Mapping[str, Any]] = None) -> Path:
    """Write a structured array as CSV with a header of its field names (``time`` first).

    Parameters
    ----------
    data : ndarray
        Structured array of numeric fields.
    path : path
        Target file (``-``: standard output); written through
        :func:`airsusp_fmu.host.files.atomic_write`, so a file is replaced only by a complete one.
    fmt : str
        Number format of each cell but the ``time`` column's, which is written to round-trip (:data:`TIME_FORMAT`).
    comment : str, optional
        A note on the table (e.g. that a trajectory is partial), kept in the sidecar as ``comment``.
    units : mapping, optional
        Column name -> unit (``""`` for a number without one), kept in the sidecar's ``columns``.
    metadata : mapping, optional
        Further JSON-serializable entries of the sidecar (the FMU, the road, ...).

    Returns
    -------
    Path

    Raises
    ------
    TypeError
        ``data`` is not a structured array.
    ValueError
        A column name holding a comma, a double quote, a ``#`` or a line break (the header would not split
        into the columns of the rows), or a ``metadata`` key that is one of the sidecar's own entries
        (:data:`SIDECAR_ENTRIES`): every such problem in one message, before anything is written.

    Notes
    -----
    The sidecar ``<path>.json`` is written when ``comment``, ``units`` or ``metadata``
    is given and the target is a file: ``{"format", "csv", "rows", "sha256", "columns":
    [{"name", "unit"}], "comment"?, ...metadata}``.
    """
    path = Path(path)
    names = getattr(getattr(data, "dtype", None), "names", None)
    if not names:
        raise TypeError(f"write_csv takes a structured array (named columns), not {type(data).__name__}"
                        + (f" of dtype {data.dtype}" if hasattr(data, "dtype") else ""))
    problems = []
    bad = [f"{n!r} ({_header_breakers(n)})" for n in names if _header_breakers(n)]
    if bad:
        problems.append(f"column name{'s' if len(bad) > 1 else ''} {', '.join(bad)}: a name in the CSV's header holds "
                        f"no comma, double quote, '#' or line break (pandas.read_csv and numpy.genfromtxt would not "
                        f"split the header into the columns of the rows)")
    taken = [str(k) for k in (metadata or {}) if str(k) in SIDECAR_ENTRIES]
    if taken:
        problems.append(f"metadata key{'s' if len(taken) > 1 else ''} {', '.join(repr(k) for k in taken)}: "
                        f"{'they are' if len(taken) > 1 else 'it is'} the sidecar's own "
                        f"(write_csv writes {', '.join(SIDECAR_ENTRIES)}; a note goes in comment=)")
    if problems:
        raise ValueError("write_csv: " + "; ".join(problems))
    cols = (np.column_stack([np.asarray(data[n], dtype=float) for n in names]) if len(data)
            else np.empty((0, len(names))))
    side = sidecar_path(path)
    doc = None
    if side is not None and (comment is not None or units is not None or metadata is not None):
        doc = {"format": SIDECAR_FORMAT, "csv": path.name, "rows": int(len(data)), "sha256": "",
               "columns": [{"name": n, "unit": (units or {}).get(n, "")} for n in names]}
        if comment is not None:
            doc["comment"] = str(comment)
        doc.update(metadata or {})
        doc = json_ready(doc)                   # what JSON cannot hold fails here, before the CSV is written
    with atomic_write(path, "w") as fh:
        np.savetxt(fh, cols, delimiter=",", header=",".join(names), comments="",
                   fmt=[TIME_FORMAT if n == "time" else fmt for n in names])
    if doc is not None:
        doc["sha256"] = _sha256(path)
        with atomic_write(side, "w", sidecar_of=path) as fh:
            fh.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    return path


#: the entries write_csv itself gives a sidecar: metadata cannot replace them
SIDECAR_ENTRIES = ("format", "csv", "rows", "sha256", "columns", "comment")
#: what a name in a CSV header cannot hold: the delimiter, pandas' quote and numpy.genfromtxt's comment marker
_HEADER_BREAKERS = {",": "a comma", '"': "a double quote", "#": "a '#'"}


def _header_breakers(name: str) -> str:
    """What in ``name`` keeps a CSV reader from splitting the header where the writer did (a comma, a double
    quote, a ``#``, a line break), or ``""``."""
    found = [text for ch, text in _HEADER_BREAKERS.items() if ch in name]
    if len(("x" + name + "x").splitlines()) > 1:
        found.append("a line break")
    return ", ".join(found)


#: how a sidecar writes a number JSON has no literal for
NON_FINITE_JSON = {math.inf: "inf", -math.inf: "-inf"}


def json_ready(value: Any) -> Any:
    """``value`` with every mapping, list and tuple made of JSON's own types: numpy scalars and arrays as numbers
    and lists, paths as strings, and a float that is not finite as the string ``"inf"``, ``"-inf"`` or
    ``"nan"`` (JSON has no literal for them). Anything else that JSON cannot hold is a TypeError naming it."""
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (np.generic, np.ndarray, os.PathLike)):
        return json_ready(_plain(value))
    if isinstance(value, float) and not math.isfinite(value):
        return NON_FINITE_JSON.get(value, "nan")
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    raise TypeError(f"{value!r} ({type(value).__name__}) cannot be written to a JSON sidecar")


def csv_text(value: Any) -> str:
    """A text cell that every CSV reader splits where the writer did: no comma (a ";" instead), no double
    quote (a single one) and no line break. ``numpy.genfromtxt`` knows no quoting, so a quoted comma
    would shift every later column of the row."""
    return " ".join(str(value).replace(",", ";").replace('"', "'").split())


def read_sidecar(path: Union[str, os.PathLike]) -> dict:
    """The sidecar of the CSV ``path``, checked to describe that very file (its SHA-256).

    Raises
    ------
    FileNotFoundError
        No sidecar beside ``path``.
    ValueError
        The sidecar describes another content of ``path`` (the CSV was written again without one).
    """
    side = sidecar_path(path)
    if side is None:
        raise FileNotFoundError(f"{path}: standard output, a device or a FIFO has no sidecar")
    doc = json.loads(side.read_text(encoding="utf-8"))
    if doc.get("sha256") != _sha256(Path(path)):
        raise ValueError(f"{side} describes another version of {path} (SHA-256 differs)")
    return doc


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(output_target(path).path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _plain(value):
    """numpy scalars and arrays, paths: as JSON numbers, lists and strings."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise TypeError(f"{type(value).__name__} is not JSON serializable")
