"""The paper's Section 5 design tool, Table 1 both ways, what-if studies and the resistance geometry.

From a vehicle's requirements (sprung mass, static pressure, semi-stroke, the
frequency omega_chi* and height H* of the transmissibility peak) to the full
parameter set of a BPR and an FAV suspension, ready to be used as FMU start
values (:meth:`ArchitectureDesign.start_values`).

The algebra of Table 1 and Section 5 is the physics core's
(:mod:`airsusp_fmu.physics.table1`); this module adds only what the core does
not have: the inverse of Table 1 for any psi and P_D0, the exact semi-stroke
bounds of Eq. 35 and 42, the Section 5 constraints with their margins, the
what-if studies of Sections 4.2 and 5.3, and the geometry of a laminar pipe
or ISO 6358 orifice that realizes the linear resistance R.

Units are SI throughout; every requirement error is a
:class:`RequirementError` (a :class:`~airsusp_fmu.physics.ParameterError`,
hence a ``ValueError``) naming the requirement, its value, unit and rule.

Where the paper rounds
----------------------
Eq. 35 and 42 take P0 - P_atm as P0, so the semi-stroke bound on the natural
frequency is sqrt(gamma g / h) = 11.7 rad/s ("~12"). Exactly it is
sqrt(gamma g P0 / ((P0 - P_atm) h)) = 12.84 rad/s for P0 = 6 bar, h = 0.1 m.
This module uses the exact form everywhere and reports the paper's figure
beside it (``omega_n_max_paper``); the FAV "cost" of a requested omega_chi*
is given both ways: for 8.8 rad/s the rounded 12 rad/s gives lambda = 2.72,
H* = 2.16 (the paper prints 2.74 and 2.16), the exact bound lambda = 3.26, H* = 1.89.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import analytic
from .physics import constants as c
from .physics.architectures import network_for
from .physics.components import LaminarPipe, Orifice
from .physics.errors import ParameterError, Violation
from .physics.params import BPRParams, FAVParams, PIPE_LENGTH, levelling_violations, pipe_diameter_for
from .physics.table1 import (bpr_coefficients, bpr_section5, chi_star, fav_coefficients, fav_section5, h_star,
                             lambda_from_h_star, psi_star)

__all__ = [
    "RequirementError", "Constraint", "ResistanceGeometry", "ArchitectureDesign", "DesignResult",
    "design", "table1_forward", "bpr_from_table1", "fav_from_table1", "omega_n_max", "omega_n_max_paper",
    "fav_cost_of_omega_chi", "sutherland_viscosity", "resistance_geometry", "pressure_phasors",
    "peak_transmissibility", "what_if_temperature", "what_if_damper_pressure", "what_if_mass", "what_if_table",
    "GAS_DEFAULTS", "ROAD_AMPLITUDE_FRACTION", "PAPER_OMEGA_N_MAX", "RE_LAMINAR",
]

#: gas and gravity constants ``design(**gas)`` accepts, with their defaults [SI]
GAS_DEFAULTS: Dict[str, float] = {"gamma": c.GAMMA, "R_g": c.R_G, "P_atm": c.P_ATM, "g": c.G_ACC}
_GAS_UNITS = {"gamma": "1", "R_g": "J/(kg.K)", "P_atm": "Pa", "g": "m/s2"}
#: default road amplitude at which the orifice is matched to R, as a fraction of the semi-stroke [1]
#: (0.1: a 10 mm road for the paper's 0.1 m stroke)
ROAD_AMPLITUDE_FRACTION = 0.1
#: the paper's rounded semi-stroke bound on omega_n, Eq. 35 and 42 [rad/s]
PAPER_OMEGA_N_MAX = 12.0
#: Reynolds number below which pipe flow is taken as laminar [1] (the physics' constant)
RE_LAMINAR = c.RE_LAMINAR
#: relative tolerance for a constraint that the design meets with equality (FAV Eq. 42, damper travel)
_EQ_TOL = 1e-9


class RequirementError(ParameterError):
    """A design requirement (mass, pressure, stroke, omega_chi, h_star, temperature, gas) breaks its rule.

    ``violations`` lists every broken rule as :class:`~airsusp_fmu.physics.Violation`
    (requirement name, value, unit, rule).
    """

    def __init__(self, violations: Sequence[Violation], context: str = "design requirement"):
        super().__init__(violations, context)


# =========================================================================== result types
@dataclass(frozen=True)
class Constraint:
    """One Section 5 constraint, checked.

    Attributes
    ----------
    name : str
        Identifier (``semi_stroke_omega_n``, ``levelling``, ...).
    value : float
        The design's value [``unit``].
    limit : float
        The bound [``unit``].
    margin : float
        Distance to the bound [``unit``], positive when the constraint holds
        with room (``limit - value`` for an upper bound, ``value - limit`` for
        a lower bound, ``-|value - limit|`` for an equality).
    ok : bool
        Whether the constraint holds (equalities and bounds met with equality
        within a relative 1e-9).
    text : str
        The rule, its equation in the paper and, where the paper rounds, the
        paper's figure.
    unit : str
        Unit of ``value``, ``limit`` and ``margin``.
    """

    name: str
    value: float
    limit: float
    margin: float
    ok: bool
    text: str
    unit: str = ""

    def to_json(self) -> Dict[str, Any]:
        return {"name": self.name, "value": _js(self.value), "limit": _js(self.limit), "margin": _js(self.margin),
                "ok": bool(self.ok), "unit": self.unit, "text": self.text}


@dataclass(frozen=True)
class ResistanceGeometry:
    """Physical resistances that realize a linear R (Eq. 8 laminar pipe, Eq. 7 ISO 6358 orifice).

    Attributes
    ----------
    R : float [s Pa/kg]
        The linear resistance to realize.
    T, P, rho : float [K], [Pa], [kg/m3]
        Static state of the gas upstream (damper chambers for BPR, spring for FAV).
    mu : float [Pa s]
        Viscosity of air at ``T`` by Sutherland's law (:func:`sutherland_viscosity`).
    L, D : float [m]
        Laminar pipe length (chosen) and diameter (from R = 128 mu L / (rho pi D^4), Eq. 8).
    C, b : float [m3/(s Pa)], [1]
        ISO 6358 sonic conductance with the same energy dissipated per cycle as
        R at ``road_amplitude``, ``omega``; ``b`` the critical pressure ratio used.
    road_amplitude, omega : float [m], [rad/s]
        The stated road amplitude and frequency of the orifice match.
    dP_amplitude, flow_amplitude : float [Pa], [kg/s]
        Pressure-difference and mass-flow amplitudes across R there (linear model).
    energy_per_cycle : float [J]
        Energy R dissipates per cycle there, int G dP / rho0 dt = pi |dP|^2 / (omega R rho0).
    reynolds : float [1]
        Pipe Reynolds number 4 G / (pi D mu) at ``flow_amplitude``.
    laminar_length_min : float [m]
        Length of the single pipe of resistance R that stays laminar (Re <= 2300) at ``flow_amplitude``.
    n_capillaries, d_capillary : int, float [m]
        A laminar realization of length ``L``: ``n_capillaries`` parallel capillaries of diameter
        ``d_capillary`` (n d^4 = D^4, so the same R; each at Re <= 2300 at ``flow_amplitude``).
    method : str
        How C was derived.
    """

    R: float
    T: float
    P: float
    rho: float
    mu: float
    L: float
    D: float
    C: float
    b: float
    road_amplitude: float
    omega: float
    dP_amplitude: float
    flow_amplitude: float
    energy_per_cycle: float
    reynolds: float
    laminar_length_min: float
    n_capillaries: int
    d_capillary: float
    method: str

    @property
    def laminar(self) -> bool:
        """Whether the pipe's flow at ``flow_amplitude`` is laminar (Re <= 2300), as Eq. 8 assumes."""
        return self.reynolds <= RE_LAMINAR

    def to_json(self) -> Dict[str, Any]:
        out = {k: _js(v) if isinstance(v, float) else v for k, v in dataclasses.asdict(self).items()}
        out["laminar"] = bool(self.laminar)
        return out


