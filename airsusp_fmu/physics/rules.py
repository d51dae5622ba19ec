"""The rule table: one home for every value rule and its message text (standard library only).

A rule states what a value must be ("finite and > 0"); :func:`check` applies it
and raises a :class:`~.errors.ParameterError` naming the variable, its value, its
unit and the rule; :func:`violation` returns the broken rule instead, so callers
can collect every problem before raising. The physics dataclasses, the design
tool, the roads, the sweeps, the driver and the FMU slaves all use this table,
so a rule and its text live here only.

Rules are referred to by name (``"positive"``) or built with a factory for a
parametrised range (:func:`integer_at_least`, :func:`in_range`, ...).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Callable, Iterable, List, Optional, Union

from .constants import RESISTANCE_NAMES
from .errors import ParameterError, Violation, format_number


@dataclass(frozen=True)
class Rule:
    """One value rule.

    Attributes
    ----------
    name : str
        Key in :data:`RULES` (or a descriptive name for a parametrised rule).
    text : str
        The rule as a message states it, e.g. ``"finite and > 0"``.
    test : callable
        ``test(value, context) -> bool`` on a value already known to be of ``kind``
        (and finite, for ``"real"``); ``context`` is an object with attributes
        (a parameter dataclass) for rules that depend on other values, else None.
    kind : str
        ``"real"`` (finite int or float, not bool), ``"integer"`` (int, not bool) or ``"boolean"``.
    fmi_min, fmi_max : float or None
        Bounds an FMU declares for a variable under this rule (min/max attributes).
    c_test : str
        The test as a C expression in ``v`` (the value, a double) and ``p`` (the native FMU's
        parameter struct, for rules that depend on other values); the native FMUs' rule checks
        are generated from it, so a rule is written here only.
    """

    name: str
    text: str
    test: Callable[[Any, Any], bool]
    kind: str = "real"
    fmi_min: Optional[float] = None
    fmi_max: Optional[float] = None
    c_test: str = ""

    def holds(self, value: Any, context: Any = None) -> bool:
        """True when ``value`` satisfies this rule (type, finiteness and the test)."""
        if type(value) is float and self.kind == "real":  # every step size and fmi2SetReal value: the short way
            return math.isfinite(value) and self._passes(value, context)
        if self.kind == "boolean":
            return isinstance(value, bool) and bool(self.test(value, context))
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if self.kind == "integer":
            if isinstance(value, float):
                if not (math.isfinite(value) and value.is_integer()):
                    return False
        elif not math.isfinite(value):
            return False
        return self._passes(value, context)

    def _passes(self, value: Any, context: Any) -> bool:
        """The rule's own test on a value of its kind (a test that cannot take the value fails it)."""
        try:
            return bool(self.test(value, context))
        except (TypeError, ValueError, ArithmeticError, AttributeError):
            return False


def plain_number(value: Any) -> Any:
    """A number of another numeric type (numpy's float32, int64, bool_, a 0-d array) as the Python bool, int or
    float it equals; anything else as it is.

    The rule table checks Python numbers, and the physics computes with them: a float32 would carry its
    precision into every product it meets. Every value that reaches the table from outside goes through this.
    """
    if type(value) in (bool, int, float):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    item = getattr(value, "item", None)      # numpy's bool_ and 0-d arrays, without importing numpy here
    if callable(item) and getattr(value, "shape", None) == ():
        inner = item()
        return inner if type(inner) in (bool, int, float) else value
    return value


def _patm(context: Any) -> float:
    return getattr(context, "P_atm")


