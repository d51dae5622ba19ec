"""The sprung body of a toolchain coupling: a mass on a strut force element, carrying its own road.

A vehicle toolchain couples a strut FMU (force element, input its extension)
to the body that owns the mass. :class:`SprungBody` is that body for one
corner: a mass ``M`` under gravity ``g``, pushed up by the total strut force
``F``, over a cosine bump road ``u(t)``. Its outputs are what the strut needs:
the extension ``x = z - u`` and its rate ``dx = v - du`` (the quarter-car's
stroke, Eq. 25 with the mass and the suspension in separate models).

Equation of motion (the dynamic equilibrium of Section 4 with the static
equilibrium F0 = M g, Eq. 15, written for the total force)::

    M z'' = F - M g,   z from static equilibrium, z > 0 up

Over a communication step [t_k, t_k + h] the force is the ramp
``F + dF (t - t_k)`` (``dF = 0``: the force held over the step, what a master
that connects only ``F`` gives), and the step is the closed form of that
motion, exact for any h.

Standard library only, like the rest of the physics.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

from .errors import InputError
from .params import BPRParams
from .rules import raise_all, violation

_GRAVITY = {f.name: f for f in dataclasses.fields(BPRParams)}["g"]


def _p(default: float, unit: str, description: str, rule: str = "positive", **extra) -> float:
    meta = {"unit": unit, "description": description, "rule": rule}
    meta.update(extra)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class SprungBodyParams:
    """A body of mass ``M`` [kg] under gravity ``g`` [m/s2], over a cosine bump road.

    Parameters
    ----------
    M : float [kg]
        Sprung mass carried by the strut (levelled when the strut's static force F0 = M g).
    g : float [m/s2]
        Gravitational acceleration.
    height, length : float [m]
        Bump height (0 for a flat road) and length along the road.
    speed : float [m/s]
        Speed at which the body crosses the bump.
    t0 : float [s]
        Time at which the wheel reaches the bump.
    """

    M: float = _p(500.0, "kg", "Sprung mass carried by the strut (levelled when the strut's F0 = M g)")
    height: float = _p(0.05, "m", "Height of the cosine bump of the road (0: a flat road)", "nonneg", display="mm")
    length: float = _p(0.5, "m", "Length of the cosine bump along the road", display="mm")
    speed: float = _p(10.0, "m/s", "Speed at which the body crosses the bump")
    t0: float = _p(0.5, "s", "Time at which the wheel reaches the bump", "nonneg")
    g: float = field(default=_GRAVITY.default, metadata=_GRAVITY.metadata)

    def __post_init__(self) -> None:
        # every field against its rule, all problems in one ParameterError
        raise_all((violation(f.name, getattr(self, f.name), f.metadata["unit"], f.metadata["rule"])
                   for f in dataclasses.fields(self)), type(self).__name__)


def cosine_bump(p: SprungBodyParams, t: float) -> tuple:
    """Road displacement u [m] and velocity du [m/s] at time ``t`` [s].

    ``u = height (1 - cos(2 pi tau)) / 2`` for tau = (t - t0) speed / length in [0, 1], else 0
    (the driver's ``roads.CosineBump``).
    """
    crossing = p.length / p.speed
    tau = (t - p.t0) / crossing
    if not 0.0 < tau < 1.0:
        return 0.0, 0.0
    return (p.height * 0.5 * (1.0 - math.cos(2.0 * math.pi * tau)),
            p.height * math.pi / crossing * math.sin(2.0 * math.pi * tau))


class SprungBody:
    """The body's motion: state z [m], v [m/s] from static equilibrium and the time t [s].

    Inputs are the total strut force ``F`` [N] and its rate ``dF`` [N/s] over the step.
    """

    input_names = ("F", "dF")
    input_units = ("N", "N/s")
    linearized = True  # the step is the closed form: exact for any step size

    def __init__(self, params: SprungBodyParams, rtol: Optional[float] = None):
        # rtol: taken as every assembly takes it, and unused (the step is the closed form, with no sub-steps)
        self.params = params
        self.M, self.g = params.M, params.g
        self.reset()

    def initial_state(self) -> List[float]:
        return [0.0, 0.0, 0.0]

    def reset(self) -> None:
        self.y = self.initial_state()
        self.h_try = 0.0

    def set_time(self, t: float) -> None:
        """Set the body's clock (the experiment's start time) [s]; the road is a function of it."""
        self.y[2] = float(t)

    def get_state(self) -> List[float]:
        return list(self.y) + [self.h_try]

    def set_state(self, s: Sequence[float]) -> None:
        s = [float(v) for v in s]
        if len(s) != 4:
            raise ValueError(f"state of length {len(s)}, expected 4")
        self.y, self.h_try = s[:3], s[3]

    def check_inputs(self, F: float, dF: float) -> None:
        """Raise :class:`InputError` for a non-finite force or force rate."""
        for name, value, unit in (("F", F, "N"), ("dF", dF, "N/s")):
            problem = violation(name, value, unit, "finite")
            if problem is not None:
                raise InputError(problem)

    def step(self, h: float, F: float, dF: float) -> None:
        """Advance over ``h`` [s] with the force ramp ``F + dF tau`` [N, N/s] (closed form).

        a(tau) = (F + dF tau) / M - g, so v gains a0 h + dF h^2 / (2 M) and z gains
        v h + a0 h^2 / 2 + dF h^3 / (6 M), with a0 = F / M - g.
        """
        problem = violation("communicationStepSize", h, "s", "positive")
        if problem is not None:
            raise InputError(problem)
        self.check_inputs(F, dF)
        z, v, t = self.y
        a0 = F / self.M - self.g
        j = dF / self.M
        self.y = [z + v * h + a0 * h * h / 2.0 + j * h ** 3 / 6.0, v + a0 * h + j * h * h / 2.0, t + h]

    def outputs(self, F: float, dF: float) -> Dict[str, float]:
        """Outputs [SI] at the current state for the force ``F`` [N].

        ``x = z - u`` and ``dx = v - du`` are the strut's extension and its rate (x > 0 extends it).
        """
        z, v, t = self.y
        u, du = cosine_bump(self.params, t)
        return {"x": z - u, "dx": v - du, "z": z, "v": v, "a": F / self.M - self.g, "u": u, "du": du}