@dataclass(frozen=True)
class ArchitectureDesign:
    """One architecture's design.

    Attributes
    ----------
    architecture : str
        ``"BPR"`` or ``"FAV"``.
    parameters : BPRParams or FAVParams
        The full, validated parameter set (resistance = 1, linear R; the pipe
        ``D, L, mu`` and orifice ``C, b`` that realize R are filled in).
    derived : dict
        ``omega_n`` [rad/s], ``lambda``, ``psi``, ``omega_chi_star`` [rad/s],
        ``H_star``, ``h_S`` = V_S0 / A_S [m] (the spring height), the stiffnesses,
        the semi-stroke bounds (exact and the paper's) and, for FAV, the cost of
        the requested omega_chi* (``lambda_for_requested``, ``H_star_for_requested``).
    constraints : tuple of Constraint
        Section 5's constraints with their margins.
    resistance : ResistanceGeometry
        Laminar pipe and orifice equivalent to R.
    notes : tuple of str
        Where the exact figures differ from the paper's and why.
    """

    architecture: str
    parameters: Any
    derived: Dict[str, Any]
    constraints: Tuple[Constraint, ...]
    resistance: ResistanceGeometry
    notes: Tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """Whether every constraint holds."""
        return all(k.ok for k in self.constraints)

    def constraint(self, name: str) -> Constraint:
        for k in self.constraints:
            if k.name == name:
                return k
        raise KeyError(name)

    def start_values(self) -> Dict[str, Any]:
        """FMU start values the design fixes: FMU parameter name -> SI value.

        BPR: M, A_S, V_S0, P_S0, A_D, V_D0, P_D0, T_D0, R, h_S, h_D; FAV: M, A_S,
        V_S0, V_A0, P_0, T_0, R, h_S; both: the resistance geometry D, L, mu,
        C, b and the gas and gravity constants gamma, R_g, P_atm, g (declared by every FMU).
        """
        p = self.parameters.as_dict()
        names = list(_START_NAMES[self.architecture]) + ["D", "L", "mu", "C", "b", "gamma", "R_g", "P_atm", "g"]
        return {n: p[n] for n in names}

    def to_json(self) -> Dict[str, Any]:
        return {
            "parameters": {k: _js(v) for k, v in self.start_values().items()},
            "derived": {k: _js(v) for k, v in self.derived.items()},
            "constraints": [k.to_json() for k in self.constraints],
            "resistance": self.resistance.to_json(),
            "notes": list(self.notes),
        }


_START_NAMES = {
    "BPR": ("M", "A_S", "V_S0", "P_S0", "A_D", "V_D0", "P_D0", "T_D0", "R", "h_S", "h_D"),
    "FAV": ("M", "A_S", "V_S0", "V_A0", "P_0", "T_0", "R", "h_S"),
}