#: the named rules; field metadata of the physics dataclasses refers to these keys
RULES = {
    "finite": Rule("finite", "a finite number", lambda v, c: True, c_test="1"),
    "positive": Rule("positive", "finite and > 0", lambda v, c: v > 0.0, fmi_min=0.0, c_test="v > 0.0"),
    "nonneg": Rule("nonneg", "finite and >= 0", lambda v, c: v >= 0.0, fmi_min=0.0, c_test="v >= 0.0"),
    "gt_one": Rule("gt_one", "finite and > 1", lambda v, c: v > 1.0, fmi_min=1.0, c_test="v > 1.0"),
    # an ideal gas's c_p / c_v is 1 + 2 / f over its f >= 3 degrees of freedom: 5/3 for a monatomic gas, less with
    # more atoms; above it the gas laws give pressures without a physical gas (gamma = 1e10 made every output inf)
    "gas_gamma": Rule("gas_gamma", "finite and 1 < value <= 5/3 (an ideal gas: 5/3 monatomic, less for more atoms)",
                      lambda v, c: 1.0 < v <= 5.0 / 3.0, fmi_min=1.0, fmi_max=5.0 / 3.0,
                      c_test=f"v > 1.0 && v <= {5.0 / 3.0!r}"),
    "gt_patm": Rule("gt_patm", "finite and > P_atm (an absolute pressure above atmospheric)",
                    lambda v, c: v > _patm(c), fmi_min=0.0, c_test="v > p->P_atm"),
    "unit_interval": Rule("unit_interval", "finite and 0 <= b < 1", lambda v, c: 0.0 <= v < 1.0,
                          fmi_min=0.0, fmi_max=1.0, c_test="0.0 <= v && v < 1.0"),
    # the orifice's laminar region (its flow linear in the pressure difference) lies between b_lam and 1, inside
    # the subsonic one (b to 1): at b_lam = 1 it is empty and the law's infinite slope at zero pressure difference
    # is back; at b_lam <= b it would start in the choked region
    "laminar_ratio": Rule("laminar_ratio", "finite and b < value < 1 (the laminar region lies inside the subsonic "
                                           "one)", lambda v, c: getattr(c, "b") < v < 1.0, fmi_min=0.0, fmi_max=1.0,
                          c_test="v > p->b && v < 1.0"),
    "resistance": Rule("resistance", "one of 1 (linear R), 2 (laminar pipe), 3 (ISO 6358 orifice)",
                       lambda v, c: v in RESISTANCE_NAMES, kind="integer",
                       fmi_min=float(min(RESISTANCE_NAMES)), fmi_max=float(max(RESISTANCE_NAMES)),
                       c_test=" || ".join(f"v == {k}" for k in sorted(RESISTANCE_NAMES))),
    "bool": Rule("bool", "a Boolean", lambda v, c: True, kind="boolean", c_test="1"),
    # a coefficient a design derives from its parameters (physics.derived: Table 1's, the passive k and c, the tyre
    # terms): the model multiplies them together (a state matrix's entries in its exponential's squarings, a rate by
    # a rate in a Dormand-Prince stage), so each stays at most 1e150, and a product of two at most 1e300, inside
    # doubles (1.8e308). Finite alone let omega_D = 3.9e296 rad/s (mu = 1e-300 Pa.s) through, and every step then
    # failed; no physical value comes near (stiffnesses to 1e12 N/m, rates to 1e9 1/s)
    "derived": Rule("derived", "finite and 0 < value <= 1e+150 (a product of two stays finite)",
                    lambda v, c: 0.0 < v <= 1e150, fmi_min=0.0, fmi_max=1e150, c_test="v > 0.0 && v <= 1e150"),
    # a host's relative tolerance for the nonlinear models' sub-steps (fmi2SetupExperiment): tighter than 1e-12 the
    # error estimate of a step is its rounding, so the step control cannot meet it; looser than 1e-3 the sub-steps
    # leave errors above a stepped sine's settle tolerances and the orifice's flow (which amplifies a gas mass's
    # relative error about 1e4 times) errors of tens of percent
    "tolerance": Rule("tolerance", "finite and 1e-12 <= value <= 0.001 (a relative tolerance the nonlinear models' "
                                   "sub-steps meet in double precision)",
                      lambda v, c: 1e-12 <= v <= 1e-3, fmi_min=1e-12, fmi_max=1e-3, c_test="v >= 1e-12 && v <= 0.001"),
}

