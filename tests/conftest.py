"""Shared fixtures.

``fmu_paths`` builds the five FMUs once per test session (the way a user does,
through :func:`airsusp_fmu.export.build.build_all`, including the fmpy validation) and
returns ``{model identifier: Path}``. ``staged_slaves`` lays out the FMU
resources (slave scripts, base, ``airsusp_physics``) in a folder on
``sys.path`` so slaves can be instantiated in-process.

fmusim and the FMU Compliance Checker are found through ``AIRSUSP_FMUSIM`` and ``AIRSUSP_FMUCHECK``
(set here to ``../shared/tools/bin/`` beside the checkout when they are unset and the binaries are
there) or PATH; see ``tools.py`` for what a test does when a tool is missing.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

# the tests build the status layer with warnings as errors (a user's build does not)
os.environ.setdefault("AIRSUSP_FMU_WERROR", "1")

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from tools import TOOLS  # noqa: E402

SHARED_TOOLS = ROOT.parent / "shared" / "tools" / "bin"
for _tool in TOOLS.values():
    if _tool.variable and not os.environ.get(_tool.variable) and (SHARED_TOOLS / _tool.name).is_file():
        os.environ[_tool.variable] = str(SHARED_TOOLS / _tool.name)


@pytest.fixture(scope="session")
def fmu_paths(tmp_path_factory):
    from airsusp_fmu.export.build import build_all
    out = tmp_path_factory.mktemp("fmus")
    return build_all(out, quiet=True)


@pytest.fixture(scope="session")
def fmu_dir(fmu_paths):
    return next(iter(fmu_paths.values())).parent


@pytest.fixture(scope="session")
def staged_slaves(tmp_path_factory):
    from airsusp_fmu.export.build import stage
    folder = stage(tmp_path_factory.mktemp("staged"))
    sys.path.insert(0, str(folder))
    yield folder
    sys.path.remove(str(folder))
