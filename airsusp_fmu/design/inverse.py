"""Table 1 both ways: the Table 1 quantities of a parameter set, and parameter sets from them.

The forward map is the physics core's (:func:`~airsusp_fmu.physics.bpr_coefficients`,
:func:`~airsusp_fmu.physics.fav_coefficients`) plus the invariant point of
Eq. 32-33; the inverse solves Table 1 for the physical parameters given
omega_n, psi, lambda and the free choices (mass, pressures, temperature, strokes).
"""
from __future__ import annotations

from typing import Dict, List, Mapping, Optional, Sequence, Tuple

from ..physics import constants as c
from ..physics.errors import Violation
from ..physics.params import BPRParams, FAVParams
from ..physics.rules import plain_number, violation
from ..physics.table1 import bpr_coefficients, chi_star, fav_coefficients, h_star, psi_star
from .results import RequirementError, raise_requirements

__all__ = ["GAS_DEFAULTS", "GAS_RULES", "gas_constants", "gas_problems", "table1_forward", "bpr_from_table1",
           "fav_from_table1"]

#: gas and gravity constants ``design(**gas)`` accepts, with their defaults [SI]
GAS_DEFAULTS: Dict[str, float] = {"gamma": c.GAMMA, "R_g": c.R_G, "P_atm": c.P_ATM, "g": c.G_ACC}
#: unit and rule of each gas constant (the rule table's names)
GAS_RULES: Dict[str, tuple] = {"gamma": ("1", "gas_gamma"), "R_g": ("J/(kg.K)", "positive"),
                               "P_atm": ("Pa", "positive"), "g": ("m/s2", "positive")}


def gas_constants(gas: Mapping[str, float]) -> Dict[str, float]:
    """The gas and gravity constants: :data:`GAS_DEFAULTS` updated by ``gas``, each checked by its rule.

    Raises
    ------
    RequirementError
        An unknown name (the message lists the valid ones) or a value that breaks its rule (all listed).
    """
    out, problems = gas_problems(gas)
    raise_requirements(problems)
    return out


def gas_problems(gas: Mapping[str, float], requirements: Sequence[str] = ()) -> Tuple[Dict[str, float],
                                                                                      List[Violation]]:
    """The gas and gravity constants of ``gas`` and every problem with them, for a caller that names them with
    its other problems in one error.

    Parameters
    ----------
    gas : mapping
        Name -> value [SI] of the constants given (the keyword arguments a function took as ``**gas``).
    requirements : sequence of str
        The caller's other requirement names: a name in ``gas`` that is no gas constant is an unknown
        requirement, and the message lists these and the gas constants as the valid ones.

    Returns
    -------
    (dict, list of Violation)
        :data:`GAS_DEFAULTS` updated by the valid values of ``gas`` (a refused one stays at its default, so the
        caller can check its other requirements against it), and the problems: each unknown name, then each
        value that breaks its rule.
    """
    valid = ", ".join([*requirements, *GAS_DEFAULTS])
    what = "requirement" if requirements else "gas constant"
    problems = [Violation(n, gas[n], "", f"a {what}'s name ({n} is an unknown {what}); valid {what}s: {valid}")
                for n in sorted(set(gas) - set(GAS_DEFAULTS))]
    out = dict(GAS_DEFAULTS)
    for n in GAS_DEFAULTS:
        if n in gas:
            v = violation(n, plain_number(gas[n]), *GAS_RULES[n])
            problems.append(v) if v is not None else out.update({n: float(plain_number(gas[n]))})
    return out, problems


def _check_table1(omega_n: float, psi: float, lam: float) -> None:
    raise_requirements([violation("omega_n", omega_n, "rad/s", "positive"), violation("psi", psi, "1", "positive"),
                        violation("lambda", lam, "1", "gt_one")], "Table 1")


def table1_forward(p) -> Dict[str, float]:
    """Table 1 from physical parameters: omega_n, psi, lambda, the chi scale, chi*, H*, psi*.

    Parameters
    ----------
    p : BPRParams or FAVParams

    Returns
    -------
    dict
        The core's coefficients (``bpr_coefficients`` / ``fav_coefficients``:
        stiffnesses [N/m], corner frequencies [rad/s], ``omega_n`` [rad/s],
        ``psi``, ``lambda``, ``F0`` [N]) plus ``chi_scale`` [s/rad] = 1/omega_n
        (chi = omega * chi_scale), ``chi_star``, ``H_star`` (Eq. 32),
        ``psi_star`` (Eq. 33) and ``omega_chi_star`` = chi* omega_n [rad/s].
    """
    if isinstance(p, BPRParams):
        co = dict(bpr_coefficients(p))
    elif isinstance(p, FAVParams):
        co = dict(fav_coefficients(p))
    else:
        raise TypeError(f"Table 1 covers BPRParams and FAVParams, not {type(p).__name__}")
    lam = co["lambda"]
    co.update(chi_scale=1.0 / co["omega_n"], chi_star=chi_star(lam), H_star=h_star(lam), psi_star=psi_star(lam),
              omega_chi_star=chi_star(lam) * co["omega_n"])
    return co