@dataclass(frozen=True)
class DesignResult:
    """Both designs for one set of requirements.

    Attributes
    ----------
    requirements : dict
        The requirements as given (mass [kg], pressure [Pa], stroke [m],
        omega_chi [rad/s], h_star, temperature [K], gas constants).
    bpr, fav : ArchitectureDesign
    """

    requirements: Dict[str, float]
    bpr: ArchitectureDesign
    fav: ArchitectureDesign

    def __getitem__(self, architecture: str) -> ArchitectureDesign:
        return {"BPR": self.bpr, "FAV": self.fav}[architecture]

    @property
    def ok(self) -> bool:
        return self.bpr.ok and self.fav.ok

    def to_json(self) -> Dict[str, Any]:
        """``{"BPR": {...}, "FAV": {...}}``, each with "parameters", "derived", "constraints" (JSON-ready)."""
        return {"BPR": self.bpr.to_json(), "FAV": self.fav.to_json()}


def _js(v: Any) -> Any:
    """A JSON-safe value: non-finite floats become None."""
    if isinstance(v, bool) or v is None or isinstance(v, (int, str)):
        return v
    v = float(v)
    return v if math.isfinite(v) else None


# =========================================================================== Table 1 both ways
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


def _gas(gas: Mapping[str, float]) -> Dict[str, float]:
    unknown = sorted(set(gas) - set(GAS_DEFAULTS))
    if unknown:
        raise RequirementError([Violation(n, gas[n], "", "one of the gas constants " + ", ".join(GAS_DEFAULTS))
                                for n in unknown])
    out = dict(GAS_DEFAULTS)
    out.update(gas)
    bad = []
    for n, v in out.items():
        ok = _finite(v) and (v > 1.0 if n == "gamma" else v > 0.0)
        if not ok:
            bad.append(Violation(n, v, _GAS_UNITS[n], "finite and > 1" if n == "gamma" else "finite and > 0"))
    if bad:
        raise RequirementError(bad)
    return {n: float(v) for n, v in out.items()}


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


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
    gs = _gas(gas)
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
    gs = _gas(gas)
    _check_table1(omega_n, psi, lam)
    A_S = M * gs["g"] / (P_0 - gs["P_atm"])
    V_tot = gs["gamma"] * A_S ** 2 * P_0 / (M * omega_n ** 2)
    V_S0 = V_tot / lam
    V_A0 = V_tot - V_S0
    R = psi * gs["gamma"] * gs["R_g"] * T_0 * V_tot / (V_A0 * V_S0 * omega_n)
    return FAVParams(M=M, A_S=A_S, V_S0=V_S0, V_A0=V_A0, P_0=P_0, T_0=T_0, R=R,
                     h_S=V_S0 / A_S if h_S is None else h_S, **gs)


def _check_table1(omega_n: float, psi: float, lam: float) -> None:
    bad = []
    if not (_finite(omega_n) and omega_n > 0):
        bad.append(Violation("omega_n", omega_n, "rad/s", "finite and > 0"))
    if not (_finite(psi) and psi > 0):
        bad.append(Violation("psi", psi, "1", "finite and > 0"))
    if not (_finite(lam) and lam > 1):
        bad.append(Violation("lambda", lam, "1", "finite and > 1"))
    if bad:
        raise RequirementError(bad, "Table 1")


# =========================================================================== Section 5 bounds
def omega_n_max(P0: float, stroke: float, gamma: float = c.GAMMA, g: float = c.G_ACC,
                P_atm: float = c.P_ATM) -> float:
    """Exact semi-stroke bound on the spring's natural frequency, Eq. 35 and 42 without rounding [rad/s].

    A spring of area A_S levelled at P0 (A_S = M g / (P0 - P_atm)) whose volume
    holds the semi-stroke, V_S0 >= A_S h, has k_S / M = gamma A_S^2 P0 / (M V_S0)
    <= gamma g P0 / ((P0 - P_atm) h). The paper drops P_atm: sqrt(gamma g / h)
    (:func:`omega_n_max_paper`).
    """
    return math.sqrt(gamma * g * P0 / ((P0 - P_atm) * stroke))


def omega_n_max_paper(stroke: float, gamma: float = c.GAMMA, g: float = c.G_ACC) -> float:
    """The paper's form of the bound, Eq. 35 and 42 with P0 - P_atm taken as P0: sqrt(gamma g / h) [rad/s]."""
    return math.sqrt(gamma * g / stroke)


def fav_cost_of_omega_chi(omega_chi: float, omega_max: float) -> Tuple[Optional[float], Optional[float]]:
    """lambda and H* an FAV needs to put its peak at ``omega_chi`` [rad/s] with omega_nF2 = ``omega_max``.

    With the spring on its semi-stroke bound, omega_nF = omega_max / sqrt(lambda), so
    omega_chi* = chi*(lambda) omega_nF = omega_max sqrt(2 / (lambda + 1)) (Eq. 32, 42, 43), hence
    lambda = 2 (omega_max / omega_chi)^2 - 1 and H* = (lambda + 1)/(lambda - 1) = 1 / (1 - (omega_chi/omega_max)^2).

    Returns ``(None, None)`` when omega_chi >= omega_max: no lambda > 1 reaches it.
    """
    r2 = (omega_chi / omega_max) ** 2
    if r2 >= 1.0:
        return None, None
    lam = 2.0 / r2 - 1.0
    return lam, h_star(lam)


