"""Exceptions of the physics layer (standard library only).

Every rule a value breaks is reported with the variable's name, its value, its
unit and the rule, so a user (or an FMU log) can act on the message alone.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Sequence


@dataclass(frozen=True)
class Violation:
    """One broken rule: ``name = value unit`` breaks ``rule``."""

    name: str
    value: object
    unit: str
    rule: str

    def __str__(self) -> str:
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        return f"{self.name} = {self.value!r}{unit} violates the rule: {self.rule}"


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