def bpr_from_table1(omega_n: float, psi: float, lam: float, *, M: float = 500.0, P_S0: float = c.P_REF,
                    P_D0: Optional[float] = None, T_D0: float = c.T_REF, h_S: float = 0.1, h_D: float = 0.1,
                    **gas: float) -> BPRParams:
    """Table 1 backwards for BPR: physical parameters from omega_n, psi, lambda and the free choices.

    Parameters
    ----------
    omega_n : float [rad/s]
        omega_nB = sqrt(k_S / M).
    psi, lam : float [1]
        Table 1's psi (> 0) and lambda (> 1).
    M, P_S0, P_D0, T_D0 : float [kg], [Pa], [Pa], [K]
        Free choices: sprung mass, static spring and damper pressures
        (``P_D0`` defaults to ``P_S0``, as in Section 5.1) and damper temperature.
    h_S, h_D : float [m]
        Semi-strokes. The damper chambers are sized to their travel, V_D0 = A_D h_D
        (Section 5.1); ``h_S`` must fit the spring, h_S <= V_S0 / A_S.
    **gas
        ``gamma``, ``R_g``, ``P_atm``, ``g``.

    Returns
    -------
    BPRParams
        Levelled: A_S = M g / (P_S0 - P_atm) (Eq. 37), V_S0 = gamma A_S^2 P_S0 / (M omega_n^2)
        (Eq. 39), A_D from lambda - 1 = 2 V_S0 P_D0 A_D^2 / (V_D0 P_S0 A_S^2) with
        V_D0 = A_D h_D (Eq. 40 for any P_D0), R = 2 psi gamma R_g T_D0 / (V_D0 omega_n) (Eq. 41).
    """
    gs = gas_constants(gas)
    P_D0 = P_S0 if P_D0 is None else P_D0
    _check_table1(omega_n, psi, lam)
    A_S = M * gs["g"] / (P_S0 - gs["P_atm"])
    V_S0 = gs["gamma"] * A_S ** 2 * P_S0 / (M * omega_n ** 2)
    A_D = (lam - 1.0) * h_D * P_S0 * A_S ** 2 / (2.0 * V_S0 * P_D0)
    V_D0 = A_D * h_D
    R = 2.0 * psi * gs["gamma"] * gs["R_g"] * T_D0 / (V_D0 * omega_n)
    return BPRParams(M=M, A_S=A_S, V_S0=V_S0, P_S0=P_S0, A_D=A_D, V_D0=V_D0, P_D0=P_D0, T_D0=T_D0, R=R,
                     h_S=h_S, h_D=h_D, **gs)


def fav_from_table1(omega_n: float, psi: float, lam: float, *, M: float = 500.0, P_0: float = c.P_REF,
                    T_0: float = c.T_REF, h_S: Optional[float] = None, **gas: float) -> FAVParams:
    """Table 1 backwards for FAV: physical parameters from omega_n, psi, lambda and the free choices.

    Parameters
    ----------
    omega_n : float [rad/s]
        omega_nF = sqrt(k_SA / M).
    psi, lam : float [1]
        Table 1's psi (> 0) and lambda (> 1).
    M, P_0, T_0 : float [kg], [Pa], [K]
        Free choices: sprung mass, static pressure and temperature.
    h_S : float [m], optional
        Semi-stroke; defaults to the spring height V_S0 / A_S, the largest the
        spring allows.
    **gas
        ``gamma``, ``R_g``, ``P_atm``, ``g``.

    Returns
    -------
    FAVParams
        Levelled: A_S = M g / (P_0 - P_atm) (Eq. 44), V_S0 + V_A0 = gamma A_S^2 P_0 / (M omega_n^2),
        V_A0 = (lambda - 1) V_S0 (Eq. 45), R from Table 1's psi:
        R = psi gamma R_g T_0 (V_S0 + V_A0) / (V_A0 V_S0 omega_n).
    """
    gs = gas_constants(gas)
    _check_table1(omega_n, psi, lam)
    A_S = M * gs["g"] / (P_0 - gs["P_atm"])
    V_tot = gs["gamma"] * A_S ** 2 * P_0 / (M * omega_n ** 2)
    V_S0 = V_tot / lam
    V_A0 = V_tot - V_S0
    R = psi * gs["gamma"] * gs["R_g"] * T_0 * V_tot / (V_A0 * V_S0 * omega_n)
    return FAVParams(M=M, A_S=A_S, V_S0=V_S0, V_A0=V_A0, P_0=P_0, T_0=T_0, R=R,
                     h_S=V_S0 / A_S if h_S is None else h_S, **gs)
