"""Exceptions of the physics layer (standard library only).

Every rule a value breaks is reported with the variable's name, its value, its
unit and the rule, so a user (or an FMU log) can act on the message alone.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, List, Sequence


def format_number(v: Any) -> str:
    """A value as a message shows it: a float as given, or to 12 significant digits when its repr is long.

    ``0.01`` stays ``0.01``, the computed ``0.010000000000000002`` shows as ``0.01``;
    anything else (integers, booleans, strings, lists) is shown by ``repr``.
    """
    if isinstance(v, float) and math.isfinite(v):
        r = repr(v)
        return r if len(r) <= 12 else format(v, ".12g")
    return repr(v)


def numbers_and(numbers: Sequence[int]) -> str:
    """Numbers as a message lists them: ``[1, 2, 4]`` -> ``"1, 2 and 4"`` (lines, items, indices)."""
    words = [str(n) for n in numbers]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


@dataclass(frozen=True)
class Violation:
    """One broken rule: ``name = value unit`` breaks ``rule``."""

    name: str
    value: object
    unit: str
    rule: str

    def __str__(self) -> str:
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        return f"{self.name} = {format_number(self.value)}{unit} violates the rule: {self.rule}"


class AirsuspError(Exception):
    """Base class of every error raised by airsusp_fmu."""


class ParameterError(AirsuspError, ValueError):
    """One or more parameters break their rules.

    All problems are collected before raising; ``violations`` lists them.
    """

    def __init__(self, violations: Sequence[Violation], context: str = ""):
        self.violations: List[Violation] = list(violations)
        head = f"{context}: " if context else ""
        if len(self.violations) == 1:
            msg = head + str(self.violations[0])
        else:
            msg = head + f"{len(self.violations)} invalid parameters:\n" + "\n".join(
                f"  - {v}" for v in self.violations)
        super().__init__(msg)


class InputError(AirsuspError, ValueError):
    """An input (road, strut extension) is not finite or breaks its rule."""

    def __init__(self, violation: Violation):
        self.violation = violation
        super().__init__(str(violation))


class StrokeLimitError(InputError):
    """A cylinder's stroke left its semi-stroke [-h, h]: the piston hit its end stop."""


class IntegrationError(AirsuspError, RuntimeError):
    """The nonlinear integrator could not meet its tolerance (a smaller step may help)."""
