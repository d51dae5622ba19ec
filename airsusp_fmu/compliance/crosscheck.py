"""The FMI Cross-Check tree of every FMU: ``airsusp-fmu cross-check --out DIR``.

The layout is the FMI Cross-Check rules' (version 4.1, sections 9.1.4, 9.1.5,
9.2.3, 9.2.4)::

    DIR/fmus/2.0/cs/linux64/<exporting tool>/<version>/<model>/
        <model>.fmu  <model>_in.csv  <model>_ref.csv  <model>_ref.opt  ReadMe.md
    DIR/results/2.0/cs/linux64/<importing tool>/<its version>/<exporting tool>/<version>/<model>/
        <model>_out.csv  passed (only when it passed)  ReadMe.md

The two kinds of an FMU have the same model name, so each kind is its own
exporting tool: ``airsusp-fmu`` for the pythonfmu FMUs and ``airsusp-fmu-native``
for the native ones (a tool name is a free folder name to the rules and to
fmpy's validator; the platform folder must stay one of the rules' platforms).

Inputs (``_in.csv``): a cosine bump of 20 mm over 0.5 m at 10 m/s from 0.2 s on
top of a 5 mm sine at 1.5 Hz, sampled at every communication point (1 ms, 0 to
2 s) with its exact rate in the second input column (``u, du`` of a
quarter-car, ``x, dx`` of a strut). The reference (``_ref.csv``) is this
package's own driver (:class:`airsusp_fmu.host.fmu.FMU`) setting those rows at each
communication point. Each importer found runs the FMU with ``_in.csv``:
fmpy (always), fmusim and the FMU Compliance Checker (found as
:mod:`airsusp_fmu.compliance.tools` says: the option, ``AIRSUSP_FMUSIM`` /
``AIRSUSP_FMUCHECK``, then ``PATH``; a pythonfmu FMU gets libpython preloaded,
as every C host needs). Every FMU's archive is checked
(:func:`airsusp_fmu.host.archive.check_archive`) before anything is written or run,
and every path is made absolute first (the hosts run in folders of their own).

``passed`` is written where the output lies within the rules' epsilon band:
:func:`band_outliers` (the band the Cross-Check's own validation computes).
"""
from __future__ import annotations

import math
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..host.archive import check_archive
from .description import load
from .tools import find_tool, host_environment, run_fmucheck

FMI_VERSION, FMI_TYPE, PLATFORM = "2.0", "cs", "linux64"
#: exporting tool name of each kind of FMU in the tree (the FMI 3.0 FMUs are the native model's)
TOOL_NAMES = {"python": "airsusp-fmu", "native": "airsusp-fmu-native", "fmi3": "airsusp-fmu-native"}
#: the parts of the tree, (FMI version, interface), each kind's FMUs are written into where their
#: modelDescription declares the interface; the platform folder stays linux64, the one fmpy's validator accepts
PARTS = {"python": (("2.0", "cs"),), "native": (("2.0", "cs"), ("2.0", "me")),
         "fmi3": (("3.0", "cs"), ("3.0", "me"))}
#: the reference experiment [s] and the relative tolerance the results are held to
START, STOP, STEP, REL_TOL = 0.0, 2.0, 1e-3, 1e-9
#: the Compliance Checker's Model Exchange step [s], its results kept at the reference's STEP: its solver is
#: explicit Euler with the step it is given, and at the reference's 1 ms the two-mass cars' wheel (on a 230 kN/m
#: tyre) left 54-62 % of the samples of v and z outside the band (BPRQuarterCar2, FAVQuarterCar2), at 0.1 ms
#: 56 % of FAVQuarterCar2's E_diss; at 0.01 ms every output is inside
FMUCHECK_ME_STEP = 1e-5
#: the Cross-Check band: reference resampled on BAND_SAMPLES points, widened by BAND_WIDTH samples in time and by
#: BAND_HEIGHT of the reference's range in value; a signal fails with more than MAX_OUTLIERS of its samples outside
BAND_SAMPLES, BAND_WIDTH, BAND_HEIGHT, MAX_OUTLIERS = 1000, 21, 0.1, 0.1


class CrossCheckError(RuntimeError):
    """The tree could not be written (an FMU missing, a reference run failed)."""