RuleLike = Union[str, Rule]


def rule(r: RuleLike) -> Rule:
    """The :class:`Rule` for a name in :data:`RULES` (or ``r`` itself)."""
    if isinstance(r, Rule):
        return r
    try:
        return RULES[r]
    except KeyError:
        raise KeyError(f"no rule named {r!r}; rules: {', '.join(RULES)}") from None


def integer_at_least(lo: int) -> Rule:
    """An integer >= ``lo``."""
    return Rule(f"integer >= {lo}", f"an integer >= {lo}", lambda v, c: v >= lo, kind="integer",
                fmi_min=float(lo), c_test=f"v >= {lo}")


def integer_in(lo: int, hi: int) -> Rule:
    """An integer in [``lo``, ``hi``]."""
    return Rule(f"integer in [{lo}, {hi}]", f"an integer from {lo} to {hi}", lambda v, c: lo <= v <= hi,
                kind="integer", fmi_min=float(lo), fmi_max=float(hi), c_test=f"{lo} <= v && v <= {hi}")


def in_range(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> Rule:
    """A finite number between ``lo`` and ``hi`` (each bound closed unless said open)."""
    lo_op, hi_op = ("<" if lo_open else "<="), ("<" if hi_open else "<=")
    text = f"finite and {format_number(lo)} {lo_op} value {hi_op} {format_number(hi)}"

    def test(v, c):
        return (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    c_test = f"v {'>' if lo_open else '>='} {float(lo)!r} && v {'<' if hi_open else '<='} {float(hi)!r}"
    return Rule(f"range {lo}..{hi}", text, test, fmi_min=lo, fmi_max=hi, c_test=c_test)


def at_least(lo: float, why: str = "") -> Rule:
    """A finite number >= ``lo`` (``why`` is added to the text in brackets)."""
    text = f"finite and >= {format_number(lo)}" + (f" ({why})" if why else "")
    return Rule(f">= {lo}", text, lambda v, c: v >= lo, fmi_min=lo, c_test=f"v >= {float(lo)!r}")


def greater_than(lo: float, why: str = "", unit: str = "") -> Rule:
    """A finite number > ``lo`` [``unit``] (``why`` is added to the text in brackets)."""
    text = (f"finite and > {format_number(lo)}" + (f" {unit}" if unit and unit != "1" else "")
            + (f" ({why})" if why else ""))
    return Rule(f"> {lo}", text, lambda v, c: v > lo, fmi_min=lo, c_test=f"v > {float(lo)!r}")


def violation(name: str, value: Any, unit: str, r: RuleLike, context: Any = None,
              note: str = "") -> Optional[Violation]:
    """The :class:`Violation` when ``value`` breaks rule ``r``, else None.

    ``note`` explains the rule for this variable and is added to its text in brackets:
    ``violation("mass", -1, "kg", "positive", note="the sprung mass on one wheel")``
    states ``mass = -1 kg violates the rule: finite and > 0 (the sprung mass on one wheel)``.
    """
    ru = rule(r)
    if ru.holds(value, context):
        return None
    return Violation(name, value, unit, ru.text + (f" ({note})" if note else ""))


def check(name: str, value: Any, unit: str, r: RuleLike, context: Any = None, note: str = "",
          where: str = "") -> Any:
    """Return ``value`` when it satisfies rule ``r``; else raise :class:`ParameterError` naming it.

    ``where`` is the context of the message (a function or FMU name).
    """
    v = violation(name, value, unit, r, context, note)
    if v is not None:
        raise ParameterError([v], where)
    return value


def raise_all(problems: Iterable[Optional[Violation]], where: str = "") -> None:
    """Raise one :class:`ParameterError` listing every non-None problem (nothing when all are None)."""
    found: List[Violation] = [p for p in problems if p is not None]
    if found:
        raise ParameterError(found, where)
