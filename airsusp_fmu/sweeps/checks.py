"""The checks of a batch of sweeps, all made in the calling process before any work is shipped.

:func:`check_batch` checks every task's settings, frequencies and output and the batch's own settings (``jobs``,
``errors``, ``engine``, ``client``) at once; :func:`checked_start_values` then every task's start values, one
:class:`VariantStartValueError` naming each bad variant (``variants[i]`` of
:func:`~airsusp_fmu.sweeps.batch.sweep_batch`, ``tasks[i]`` of :func:`~airsusp_fmu.sweeps.batch.run_sweeps`)
with its label and all its problems. A task is a :class:`~airsusp_fmu.sweeps.batch.SweepTask`.
"""
from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple

from ..host.engine import engine_violation
from ..host.instance import FMUInstance
from ..host.settings import frequency_list, setting_violations
from ..host.simulation import road_inputs, tolerance_violations
from ..host.start_values import CheckedStartValues, StartValueError, valid_names_note
from ..physics import Violation
from ..physics.rules import raise_all
from .measure import ERRORS, METHODS, default_output, multisine_problem, output_violations, response_spec, steps_for
from .processes import client_violation

__all__ = ["check_batch", "task_problems", "task_key", "checked_start_values", "variant_problems",
           "VariantStartValueError", "check_amplitudes", "NONLINEAR_AMPLITUDE_MIN"]

#: the smallest sweep amplitude [m] of a nonlinear model (linearized = false). Its states are the chambers' gas
#: masses, whose change in a sine of amplitude a is about a / (V0 / A) of themselves, so their rounding leaves
#: about 1e-17 m / a of the response: 9e-8 at 1e-9 m, 6e-6 at 1e-11 m, and at 1e-13 m 0.13 % (FAVStrut),
#: above the error estimate, which does not count rounding; at 1e-20 m the response came out 0, settled
NONLINEAR_AMPLITUDE_MIN = 1e-9


def task_problems(task, fmu: FMUInstance) -> List[Optional[Violation]]:
    """Every problem of a task's settings, frequencies and output (None where there is none)."""
    problems: List[Optional[Violation]] = list(setting_violations(
        {"amplitude": task.amplitude, "steps_per_period": task.steps_per_period, "tol": task.tol,
         "max_periods": task.max_periods}))
    problems += tolerance_violations(fmu, task.relative_tolerance)
    if task.method not in METHODS:
        problems.append(Violation("method", task.method, "", " or ".join(repr(m) for m in METHODS)))
    frequencies, bad = frequency_list(task.frequencies)
    problems += bad
    output = task.output if task.output is not None else default_output(fmu)
    problems += output_violations(fmu, output, task.stiffness)
    if task.method == "multisine" and not any(problems):   # its period must fit, known before any run
        steps = task.steps_per_period or steps_for(response_spec(fmu, task.output, task.stiffness))
        problems.append(multisine_problem(frequencies, int(steps)))
    return problems


def task_key(task, fmu: FMUInstance) -> tuple:
    """What :func:`task_problems` reads of a task, as its messages would show it (the variants of a batch share
    it: checked once; by repr and type, so that 1, 1.0 and True or 0.0 and -0.0 are checked each)."""
    settings = (task.amplitude, task.steps_per_period, task.tol, task.max_periods, task.method, task.output,
                task.stiffness, task.relative_tolerance)
    return (id(fmu), id(task.frequencies)) + tuple((type(v).__name__, repr(v)) for v in settings)


def check_batch(tasks: Sequence[Any], fmus: Sequence[FMUInstance], jobs, errors, engine=None,
                client=None) -> None:
    """Check every task and the batch's own settings (``jobs``, ``errors``, ``engine``, ``client``) at once: one
    ParameterError lists every problem.

    First each FMU must be one the driver can drive (its own error, naming what it needs).
    """
    for fmu in {id(f): f for f in fmus}.values():
        road_inputs(fmu)
    problems: List[Optional[Violation]] = list(setting_violations({"jobs": jobs}))
    if errors not in ERRORS:
        problems.append(Violation("errors", errors, "", " or ".join(repr(e) for e in ERRORS)))
    problems += [engine_violation(engine), client_violation(client)]
    checked = set()   # the tasks (and their frequencies) live through the batch: their ids are theirs
    for task, fmu in zip(tasks, fmus):
        key = task_key(task, fmu)
        if key in checked:
            continue
        checked.add(key)
        problems += [p for p in task_problems(task, fmu) if p is not None and p not in problems]
    names = sorted({f.name for f in fmus})
    raise_all(problems, f"sweep of {names[0]}" if len(names) == 1 else "sweep")