# =========================================================================== inputs, reference
def input_table(input_names: Sequence[str]) -> np.ndarray:
    """Rows ``time, value, rate`` at every communication point of the reference experiment.

    value = bump + sine: a cosine bump of 20 mm over 0.5 m at 10 m/s from t = 0.2 s, plus 5 mm at 1.5 Hz;
    rate = its exact time derivative [m/s].
    """
    from ..host.roads import CosineBump, Sine
    if len(input_names) != 2:
        raise CrossCheckError(f"expected two inputs (value, rate), found {list(input_names)}")
    t = START + STEP * np.arange(int(round((STOP - START) / STEP)) + 1)
    bump, sine = CosineBump(height=0.02, length=0.5, speed=10.0, t0=0.2), Sine(0.005, 1.5)
    return np.column_stack([t, bump.u(t) + sine.u(t), bump.du(t) + sine.du(t)])


def write_csv(path: Path, names: Sequence[str], rows: np.ndarray) -> Path:
    """A Cross-Check CSV: quoted names, then numbers that read back to the same doubles."""
    with open(path, "w", newline="\n") as f:
        f.write(",".join(f'"{n}"' for n in names) + "\n")
        for row in np.asarray(rows, dtype=float).tolist():      # Python floats: repr is the shortest round trip
            f.write(",".join(map(repr, row)) + "\n")
    return path


