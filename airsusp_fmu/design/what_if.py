"""What-if studies of Sections 4.2 and 5.3: heating, the damper pressure, a change of sprung mass.

Each study takes a parameter set (default: the paper's designs) and returns
the changed one; :func:`what_if_table` tabulates them with the Table 1
quantities and the actual peak of |H|, :func:`what_if_row_json` makes a row
JSON-ready.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Dict, List, Optional, Sequence, Tuple

from ..physics.errors import Violation, format_number
from ..physics.params import BPRParams, FAVParams
from ..physics.rules import Rule, greater_than, plain_number, rule, violation
from .inverse import table1_forward
from .response import peak_transmissibility
from .results import ParameterSetError, json_value, raise_requirements

__all__ = ["what_if_temperature", "what_if_damper_pressure", "what_if_mass", "what_if_table", "what_if_row_json",
           "TABLE_QUANTITIES"]


#: the parameter-set arguments of the studies and the type each takes
_PARAMETER_SETS = {"bpr": BPRParams, "fav": FAVParams}


def _parameter_sets(**given: Any) -> Tuple[Any, ...]:
    """The given ``bpr=``, ``fav=`` in order, None as the paper's design; any of another type is a
    :class:`ParameterSetError` (all listed at once) naming the argument, the type given and the type needed."""
    out, problems = [], []
    for name, value in given.items():
        cls = _PARAMETER_SETS[name]
        out.append(cls() if value is None else value)
        if value is not None and not isinstance(value, cls):
            what = type(value).__name__
            why = (f"the parameters of {what} belong to another architecture" if hasattr(value, "parameter_fields")
                   else f"a {what} is not a parameter set")
            problems.append(Violation(name, what, "", f"a {cls.__name__} ({why})"))
    if problems:
        raise ParameterSetError(problems, "what-if")
    return tuple(out)


def what_if_temperature(T: float = 393.0, bpr: Optional[BPRParams] = None,
                        fav: Optional[FAVParams] = None) -> Dict[str, Any]:
    """Section 5.3: both suspensions with their gas heated to ``T`` [K].

    - BPR: only the damper heats (its air dissipates the energy), at constant
      volume, so P_D0 -> P_D0 T / T_D0 and T_D0 -> T; the spring and the static
      height are unchanged.
    - FAV: the pressure is fixed by the load, so the heated gas expands; air is
      discharged to re-level to the static height: T_0 -> T, P_0, V_S0, V_A0 unchanged.

    R is kept (the paper's linear Eq. 9). Defaults are the paper's designs.

    Returns
    -------
    dict
        ``{"BPR": BPRParams, "FAV": FAVParams}``.
    """
    bpr, fav = _parameter_sets(bpr=bpr, fav=fav)
    T = plain_number(T)
    raise_requirements([violation("T", T, "K", "positive", note="an absolute temperature")], "what-if")
    raise_requirements([violation("T", T, "K", _temperature_rule(bpr))], "what-if")
    return {"BPR": bpr.replace(T_D0=float(T), P_D0=bpr.P_D0 * T / bpr.T_D0), "FAV": fav.replace(T_0=float(T))}


def _temperature_rule(bpr: BPRParams) -> Rule:
    """The rule on the temperature ``T`` [K] of :func:`what_if_temperature` for the design ``bpr``.

    The BPR damper heats at constant volume, P_D0 -> P_D0 T / T_D0, and that
    pressure must stay finite and above atmospheric (the rule on P_D0): the
    bound is T > T_D0 P_atm / P_D0, and the test is the one on P_D0 itself, so
    a T that passes always gives a valid damper. The FAV, re-levelled at the
    load's pressure, only needs T > 0. Nothing in the model (a perfect gas, R
    kept) bounds T from above.
    """
    bound = greater_than(bpr.T_D0 * bpr.P_atm / bpr.P_D0,
                         f"P_D0 * T / T_D0 finite and > P_atm: the BPR damper, heated at constant volume, stays above "
                         f"atmospheric; here P_D0 = {format_number(bpr.P_D0)} Pa, T_D0 = {format_number(bpr.T_D0)} K, "
                         f"P_atm = {format_number(bpr.P_atm)} Pa", unit="K")
    return dataclasses.replace(bound, test=lambda v, c: rule("gt_patm").holds(bpr.P_D0 * v / bpr.T_D0, bpr))


def what_if_damper_pressure(factor: float, bpr: Optional[BPRParams] = None) -> BPRParams:
    """Section 5.3, Fig. 13: BPR with its damper pressure P_D0 multiplied by ``factor`` [1].

    The damper's two chambers push on opposite faces of one piston, so its
    static force is zero whatever P_D0: the static height and levelling are
    unchanged. Only P_D0 changes (lambda - 1 scales with P_D0; omega_n and psi stay).
    """
    bpr, = _parameter_sets(bpr=bpr)
    factor = plain_number(factor)
    raise_requirements([violation("factor", factor, "1", "positive")], "what-if")
    floor = greater_than(bpr.P_atm / bpr.P_D0, f"P_D0 * factor finite and > P_atm: here P_D0 = "
                                               f"{format_number(bpr.P_D0)} Pa, P_atm = {format_number(bpr.P_atm)} Pa")
    # the test is the one on P_D0 itself, so a factor that passes always gives a valid damper (1e308 overflows it)
    floor = dataclasses.replace(floor, test=lambda v, c: rule("gt_patm").holds(bpr.P_D0 * v, bpr))
    raise_requirements([violation("factor", factor, "1", floor)], "what-if")
    return bpr.replace(P_D0=bpr.P_D0 * factor)


def what_if_mass(M: float, bpr: Optional[BPRParams] = None, fav: Optional[FAVParams] = None) -> Dict[str, Any]:
    """Section 4.2: a sprung-mass change with levelling, R and the volumes kept.

    - FAV: the pressure adapts to the load, P_0 = P_atm + M g / A_S.
    - BPR: both pressures scale together, P_S0 = P_atm + M g / A_S and
      P_D0 -> P_D0 P_S0' / P_S0 (absolute pressures in proportion, so lambda stays).

    lambda stays exactly; omega_n and psi move a little because the levelled
    absolute pressure is P_atm + M g / A_S, not proportional to M (the paper's
    "almost automatically").

    Returns
    -------
    dict
        ``{"BPR": BPRParams, "FAV": FAVParams}``.
    """
    bpr, fav = _parameter_sets(bpr=bpr, fav=fav)
    M = plain_number(M)
    raise_requirements([violation("M", M, "kg", "positive", note="the new sprung mass")], "what-if")
    raise_requirements([violation("M", M, "kg", _mass_rule(bpr, fav))], "what-if")
    return {"BPR": bpr.replace(M=float(M), **_levelled_bpr(bpr, M)), "FAV": fav.replace(M=float(M), P_0=_levelled(fav, M))}


def _levelled(p, M: float) -> float:
    """The levelled static pressure P_atm + M g / A_S [Pa] of design ``p`` carrying the sprung mass ``M`` [kg]."""
    return p.P_atm + M * p.g / p.A_S


def _levelled_bpr(bpr: BPRParams, M: float) -> Dict[str, float]:
    """BPR's pressures at the sprung mass ``M`` [kg]: P_S0 levelled, P_D0 in proportion to it [Pa]."""
    PS = _levelled(bpr, M)
    return {"P_S0": PS, "P_D0": bpr.P_D0 * PS / bpr.P_S0}