def sutherland_viscosity(T: float) -> float:
    """Dynamic viscosity of air [Pa s] at ``T`` [K], Sutherland's law.

    mu = 1.716e-5 (T / 273.15)^1.5 (273.15 + 110.4) / (T + 110.4); 1.813e-5 Pa s at 293 K.
    """
    if not (_finite(T) and T > 0):
        raise RequirementError([Violation("temperature", T, "K", "finite and > 0")])
    return 1.716e-5 * (T / 273.15) ** 1.5 * (273.15 + 110.4) / (T + 110.4)


# =========================================================================== frequency response
def peak_transmissibility(p) -> Tuple[float, float]:
    """Maximum of |H(j omega)| of a design and where it is: ``(H_max [1], omega_peak [rad/s])``.

    A log grid over chi in [0.05, 20] refined by a bounded scalar search on the
    closed form (Eq. 27 via :func:`airsusp_fmu.analytic.transmissibility`).
    """
    from scipy.optimize import minimize_scalar

    wn = table1_forward(p)["omega_n"]
    chi = np.geomspace(0.05, 20.0, 4001)
    H = np.abs(analytic.transmissibility(p, chi * wn))
    i = int(np.argmax(H))
    lo, hi = chi[max(i - 1, 0)], chi[min(i + 1, len(chi) - 1)]
    res = minimize_scalar(lambda x: -abs(complex(analytic.transmissibility(p, x * wn))), bounds=(lo, hi),
                          method="bounded", options={"xatol": 1e-10})
    if -res.fun >= H[i]:
        return float(-res.fun), float(res.x * wn)
    return float(H[i]), float(chi[i] * wn)


def pressure_phasors(p, omega: float, road_amplitude: float) -> Dict[str, Any]:
    """Steady-state phasors of the linear quarter-car at road u = road_amplitude sin(omega t).

    The chamber dynamics are the core's own linear network (the code the
    linearized FMUs run), ``q' = f(q, x)`` with q_i = p_i + c_i x; this solves
    j omega Q = A_q Q + b_x X with X = (H(j omega) - 1) U (stroke x = z - u, H from Eq. 27).

    Returns
    -------
    dict
        ``H`` (complex z/u), ``X`` [m] stroke phasor, ``p`` list of chamber
        pressure phasors [Pa] in the network's order, ``names`` the pressure
        names, ``P0`` static pressures [Pa], ``T0`` static temperatures [K],
        ``force`` phasor of the strut's dynamic force [N], ``network``.
    """
    net = network_for(p)
    f = net.linear_q_rates()
    n = len(net.chambers)
    Aq = np.array([f([1.0 if j == i else 0.0 for j in range(n)], 0.0) for i in range(n)]).T
    bx = np.array(f([0.0] * n, 1.0))
    H = complex(analytic.transmissibility(p, omega))
    X = (H - 1.0) * road_amplitude
    Q = np.linalg.solve(1j * omega * np.eye(n) - Aq, bx * X)
    cx = np.array([ch.linear_stiffness(net.gamma) for ch in net.chambers])
    P = Q - cx * X
    force = sum(ch.sigma * ch.A * pk for ch, pk in zip(net.chambers, P))
    return {"H": H, "X": X, "p": list(P), "names": net.pressure_names, "P0": [ch.P0 for ch in net.chambers],
            "T0": [ch.T0 for ch in net.chambers], "force": force, "network": net}


