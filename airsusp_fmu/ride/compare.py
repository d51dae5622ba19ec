"""Ride comfort against road holding against working space: BPR, FAV and the passive reference on one road.

:func:`compare` runs the paper's BPR and FAV designs and the passive reference
quarter-car, as two-mass cars (sprung mass on a tyre) where the build
provides them, on one seeded ISO 8608 road, and sweeps each suspension's
damping element about its design value: the fluidic resistance ``R`` of BPR
and FAV, the damping ratio ``zeta`` of the passive car, and for the BPR also
the static damper pressure ``P_D0`` (a factor times the design value, the
design at factor 1). Each run gives the :class:`~airsusp_fmu.ride.metrics.RideMetrics`
of :func:`airsusp_fmu.ride.metrics.ride_metrics`; a run the FMU stops (a stroke past a
cylinder's end) is kept with its reason and no metrics.

:func:`~airsusp_fmu.ride.run.run_ride` (:mod:`.run`) is one run (the ``airsusp-fmu ride`` command).

Results first: :class:`Comparison` holds the runs and writes them as CSV and
Markdown text; :mod:`airsusp_fmu.ride.plots` draws the figure.

The runs are independent and alike, so they are shared among worker
processes (``jobs``; one process per CPU by default).
"""
from __future__ import annotations

import warnings

import csv
import io
import json
import re
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from ..host.settings import as_list, read_once, setting_violations
from ..physics.errors import AirsuspError, ParameterError, Violation
from ..physics.rules import integer_at_least, plain_number, raise_all, violation
from .metrics import KEYS, UNITS, RideMetrics, ShortRecordWarning, short_record
from .run import run_ride

__all__ = ["Suspension", "SUSPENSIONS", "RoadSpec", "RideCase", "RideRun", "Comparison", "compare",
           "cases", "model_for", "design_values", "DEFAULT_FACTORS"]

#: the factors on a swept parameter's design value (1: the design)
DEFAULT_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)


@dataclass(frozen=True)
class Suspension:
    """One suspension of the comparison: its two-mass FMU, its one-mass fallback and what is swept.

    Attributes
    ----------
    label : str
    two_mass, one_mass : str
        Model identifiers of the quarter-car FMUs with and without a tyre.
    sweeps : tuple of str
        Parameters swept about their design values (the first is the damping element).
    """

    label: str
    two_mass: str
    one_mass: str
    sweeps: Tuple[str, ...]


SUSPENSIONS: Tuple[Suspension, ...] = (
    Suspension("BPR", "BPRQuarterCar2", "BPRQuarterCar", ("R", "P_D0")),
    Suspension("FAV", "FAVQuarterCar2", "FAVQuarterCar", ("R",)),
    Suspension("passive", "PassiveQuarterCar2", "PassiveQuarterCar", ("zeta",)),
)


@dataclass(frozen=True)
class RoadSpec:
    """An ISO 8608 road (:class:`airsusp_fmu.host.roads.ISO8608Road`) as plain data: class, speed [m/s], length [m], seed."""

    road_class: str = "C"
    speed: float = 20.0
    length: float = 200.0
    seed: int = 1

    def road(self):
        from ..host.roads import ISO8608Road
        return ISO8608Road(self.road_class, self.speed, self.length, self.seed)

    @property
    def duration(self) -> float:
        """The time [s] to drive the road's length (a road whose settings break their rules: the road's
        ParameterError naming them)."""
        return self.road().duration

    def describe(self) -> str:
        return (f"ISO 8608 class {self.road_class} road, {self.length:g} m at {self.speed:g} m/s "
                f"({self.duration:g} s, seed {self.seed})")


@dataclass(frozen=True)
class RideCase:
    """One run: a suspension, its FMU (path or model identifier), the swept parameter and its value."""

    suspension: str
    fmu: str
    parameter: str
    factor: float
    value: float
    start_values: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class RideRun:
    """A case and its metrics (None when the FMU stopped the run: ``failure`` says why)."""

    case: RideCase
    metrics: Optional[RideMetrics]
    failure: str = ""


def model_for(suspension: Suspension, available: Sequence[str]) -> str:
    """The suspension's two-mass model identifier when ``available`` has it, else its one-mass one."""
    return suspension.two_mass if suspension.two_mass in available else suspension.one_mass


def _factor_problems(factors: Any) -> List[Optional[Violation]]:
    listed = as_list(factors)
    if not listed:
        return [Violation("factors", factors if listed is None else [], "1", "a non-empty list of factors > 0")]
    # numpy numbers as the Python numbers they hold, which the rule table checks
    return [violation(f"factors[{i}]", plain_number(f), "1", "positive")
            for i, f in enumerate(listed)]