def _mass_rule(bpr: BPRParams, fav: FAVParams) -> Rule:
    """The rule on the sprung mass ``M`` [kg] of :func:`what_if_mass` for the designs ``bpr`` and ``fav``.

    Every pressure the study sets must pass the rule on P_S0, P_D0 and P_0
    (finite and above atmospheric). In exact arithmetic any M > 0 does; in
    floating point an M too small to move P_atm + M g / A_S leaves the spring at
    P_atm, and one too large makes a pressure infinite. The test is the one on
    those pressures themselves, so an M that passes always gives valid designs.
    """
    why = (f"the levelled spring pressure P_atm + M g / A_S and P_D0 in proportion to it stay finite and > P_atm; here P_atm = {format_number(bpr.P_atm)} Pa, g = {format_number(bpr.g)} "
           f"m/s^2, A_S = {format_number(bpr.A_S)} m^2 (BPR), {format_number(fav.A_S)} m^2 (FAV), P_S0 = "
           f"{format_number(bpr.P_S0)} Pa, P_D0 = {format_number(bpr.P_D0)} Pa")
    holds = rule("gt_patm").holds

    def test(M: float, _context: Any) -> bool:
        return (all(holds(P, bpr) for P in _levelled_bpr(bpr, M).values())
                and holds(_levelled(fav, M), fav))

    return dataclasses.replace(greater_than(0, why, unit="kg"), test=test)


