"""The two kinds of every FMU in the tests: the pythonfmu kind (``fmu_paths``) and the native kind beside it.

The build writes the native kind to ``<fmu_dir>/native/<Name>.fmu``; a test of a native FMU skips, with the
reason, when this build made none.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from airsusp_fmu.catalog import FMU_NAMES

KINDS = ("python", "native")
#: every (kind, model) pair, for pytest.mark.parametrize
CASES = [(kind, name) for kind in KINDS for name in FMU_NAMES]


def fmu_of(fmu_paths, kind: str, name: str) -> Path:
    """The FMU of ``kind`` for model ``name`` (skips when the native kind is not built)."""
    if kind == "python":
        return Path(fmu_paths[name])
    path = Path(fmu_paths[name]).parent / "native" / f"{name}.fmu"
    if not path.is_file():
        pytest.skip(f"no native FMU at {path}: this build makes the pythonfmu kind only")
    return path