# =========================================================================== resistance geometry
def resistance_geometry(p, L: float = PIPE_LENGTH, road_amplitude: Optional[float] = None,
                        omega: Optional[float] = None, n_theta: int = 4096) -> ResistanceGeometry:
    """Laminar pipe and ISO 6358 orifice that realize the linear resistance ``p.R``.

    Pipe (Eq. 8): R = 128 mu L / (rho pi D^4) at the static state (rho = P / (R_g T),
    mu by Sutherland's law at T), so D = (128 mu L / (rho pi R))^(1/4).

    Orifice (Eq. 7): its law has no slope at zero pressure difference, so it can
    match R only at a stated motion. C is chosen so that the orifice dissipates
    the same energy per cycle as R at road amplitude ``road_amplitude`` and
    frequency ``omega`` (default: the design's omega_chi*). Derivation
    (describing function, i.e. first-harmonic balance): the linear model gives
    the steady pressures P_a(t), P_b(t) on both sides of R (:func:`pressure_phasors`);
    over one cycle the energy a flow law G dissipates is E = int G dP / rho0 dt
    (rho0 the static density).
    The orifice flow is proportional to C, so C = E_R / E_orifice(C = 1) on
    the same pressure waveforms. Equal energy per cycle is equal in-phase first
    harmonic of the flow, so with this C the linear solution is also the
    first-harmonic solution with the orifice: the match is self-consistent at
    that amplitude and frequency (higher harmonics and the chambers' own
    nonlinearity are what it neglects).

    Parameters
    ----------
    p : BPRParams or FAVParams
        The design (its ``R``, static state, ``b`` and gas constants).
    L : float [m]
        Chosen pipe length.
    road_amplitude : float [m], optional
        Road amplitude of the orifice match (default: 0.1 times the semi-stroke,
        the smaller of h_S and h_D for BPR). The linear response there must keep
        the stroke within the semi-stroke and every pressure above zero.
    omega : float [rad/s], optional
        Road frequency of the orifice match (default omega_chi*).
    n_theta : int
        Samples per cycle of the energy quadrature (trapezoid on a periodic
        integrand: spectrally accurate).
    """
    h = min(p.h_S, p.h_D) if isinstance(p, BPRParams) else p.h_S
    if road_amplitude is None:
        road_amplitude = ROAD_AMPLITUDE_FRACTION * h
    bad = []
    if not (_finite(L) and L > 0):
        bad.append(Violation("pipe_length", L, "m", "finite and > 0"))
    if not (_finite(road_amplitude) and road_amplitude > 0):
        bad.append(Violation("road_amplitude", road_amplitude, "m", "finite and > 0"))
    if omega is not None and not (_finite(omega) and omega > 0):
        bad.append(Violation("road_omega", omega, "rad/s", "finite and > 0"))
    if bad:
        raise RequirementError(bad, "resistance geometry")
    if omega is None:
        omega = table1_forward(p)["omega_chi_star"]
    R = p.R
    T, P = (p.T_D0, p.P_D0) if isinstance(p, BPRParams) else (p.T_0, p.P_0)
    rho = P / (p.R_g * T)
    mu = sutherland_viscosity(T)
    D = pipe_diameter_for(R, L, mu, rho)

    ph = pressure_phasors(p, omega, road_amplitude)
    X = abs(ph["X"])
    low = min(P0 - abs(pk) for P0, pk in zip(ph["P0"], ph["p"]))
    if X > h or low <= 0.0:
        raise RequirementError([Violation(
            "road_amplitude", road_amplitude, "m",
            f"small enough for the linear model at {omega:.6g} rad/s: its stroke amplitude |X| = {X:.4g} m must stay "
            f"within the semi-stroke {h:g} m and every pressure above 0 (lowest {low:.4g} Pa)")],
            "resistance geometry")
    net = ph["network"]
    link = net.links[0]
    a, b = net.chambers[link.a], net.chambers[link.b]
    theta = np.arange(n_theta) * (2.0 * math.pi / n_theta)
    rot = np.exp(1j * theta)
    Pa = a.P0 + np.real(ph["p"][link.a] * rot)
    Pb = b.P0 + np.real(ph["p"][link.b] * rot)
    Ta = np.array([a.temperature(x, p.gamma) for x in Pa])
    Tb = np.array([b.temperature(x, p.gamma) for x in Pb])
    dP = Pa - Pb
    unit = Orifice(1.0, p.b)
    G1 = np.array([unit.flow(pa, ta, pb, tb, p.R_g) for pa, ta, pb, tb in zip(Pa, Ta, Pb, Tb)])
    period = 2.0 * math.pi / omega
    # energy dissipated per cycle, int G dP / rho0 dt: in the linear model the exact dissipation (its
    # energy balance closes with the stored energy sum p^2 V / (2 gamma P0)), = pi |dP|^2 / (omega R rho0)
    E_lin = float(np.mean(dP * dP)) / R / rho * period
    E_one = float(np.mean(G1 * dP)) / rho * period
    C = E_lin / E_one
    dP_amp = abs(ph["p"][link.a] - ph["p"][link.b])
    G_amp = dP_amp / R
    Re = LaminarPipe(D, L, mu).reynolds(G_amp)
    # laminar alternatives at this flow: one pipe of length L_lam, or N parallel capillaries of length L
    S = 4.0 * G_amp / (math.pi * mu * RE_LAMINAR)             # N d >= S keeps each capillary at Re <= 2300
    L_lam = R * rho * math.pi * S ** 4 / (128.0 * mu)
    N = max(1, math.ceil(S / (D ** 4 / S) ** (1.0 / 3.0) - 1e-9))
    d_cap = D / N ** 0.25                                     # N d^4 = D^4 keeps R
    method = ("describing function: equal energy per cycle int G dP / rho0 dt on the linear model's steady "
              f"pressure waveforms at road amplitude {road_amplitude:g} m, {omega:.6g} rad/s; orifice flow "
              "is proportional to C, so C = E_R / E_orifice(C=1)")
    return ResistanceGeometry(R=R, T=T, P=P, rho=rho, mu=mu, L=float(L), D=D, C=C, b=p.b,
                              road_amplitude=float(road_amplitude), omega=float(omega), dP_amplitude=float(dP_amp),
                              flow_amplitude=float(G_amp), energy_per_cycle=E_lin, reynolds=float(Re),
                              laminar_length_min=float(L_lam), n_capillaries=int(N), d_capillary=float(d_cap),
                              method=method)