def read_csv(path: Path) -> Tuple[List[str], np.ndarray]:
    with open(path) as f:
        names = [n.strip().strip('"') for n in f.readline().strip().split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return names, data


def reference(fmu_path: Path, inputs: np.ndarray, interface: str = "cs") -> Tuple[List[str], np.ndarray]:
    """``(names, rows)``: time and every Real output at each communication point, by this package's driver
    through ``interface`` (Model Exchange: fmpy's CVode, rtol 1e-10, the same ramp over each step)."""
    from ..host.fmu import FMU
    with FMU(fmu_path, build=False, interface=interface) as fmu:
        outs = [o for o in fmu.outputs if fmu.variables[o].type in ("Real", "Float64")]
        names_in = list(fmu.input_pair)
        fmu.initialize(start_time=START)
        # as the Cross-Check's importers do: the inputs at a communication point are set before the step
        # from it, the outputs read after the step to it (the first row: after the first inputs are set,
        # so an output with direct feedthrough, e.g. a damper force, sees them)
        fmu.set(dict(zip(names_in, inputs[0, 1:])))
        first = fmu.get(outs)
        rest = fmu.run_steps(START, STEP, inputs[:-1, 1:], names_in, outs)
    return ["time"] + outs, np.column_stack([inputs[:, 0], np.vstack([first, rest])])


# =========================================================================== the band
def band_outliers(t: np.ndarray, y: np.ndarray, t_ref: np.ndarray, y_ref: np.ndarray, t_start: float = START,
                  t_stop: float = STOP) -> np.ndarray:
    """Which samples of ``y(t)`` lie outside the Cross-Check's epsilon band around ``y_ref(t_ref)``.

    The band, as the Cross-Check's validation computes it: the reference (a repeated time keeps its first
    sample, an event's left limit) resampled linearly on BAND_SAMPLES equidistant times over
    [t_start, t_stop]; at each, the minimum and maximum over a window of BAND_WIDTH samples, minus and plus
    BAND_HEIGHT of the resampled reference's range (of its |value| when it is constant, 0.5 when it is
    constantly 0). Only samples with t_start <= t <= t_stop count.
    """
    from scipy.ndimage import maximum_filter1d, minimum_filter1d
    t_band = np.linspace(t_start, t_stop, BAND_SAMPLES)
    first = np.concatenate(([True], np.diff(t_ref) > 0))
    y_band = np.interp(t_band, t_ref[first], y_ref[first])
    lo, hi = float(np.min(y_band)), float(np.max(y_band))
    w = (hi - lo) * BAND_HEIGHT if hi > lo else (0.5 if lo == 0 else abs(lo) * BAND_HEIGHT)
    y_min = np.interp(t, t_band, minimum_filter1d(y_band, size=BAND_WIDTH) - w)
    y_max = np.interp(t, t_band, maximum_filter1d(y_band, size=BAND_WIDTH) + w)
    return ((y < y_min) | (y > y_max)) & (t >= t_start) & (t <= t_stop)


@dataclass
class Comparison:
    passed: bool
    problem: str
    max_relative: float  # largest |out - ref| / max |ref| over the outputs, at equal times


def compare(names: Sequence[str], rows: np.ndarray, ref_names: Sequence[str], ref: np.ndarray) -> Comparison:
    """The result against the reference by the Cross-Check rules: it spans [START, STOP], has every
    reference signal, and no signal has more than MAX_OUTLIERS of its samples outside the band."""
    if rows.shape[0] < 2:
        return Comparison(False, "fewer than two samples", math.inf)
    t, t_ref = rows[:, 0], ref[:, 0]
    if t[0] > START or t[-1] < STOP:
        return Comparison(False, f"the result spans [{t[0]:g}, {t[-1]:g}] s, not [{START:g}, {STOP:g}] s", math.inf)
    col = {n: i for i, n in enumerate(names)}
    missing = [n for n in ref_names[1:] if n not in col]
    if missing:
        return Comparison(False, f"signals missing: {', '.join(missing)}", math.inf)
    worst, problem = 0.0, ""
    for j, name in enumerate(ref_names[1:], start=1):
        y, y_ref = rows[:, col[name]], ref[:, j]
        share = float(np.mean(band_outliers(t, y, t_ref, y_ref)))
        if share > MAX_OUTLIERS and not problem:
            problem = f"{share:.0%} of the samples of {name} outside the band"
        if len(t) == len(t_ref) and np.allclose(t, t_ref, rtol=0.0, atol=1e-6 * STEP):  # printed times
            scale = max(float(np.max(np.abs(y_ref))), np.finfo(float).tiny)
            worst = max(worst, float(np.max(np.abs(y - y_ref))) / scale)
        else:
            worst = math.nan
    return Comparison(not problem, problem, worst)


# =========================================================================== importers
@dataclass
class Importer:
    """An importing tool: ``run(fmu, generation_tool, in_csv, out_csv, work)`` writes the tool's output CSV."""

    name: str
    version: str
    run: Callable[[Path, str, Path, Path, Path], None]
    note: str


def _fmpy(fmi_type: str) -> Callable:
    def run(fmu: Path, generation_tool: str, in_csv: Path, out_csv: Path, work: Path) -> None:
        _run_fmpy(fmu, in_csv, out_csv, fmi_type)
    return run


def _run_fmpy(fmu: Path, in_csv: Path, out_csv: Path, fmi_type: str = "cs") -> None:
    from fmpy import simulate_fmu
    from fmpy.util import read_csv as fmpy_read_csv
    extra = dict(fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-6) if fmi_type == "me" else \
        dict(fmi_type="CoSimulation")
    result = simulate_fmu(str(fmu), start_time=START, stop_time=STOP, output_interval=STEP,
                          input=fmpy_read_csv(str(in_csv)), **extra)
    names = list(result.dtype.names)
    write_csv(out_csv, names, np.column_stack([result[n] for n in names]))


def _subprocess(cmd: List[str], generation_tool: str, work: Path) -> str:
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=work,
                         env=host_environment(generation_tool))
    if res.returncode != 0:
        raise RuntimeError(f"{Path(cmd[0]).name} exit {res.returncode}: {(res.stdout + res.stderr).strip()[-500:]}")
    return res.stdout + res.stderr


def _fmusim(exe: str, fmi_type: str = "cs") -> Callable:
    solver = ["--solver", "cvode"] if fmi_type == "me" else []

    def run(fmu: Path, generation_tool: str, in_csv: Path, out_csv: Path, work: Path) -> None:
        _subprocess([exe, "--interface-type", fmi_type, *solver, "--start-time", repr(START), "--stop-time", repr(STOP),
                     "--output-interval", repr(STEP), "--input-file", str(in_csv), "--output-file", str(out_csv),
                     str(fmu)], generation_tool, work)
    return run


