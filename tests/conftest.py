"""Shared fixtures and the test run's set-up.

``fmu_paths`` builds every suspension FMU of ``airsusp_fmu.catalog.FMU_NAMES``, in both kinds and
(native) as FMI 3.0 too (``fmi3_paths``), once per test run (the way a user does, through
:func:`airsusp_fmu.export.build.build_all`, including the fmpy validation) and returns
``{model identifier: Path}``; under pytest-xdist the workers share that one build (a folder named
by the sources' hash beside the workers' temporary folders, each part made by the first worker under a
file lock; ``fmu_paths`` waits for the two kinds of FMI 2.0, ``fmu_dir`` and ``fmi3_paths`` for all);
``body_fmu`` is the SprungBody FMU (both kinds of FMI 2.0), built and shared the same way.
``staged_slaves`` lays out the FMU resources (slave scripts, base, ``airsusp_physics``) in a folder on
``sys.path`` so slaves can be instantiated in-process.

The whole suite (no test named on the command line) runs on every core with pytest-xdist when it is
installed; a selection runs in one process unless ``-n`` says otherwise; ``-p no:xdist`` or ``-n 0``
runs serially. fmusim and the FMU Compliance Checker are found through ``AIRSUSP_FMUSIM`` and
``AIRSUSP_FMUCHECK`` (set here to ``../shared/tools/bin/`` beside the checkout when they are unset and
the binaries are there) or PATH; see ``tools.py`` for what a test does when a tool is missing.
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path

import pytest

# the tests build the status layer with warnings as errors (a user's build does not)
os.environ.setdefault("AIRSUSP_FMU_WERROR", "1")

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import hypothesis_profiles  # noqa: E402,F401  (loads the suite's hypothesis profile)
from tools import TOOLS  # noqa: E402

SHARED_TOOLS = ROOT.parent / "shared" / "tools" / "bin"
for _tool in TOOLS.values():
    if _tool.variable and not os.environ.get(_tool.variable) and (SHARED_TOOLS / _tool.name).is_file():
        os.environ[_tool.variable] = str(SHARED_TOOLS / _tool.name)


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    """The whole suite runs on every core (pytest-xdist's ``-n auto``) unless ``-n`` is given; the tests
    that share a module's fixture run in one worker (``--dist loadgroup``, the groups made below)."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    if hasattr(config, "workerinput"):
        # a worker parses the command line again, so it does not see the loadgroup chosen here: it always
        # reports the groups (the schedulers other than loadgroup ignore them)
        config.option.loadgroup = True
        return
    if (config.args_source == pytest.Config.ArgsSource.TESTPATHS and config.option.numprocesses is None
            and not config.option.usepdb and not config.option.collectonly):
        config.option.numprocesses = "auto"
    if config.option.numprocesses and config.option.dist == "no":
        config.option.dist = "loadgroup"
        # the work goes out in the order collected (LONGEST_FIRST), not by the groups' sizes
        config.option.loadscopereorder = False


#: the tests that cost most (seconds of one core on the 2-core reference machine, measured per test), longest
#: first: the workers start them first, so no long test starts while the other workers run out of work.
#: A node id starts with one of these (an entry takes every test of a module-scoped fixture, so the fixture is
#: made once); the rest keep their order behind them.
LONGEST_FIRST = (
    "test_reliability.py::test_1000_cycles",      # 36-46 s: sixteen cycling processes at once (one group)
    "test_crosscheck.py",                         # 48 s: the cross-check tree, each FMU of each kind in 3 importers
    "test_cli.py::test_paper",                    # 19 s: builds one FMU, every figure
    "test_process_exit.py",                       # 16 s: a session under valgrind
    "test_fmi_contract.py::test_discarded_step",  # 14 s: 180000 sub-steps in the pythonfmu kind and in-process
    "test_nonlinear_fmus.py",                     # about 29 s in 45 tests of up to 2.5 s
    "test_fuzz_fmi.py",                           # about 30 s in 24 tests of 1-4 s (child processes)
    "test_importers.py",                          # 96 tests of up to a few s
    "test_check.py::test_our_fmus_pass_every_check",
)


def _cost_rank(item) -> int:
    path, _, rest = item.nodeid.partition("::")
    key = f"{path.rsplit('/', 1)[-1]}::{rest}"
    return next((i for i, prefix in enumerate(LONGEST_FIRST) if key.startswith(prefix)), len(LONGEST_FIRST))


def pytest_collection_modifyitems(config, items):
    """A test that uses a module-scoped fixture joins its module's group: one worker computes the fixture
    (a tree of cross-check results, sixteen cycling processes) instead of every worker. Under xdist the
    longest tests come first (LONGEST_FIRST)."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        defs = getattr(item, "_fixtureinfo", None)
        scopes = {d[-1].scope for d in defs.name2fixturedefs.values()} if defs else set()
        if "module" in scopes or "class" in scopes:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
    if hasattr(config, "workerinput"):       # the workers collect; every worker sorts alike (a stable sort)
        items.sort(key=_cost_rank)


def pytest_terminal_summary(terminalreporter):
    """The number of cases each property-based test tried (``record_property("cases", (group, what, n))``)."""
    tried = {}
    for report in terminalreporter.getreports("passed") + terminalreporter.getreports("failed"):
        for key, value in getattr(report, "user_properties", ()):
            if key == "cases" and report.when == "call":
                group, what, n = value
                tried.setdefault(group, {}).setdefault(what, 0)
                tried[group][what] += n
    for group, counts in sorted(tried.items()):
        terminalreporter.write_line(f"{group}: {sum(counts.values())} cases in all")
        for what, n in sorted(counts.items()):
            terminalreporter.write_line(f"  {what}: {n} cases")


def _build_key() -> str:
    """The sources' hash of both kinds: a build made from other sources is never reused."""
    from airsusp_fmu.export import build, native, native3
    return hashlib.sha256((build.source_hash() + native.source_hash() + native3.source_hash()).encode()
                          ).hexdigest()[:16]


#: the parts of the shared build, each built by one worker: what build_all is asked for each
BUILD_PARTS = {"native": dict(kind="native", fmi="2"), "python": dict(kind="python"),
               "fmi3": dict(kind="native", fmi="3")}


def _shared_build(folder: Path, needed=tuple(BUILD_PARTS)) -> dict:
    """The FMUs in ``folder``, each part (:data:`BUILD_PARTS`) built by the first worker that takes its lock:
    two workers build two parts side by side; then a worker waits only for the parts it ``needed`` (the one
    whose parts are done goes on to its tests while the other builds the rest). Returns ``{part: {model
    identifier: Path}}``."""
    from filelock import FileLock, Timeout
    from airsusp_fmu.export.build import build_all
    done = {}
    for wait in (0, -1):  # first take a part nobody builds yet, then wait for the needed ones
        for kind, part in BUILD_PARTS.items():
            if kind in done or (wait and kind not in needed):
                continue
            index = folder / f"{kind}.json"
            try:
                with FileLock(f"{folder}-{kind}.lock", timeout=wait):
                    if not index.is_file():
                        paths = build_all(folder, quiet=True, **part)
                        index.write_text(json.dumps({name: str(path) for name, path in paths.items()}))
            except Timeout:
                continue
            done[kind] = {name: Path(path) for name, path in json.loads(index.read_text()).items()}
    return done


@pytest.fixture(scope="session", autouse=True)
def engine_cache(tmp_path_factory):
    """The C stepping engine compiles into this run's temporary folder (one for all its workers), not into the
    user's cache folder: a test run leaves nothing in the user's home. ``AIRSUSP_FMU_CACHE`` set by the caller
    is kept."""
    if os.environ.get("AIRSUSP_FMU_CACHE"):
        yield os.environ["AIRSUSP_FMU_CACHE"]
        return
    base = tmp_path_factory.getbasetemp()
    folder = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "engine-cache"
    os.environ["AIRSUSP_FMU_CACHE"] = str(folder)
    yield str(folder)
    del os.environ["AIRSUSP_FMU_CACHE"]


@pytest.fixture
def no_c_compiler(tmp_path, monkeypatch):
    """A machine without a C compiler, as the C stepping engine sees it: ``$CC`` names no executable, an empty
    engine cache, nothing loaded yet."""
    from airsusp_fmu.host.engine import build
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setattr(build, "_LOADED", {})


@pytest.fixture(scope="session")
def fmu_paths(tmp_path_factory):
    if os.environ.get("PYTEST_XDIST_WORKER") is None:  # one process: build in this run's folder
        from airsusp_fmu.export.build import build_all
        return build_all(tmp_path_factory.mktemp("fmus"), quiet=True)
    return _shared_build(_shared_folder(tmp_path_factory), ("python", "native"))["python"]


def _shared_folder(tmp_path_factory) -> Path:
    # the parent of a worker's temporary folder is the run's, shared by all its workers
    return tmp_path_factory.getbasetemp().parent / f"fmus-{_build_key()}"


@pytest.fixture(scope="session")
def body_fmu(tmp_path_factory):
    """The SprungBody FMU (a mass driven by a force: no road inputs, not in ``FMU_NAMES``) of the pythonfmu kind,
    built once per test run with its native FMI 2.0 twin beside it (``native_path(body_fmu.parent,
    "SprungBody")``); under pytest-xdist the workers share it, as they share ``fmu_paths``."""
    from airsusp_fmu.export.build import build_all

    def build(folder):
        return build_all(folder, names=["SprungBody"], quiet=True, kind="all", fmi="2")["SprungBody"]
    if os.environ.get("PYTEST_XDIST_WORKER") is None:
        return build(tmp_path_factory.mktemp("body"))
    from filelock import FileLock
    folder = tmp_path_factory.getbasetemp().parent / f"body-{_build_key()}"
    index = folder / "body.json"
    with FileLock(f"{folder}.lock"):
        if not index.is_file():
            index.write_text(json.dumps(str(build(folder))))
    return Path(json.loads(index.read_text()))


@pytest.fixture(scope="session")
def fmu_dir(fmu_paths, tmp_path_factory):
    """The build folder, every part of it built (a test that names an FMU by kind and FMI version finds it)."""
    if os.environ.get("PYTEST_XDIST_WORKER") is not None:
        _shared_build(_shared_folder(tmp_path_factory))
    return next(iter(fmu_paths.values())).parent


@pytest.fixture(scope="session")
def fmi3_paths(fmu_dir):
    """``{model identifier: Path}`` of the FMUs of FMI 3.0 from the same build (``<fmu_dir>/fmi3/<Name>.fmu``)."""
    from airsusp_fmu.catalog import FMU_NAMES
    from airsusp_fmu.export.native3 import fmi3_path
    return {name: fmi3_path(fmu_dir, name) for name in FMU_NAMES}


@pytest.fixture(scope="session")
def staged_slaves(tmp_path_factory):
    from airsusp_fmu.export.build import stage
    folder = stage(tmp_path_factory.mktemp("staged"))
    sys.path.insert(0, str(folder))
    yield folder
    sys.path.remove(str(folder))