# =========================================================================== the design procedure
def _check_requirements(mass, pressure, stroke, omega_chi, h_star_req, temperature, gs) -> None:
    bad = []
    P_atm = gs["P_atm"]
    if not (_finite(mass) and mass > 0):
        bad.append(Violation("mass", mass, "kg", "finite and > 0 (the sprung mass on one wheel)"))
    if not (_finite(pressure) and pressure > P_atm):
        bad.append(Violation("pressure", pressure, "Pa",
                             f"finite and > P_atm = {P_atm:g} Pa (an absolute static pressure above atmospheric, "
                             "so the spring can carry the load: A_S = M g / (P0 - P_atm))"))
    if not (_finite(stroke) and stroke > 0):
        bad.append(Violation("stroke", stroke, "m", "finite and > 0 (the semi-stroke of the cylinders)"))
    if not (_finite(omega_chi) and omega_chi > 0):
        bad.append(Violation("omega_chi", omega_chi, "rad/s", "finite and > 0 (the frequency of the peak)"))
    if not (_finite(h_star_req) and h_star_req > 1):
        bad.append(Violation("h_star", h_star_req, "1",
                             "finite and > 1 (the peak transmissibility H* = (lambda+1)/(lambda-1), Eq. 32, "
                             "tends to 1 only as lambda -> infinity)"))
    if not (_finite(temperature) and temperature > 0):
        bad.append(Violation("temperature", temperature, "K", "finite and > 0 (an absolute temperature)"))
    if bad:
        raise RequirementError(bad)


def design(mass: float = 500.0, pressure: float = 6e5, stroke: float = 0.1, omega_chi: float = 8.8,
           h_star: float = 1.4, temperature: float = 293.0, *, pipe_length: float = PIPE_LENGTH,
           road_amplitude: Optional[float] = None, road_omega: Optional[float] = None,
           **gas: float) -> DesignResult:
    """Section 5: BPR and FAV suspensions from a vehicle's requirements.

    Parameters
    ----------
    mass : float [kg]
        Sprung mass on one wheel (> 0).
    pressure : float [Pa]
        Static absolute pressure P0 of the spring (and, for BPR, the damper), > P_atm.
    stroke : float [m]
        Semi-stroke of the cylinders, h_S = h_D (> 0).
    omega_chi : float [rad/s]
        Frequency omega_chi* of the transmissibility peak (BPR meets it; for FAV
        it is a consequence and the cost of meeting it is reported).
    h_star : float [1]
        Peak transmissibility H* (> 1), hence lambda = (H* + 1)/(H* - 1) (Eq. 32).
    temperature : float [K]
        Static gas temperature T0.
    pipe_length : float [m], keyword-only
        Chosen laminar-pipe length of the resistance geometry.
    road_amplitude : float [m], keyword-only, optional
        Road amplitude at which the orifice is matched to R (default 0.1 * stroke).
    road_omega : float [rad/s], keyword-only, optional
        Road frequency of the orifice match (default: each design's omega_chi*).
    **gas
        ``gamma`` [1], ``R_g`` [J/(kg K)], ``P_atm`` [Pa], ``g`` [m/s2].

    Returns
    -------
    DesignResult

    Raises
    ------
    RequirementError
        A requirement breaks its rule (all broken rules are listed), or
        omega_chi is beyond what the semi-stroke lets a BPR reach:
        omega_chi <= chi*(lambda) sqrt(gamma g P0 / ((P0 - P_atm) stroke)) (Eq. 35-36, exact).
    """
    gs = _gas(gas)
    _check_requirements(mass, pressure, stroke, omega_chi, h_star, temperature, gs)
    lam = lambda_from_h_star(h_star)
    w_max = omega_n_max(pressure, stroke, gs["gamma"], gs["g"], gs["P_atm"])
    w_max_paper = omega_n_max_paper(stroke, gs["gamma"], gs["g"])
    chi_s = chi_star(lam)
    if omega_chi > chi_s * w_max * (1.0 + _EQ_TOL):
        raise RequirementError([Violation(
            "omega_chi", omega_chi, "rad/s",
            f"omega_chi* <= chi*(lambda) * omega_n,max = {chi_s:.6g} * {w_max:.6g} = {chi_s * w_max:.6g} rad/s, the "
            f"largest peak frequency the semi-stroke stroke = {stroke!r} m lets the BPR spring reach with "
            f"H* = {h_star!r} (Eq. 35-36 exact: omega_n^2 <= gamma g P0 / ((P0 - P_atm) h), i.e. V_S0 >= A_S h)")])
    req = dict(mass=mass, pressure=pressure, stroke=stroke, omega_chi=omega_chi, h_star=h_star,
               temperature=temperature, **gs)
    geo = dict(L=pipe_length, road_amplitude=road_amplitude, omega=road_omega)
    return DesignResult(requirements=req, bpr=_design_bpr(req, lam, w_max, w_max_paper, geo),
                        fav=_design_fav(req, lam, w_max, w_max_paper, geo))


def _with_geometry(p, geo):
    g = resistance_geometry(p, **geo)
    return p.replace(D=g.D, L=g.L, mu=g.mu, C=g.C), g


def _common_derived(p, co) -> Dict[str, Any]:
    H_max, w_peak = peak_transmissibility(p)
    return {"omega_n": co["omega_n"], "lambda": co["lambda"], "psi": co["psi"], "psi_star": co["psi_star"],
            "chi_star": co["chi_star"], "omega_chi_star": co["omega_chi_star"], "H_star": co["H_star"],
            "h_S": p.V_S0 / p.A_S, "H_peak": H_max, "omega_peak": w_peak, "F0": co["F0"]}


def _levelling(p) -> Constraint:
    W = p.M * p.g
    F0 = table1_forward(p)["F0"]
    return Constraint("levelling", F0, W, 0.0 - abs(F0 - W), not levelling_violations(p),
                      "(P0 - P_atm) A_S = M g within 1e-6 (Eq. 37, 44: the static force carries the load)", "N")