def _fmucheck(exe: str, fmi_type: str = "cs") -> Callable:
    step = FMUCHECK_ME_STEP if fmi_type == "me" else STEP
    def run(fmu: Path, generation_tool: str, in_csv: Path, out_csv: Path, work: Path) -> None:
        code, warnings, errors, text = run_fmucheck(load(fmu), exe, work, in_csv, STOP, step, fmi_type,
                                                    outputs=int(round((STOP - START) / STEP)))
        if code != 0 or warnings != 0 or errors != 0:
            raise RuntimeError(f"fmuCheck exit {code}, {warnings} warning(s), {errors} error(s)")
        shutil.copyfile(work / "fmucheck_out.csv", out_csv)
    return run


def _version(exe: str, flag: str, pattern: str) -> str:
    try:
        res = subprocess.run([exe, flag], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    m = re.search(pattern, res.stdout + res.stderr)
    return m.group(1) if m else "unknown"


def importers(fmusim: Optional[str] = None, fmucheck: Optional[str] = None,
              part: Tuple[str, str] = (FMI_VERSION, FMI_TYPE)) -> List[Importer]:
    """fmpy, and fmusim and the FMU Compliance Checker (FMI 2.0 only) where found, for a part of the tree."""
    import fmpy
    version, fmi_type = part
    how = ("fmpy.simulate_fmu(fmi_type='ModelExchange', solver='CVode', relative_tolerance=1e-6) with the "
           "input table (inputs set at each communication point)") if fmi_type == "me" else (
        "fmpy.simulate_fmu with the input table, output_interval = the step (inputs interpolated from the "
        "table at each point)")
    found = [Importer("FMPy", fmpy.__version__, _fmpy(fmi_type), how)]
    exe = find_tool("fmusim", fmusim, "--fmusim")
    if exe:
        found.append(Importer("fmusim", _version(exe, "--version", r"fmusim\s+(\S+)"), _fmusim(exe, fmi_type),
                              f"fmusim --interface-type {fmi_type}{' --solver cvode' * (fmi_type == 'me')} with "
                              f"--input-file (the Modelica Association's Reference-FMUs host)"))
    exe = find_tool("fmuCheck", fmucheck, "--fmucheck")
    if exe and version == "2.0":
        found.append(Importer("FMUComplianceChecker", _version(exe, "-v", r"checker\s+(\S+)"),
                              _fmucheck(exe, fmi_type), f"fmuCheck -l 3 -k {fmi_type} -s STOP -h "
                              f"{'STEP' if fmi_type == 'cs' else repr(FMUCHECK_ME_STEP)} -n "
                              f"{int(round((STOP - START) / STEP))} -i <model>_in.csv; passes only with 0 warnings "
                              f"and 0 errors"))
    return found


# =========================================================================== the tree
def fmu_folder(out: Path, kind: str, model: str, version: str, part: Tuple[str, str] = (FMI_VERSION, FMI_TYPE)
               ) -> Path:
    return Path(out) / "fmus" / part[0] / part[1] / PLATFORM / TOOL_NAMES[kind] / version / model


def result_folder(out: Path, importer: Importer, kind: str, model: str, version: str,
                  part: Tuple[str, str] = (FMI_VERSION, FMI_TYPE)) -> Path:
    return (Path(out) / "results" / part[0] / part[1] / PLATFORM / importer.name / importer.version
            / TOOL_NAMES[kind] / version / model)


_FMU_README = """# {model} ({kind})

Exported by {tool} {version}: {description}.

- Kind: {kind_text}
- `{model}_in.csv`: the inputs `{inputs}`: a cosine bump of 20 mm over 0.5 m at 10 m/s from t = 0.2 s
  plus a 5 mm sine at 1.5 Hz, and its exact rate, at every communication point.
- `{model}_ref.csv`: the reference, computed by {tool}'s own driver setting each row of the input file at
  its communication point and stepping {step:g} s from {start:g} s to {stop:g} s.
- `{model}_ref.opt`: StartTime, StopTime, StepSize, RelTol of that run (the RelTol is what an importer's
  output is held to when it uses the same steps; the Cross-Check band is wider).
- A host sets the inputs at each communication point; over a step the FMU reads the input as the ramp
  value + rate (t - t_k).
"""

_RESULT_README = """# {model} ({kind}) imported by {importer} {importer_version}

- How: {note}, from {start:g} s to {stop:g} s with a {step:g} s communication step.
- Result: {verdict}.
- Cross-Check band: {band}
- Largest deviation from `{model}_ref.csv` at equal times: {deviation} of each signal's largest magnitude
  (RelTol {rel_tol:g}).
"""

_KIND_TEXT = {"python": "pythonfmu (the model in Python; a C host preloads libpython)",
              "native": "native (the model in C; no requirement on the host)",
              "fmi3": "native FMI 3.0 (the model in C; no requirement on the host)"}


def write_fmu_entry(out: Path, kind: str, fmu: Path, version: str, part: Tuple[str, str] = (FMI_VERSION, FMI_TYPE)
                    ) -> Tuple[Path, List[str], np.ndarray]:
    """Write one FMU's folder in a part of the tree; returns it with the reference (names, rows)."""
    from fmpy import read_model_description
    out, fmu = Path(out).resolve(), Path(fmu).resolve()
    md = read_model_description(str(fmu))
    model = (md.coSimulation or md.modelExchange).modelIdentifier
    folder = fmu_folder(out, kind, model, version, part)
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(fmu, folder / f"{model}.fmu")
    inputs = [v.name for v in md.modelVariables if v.causality == "input" and v.type in ("Real", "Float64")]
    table = input_table(inputs)
    write_csv(folder / f"{model}_in.csv", ["time"] + inputs, table)
    names, rows = reference(fmu, table, part[1])
    write_csv(folder / f"{model}_ref.csv", names, rows)
    (folder / f"{model}_ref.opt").write_text(f"StartTime, {START!r}\nStopTime, {STOP!r}\nStepSize, {STEP!r}\n"
                                             f"RelTol, {REL_TOL!r}\n")
    (folder / "ReadMe.md").write_text(_FMU_README.format(
        model=model, kind=kind, tool=TOOL_NAMES[kind], version=version, kind_text=_KIND_TEXT[kind],
        description=read_model_description(str(fmu)).description or model, inputs=", ".join(inputs),
        start=START, stop=STOP, step=STEP))
    return folder, names, rows


def write_result(out: Path, importer: Importer, kind: str, fmu_entry: Path, version: str,
                 ref_names: Sequence[str], ref: np.ndarray, part: Tuple[str, str] = (FMI_VERSION, FMI_TYPE)
                 ) -> Tuple[bool, str]:
    """Run ``importer`` on one FMU of the tree and write its result folder; ``(passed, one line)``."""
    from fmpy import read_model_description
    out, fmu_entry = Path(out).resolve(), Path(fmu_entry).resolve()
    model = fmu_entry.name
    folder = result_folder(out, importer, kind, model, version, part)
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    out_csv = folder / f"{model}_out.csv"
    fmu = fmu_entry / f"{model}.fmu"
    with tempfile.TemporaryDirectory(prefix="airsusp_xc_") as tmp:
        try:
            importer.run(fmu, read_model_description(str(fmu)).generationTool or "", fmu_entry / f"{model}_in.csv", out_csv, Path(tmp))
            names, rows = read_csv(out_csv)
            cmp = compare(names, rows, ref_names, ref)
        except Exception as exc:  # a failed import is a result ("failed"), not a crash of the tree
            cmp = Comparison(False, f"{type(exc).__name__}: {exc}", math.inf)
    if cmp.passed:
        (folder / "passed").write_text("")
        # the rules keep only the reference's variables in an output file
        names, rows = read_csv(out_csv)
        write_csv(out_csv, ref_names, rows[:, [names.index(n) for n in ref_names]])
    else:
        (folder / "failed").write_text(cmp.problem + "\n")
    band = (f"the reference resampled on {BAND_SAMPLES} points, widened by {BAND_WIDTH} samples in time and "
            f"{BAND_HEIGHT:.0%} of its range in value; at most {MAX_OUTLIERS:.0%} of the samples may lie outside")
    deviation = f"{cmp.max_relative:.3g}" if math.isfinite(cmp.max_relative) else "not measured"
    (folder / "ReadMe.md").write_text(_RESULT_README.format(
        model=model, kind=kind, importer=importer.name, importer_version=importer.version, note=importer.note,
        start=START, stop=STOP, step=STEP, verdict="passed" if cmp.passed else f"failed ({cmp.problem})",
        band=band, deviation=deviation, rel_tol=REL_TOL))
    return cmp.passed, f"{importer.name} {importer.version}: FMI {part[0]} {part[1]} {kind} {model}: " + (
        f"passed (max deviation {deviation})" if cmp.passed else f"FAILED: {cmp.problem}")


def available_kinds() -> Tuple[str, ...]:
    """The kinds of FMU this package builds (``python``, and ``native`` and its FMI 3.0 twin ``fmi3`` where the
    native build exists)."""
    from ..export import build
    kinds = getattr(build, "KINDS", ("python",))
    found = tuple(k for k in ("python", "native") if k in kinds or k == "python")
    return found + ("fmi3",) * ("native" in found)


def build_kind(kind: str, out: Path) -> Dict[str, Path]:
    """Build every FMU of ``kind`` into ``out``: ``{model: path}``."""
    from ..export.build import build_all
    if kind == "python":
        return build_all(out, quiet=True) if "kind" not in build_all.__code__.co_varnames \
            else build_all(out, quiet=True, kind="python")
    if kind == "fmi3":
        from ..export.native3 import build_fmi3
        return build_fmi3(out, quiet=True)
    return build_all(out, quiet=True, kind=kind, fmi="2")


def cross_check(out: Path, fmus: Optional[Dict[str, Dict[str, Path]]] = None, fmusim: Optional[str] = None,
                fmucheck: Optional[str] = None, progress: Optional[Callable[[str], None]] = None,
                parts: Optional[Sequence[Tuple[str, str]]] = None) -> List[Tuple[bool, str]]:
    """Write the Cross-Check tree of ``fmus`` (``{kind: {model: path}}``; default: build every kind) into ``out``.

    Each FMU goes into every part of :data:`PARTS` for its kind that it declares (``parts``: only those).

    Returns one ``(passed, line)`` per importer and FMU.

    Raises
    ------
    airsusp_fmu.host.archive.UnsafeArchiveError
        An FMU's archive breaks a rule (checked for every FMU before anything is written or run).
    airsusp_fmu.compliance.tools.ToolNotFoundError
        ``fmusim`` or ``fmucheck`` (or its environment variable) names no executable file.
    """
    from .. import __version__
    out = Path(out).resolve()
    lines: List[Tuple[bool, str]] = []
    found = {(FMI_VERSION, FMI_TYPE): importers(fmusim, fmucheck)}
    with tempfile.TemporaryDirectory(prefix="airsusp_xc_build_") as tmp:
        if fmus is None:
            fmus = {kind: build_kind(kind, Path(tmp) / kind) for kind in available_kinds()}
        fmus = {kind: {model: Path(p).resolve() for model, p in paths.items()} for kind, paths in fmus.items()}
        for paths in fmus.values():
            for path in paths.values():
                check_archive(path)
        for kind, paths in fmus.items():
            for model, path in paths.items():
                for part in [p for p in _parts_of(kind, Path(path)) if parts is None or p in parts]:
                    entry, ref_names, ref = write_fmu_entry(out, kind, Path(path), __version__, part)
                    for importer in found.setdefault(part, importers(fmusim, fmucheck, part)):
                        lines.append(write_result(out, importer, kind, entry, __version__, ref_names, ref, part))
                        if progress:
                            progress(lines[-1][1])
    return lines


def _parts_of(kind: str, path: Path) -> List[Tuple[str, str]]:
    """The parts of the tree an FMU of ``kind`` goes into: those of :data:`PARTS` its modelDescription declares."""
    from fmpy import read_model_description
    md = read_model_description(str(path))
    have = {"cs": md.coSimulation is not None, "me": md.modelExchange is not None}
    return [p for p in PARTS.get(kind, ((FMI_VERSION, FMI_TYPE),)) if p[0] == md.fmiVersion and have[p[1]]]


def validate(out: Path) -> Tuple[int, int, List[str]]:
    """fmpy's validation of a Cross-Check tree: ``(FMU count, result count, problems)``."""
    from fmpy.cross_check.validate_vendor_repo import validate_repo
    return validate_repo(str(Path(out).resolve()))