def amplitude_violation(amplitude: float, fmu: FMUInstance, values: Any) -> Optional[Violation]:
    """The Violation of a sweep ``amplitude`` [m] too small for the nonlinear model the start ``values`` give
    (:data:`NONLINEAR_AMPLITUDE_MIN`), else None (a linearized model, an FMU of no architecture of this package)."""
    if not (isinstance(amplitude, (int, float)) and amplitude < NONLINEAR_AMPLITUDE_MIN):
        return None
    params = fmu.params(values)
    if params is None or getattr(params, "linearized", True):
        return None
    return Violation("amplitude", amplitude, "m", f"at least {NONLINEAR_AMPLITUDE_MIN:g} m for the nonlinear model "
                     "(linearized = false), whose gas masses' rounding would leave more than 1e-7 of a smaller "
                     "response; the linearized model (linearized = true) is its small-amplitude limit")


def check_amplitudes(tasks: Sequence[Any], fmus: Sequence[FMUInstance], values: Sequence[Any]) -> None:
    """Every task's amplitude against the model its checked start ``values`` give (:func:`amplitude_violation`):
    one ParameterError lists every problem."""
    problems: List[Optional[Violation]] = []
    for task, fmu, v in zip(tasks, fmus, values):
        p = amplitude_violation(task.amplitude, fmu, v)
        if p is not None and p not in problems:
            problems.append(p)
    names = sorted({f.name for f in fmus})
    raise_all(problems, f"sweep of {names[0]}" if len(names) == 1 else "sweep")


class VariantStartValueError(StartValueError):
    """The start values of one or more variants of a batch (or tasks of
    :func:`~airsusp_fmu.sweeps.batch.run_sweeps`) are bad.

    Every variant is checked before any sweep runs; the message lists each bad one by its index (and its
    label, when it has one) with every problem it has. ``by_variant`` maps each bad variant's name
    (``"variants[1]"``, ``"tasks[2]"``) to its problems (:class:`~airsusp_fmu.physics.Violation`, named by the
    variable alone).
    """

    def __init__(self, by_variant: Dict[str, List[Violation]], total: int, what: str, fmu: str,
                 valid: Sequence[str] = ()):
        self.by_variant = dict(by_variant)
        flat = [Violation(f"{owner}: {v.name}" if v.name != owner else owner, v.value, v.unit, v.rule)
                for owner, problems in self.by_variant.items() for v in problems]
        super().__init__(flat, fmu, valid)
        k, one = len(self.by_variant), what[:-1]
        head = (f"start values of {fmu}: {k} of {total} {one if total == 1 else what} "
                f"{'is' if k == 1 else 'are'} invalid (every {one} is checked before any sweep runs):\n")
        self.args = (head + "\n".join(f"  - {v}" for v in flat) + valid_names_note(flat, self.valid),)


def variant_problems(fmu: FMUInstance, values: Any) -> Tuple[Optional[CheckedStartValues], List[Violation]]:
    """``(checked values, [])`` or ``(None, every problem)`` of one variant's start values; a value that is no
    start values at all (a text, a number) is a Violation named ``""``, which its caller names by the variant."""
    if values is None:
        return CheckedStartValues(model=fmu.name), []
    try:
        return fmu.check_start_values(values), []
    except StartValueError as exc:
        return None, list(exc.violations)
    except TypeError:       # not a mapping nor a parameter dataclass
        shown = values if len(repr(values)) <= 60 else f"an object of type {type(values).__name__}"
        return None, [Violation("", shown, "", "a mapping of start values (name -> value) or a parameter "
                                "dataclass of the FMU's architecture")]


def checked_start_values(tasks: Sequence[Any], fmus: Sequence[FMUInstance], owners: Optional[Sequence[str]] = None,
                         labels: Optional[Sequence[str]] = None, what: str = "tasks") -> List[CheckedStartValues]:
    """Every task's start values checked, all before any run: one :class:`VariantStartValueError` names every
    bad one by its owner (``owners[i]``, the variant task ``i`` comes from; default ``tasks[i]``), with its label.

    One task alone (:func:`~airsusp_fmu.sweeps.sweep.sweep`) raises its own error as it is.
    """
    if owners is None:
        if len(tasks) == 1:
            fmu, values = fmus[0], tasks[0].start_values
            return [fmu.check_start_values(values) if values is not None else CheckedStartValues(model=fmu.name)]
        owners, labels = [f"tasks[{i}]" for i in range(len(tasks))], [t.label for t in tasks]
    cache: Dict[tuple, Tuple[Optional[CheckedStartValues], List[Violation]]] = {}
    bad: Dict[str, List[Violation]] = {}
    out = []
    for i, (task, fmu) in enumerate(zip(tasks, fmus)):
        key = (id(fmu), id(task.start_values))      # a variant's tasks (one per amplitude) share one check
        if key not in cache:
            cache[key] = variant_problems(fmu, task.start_values)
        checked, problems = cache[key]
        if problems:
            name = owners[i] + (f" ({labels[i]!r})" if labels and labels[i] else "")
            bad.setdefault(name, [Violation(v.name or name, v.value, v.unit, v.rule) for v in problems])
        out.append(checked)
    if bad:
        names = sorted({f.name for f in fmus})
        valid = ([n for n, v in fmus[0].variables.items() if v.causality in ("parameter", "input")]
                 if len(names) == 1 else ())
        raise VariantStartValueError(bad, len(set(owners)), what, ", ".join(names), valid)
    return out
