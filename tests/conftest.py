"""Shared fixtures.

``fmu_paths`` builds every suspension FMU of ``airsusp_fmu.catalog.FMU_NAMES``, in both kinds, once per
test session (the way a user does, through :func:`airsusp_fmu.export.build.build_all`, including the fmpy
validation) and returns ``{model identifier: Path}`` (the pythonfmu ones). ``staged_slaves`` lays out the FMU
resources (slave scripts, base, ``airsusp_physics``) in a folder on
``sys.path`` so slaves can be instantiated in-process.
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

# the host tools beside a checkout, when no variable names them (the package itself looks only at an explicit
# option, AIRSUSP_FMUSIM / AIRSUSP_FMUCHECK and PATH)
for _tool, _variable in (("fmusim", "AIRSUSP_FMUSIM"), ("fmuCheck", "AIRSUSP_FMUCHECK")):
    _beside = ROOT.parent / "shared" / "tools" / "bin" / _tool
    if not os.environ.get(_variable) and _beside.is_file():
        os.environ[_variable] = str(_beside)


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
