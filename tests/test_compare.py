"""The comparison's cases and tables, without running an FMU."""
from __future__ import annotations

import csv
import io

import pytest

from airsusp_fmu.ride.compare import SUSPENSIONS, Comparison, RideRun, RoadSpec, cases, model_for
from airsusp_fmu.physics import ParameterError
from airsusp_fmu.ride.metrics import KEYS, RideMetrics

pytestmark = pytest.mark.closed_form

DESIGNS = {"BPR": ("BPRQuarterCar2.fmu", {"R": 2e7, "P_D0": 6e5}), "FAV": ("FAVQuarterCar2.fmu", {"R": 1e7}),
           "passive": ("PassiveQuarterCar2.fmu", {"zeta": 0.35})}


def test_cases_sweep_each_parameter_about_its_design_and_run_the_design_once():
    cs = cases(DESIGNS, factors=(0.5, 2.0))
    got = [(c.suspension, c.parameter, c.factor) for c in cs]
    assert got == [("BPR", "R", 0.5), ("BPR", "R", 1.0), ("BPR", "R", 2.0), ("BPR", "P_D0", 0.5),
                   ("BPR", "P_D0", 2.0), ("FAV", "R", 0.5), ("FAV", "R", 1.0), ("FAV", "R", 2.0),
                   ("passive", "zeta", 0.5), ("passive", "zeta", 1.0), ("passive", "zeta", 2.0)]
    bpr_pd0 = [c for c in cs if c.parameter == "P_D0"]
    assert [c.start_values for c in bpr_pd0] == [{"P_D0": 3e5}, {"P_D0": 1.2e6}]
    design = [c for c in cs if c.factor == 1.0]
    assert all(c.start_values == {} for c in design)  # the design is the FMU's own start values
    assert [c.value for c in design] == [2e7, 1e7, 0.35]


def test_bad_factors_are_named():
    with pytest.raises(ParameterError, match=r"(?s)factors\[0\] = -1.*factors\[1\] = nan"):
        cases(DESIGNS, factors=(-1.0, float("nan")))
    with pytest.raises(ParameterError, match="a non-empty list"):
        cases(DESIGNS, factors=())


def test_model_for_prefers_the_two_mass_car():
    bpr = SUSPENSIONS[0]
    assert model_for(bpr, ["BPRQuarterCar", "BPRQuarterCar2"]) == "BPRQuarterCar2"
    assert model_for(bpr, ["BPRQuarterCar"]) == "BPRQuarterCar"


def _comparison():
    cs = cases(DESIGNS, factors=(2.0,))
    runs = []
    for i, c in enumerate(cs):
        if c.suspension == "FAV" and c.factor == 2.0:
            runs.append(RideRun(c, None, "stroke = 0.11 m violates the rule: |stroke| <= h_S"))
        else:
            runs.append(RideRun(c, RideMetrics(1.0 + i, 2.0, 3.0, 0.1 * i, 0.01, 0.03, 0.0)))
    return Comparison(RoadSpec("C", 20.0, 200.0, 1), tuple(runs))


def test_tables_list_every_run_and_the_design_points():
    cmp_ = _comparison()
    rows = list(csv.DictReader(io.StringIO(cmp_.to_csv())))
    assert len(rows) == len(cmp_.runs) == 7
    assert list(rows[0]) == ["suspension", "model", "parameter", "factor", "value", *KEYS, "failure"]
    stopped = [r for r in rows if r["failure"]]
    assert len(stopped) == 1 and stopped[0]["a_w"] == "" and stopped[0]["suspension"] == "FAV"
    assert rows[0]["model"] == "BPRQuarterCar2"
    md = cmp_.to_markdown()
    design = md.split("### Design points")[1].split("###")[0]
    assert design.count("| BPR |") == 1 and design.count("| FAV |") == 1 and design.count("| passive |") == 1
    assert "stopped: stroke = 0.11 m" in md
    assert "class C road, 200 m at 20 m/s (10 s, seed 1)" in md


def test_curves_include_the_design_point_in_factor_order():
    cmp_ = _comparison()
    assert [r.case.factor for r in cmp_.curve("BPR", "P_D0")] == [1.0, 2.0]
    assert [r.case.parameter for r in cmp_.curve("BPR", "P_D0")] == ["R", "P_D0"]
    assert [r.case.factor for r in cmp_.curve("FAV", "R")] == [1.0, 2.0]


def test_figure_draws_road_holding_and_working_space():
    from airsusp_fmu.ride.plots import plot_comparison
    fig = plot_comparison(_comparison())
    axes = fig.get_axes()
    assert len(axes) == 2
    assert "tyre load" in axes[0].get_ylabel() and "stroke" in axes[1].get_ylabel()
    # one line per curve with at least one run (FAV's R curve keeps its design point)
    assert len(axes[0].get_legend().get_texts()) == 4


def test_compare_names_every_bad_setting_before_any_run():
    # one at a time before (the road's class hid its speed, the factors, jobs and kind), and a bad engine was
    # not refused at all: every run then failed on it
    from airsusp_fmu.ride.compare import compare
    with pytest.raises(ParameterError) as exc:
        compare(RoadSpec("Z", speed=-1.0), factors=[-1.0], jobs=0, kind="fortran", engine="fortran")
    assert [v.name for v in exc.value.violations] == ["class", "speed", "factors[0]", "jobs", "kind", "engine"]
    with pytest.raises(TypeError, match="compare takes a RoadSpec"):
        compare("C")


@pytest.mark.parametrize("kwargs,shown", [
    ({"factors": 2.0}, "factors = 2.0 violates the rule: a non-empty list of factors > 0"),
    ({"factors": "1,2"}, "factors = '1,2' violates the rule: a non-empty list of factors > 0"),
    ({"models": {"XYZ": "BPRQuarterCar2"}}, "models = 'XYZ' violates the rule: a suspension label: one of BPR, FAV, "
                                            "passive"),
    ({"models": {}}, "models = {} violates the rule: at least one of BPR, FAV, passive"),
    ({"models": ["BPR"]}, "models = ['BPR'] violates the rule: a mapping of suspension labels")])
def test_compare_refuses_factors_and_models_it_cannot_run(kwargs, shown):
    # one number as factors raised TypeError, a text was split into characters; a label that is no suspension
    # was left out without a word (a Comparison of no runs)
    from airsusp_fmu.ride.compare import compare
    with pytest.raises(ParameterError) as exc:
        compare(RoadSpec("C", 20.0, 20.0, 1), **kwargs)
    assert shown in str(exc.value)


def test_a_road_spec_at_no_speed_has_no_duration_but_a_named_rule():
    # length / speed raised ZeroDivisionError
    assert RoadSpec("C", 20.0, 200.0).duration == 10.0
    with pytest.raises(ParameterError, match=r"speed = 0 m/s violates the rule: finite and > 0"):
        RoadSpec("C", 0).duration