def _factors(factors: Sequence[float]) -> Tuple[float, ...]:
    fs = tuple(factors)
    raise_all(_factor_problems(fs), "compare")
    return tuple(sorted(set(float(f) for f in fs) | {1.0}))


def cases(designs: Mapping[str, Tuple[str, Mapping[str, Any]]], factors: Sequence[float] = DEFAULT_FACTORS,
          base: Optional[Mapping[str, Mapping[str, Any]]] = None) -> List[RideCase]:
    """The runs of a comparison: per suspension the design, and each swept parameter at each factor.

    Parameters
    ----------
    designs : mapping
        ``{suspension label: (FMU path, the design's start values: the FMU's defaults and base)}``.
    factors : sequence of float [1]
        Multipliers of a swept parameter's design value (1 is always included, and run once).
    base : mapping, optional
        ``{suspension label: start values}`` every run of that suspension is given (a design file's),
        the swept parameter on top.
    """
    fs = _factors(factors)
    out: List[RideCase] = []
    for s in SUSPENSIONS:
        if s.label not in designs:
            continue
        path, defaults = designs[s.label]
        given = dict((base or {}).get(s.label, {}))
        for p in s.sweeps:
            design = float(defaults[p])
            for f in fs:
                if f == 1.0 and p != s.sweeps[0]:
                    continue  # the design point is run once, under the first swept parameter
                values = dict(given, **({p: f * design} if f != 1.0 else {}))
                out.append(RideCase(s.label, str(path), p, f, f * design, values))
    return out


def design_values(set_file, fmu) -> Dict[str, Any]:
    """The start values a set file gives one suspension FMU (checked against it).

    A design JSON (``airsusp-fmu design --json``) gives each architecture its entry, and a
    suspension without an entry (the passive reference) keeps its own design ({}); a
    ``NAME=VALUE`` file or a flat JSON object applies to every suspension.
    """
    from ..host.fmu import load_set_file
    from ..host.start_values import architecture_of
    entries = _design_entries(set_file)
    if entries is not None and architecture_of(fmu.name) not in entries:
        return {}
    return dict(fmu.check_start_values(load_set_file(set_file, fmu.name, fmu.variables)))


def _design_entries(set_file) -> Optional[List[str]]:
    """The architectures a design JSON has entries for; None for any other file (load_set_file reads it)."""
    from pathlib import Path
    try:
        data = json.loads(Path(set_file).read_text())
    except (OSError, ValueError):
        return None
    keys = [k for k, v in data.items() if k in ("BPR", "FAV", "Passive") and isinstance(v, dict)] \
        if isinstance(data, dict) else []
    return keys or None


# --------------------------------------------------------------------------- worker side
def _run_case(case: RideCase, road: RoadSpec, engine: Optional[str] = None,
              relative_tolerance: Optional[float] = None) -> RideRun:
    """One run in this process; the FMU is opened for it and closed after it. A road too short for the
    measures is :func:`compare`'s one warning, not each run's."""
    from ..host.fmu import FMU, FMUError
    with FMU(case.fmu, build=False) as fmu, warnings.catch_warnings():
        warnings.simplefilter("ignore", ShortRecordWarning)
        try:
            return RideRun(case, run_ride(fmu, road.road(), road.duration, case.start_values, engine=engine,
                                          relative_tolerance=relative_tolerance))
        except (FMUError, AirsuspError) as exc:  # the FMU stopped the run: kept, with its reason
            return RideRun(case, None, _reason(exc))


def _reason(exc: Exception) -> str:
    """Why a run stopped, on one line: an FMU's call, status and its own message; else the error's text."""
    from ..host.fmu import FMUError
    from ..sweeps.measure import failure_text
    text = failure_text(exc) if isinstance(exc, FMUError) else " ".join(str(exc).split())
    return text[:400]


def _run_all(todo: Sequence[RideCase], road: RoadSpec, workers: int, progress: bool,
             engine: Optional[str] = None, relative_tolerance: Optional[float] = None) -> List[RideRun]:
    """Every case, in this process (one worker) or in a process pool (``process_map``); results in the order of
    ``todo``."""
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), desc=f"ride runs ({min(workers, len(todo))} processes)", unit="run")
    out: List[Optional[RideRun]] = [None] * len(todo)
    try:
        if workers <= 1 or len(todo) <= 1:
            for i, c in enumerate(todo):
                out[i] = _run_case(c, road, engine, relative_tolerance)
                if bar is not None:
                    bar.update(1)
        else:
            from ..sweeps.batch import process_map
            out = process_map(_run_case, [(c, road, engine, relative_tolerance) for c in todo], workers, bar)
    finally:
        if bar is not None:
            bar.close()
    return [r for r in out if r is not None]


