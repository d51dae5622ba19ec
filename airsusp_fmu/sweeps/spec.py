"""What a sweep measures on an FMU: the input pair, the output and its derivative output, the quantity and unit.

:func:`response_spec` is the one place that decides it (a quarter-car's ``z/u``, a
strut's ``F_dyn/x`` or ``K = -F_dyn/x``, any other Real output per unit input) and
:func:`output_violations` every reason an output cannot be swept: a sweep fits a
phasor to a Real output, so a name that is no output, a Boolean (``lift_off``) and
``stiffness`` off a strut's ``F_dyn`` are refused. :class:`MeasureSettings` holds the
numerical settings of a measurement (their ranges: :data:`airsusp_fmu.host.settings.SETTINGS`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

from ..host.instance import FMUInstance
from ..host.settings import DEFAULT_AMPLITUDE, DEFAULT_TOL
from ..host.simulation import road_inputs
from ..physics import Violation
from ..physics.rules import raise_all

__all__ = ["ResponseSpec", "MeasureSettings", "response_spec", "output_violations", "default_output", "steps_for",
           "STEPS_HERMITE", "STEPS_LINEAR", "RATE_READING_DERIVATIVES"]

#: steps per period with a derivative output (Hermite reconstruction) and without
STEPS_HERMITE = 64
STEPS_LINEAR = 256
#: the Boolean output of a two-mass car that is true while its tyre is off the road
LIFT_OFF = "lift_off"
#: output -> the output that is its time derivative
_DERIVATIVE = {"z": "v", "v": "a", "stroke": None}

#: the derivative outputs that may pass on the rate input at once, so that their samples jump at each step:
#: a body acceleration through a damper (c (du - v) / M). A velocity is a state and never does. The result
#: probes what they pass on and corrects the Hermite fit for it
#: (:func:`~airsusp_fmu.sweeps.phasors.hermite_fit_corrected`)
RATE_READING_DERIVATIVES = frozenset({"a"})


@dataclass(frozen=True)
class ResponseSpec:
    """What a sweep measures: input and rate names, the output, its derivative output, quantity and unit.

    ``sign`` is -1 for the dynamic stiffness K = -F_dyn/x of a strut, else 1. ``lift_off``: the Boolean
    output that says the tyre is off the road (a two-mass car's :data:`LIFT_OFF`), read at every step of a
    stepped sine, else None.
    """

    input: str
    rate: str
    output: str
    derivative: Optional[str]
    quantity: str
    unit: str
    sign: float = 1.0
    lift_off: Optional[str] = None

    @property
    def stepped_outputs(self) -> List[str]:
        """The outputs a stepped sine reads after each step: the output, its derivative, the lift-off flag."""
        return [self.output] + [n for n in (self.derivative, self.lift_off) if n]


@dataclass(frozen=True)
class MeasureSettings:
    """Numerical settings of a measurement (ranges: :data:`airsusp_fmu.host.settings.SETTINGS`).

    ``steps_per_period`` and ``max_periods`` None mean the method's default. ``extrapolate`` (stepped
    sine): also extrapolate each frequency's phasor sequence past its transient modes and stop when those
    limits settle (:func:`~airsusp_fmu.sweeps.phasors.settled`), so a lightly damped variant does not wait
    for its transient to decay. ``relative_tolerance`` [1]: given to the FMU's ``fmi2SetupExperiment`` at every
    initialization (its nonlinear sub-steps meet it); None, the FMU's default.
    """

    amplitude: float = DEFAULT_AMPLITUDE
    steps_per_period: Optional[int] = None
    tol: float = DEFAULT_TOL
    max_periods: Optional[int] = None
    min_periods: int = 3
    confirm: int = 2
    extrapolate: bool = False
    relative_tolerance: Optional[float] = None


def default_output(fmu: FMUInstance) -> str:
    """What a sweep measures unless told: ``z`` (quarter-car), ``F_dyn`` (strut), else the first Real output."""
    reals = _real_outputs(fmu)
    return {"quarter-car": "z", "strut": "F_dyn"}.get(fmu.assembly) or (reals[0] if reals else "")


def _real_outputs(fmu: FMUInstance) -> List[str]:
    return [o for o in fmu.outputs if fmu.variables[o].type in ("Real", "Float64")]


def output_violations(fmu: FMUInstance, output: str, stiffness: bool = False) -> List[Violation]:
    """Every reason ``output`` cannot be swept on ``fmu`` (empty when it can).

    A sweep fits a phasor to a Real output: a name that is no output, a Boolean
    (``lift_off``) or Integer output, and ``stiffness`` off a strut's ``F_dyn`` are refused.
    """
    reals = _real_outputs(fmu)
    problems = []
    if output not in fmu.outputs:
        problems.append(Violation("output", output, "", f"an output of {fmu.name} (its Real outputs: "
                                                         f"{', '.join(reals) or 'none'})"))
    elif output not in reals:
        problems.append(Violation("output", output, "", f"a Real output ({output} is a "
                                  f"{fmu.variables[output].type} output of {fmu.name}; its Real outputs: "
                                  f"{', '.join(reals) or 'none'})"))
    if stiffness and not (fmu.assembly == "strut" and output == "F_dyn"):
        problems.append(Violation("stiffness", True, "", f"only for a strut's F_dyn (here {fmu.name}, "
                                                         f"output {output})"))
    return problems


def response_spec(fmu: FMUInstance, output: Optional[str] = None, stiffness: bool = False) -> ResponseSpec:
    """What a sweep measures on ``fmu``: input, output, its derivative output, quantity name and unit.

    ``stiffness=True`` (a strut's ``F_dyn`` only) measures the dynamic stiffness K = -F_dyn/x,
    near 0 deg at low frequency: x > 0 extends the strut and an extension lowers its force,
    so F_dyn/x itself sits near -180 deg there.

    Raises
    ------
    UnsupportedFMUError
        The FMU has no displacement and rate inputs (:func:`~airsusp_fmu.host.simulation.road_inputs`).
    ParameterError
        Every problem of ``output`` and ``stiffness`` (:func:`output_violations`).
    """
    u, du = road_inputs(fmu)
    if output is None:
        output = default_output(fmu)
    raise_all(output_violations(fmu, output, stiffness), "sweep")
    deriv = _DERIVATIVE.get(output)
    deriv = deriv if deriv in fmu.outputs else None
    flag = LIFT_OFF if LIFT_OFF in fmu.outputs and fmu.variables[LIFT_OFF].type == "Boolean" else None
    if stiffness:
        return ResponseSpec(u, du, output, deriv, "dynamic stiffness K = -F_dyn/x", "N/m", -1.0, flag)
    if fmu.assembly == "quarter-car" and output == "z":
        return ResponseSpec(u, du, output, deriv, "transmissibility z/u", "1", lift_off=flag)
    if fmu.assembly == "strut" and output == "F_dyn":
        return ResponseSpec(u, du, output, deriv, "dynamic stiffness F_dyn/x", "N/m", lift_off=flag)
    uo, ui = fmu.unit(output), fmu.unit(u)
    unit = uo if ui in ("", "1") else (f"{uo}/{ui}" if uo != ui else "1")
    return ResponseSpec(u, du, output, deriv, f"{output}/{u}", unit, lift_off=flag)


def steps_for(spec: ResponseSpec) -> int:
    """Default steps per period: 64 with a derivative output (Hermite), 256 without."""
    return STEPS_HERMITE if spec.derivative else STEPS_LINEAR
