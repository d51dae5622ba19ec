"""Requirements at the extremes of floating point: from a crash in the arithmetic to an error naming them.

Each requirement of the design tool has its own rule (finite and > 0, > P_atm,
> 1), but a value that passes it can still leave no design a double can hold:
a sprung mass of 1e-300 kg or a pressure of 1e300 Pa makes the spring area so
small that its square underflows to 0 and the spring volume divides by zero,
a sprung mass of 1e308 kg makes the area overflow. The procedure runs with numpy's floating
point errors raised (:func:`strict_arithmetic`), so such a value fails in the
arithmetic instead of flowing on as inf or NaN; :func:`unrepresentable_error`
then finds the requirements to blame and states the rule they break.
"""
from __future__ import annotations

import contextlib
import math
from typing import Any, Callable, Dict, Iterator, List, Mapping, Tuple

import numpy as np

from ..physics.errors import ParameterError, Violation, format_number
from .results import RequirementError

__all__ = ["UNREPRESENTABLE", "unrepresentable", "strict_arithmetic", "unrepresentable_error", "first_nan"]

#: the exception types that may be what the procedure's arithmetic raises at such a value
#: (:func:`unrepresentable` tells which are)
UNREPRESENTABLE = (ArithmeticError, ValueError)

#: how the messages of the plain ValueErrors Python's arithmetic raises begin: math's domain errors (from
#: Python 3.14 worded per function, "expected a nonnegative input, got -1.0"), a NaN made an integer
_ARITHMETIC_VALUE_ERRORS = ("math domain error", "expected a ", "cannot convert float NaN to integer")


def unrepresentable(exc: BaseException) -> bool:
    """Whether ``exc`` is what the procedure's arithmetic raises at a value no double can carry through it:
    ZeroDivisionError, OverflowError and numpy's FloatingPointError (ArithmeticError), a derived parameter set
    outside its rules (ParameterError), math's domain errors and a NaN made an integer. Any other ValueError is
    not (it is a defect, raised as it is), nor a RequirementError: that already names a requirement."""
    if isinstance(exc, RequirementError):
        return False
    if isinstance(exc, (ArithmeticError, ParameterError)):
        return True
    return type(exc) is ValueError and str(exc).startswith(_ARITHMETIC_VALUE_ERRORS)


@contextlib.contextmanager
def strict_arithmetic() -> Iterator[None]:
    """numpy's division by zero, overflow and invalid operations raise FloatingPointError (underflow to 0 stays:
    a tiny term beside a finite one is exact enough)."""
    with np.errstate(divide="raise", over="raise", invalid="raise", under="ignore"):
        yield


def first_nan(values: Mapping[str, Any]) -> Tuple[str, float] | None:
    """The first (name, value) of ``values`` that is a float NaN, else None (inf may mean "not reachable")."""
    for name, v in values.items():
        if isinstance(v, float) and math.isnan(v):
            return name, v
    return None


def _cause(exc: BaseException) -> str:
    """What failed, in words: a derived parameter's own violations, or the arithmetic and where it happened."""
    if isinstance(exc, ParameterError):
        return "; ".join(str(v) for v in exc.violations)
    tb, where, frame = exc.__traceback__, "", None
    while tb is not None:
        frame, tb = tb.tb_frame, tb.tb_next
        where = frame.f_code.co_name
    text = _WORDS.get(type(exc)) or str(exc) or type(exc).__name__
    zero = _zero_quantities(frame) if isinstance(exc, ZeroDivisionError) else []
    if zero:        # the quantities that became 0, so the message says which one underflowed, not only that one did
        text = f"a division by zero: {', '.join(f'{n} = 0.0' for n in zero)} (underflowed to 0)"
    return f"{text} in {where}" if where else text


def _zero_quantities(frame) -> List[str]:
    """The names of the float quantities that are 0.0 in ``frame`` (the function the division by zero was in):
    every requirement is > 0, so a quantity made from them that is 0 underflowed."""
    if frame is None:
        return []
    return [n for n, v in frame.f_locals.items() if type(v) is float and v == 0.0 and not n.startswith("_")]


#: Python's own words for these are "float division by zero" and "(34, 'Numerical result out of range')"
_WORDS = {ZeroDivisionError: "a division by zero (a quantity underflowed to 0)",
          OverflowError: "a quantity overflows the largest double"}


def unrepresentable_error(exc: BaseException, given: Mapping[str, float], units: Mapping[str, str],
                          defaults: Mapping[str, float],
                          fails: Callable[[Dict[str, float]], bool]) -> RequirementError:
    """The :class:`RequirementError` for a design that failed with ``exc`` at the requirements ``given``.

    ``defaults`` are the paper's requirements and ``fails(req)`` whether the procedure fails in the arithmetic
    at ``req``. The requirements blamed are those that differ from the defaults and fail alone (every other one
    at its default); when none does alone, all that differ are blamed together.
    """
    differ = [n for n in given if given[n] is not None and given[n] != defaults.get(n)]
    alone = [n for n in differ if fails({**defaults, n: given[n]})]
    blamed = alone or differ or list(given)
    cause = _cause(exc)

    def rule(name: str) -> str:
        others = [m for m in blamed if m != name] if not alone else []
        here = "".join(f", with {m} = {format_number(given[m])} {units.get(m, '')}".rstrip() for m in others)
        return (f"a value whose design a double can hold (at the limits of floating point a quantity underflows to "
                f"0 or overflows); here{here}: {cause}")

    return RequirementError([Violation(n, given[n], units.get(n, ""), rule(n)) for n in blamed])
