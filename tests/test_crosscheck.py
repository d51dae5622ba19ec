"""The FMI Cross-Check tree: layout, files, the rules' epsilon band, importers' results, fmpy's validator.

One tree of every FMU of every kind is written once for the module (the importers found: fmpy, and
fmusim and the FMU Compliance Checker where present); fmpy's validator must report 0 problems on it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from airsusp_fmu.compliance import crosscheck as xc
from airsusp_fmu.catalog import FMU_NAMES
from airsusp_fmu.cli.check import main as cli_check
from fmu_kinds import KINDS
from tools import find, require_tool

pytestmark = pytest.mark.fmu


def _kind_paths(fmu_paths):
    out = {"python": dict(fmu_paths)}
    native = {n: Path(p).parent / "native" / f"{n}.fmu" for n, p in fmu_paths.items()}
    if all(p.is_file() for p in native.values()):
        out["native"] = native
    return out


@pytest.fixture(scope="module")
def tree(fmu_paths, tmp_path_factory):
    out = tmp_path_factory.mktemp("xc")
    fmus = _kind_paths(fmu_paths)
    # the FMI 2.0 co-simulation part (the Model Exchange and FMI 3.0 parts: test_driver_interfaces)
    lines = xc.cross_check(out, fmus, fmusim=find("fmusim"), fmucheck=find("fmuCheck"), parts=[("2.0", "cs")])
    return out, fmus, lines


def test_validator_reports_no_problem(tree):
    out, fmus, lines = tree
    n_fmus, n_results, problems = xc.validate(out)
    assert problems == []
    assert n_fmus == len(FMU_NAMES) * len(fmus)
    assert n_results == n_fmus * len(xc.importers(find("fmusim"), find("fmuCheck")))
    print(f"\ncross-check tree: {n_fmus} FMUs, {n_results} results, 0 problems")


def test_the_c_hosts_import_every_fmu(tree):
    require_tool("fmusim")
    require_tool("fmuCheck")
    out, fmus, _ = tree
    hosts = {p.name for p in (out / "results/2.0/cs/linux64").iterdir()}
    assert {"FMPy", "fmusim", "FMUComplianceChecker"} == hosts


def test_every_import_passes(tree):
    out, fmus, lines = tree
    failed = [line for ok, line in lines if not ok]
    assert not failed, failed
    print("\n" + "\n".join(line for _, line in lines))


@pytest.mark.parametrize("kind", KINDS)
def test_fmu_folders(tree, kind):
    out, fmus, _ = tree
    if kind not in fmus:
        pytest.skip("this build makes no native FMU")
    for name in FMU_NAMES:
        folder = out / "fmus/2.0/cs/linux64" / xc.TOOL_NAMES[kind] / "0.1.0" / name
        files = sorted(p.name for p in folder.iterdir())
        assert files == sorted([f"{name}.fmu", f"{name}_in.csv", f"{name}_ref.csv", f"{name}_ref.opt", "ReadMe.md"])
        assert (folder / f"{name}.fmu").read_bytes() == Path(fmus[kind][name]).read_bytes()
        opt = dict(line.split(", ") for line in (folder / f"{name}_ref.opt").read_text().splitlines())
        assert {k: float(v) for k, v in opt.items()} == {"StartTime": 0.0, "StopTime": 2.0, "StepSize": 1e-3,
                                                          "RelTol": 1e-9}
        names, rows = xc.read_csv(folder / f"{name}_in.csv")
        assert names == (["time", "u", "du"] if "QuarterCar" in name else ["time", "x", "dx"])
        assert rows.shape == (2001, 3)
        # the second column is the exact rate of the first: a central difference differs from it by at most
        # h/2 max|u''| where u'' jumps (the bump's edges), max|u''| = H/2 (2 pi V/L)^2 + A (2 pi f)^2,
        # and by h^2/6 max|u'''| = h^2/6 A (2 pi f)^3 past the bump
        t, u, du = rows.T
        mid = (u[2:] - u[:-2]) / (t[2:] - t[:-2])
        u2 = 0.02 / 2 * (2 * np.pi * 10 / 0.5) ** 2 + 0.005 * (2 * np.pi * 1.5) ** 2
        assert np.max(np.abs(mid - du[1:-1])) <= 1e-3 / 2 * u2
        smooth = (t[1:-1] > 0.3) & (t[1:-1] < 2.0)
        assert np.max(np.abs(mid - du[1:-1])[smooth]) <= 1e-6 / 6 * 0.005 * (2 * np.pi * 1.5) ** 3 * 1.01
        with open(folder / f"{name}_ref.csv") as f:
            assert f.readline().startswith('"time",')
        assert all(p.stat().st_size < 1e6 for p in folder.iterdir() if p.suffix != ".fmu")


def test_fmpy_result_equals_the_reference_to_reltol(tree):
    out, fmus, _ = tree
    import fmpy
    for kind in fmus:
        for name in FMU_NAMES:
            ref_names, ref = xc.read_csv(out / "fmus/2.0/cs/linux64" / xc.TOOL_NAMES[kind] / "0.1.0" / name
                                         / f"{name}_ref.csv")
            res = (out / "results/2.0/cs/linux64/FMPy" / fmpy.__version__ / xc.TOOL_NAMES[kind] / "0.1.0" / name)
            assert (res / "passed").is_file() and (res / "ReadMe.md").is_file()
            names, rows = xc.read_csv(res / f"{name}_out.csv")
            assert names == ref_names
            scale = np.max(np.abs(ref[:, 1:]), axis=0)
            assert np.all(np.max(np.abs(rows[:, 1:] - ref[:, 1:]), axis=0) <= 1e-9 * scale), (kind, name)


# --------------------------------------------------------------------------- the band
@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(30, 400), st.floats(0.0, 0.5), st.booleans())
def test_band_equals_the_cross_check_validation_band(seed, n, noise, repeat):
    """Our implementation of the band flags exactly the samples the Cross-Check's validation (fmpy's) flags."""
    from fmpy.cross_check import validate_signal
    rng = np.random.default_rng(seed)
    t_ref = np.unique(rng.uniform(0, 2, n))
    if repeat:  # an event: a repeated time with a jump
        t_ref = np.sort(np.append(t_ref, t_ref[len(t_ref) // 2]))
    y_ref = np.cumsum(rng.normal(size=t_ref.size))
    t = np.linspace(-0.1, 2.1, n + 7)
    y = np.interp(t, t_ref, y_ref) + noise * rng.normal(size=t.size) * np.ptp(y_ref)
    ours = xc.band_outliers(t, y, t_ref, y_ref, 0.0, 2.0)
    theirs = validate_signal(t, y, t_ref.copy(), y_ref, 0.0, 2.0)[3]
    assert np.array_equal(ours, theirs)


def test_compare_passes_within_and_fails_outside_the_band():
    t = np.linspace(0, 2, 2001)
    ref = np.column_stack([t, np.sin(3 * t), np.full_like(t, 5.0)])
    names = ["time", "a", "b"]
    assert xc.compare(names, ref.copy(), names, ref).passed
    shifted = ref.copy()
    shifted[:, 1] += 0.05 * 2  # 5 % of the range of sin: inside the 10 % band
    assert xc.compare(names, shifted, names, ref).passed
    shifted[:, 1] += 0.2 * 2  # now 25 % of the range: every sample outside
    cmp = xc.compare(names, shifted, names, ref)
    assert not cmp.passed and "of the samples of a outside the band" in cmp.problem
    const = ref.copy()
    const[:, 2] *= 1.2  # a constant signal's band is 10 % of its value
    assert not xc.compare(names, const, names, ref).passed
    assert "missing: b" in xc.compare(names[:2], ref[:, :2], names, ref).problem
    assert "spans" in xc.compare(names, ref[:1000], names, ref).problem


def test_a_wrong_importer_gets_no_passed_file(tree, tmp_path):
    out, fmus, _ = tree
    name = "FAVStrut"
    entry = out / "fmus/2.0/cs/linux64/airsusp-fmu/0.1.0" / name
    ref_names, ref = xc.read_csv(entry / f"{name}_ref.csv")

    def wrong(fmu, tool, in_csv, out_csv, work):  # the force of a stiffer strut: 30 % more
        rows = ref.copy()
        rows[:, 1:] *= 1.3
        xc.write_csv(out_csv, ref_names, rows)

    bad = xc.Importer("WrongTool", "1.0", wrong, "a deliberately wrong importer")
    ok, line = xc.write_result(tmp_path, bad, "python", entry, "0.1.0", ref_names, ref)
    folder = tmp_path / "results/2.0/cs/linux64/WrongTool/1.0/airsusp-fmu/0.1.0" / name
    assert not ok and "FAILED" in line
    assert not (folder / "passed").exists() and (folder / "failed").is_file()


# --------------------------------------------------------------------------- the command
def test_cli_cross_check(fmu_paths, tmp_path, monkeypatch, capsys):
    # one FMU instead of a rebuild of all: the command's own path, at a fraction of the time
    monkeypatch.setattr(xc, "build_kind", lambda kind, out: {"FAVStrut": fmu_paths["FAVStrut"]})
    monkeypatch.setattr(xc, "available_kinds", lambda: ("python",))
    assert cli_check(["cross-check", "--out", str(tmp_path / "tree"), "--quiet"]) == 0
    last = capsys.readouterr().out.splitlines()[-1]
    assert f"of {len(xc.importers())} imports passed; fmpy's validator: 0 problem(s)" in last


def test_cli_cross_check_usage_errors(tmp_path, capsys):
    f = tmp_path / "file.txt"
    f.write_text("x")
    assert cli_check(["cross-check", "--out", str(f)]) == 2
    assert "it is a file, not a folder" in capsys.readouterr().err
    assert cli_check(["cross-check"]) == 2


def test_cli_cross_check_with_relative_paths(fmu_paths, tmp_path, monkeypatch, capsys):
    # the hosts run in folders of their own: a relative --out (and FMU) must pass like an absolute one (before:
    # "Cannot open xc/fmus/..." from every fmusim and fmuCheck import, 8 of 24 passed)
    import shutil
    from airsusp_fmu.compliance.tools import find_tool
    shutil.copyfile(fmu_paths["FAVStrut"], tmp_path / "FAVStrut.fmu")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(xc, "build_kind", lambda kind, out: {"FAVStrut": Path("FAVStrut.fmu")})
    monkeypatch.setattr(xc, "available_kinds", lambda: ("python",))
    found = xc.importers()
    assert cli_check(["cross-check", "--out", "xc", "--quiet"]) == 0
    last = capsys.readouterr().out.splitlines()[-1]
    assert f"{len(found)} of {len(found)} imports passed; fmpy's validator: 0 problem(s)" in last
    results = tmp_path / "xc/results/2.0/cs/linux64"
    for tool, name in (("fmusim", "fmusim"), ("fmuCheck", "FMUComplianceChecker")):
        if find_tool(tool) is not None:
            assert name in [i.name for i in found]
            assert len(list((results / name).rglob("passed"))) == 1, name