def _peak(d) -> Constraint:
    return Constraint("peak_transmissibility", d["H_peak"], d["H_star"], d["H_star"] - d["H_peak"],
                      d["H_peak"] <= d["H_star"] * (1.0 + 1e-6),
                      "max over omega of |H(j omega)| <= H* (psi = psi*, Eq. 33: the optimal curve peaks at the "
                      f"invariant point, here at {d['omega_peak']:.6g} rad/s)", "1")


def _upper(name, value, limit, unit, text) -> Constraint:
    return Constraint(name, value, limit, limit - value, value <= limit * (1.0 + _EQ_TOL), text, unit)


def _design_bpr(req, lam, w_max, w_max_paper, geo) -> ArchitectureDesign:
    s5 = bpr_section5(M=req["mass"], P0=req["pressure"], h_D=req["stroke"],
                      T0=req["temperature"], omega_chi=req["omega_chi"], lam=lam, gamma=req["gamma"],
                      R_g=req["R_g"], P_atm=req["P_atm"], g=req["g"])
    p = BPRParams(M=req["mass"], h_S=req["stroke"], h_D=req["stroke"], gamma=req["gamma"], R_g=req["R_g"],
                  P_atm=req["P_atm"], g=req["g"], **{k: s5[k] for k in _START_NAMES["BPR"][1:9]})
    p, geom = _with_geometry(p, geo)
    co = table1_forward(p)
    d = _common_derived(p, co)
    chi_s = co["chi_star"]
    d.update(k_S=co["k_S"], k_D=co["k_D"], omega_D=co["omega_D"], omega_SD=co["omega_SD"], beta_D=co["beta_D"],
             omega_n_max=w_max, omega_n_max_paper=w_max_paper, omega_chi_star_max=chi_s * w_max,
             omega_chi_star_limit=math.sqrt(2.0) * w_max, omega_chi_star_limit_paper=math.sqrt(2.0) * PAPER_OMEGA_N_MAX)
    h = req["stroke"]
    cons = (
        _levelling(p),
        _upper("semi_stroke_omega_n", co["omega_n"], w_max, "rad/s",
               f"omega_nB = sqrt(k_S/M) <= sqrt(gamma g P0 / ((P0 - P_atm) h_S)) = {w_max:.6g} rad/s, i.e. "
               f"V_S0 >= A_S h_S (Eq. 35 exact; the paper drops P_atm: sqrt(gamma g / h_S) = {w_max_paper:.4g} rad/s, "
               f"'~12')"),
        _upper("omega_chi_star_reachable", co["omega_chi_star"], chi_s * w_max, "rad/s",
               f"omega_chi* = chi* omega_nB <= chi*(lambda) omega_n,max = {chi_s * w_max:.6g} rad/s (Eq. 36 at "
               f"lambda = {lam:.6g}; as lambda -> inf sqrt(2) omega_n,max = {math.sqrt(2) * w_max:.4g} rad/s, "
               f"the paper's '~17' uses 12 rad/s)"),
        _upper("spring_travel", h, p.V_S0 / p.A_S, "m",
               "h_S <= V_S0 / A_S: the spring chamber keeps a non-negative volume over the semi-stroke "
               f"(the spring height is {p.V_S0 / p.A_S:.4g} m; the paper's 'resulting stroke 37 cm')"),
        _upper("damper_travel", h, p.V_D0 / p.A_D, "m",
               "h_D <= V_D0 / A_D: each damper chamber keeps a non-negative volume (V_D0 = A_D h_D, the minimum, "
               "Section 5.1)"),
        _peak(d),
    )
    notes = (
        f"Eq. 35: exact bound sqrt(gamma g P0/((P0-P_atm) h)) = {w_max:.4g} rad/s; the paper's sqrt(gamma g/h) "
        f"= {w_max_paper:.4g} rad/s ('~12') takes P0 - P_atm as P0 ({100 * (w_max / w_max_paper - 1):.1f}% lower).",
        f"Eq. 36: the lambda -> infinity limit sqrt(2) omega_n,max is {math.sqrt(2) * w_max:.4g} rad/s exactly, "
        f"the paper's '~17 rad/s' is sqrt(2) * 12 = {math.sqrt(2) * 12:.4g}; at lambda = {lam:.4g} the bound is "
        f"chi* omega_n,max = {chi_s * w_max:.4g} rad/s.",
        "The paper rounds V_S0 = 3.579e-3 m3 to 0.0036, A_D = 6.722e-3 m2 to 0.0067 and R = 1.625e7 to 1.63e7 s Pa/kg.",
    )
    return ArchitectureDesign("BPR", p, d, cons, geom, notes)