# --------------------------------------------------------------------------- the result
@dataclass(frozen=True)
class Comparison:
    """The runs of :func:`compare` on one road, with the tables they make."""

    road: RoadSpec
    runs: Tuple[RideRun, ...]

    def designs(self) -> List[RideRun]:
        """The design point of each suspension (factor 1)."""
        return [r for r in self.runs if r.case.factor == 1.0]

    def curve(self, suspension: str, parameter: str) -> List[RideRun]:
        """The runs of one trade-off curve, by factor (the design point included)."""
        rows = [r for r in self.runs if r.case.suspension == suspension
                and (r.case.parameter == parameter or r.case.factor == 1.0)]
        return sorted(rows, key=lambda r: r.case.factor)

    def failure_summary(self) -> str:
        """"" when every run has its metrics; else how many the FMU stopped and why (each rule broken, counted)."""
        stopped = [r for r in self.runs if r.metrics is None]
        if not stopped:
            return ""
        why = Counter(_broken_rule(r.failure) for r in stopped)
        return (f"{len(stopped)} of {len(self.runs)} runs stopped by the FMU: "
                + "; ".join(f"{n} x {text}" for text, n in why.most_common()))

    def rows(self) -> List[Dict[str, Any]]:
        """One flat record per run: the case, then the metrics (None where there are none)."""
        out = []
        for r in self.runs:
            c = r.case
            rec: Dict[str, Any] = {"suspension": c.suspension, "model": _model_name(c.fmu),
                                   "parameter": c.parameter, "factor": c.factor, "value": c.value}
            m = r.metrics.to_json() if r.metrics is not None else {k: None for k in KEYS}
            rec.update(m)
            rec["failure"] = r.failure
            out.append(rec)
        return out

    def to_csv(self) -> str:
        """All runs as CSV text (header: the record keys, metrics in SI units; empty for none; text cells
        without commas, :func:`~airsusp_fmu.host.tables.csv_text`)."""
        from ..host.tables import csv_text
        buf = io.StringIO()
        rows = self.rows()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for rec in rows:
            w.writerow({k: ("" if v is None else (f"{v:.8g}" if isinstance(v, float) else csv_text(v)))
                        for k, v in rec.items()})
        return buf.getvalue()

    def to_markdown(self) -> str:
        """The design points, then every run, as Markdown tables."""
        head = ["suspension", "model", "parameter", "factor", "value"] + list(KEYS)
        units = ["", "", "", "1", "SI"] + [UNITS[k] for k in KEYS]

        def table(rows):
            lines = ["| " + " | ".join(f"{h} [{u}]" if u else h for h, u in zip(head, units)) + " |",
                     "|" + "|".join("---" for _ in head) + "|"]
            for rec in rows:
                cells = [_cell(rec[h]) for h in head]
                if rec["failure"]:
                    cells[-1] += f" (stopped: {rec['failure'][:80]})"
                lines.append("| " + " | ".join(cells) + " |")
            return "\n".join(lines)
        rows = self.rows()
        return (f"Road: {self.road.describe()}.\n\n### Design points\n\n"
                + table([r for r in rows if r["factor"] == 1.0])
                + "\n\n### Every run (a swept parameter at a factor of its design value)\n\n" + table(rows) + "\n")


def _broken_rule(failure: str) -> str:
    """The rule a failure names (``|stroke| <= h_S = 0.1 m, ...``), else its first 120 characters."""
    found = re.search(r"violates the rule: (.+)$", failure)       # the FMU's message ends with the rule
    return found.group(1).strip() if found else failure[:120]


def _model_name(fmu: str) -> str:
    from pathlib import Path
    return Path(fmu).stem


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _models_problems(models: Optional[Mapping[str, str]]) -> List[Violation]:
    """The labels of ``models`` that are no suspension compare runs (their runs would be left out unsaid)."""
    if models is None:
        return []
    labels = [s.label for s in SUSPENSIONS]
    if not isinstance(models, Mapping):
        return [Violation("models", models, "", f"a mapping of suspension labels ({', '.join(labels)}) to a model "
                                                "identifier or .fmu path")]
    problems = [Violation("models", label, "", f"a suspension label: one of {', '.join(labels)}")
                for label in models if label not in labels]
    if not models:
        problems.append(Violation("models", {}, "", f"at least one of {', '.join(labels)}"))
    return problems


