"""``airsusp-fmu check``: the contract checks for any FMU, on ours (all pass) and on broken copies (a check fails).

The broken copies are ours with an edited modelDescription: a max the FMU does not enforce (the min-max
check must catch the lie), and an exact-step claim for the nonlinear model (the step-cut check must catch
it). A file that is not an FMU is a usage error (exit 2).
"""
from __future__ import annotations

import json
import math
import re
import shutil
import zipfile

import pytest

from airsusp_fmu.compliance import check
from airsusp_fmu.cli.check import main as cli_check
from fmu_kinds import CASES, fmu_of
from tools import find

pytestmark = pytest.mark.fmu

ALL = ("fmpy-validate", "compliance-checker", "nan-inputs", "min-max", "state-round-trip", "step-cut", "reset",
       "many-instances")


def with_model_description(src, dest, edit):
    """A copy of the FMU ``src`` at ``dest`` whose modelDescription.xml is ``edit(text)``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                new = edit(data.decode())
                assert new != data.decode(), "the edit changed nothing"
                data = new.encode()
            zout.writestr(item, data)
    return dest


@pytest.mark.parametrize("kind,name", CASES)
def test_our_fmus_pass_every_check(fmu_paths, kind, name):
    fmucheck = find("fmuCheck")
    results = {r.name: r for r in check.run_checks(fmu_of(fmu_paths, kind, name), fmucheck=fmucheck)}
    assert tuple(results) == ALL
    failed = [r.line() for r in results.values() if r.status == "fail"]
    assert not failed, failed
    # our FMUs claim every capability, so only an absent tool may skip, and step-cut for a car whose tyre
    # lifts off (its modes switch within a step: it claims no exact steps)
    may_skip = {"compliance-checker"} | ({"step-cut"} if name.endswith("QuarterCar2") else set())
    skipped = [r.line() for r in results.values() if r.status == "skip"]
    assert all(r.name in may_skip for r in results.values() if r.status == "skip"), skipped
    if fmucheck is not None:
        assert results["compliance-checker"].status == "pass"
    if name.endswith("QuarterCar2"):
        assert results["step-cut"].status == "skip"
    elif name != "PassiveQuarterCar":           # the claim holds for the linearized model without end stops
        assert "linearized = true, end_stops = false" in results["step-cut"].detail


def test_a_max_the_fmu_does_not_enforce_fails_min_max(fmu_paths, tmp_path):
    # the pipe length L has no upper bound in the model; the copy declares max = 0.2 m
    def lie(text):
        return re.sub(r'(<ScalarVariable name="L" .*?<Real [^/]*?)(/>)', r'\1 max="0.2"\2', text, count=1,
                      flags=re.S)
    broken = with_model_description(fmu_paths["BPRQuarterCar"], tmp_path / "BPRQuarterCar.fmu", lie)
    result = check.check_min_max(check.load(broken))
    assert result.status == "fail"
    assert any(p.startswith("L = 1.2 ") and "returned fmi2OK, expected fmi2Error" in p for p in result.problems), \
        result.problems
    # the honest min bounds still refuse
    assert all(p.startswith("L = ") for p in result.problems)


def test_an_exact_step_claim_for_the_nonlinear_model_fails_step_cut(fmu_paths, tmp_path):
    def lie(text):
        return text.replace('<When variable="linearized" value="true"', '<When variable="linearized" value="false"')
    broken = with_model_description(fmu_paths["BPRQuarterCar"], tmp_path / "BPRQuarterCar.fmu", lie)
    info = check.load(broken)
    assert info.exact_steps.when == {"linearized": "false", "end_stops": "false"}
    result = check.check_step_cut(info)
    assert result.status == "fail", result.line()
    assert "claimed 1e-12" in result.detail


def test_step_cut_skips_without_a_claim(fmu_paths, tmp_path):
    def drop(text):
        return re.sub(r"<VendorAnnotations>.*?</VendorAnnotations>", "", text, flags=re.S)
    plain = with_model_description(fmu_paths["FAVStrut"], tmp_path / "FAVStrut.fmu", drop)
    result = check.check_step_cut(check.load(plain))
    assert result.status == "skip" and "claims no exact steps" in result.detail


def test_out_of_range_values():
    v = check.Variable("b", 0, "Real", "parameter", "fixed", 0.5, 0.0, 1.0)
    assert check.out_of_range_values(v) == [-1.0, 2.0]
    w = check.Variable("n", 1, "Integer", "parameter", "fixed", 2, 1, 3)
    assert check.out_of_range_values(w) == [0, 4]
    assert check.out_of_range_values(check.Variable("u", 2, "Real", "input", "continuous", 0.0, None, None)) == []


def test_excitation_stays_in_min_max_and_ramps_are_tangents(fmu_paths):
    info = check.load(fmu_paths["BPRStrut"])
    h = info.step
    for k in range(0, 80, 7):
        values = {v.name: x for v, x in check.excitation(info, k).items()}
        phase = 2 * math.pi * k / 40
        # x = 0.01 sin(2 pi k / 40), dx its derivative in time: 0.01 cos(.) 2 pi / (40 h)
        assert values["x"] == pytest.approx(0.01 * math.sin(phase), abs=1e-15)
        assert values["dx"] == pytest.approx(0.01 * math.cos(phase) * 2 * math.pi / (40 * h), rel=1e-12)


# --------------------------------------------------------------------------- the command
def test_cli_ours_exit_0_one_line_per_check(fmu_paths, capsys):
    assert cli_check(["check", str(fmu_paths["FAVQuarterCar"])]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(ALL) + 1
    assert [line.split()[1] for line in out[:-1]] == list(ALL)
    assert re.search(r": \d passed, 0 failed, \d skipped$", out[-1])


def test_cli_broken_exit_1_and_json(fmu_paths, tmp_path, capsys):
    def lie(text):
        return re.sub(r'(<ScalarVariable name="L" .*?<Real [^/]*?)(/>)', r'\1 max="0.2"\2', text, count=1,
                      flags=re.S)
    broken = with_model_description(fmu_paths["FAVQuarterCar"], tmp_path / "FAVQuarterCar.fmu", lie)
    assert cli_check(["check", str(broken), "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["passed"] is False
    status = {c["name"]: c["status"] for c in doc["checks"]}
    assert status["min-max"] == "fail"
    assert status["nan-inputs"] == "pass" and status["reset"] == "pass"
    out = tmp_path / "report.json"
    assert cli_check(["check", str(broken), "--json", str(out)]) == 1
    assert json.loads(out.read_text())["summary"] == doc["summary"]


def test_cli_not_an_fmu_is_a_usage_error(tmp_path, capsys):
    text = tmp_path / "road.csv"
    text.write_text("time,u\n0,0\n")
    assert cli_check(["check", str(text)]) == 2
    assert "not an FMU" in capsys.readouterr().err
    assert cli_check(["check", str(tmp_path / "missing.fmu")]) == 2
    empty_zip = tmp_path / "empty.fmu"
    zipfile.ZipFile(empty_zip, "w").close()
    assert cli_check(["check", str(empty_zip)]) == 2
    assert cli_check(["check"]) == 2