#: the Table 1 quantities a what-if row reports
TABLE_QUANTITIES = ("omega_n", "psi", "lambda", "H_star", "H_peak", "omega_peak")


def _summary(p) -> Dict[str, float]:
    co = table1_forward(p)
    H_max, w_peak = peak_transmissibility(p)
    return {"omega_n": co["omega_n"], "psi": co["psi"], "lambda": co["lambda"], "H_star": co["H_star"],
            "H_peak": H_max, "omega_peak": w_peak}


def _changed(base, new) -> Dict[str, Tuple[Any, Any]]:
    a, b = base.as_dict(), new.as_dict()
    return {k: (a[k], b[k]) for k in a if a[k] != b[k]}


def what_if_table(bpr: Optional[BPRParams] = None, fav: Optional[FAVParams] = None, T: float = 393.0,
                  factors: Sequence[float] = (2.0, 0.5), M: Optional[float] = None) -> List[Dict[str, Any]]:
    """Rows of the what-if studies (Sections 4.2, 5.3): nominal, heated to ``T``, P_D0 x ``factors``, mass ``M``.

    Each row: ``case``, ``architecture``, ``params`` (the parameter set), the
    Table 1 quantities ``omega_n`` [rad/s], ``psi``, ``lambda``, ``H_star``
    (Eq. 32, the invariant point), ``H_peak`` and ``omega_peak`` [rad/s] (the
    actual maximum of |H|, above H* once psi is no longer psi*), ``changed``
    (parameter -> (nominal, new)) and ``constant`` (Table 1 quantities that
    stay within a relative 1e-9). ``M`` defaults to 1.5 times the nominal mass.
    """
    bpr, fav = _parameter_sets(bpr=bpr, fav=fav)
    M = 1.5 * bpr.M if M is None else M
    cases: List[Tuple[str, str, Any, Any]] = [("nominal", "BPR", bpr, bpr), ("nominal", "FAV", fav, fav)]
    hot = what_if_temperature(T, bpr, fav)
    cases += [(f"T = {T:g} K", "BPR", bpr, hot["BPR"]), (f"T = {T:g} K", "FAV", fav, hot["FAV"])]
    cases += [(f"P_D0 x {f:g}", "BPR", bpr, what_if_damper_pressure(f, bpr)) for f in factors]
    heavy = what_if_mass(M, bpr, fav)
    cases += [(f"M = {M:g} kg", "BPR", bpr, heavy["BPR"]), (f"M = {M:g} kg", "FAV", fav, heavy["FAV"])]
    nominal = {"BPR": _summary(bpr), "FAV": _summary(fav)}
    rows = []
    for case, arch, base, new in cases:
        s = nominal[arch] if new is base else _summary(new)
        ref = nominal[arch]
        const = [q for q in TABLE_QUANTITIES if abs(s[q] - ref[q]) <= 1e-9 * abs(ref[q])]
        rows.append(dict(case=case, architecture=arch, params=new, changed=_changed(base, new), constant=const, **s))
    return rows


def what_if_row_json(row: Dict[str, Any]) -> Dict[str, Any]:
    """A :func:`what_if_table` row, JSON-ready: numbers (non-finite as None), ``changed`` as
    ``{name: [nominal, new]}`` and ``parameters`` the row's real-valued parameters [SI]."""
    out = {k: (json_value(v) if isinstance(v, float) else v) for k, v in row.items() if k not in ("params", "changed")}
    out["changed"] = {k: [json_value(a), json_value(b)] for k, (a, b) in row["changed"].items()}
    out["parameters"] = {k: json_value(v) for k, v in row["params"].as_dict().items()
                         if isinstance(v, float) and not isinstance(v, bool)}
    return out