def _settings_problems(road: RoadSpec, factors: Any, jobs, kind: str, engine: Optional[str],
                       models: Optional[Mapping[str, str]] = None,
                       relative_tolerance: Optional[float] = None) -> List[Optional[Violation]]:
    """Every problem of :func:`compare`'s settings at once (None where there is none)."""
    from ..catalog import FMU_KINDS
    from ..host.engine import engine_violation
    if not isinstance(road, RoadSpec):
        raise TypeError(f"road = an object of type {type(road).__name__}: compare takes a RoadSpec (road_class, "
                        "speed [m/s], length [m], seed)")
    problems: List[Optional[Violation]] = []
    try:
        road.road()  # the road's own checks (class, speed, length, seed), every problem named
    except ParameterError as exc:
        problems += exc.violations
    problems += _factor_problems(factors)
    if jobs is not None:
        problems.append(violation("jobs", jobs, "", integer_at_least(1)))
    if kind not in FMU_KINDS:
        problems.append(Violation("kind", kind, "", f"one of {', '.join(FMU_KINDS)} (the kind a model identifier "
                                                    "means)"))
    problems += setting_violations({"relative_tolerance": relative_tolerance})
    return problems + [engine_violation(engine)] + _models_problems(models)


def compare(road: RoadSpec, fmu_dir=None, factors: Sequence[float] = DEFAULT_FACTORS, jobs: Optional[int] = None,
            progress: bool = False, models: Optional[Mapping[str, str]] = None, kind: str = "python",
            set_file=None, engine: Optional[str] = None, relative_tolerance: Optional[float] = None) -> Comparison:
    """Run the comparison on ``road``.

    Parameters
    ----------
    road : RoadSpec
    fmu_dir : path, optional
        Folder of built FMUs (default ``build/fmus``; missing FMUs are built there).
    factors : sequence of float [1]
        Multipliers of each swept parameter's design value.
    jobs : int, optional
        Worker processes (None: one per CPU; 1: in this process).
    progress : bool
        A progress bar over the runs (stderr).
    models : mapping, optional
        ``{suspension label: model identifier or .fmu path}`` instead of
        :func:`model_for` of the build's FMU names.
    kind : {"python", "native"}
        Which kind of the project's FMUs a model identifier means (:func:`~airsusp_fmu.host.locate.resolve_fmu`).
    set_file : path, optional
        The designs compared instead of the FMUs' own: a design JSON (``airsusp-fmu design --json``:
        BPR and FAV each get their entry; a suspension without one keeps its design), or a
        ``NAME=VALUE`` file for every suspension (:func:`design_values`). Each is swept about its values.
    engine : {"c", "python"} or None
        Where each run steps (:func:`airsusp_fmu.host.simulation.simulate`; default the C stepping
        engine where it builds, else Python).
    relative_tolerance : float [1], optional
        The nonlinear models' sub-step tolerance, given to every run's ``fmi2SetupExperiment``
        (:func:`~airsusp_fmu.ride.run.run_ride`); None: each FMU's own. The linearized models step exactly and ignore it.

    Returns
    -------
    Comparison
    """
    from ..catalog import FMU_NAMES
    from ..host.fmu import FMU, resolve_fmu
    factors = read_once(factors)                         # checked, then swept
    raise_all(_settings_problems(road, factors, jobs, kind, engine, models, relative_tolerance), "compare")
    factors = tuple(factors)
    chosen = dict(models) if models is not None else {s.label: model_for(s, FMU_NAMES) for s in SUSPENSIONS}
    designs, opened, base = {}, {}, {}
    try:
        for label, model in chosen.items():
            path = resolve_fmu(model, fmu_dir, kind=kind)
            fmu = opened[label] = FMU(path, build=False)
            base[label] = design_values(set_file, fmu) if set_file is not None else {}
            designs[label] = (str(path), dict(fmu.default_start_values(), **base[label]))
        todo = cases(designs, factors, base)
        for c in todo:  # a swept value the FMU would refuse is named before any run
            opened[c.suspension].check_start_values(c.start_values)
    finally:
        for fmu in opened.values():
            fmu.close()
    from ..sweeps.batch import available_cpus
    workers = jobs if jobs is not None else available_cpus()
    short = short_record(road.duration)
    if short is not None:
        warnings.warn(f"the {road.length:g} m road at {road.speed:g} m/s: {short}", ShortRecordWarning, stacklevel=2)
    return Comparison(road, tuple(_run_all(todo, road, workers, progress, engine, relative_tolerance)))