def _design_fav(req, lam, w_max, w_max_paper, geo) -> ArchitectureDesign:
    s5 = fav_section5(M=req["mass"], P0=req["pressure"], h_S=req["stroke"], T0=req["temperature"], lam=lam,
                      gamma=req["gamma"], R_g=req["R_g"], P_atm=req["P_atm"], g=req["g"])
    p = FAVParams(M=req["mass"], h_S=req["stroke"], gamma=req["gamma"], R_g=req["R_g"], P_atm=req["P_atm"],
                  g=req["g"], **{k: s5[k] for k in _START_NAMES["FAV"][1:7]})
    p, geom = _with_geometry(p, geo)
    co = table1_forward(p)
    d = _common_derived(p, co)
    w2 = math.sqrt(co["k_S"] / p.M)
    lam_req, H_req = fav_cost_of_omega_chi(req["omega_chi"], w_max)
    lam_pap, H_pap = fav_cost_of_omega_chi(req["omega_chi"], PAPER_OMEGA_N_MAX)
    d.update(k_S=co["k_S"], k_SA=co["k_SA"], omega_A=co["omega_A"], omega_SA=co["omega_SA"],
             omega_nF2=w2, omega_n_max=w_max, omega_n_max_paper=w_max_paper,
             omega_chi_star_requested=req["omega_chi"], lambda_for_requested=lam_req,
             H_star_for_requested=H_req, lambda_for_requested_paper=lam_pap, H_star_for_requested_paper=H_pap)
    h = req["stroke"]
    cons = (
        _levelling(p),
        _upper("semi_stroke_omega_n", w2, w_max, "rad/s",
               f"omega_nF2 = sqrt(lambda) omega_nF = sqrt(k_S/M) <= sqrt(gamma g P0 / ((P0 - P_atm) h_S)) = "
               f"{w_max:.6g} rad/s (Eq. 42 exact; met with equality since V_S0 = A_S h_S, the smallest spring; the "
               f"paper's sqrt(gamma g / h_S) = {w_max_paper:.4g} rad/s)"),
        _upper("spring_travel", h, p.V_S0 / p.A_S, "m",
               "h_S <= V_S0 / A_S: the spring chamber keeps a non-negative volume (V_S0 = A_S h_S, Section 5.2)"),
        _peak(d),
    )
    if lam_req is None:
        cost = (f"The requested omega_chi* = {req['omega_chi']:g} rad/s is out of an FAV's reach: it needs "
                f"omega_chi* < omega_nF2 = {w_max:.4g} rad/s (lambda > 1).")
    else:
        cost = (f"Requested omega_chi* = {req['omega_chi']:g} rad/s would need lambda = 2 (omega_max/omega_chi)^2 - 1 "
                f"= {lam_req:.4g}, H* = {H_req:.4g} exactly (omega_max = {w_max:.4g} rad/s)")
        if lam_pap is None:
            cost += "; with the paper's 12 rad/s it would be out of reach."
        else:
            cost += f"; with the paper's 12 rad/s lambda = {lam_pap:.4g}, H* = {H_pap:.4g}."
    notes = (
        f"Eq. 43: omega_chi* = omega_n,max sqrt(2/(lambda+1)) = {co['omega_chi_star']:.4g} rad/s is a consequence "
        "of H* and the stroke (the paper's 6.86).",
        cost,
        f"Eq. 42: exact bound {w_max:.4g} rad/s vs the paper's sqrt(gamma g/h) = {w_max_paper:.4g} ('~12').",
        "The paper rounds V_S0 = 9.81e-4 m3 to 9.8e-4, V_A0 = 4.905e-3 to 0.005 and R = 8.569e6 to 8.57e6 s Pa/kg.",
    )
    return ArchitectureDesign("FAV", p, d, cons, geom, notes)


# =========================================================================== what-if studies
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
    if not (_finite(T) and T > 0):
        raise RequirementError([Violation("T", T, "K", "finite and > 0 (an absolute temperature)")], "what-if")
    bpr = BPRParams() if bpr is None else bpr
    fav = FAVParams() if fav is None else fav
    return {"BPR": bpr.replace(T_D0=float(T), P_D0=bpr.P_D0 * T / bpr.T_D0), "FAV": fav.replace(T_0=float(T))}


def what_if_damper_pressure(factor: float, bpr: Optional[BPRParams] = None) -> BPRParams:
    """Section 5.3, Fig. 13: BPR with its damper pressure P_D0 multiplied by ``factor`` [1].

    The damper's two chambers push on opposite faces of one piston, so its
    static force is zero whatever P_D0: the static height and levelling are
    unchanged. Only P_D0 changes (lambda - 1 scales with P_D0; omega_n and psi stay).
    """
    bpr = BPRParams() if bpr is None else bpr
    if not (_finite(factor) and factor > 0):
        raise RequirementError([Violation("factor", factor, "1", "finite and > 0")], "what-if")
    P = bpr.P_D0 * factor
    if not P > bpr.P_atm:
        raise RequirementError([Violation("factor", factor, "1",
                                          f"P_D0 * factor > P_atm (here {P:g} Pa <= {bpr.P_atm:g} Pa)")], "what-if")
    return bpr.replace(P_D0=P)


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
    if not (_finite(M) and M > 0):
        raise RequirementError([Violation("M", M, "kg", "finite and > 0 (the new sprung mass)")], "what-if")
    bpr = BPRParams() if bpr is None else bpr
    fav = FAVParams() if fav is None else fav
    PS = bpr.P_atm + M * bpr.g / bpr.A_S
    P0 = fav.P_atm + M * fav.g / fav.A_S
    return {"BPR": bpr.replace(M=float(M), P_S0=PS, P_D0=bpr.P_D0 * PS / bpr.P_S0),
            "FAV": fav.replace(M=float(M), P_0=P0)}


_TABLE_QTY = ("omega_n", "psi", "lambda", "H_star", "H_peak", "omega_peak")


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
    bpr = BPRParams() if bpr is None else bpr
    fav = FAVParams() if fav is None else fav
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
        const = [q for q in _TABLE_QTY if abs(s[q] - ref[q]) <= 1e-9 * abs(ref[q])]
        rows.append(dict(case=case, architecture=arch, params=new, changed=_changed(base, new), constant=const, **s))
    return rows
