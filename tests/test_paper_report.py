"""report.md of the paper's figures states what each figure's CSV holds: its FMU points and its curves' names.

The report once said "12 FMU points per curve" for every figure, while Fig. 9 adds chi* to each curve (13)
and Fig. 10 measures three per lambda; and its "at" columns named curves as no CSV row does ("BPRStrut"
for the CSV's "BPRStrut FMU"). Here :func:`airsusp_fmu.paper.reproduce` runs on stand-in sweeps (each
task's closed form, no FMU), so the figures, CSVs and report are the real ones, made in seconds.
"""
from __future__ import annotations

import csv
from collections import Counter

import numpy as np
import pytest

import airsusp_fmu.paper.report as report
from airsusp_fmu.paper import FIGURES, reproduce
from airsusp_fmu.paper.figures import Curve
from airsusp_fmu.paper.report import FigureReport, write_curves
from airsusp_fmu.sweeps.result import SweepResult, closed_form_of

pytestmark = pytest.mark.closed_form

#: what each figure holds at points = 12: (FMU curves, points per curve); Fig. 9 adds chi* to its 12 chi,
#: Fig. 10 measures psi*/2, psi* and 2 psi* at each of four lambda
EXPECTED = {"4": (1, 12), "5": (1, 12), "7": (1, 12), "9": (4, 13), "10": (4, 3), "11": (3, 12), "12": (4, 12),
            "13": (3, 12)}


def _closed_form_sweeps(tasks, **_):
    """Each task's "measurement": its design's closed form, 1e-6 high (a deviation to report)."""
    out = []
    for t in tasks:
        f = np.sort(np.asarray(t.frequencies, dtype=float))
        assembly, output = ("strut", "F_dyn") if str(t.fmu).endswith("Strut") else ("quarter-car", "z")
        H = closed_form_of(t.start_values, assembly, output, 2 * np.pi * f)
        out.append(SweepResult(fmu=str(t.fmu), quantity="", unit="1", method="stepped", amplitude=t.amplitude,
                               frequency_hz=f, response=H * (1 + 1e-6), error_estimate=np.zeros(f.size),
                               analytic=H, label=t.label, output=output, assembly=assembly, params=t.start_values))
    return out


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(report, "run_sweeps", _closed_form_sweeps)
        mp.setattr(report, "resolve_fmu", lambda name, *a, **k: name)
        rep = reproduce(out, jobs=1, points=12, progress=False)
    return out, rep, (out / "report.md").read_text()


def _fmu_rows(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [r for r in rows if r["source"] == "fmu"]


def _table(text):
    """Figure number -> the cells of its row of the report's table."""
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ["):
            cells = [c.strip() for c in line.strip("|").split(" | ")]
            rows[cells[0].split("]")[0].lstrip("[")] = cells
    return rows


def test_the_report_states_each_figures_points_as_its_csv_holds_them(written):
    out, rep, text = written
    table = _table(text)
    assert sorted(table, key=int) == sorted(FIGURES, key=int)
    assert "12 FMU points per curve" not in text
    for number, (curves, per_curve) in EXPECTED.items():
        counts = Counter(r["curve"] for r in _fmu_rows(out / f"fig{number}.csv"))
        assert sorted(counts.values()) == [per_curve] * curves, number
        shown = f"{curves * per_curve} ({curves} curve{'s' if curves > 1 else ''} of {per_curve})"
        assert table[number][2] == shown, number
    fig9 = next(f for f in rep.figures if f.number == "9")
    assert (fig9.points, fig9.curve_points) == (52, (13, 13, 13, 13))


def test_the_report_names_curves_as_the_csv_does(written):
    out, _, text = written
    table = _table(text)
    for number in FIGURES:
        names = {r["curve"] for r in _fmu_rows(out / f"fig{number}.csv")}
        for at in (table[number][4], table[number][6]):      # the two "at" columns: "<curve>, <f> Hz"
            curve, _, hz = at.rpartition(", ")
            assert curve in names and hz.endswith(" Hz"), (number, at, names)
    assert table["5"][4].startswith("BPRStrut FMU, ") and table["7"][4].startswith("FAVStrut FMU, ")


def test_a_curve_is_named_as_its_csv_cell(tmp_path):
    # the CSV writes "BPR, 393 K (FMU)" as "BPR; 393 K (FMU)" (no comma in a cell): the report too
    c = Curve("BPR, 393 K (FMU)", "fmu", {"frequency_hz": np.array([1.0, 2.0]), "deviation": np.array([0.01, 0.02]),
                                          "phase_deviation_deg": np.array([0.5, 0.1])})
    r = FigureReport.from_curves("12", tmp_path / "f.png", tmp_path / "f.csv", [c])
    assert (r.max_deviation_at, r.max_phase_deviation_at) == ("BPR; 393 K (FMU), 2 Hz", "BPR; 393 K (FMU), 1 Hz")
    write_curves(tmp_path / "f.csv", [c])
    assert {row["curve"] for row in _fmu_rows(tmp_path / "f.csv")} == {"BPR; 393 K (FMU)"}
