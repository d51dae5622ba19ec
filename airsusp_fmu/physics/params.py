"""Design parameters: one frozen dataclass per architecture, SI units, validated at construction.

Field names are the FMU parameter names (the paper's nomenclature). Each field
carries its unit, description and rule in ``dataclasses.field(metadata=...)``;
the FMU slaves read the same metadata to declare their variables, so a name,
unit or rule is written once.

Defaults are the paper's Section 5 designs recomputed exactly (M = 500 kg,
P0 = 6 bar abs, h = 0.1 m, T0 = 293 K, H* = 1.4 so lambda = 6, psi = psi*,
BPR omega_chi* = 8.8 rad/s).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Mapping, Tuple

from . import constants as c
from . import derived
from .components import LaminarPipe, LinearResistance, Orifice
from .errors import ParameterError, Violation
from .rules import plain_number, violation as _rule_violation
from .table1 import bpr_section5, fav_section5, lambda_from_h_star

from .constants import RESISTANCE_LAMINAR, RESISTANCE_LINEAR, RESISTANCE_NAMES, RESISTANCE_ORIFICE  # noqa: F401

def _p(default: Any, unit: str, description: str, rule: str = "positive", **extra) -> Any:
    """A dataclass field with FMU metadata (unit, description, rule, optional display unit)."""
    meta = {"unit": unit, "description": description, "rule": rule}
    meta.update(extra)
    return field(default=default, metadata=meta)


def pipe_diameter_for(R: float, L: float, mu: float, rho: float) -> float:
    """Diameter [m] of a laminar pipe of length ``L`` [m] with linear resistance ``R`` [s Pa/kg].

    From Eq. 8, G = rho pi D^4 / (128 mu L) dP, so R = 128 mu L / (rho pi D^4).
    ``mu`` [Pa s] is the viscosity and ``rho`` [kg/m3] the density of the air.
    """
    return (128.0 * mu * L / (rho * math.pi * R)) ** 0.25


#: default ISO 6358 conductances [m3/(s Pa)]: equal energy dissipated per cycle as the default R on
#: a 10 mm road at omega_chi* (describing function of ``airsusp_fmu.design.resistance_geometry``;
#: tests/test_physics.py recomputes them). Stored as numbers because that derivation needs numpy.
ORIFICE_C_DEFAULT = {"BPR": 7.7219e-9, "FAV": 1.0213e-8}
#: default laminar pipe length [m]
PIPE_LENGTH = 0.1

_LAM = lambda_from_h_star(1.4)
_BPR = bpr_section5(M=500.0, P0=c.P_REF, h_D=0.1, T0=c.T_REF, omega_chi=8.8, lam=_LAM,
                    gamma=c.GAMMA, R_g=c.R_G, P_atm=c.P_ATM, g=c.G_ACC)
_FAV = fav_section5(M=500.0, P0=c.P_REF, h_S=0.1, T0=c.T_REF, lam=_LAM,
                    gamma=c.GAMMA, R_g=c.R_G, P_atm=c.P_ATM, g=c.G_ACC)
_RHO0 = c.P_REF / (c.R_G * c.T_REF)


class _Validated:
    """Mixin: field-level rules from metadata, then cross-field rules; all collected, then raised."""

    def __post_init__(self) -> None:
        problems: List[Violation] = []
        for f in dataclasses.fields(self):
            rule = f.metadata.get("rule")
            if rule is not None:
                object.__setattr__(self, f.name, plain_number(getattr(self, f.name)))   # numpy's: as Python's
                v = _rule_violation(f.name, getattr(self, f.name), f.metadata["unit"], rule, self)
                if v is not None:
                    problems.append(v)
        if not problems:  # cross-field rules assume every field is individually valid
            problems.extend(self._cross_checks())
        if problems:
            raise ParameterError(problems, type(self).__name__)

    def _cross_checks(self) -> List[Violation]:
        return []

    def _stop_checks(self, semi_strokes: Mapping[str, float]) -> List[Violation]:
        """Rule: with end stops on, they engage before every cylinder's end (stop_clearance < semi-stroke)."""
        if not getattr(self, "end_stops", False):
            return []
        name, h = min(semi_strokes.items(), key=lambda kv: kv[1])
        if not self.stop_clearance < h:
            return [Violation("stop_clearance", self.stop_clearance, "m",
                              f"stop_clearance < {name} = {h!r} m with end_stops = true (a stop engages before "
                              f"the cylinder's end)")]
        return []

    # -- introspection used by the FMU slaves and the driver
    @classmethod
    def parameter_fields(cls) -> Tuple[dataclasses.Field, ...]:
        return dataclasses.fields(cls)

    def as_dict(self) -> Dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def _refuse_unknown(cls, values: Mapping[str, Any]) -> None:
        """Rule: every name is a field; the error lists the valid ones."""
        unknown = sorted(set(values) - {f.name for f in dataclasses.fields(cls)})
        if unknown:
            valid = ", ".join(f.name for f in dataclasses.fields(cls))
            raise ParameterError([Violation(n, values[n], "", f"a parameter of {cls.__name__}: {valid}")
                                  for n in unknown], cls.__name__)

    def replace(self, **changes: Any):
        """A copy with ``changes`` applied (validated again)."""
        self._refuse_unknown(changes)
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]):
        """Build from a name -> value mapping; unknown names are an error listing the valid ones.

        The defaults and ``values`` are validated once, together (as ``cls().replace(**values)`` would, without
        validating the defaults alone first: a sweep of design variants builds one per variant).
        """
        values = dict(values)
        cls._refuse_unknown(values)
        return cls(**values)

    def __iter__(self) -> Iterator[Tuple[str, Any]]:
        return iter(self.as_dict().items())


def resistance_law(p):
    """The flow law (a ``components`` resistance) selected by ``p.resistance``, with that law's parameters."""
    if p.resistance == RESISTANCE_LINEAR:
        return LinearResistance(p.R)
    if p.resistance == RESISTANCE_LAMINAR:
        # the energy balance (thermal) takes the viscosity at the upstream gas's temperature
        return LaminarPipe(p.D, p.L, p.mu, p._resistance_T0 if getattr(p, "thermal", False) else 0.0)
    if p.resistance == RESISTANCE_ORIFICE:
        return Orifice(p.C, p.b, p.b_lam)
    raise ValueError(f"resistance = {p.resistance!r}")  # unreachable: validated by the dataclass


class _Pneumatic(_Validated):
    """Rules shared by the pneumatic designs (resistance law, gas)."""

    @property
    def R_linear(self) -> float:
        """Linear resistance [s Pa/kg] the linearized model uses (``R``, or the pipe's at the static state)."""
        if self.resistance == RESISTANCE_LAMINAR:
            return resistance_law(self).linear_R(self._resistance_P0, self._resistance_T0, self.R_g)
        return self.R

    def _gas_checks(self) -> List[Violation]:
        out = []
        if self.linearized and self.resistance == RESISTANCE_ORIFICE:
            out.append(Violation("linearized", True, "1",
                                 "linearized = true needs resistance 1 or 2: the ISO 6358 orifice (3) has "
                                 "no linearization at zero pressure difference (infinite slope)"))
        T0 = self._resistance_T0
        if self.linearized and self.thermal and self.T_w not in (0.0, T0):
            out.append(Violation("T_w", self.T_w, "K",
                                 f"T_w = 0 or T_w = {T0!r} K (the static temperature) with linearized = true and "
                                 f"thermal = true: the linearized model is about the static equilibrium, which a "
                                 f"wall at another temperature does not keep"))
        return out

    def _derived_checks(self, key: str) -> List[Violation]:
        """Rules of the derived coefficients (``derived``): the law's resistance at the static state, the Table 1
        coefficients with it, and a two-mass design's tyre terms."""
        R = resistance_law(self).static_R(self._resistance_P0, self._resistance_T0, self.R_g)
        return derived.pneumatic_violations(self, key, R) + _tyre_checks(self)

    @staticmethod
    def _travel(name_h: str, h: float, A: float, V0: float, name_V: str, name_A: str) -> List[Violation]:
        # the chamber volume V0 - A h must stay >= 0 over the whole travel
        if A * h > V0 * (1.0 + 1e-9):
            return [Violation(name_h, h, "m", f"{name_A}*{name_h} <= {name_V} (the chamber must keep a "
                                              f"non-negative volume over the semi-stroke: {name_h} <= {V0 / A:.6g} m)")]
        return []


_GAS = dict(
    gamma=_p(c.GAMMA, "1", "Ratio of specific heats of air", "gas_gamma"),
    R_g=_p(c.R_G, "J/(kg.K)", "Specific gas constant of air"),
    P_atm=_p(c.P_ATM, "Pa", "Atmospheric pressure", display="bar"),
    g=_p(c.G_ACC, "m/s2", "Gravitational acceleration"),
)

#: end stops (bump and rebound buffers, ``components.EndStop``), off by default so the paper's models are
#: unchanged. Defaults from a published buffer, ``constants.STOP_REFERENCE_CURVE`` (the Adams/Car example
#: bump stop of Chrono::Vehicle, used there for bump and rebound alike): k its initial slope (100 N/mm,
#: linear to 10 mm), k3 so that k d + k3 d^3 passes through its last elastic point (12.5 kN at 50 mm), which
#: keeps the law within 6 % of every tabulated point; the clearance places the reference stop's metal contact
#: (60 mm of buffer) at the 100 mm semi-stroke, where the FMU's cylinder ends; no damping, as in the
#: reference (c_stop adds a viscous part). See the README, "End stops".
_STOPS = dict(
    end_stops=_p(False, "", "true: bump and rebound end stops engage past stop_clearance of stroke", "bool"),
    stop_clearance=_p(0.04, "m", "Stroke |x| at which an end stop engages (end_stops = true); default: the "
                                 "100 mm semi-stroke less the reference buffer's 60 mm to metal contact",
                      display="mm"),
    k_stop=_p(1.0e5, "N/m", "Linear stiffness k of an end stop's buffer (end_stops = true); default: the "
                            "initial slope of the Adams/Car example bump stop (Chrono::Vehicle)", "nonneg",
              display="kN/m"),
    k3_stop=_p(6.0e7, "N/m3", "Cubic stiffness k3 of an end stop's buffer: force k d + k3 d^3 + c d' "
                              "(end_stops = true); default: the law through the reference buffer's "
                              "12.5 kN at 50 mm",
               "nonneg"),
    c_stop=_p(0.0, "N.s/m", "Damping c of an end stop's buffer (end_stops = true); default 0: the reference "
                            "buffer is elastic", "nonneg"),
)

#: default wall heat-transfer coefficient h_w [W/(m2.K)] of every chamber (thermal = true). A chamber's gas
#: exchanges heat with its wall over the time constant tau = m0 c_v / (h_w A_w); linearized (no flow), its
#: pressure per volume change is the isothermal one, P0 / V0, times (1 + i omega tau gamma) / (1 + i omega tau):
#: its stiffness goes from isothermal (omega tau << 1) to adiabatic (gamma times that, omega tau >> 1) with the
#: largest phase lead at omega tau sqrt(gamma) = 1. The default puts that centre, for the BPR spring chamber S of the
#: default design with its geometric wall area (``thermal.wall_areas``), at ``F_THERMAL_TRANSITION`` = 0.01 Hz,
#: the geometric centre of the 0.001-0.1 Hz band of Pelz and Buttenbender (ISMA 2004):
#: tau = 1 / (2 pi 0.01 sqrt(1.4)) = 13.45 s, m0 = 0.02553 kg, A_w = 0.1477 m2, h_w = m0 c_v / (tau A_w)
#: = 9.2216, stored to 3 significant digits (``thermal.transition_h_w`` recomputes it, a test checks).
#: The same value serves FAV (its spring chamber S then centres at 0.0135 Hz).
H_W_DEFAULT = 9.22


def _thermal_fields(T0_name: str, chambers: Tuple[Tuple[str, str], ...]) -> Dict[str, Any]:
    """The thermal parameters of a design whose chambers are ``(suffix, description)`` at static T ``T0_name``."""
    out = dict(
        thermal=_p(False, "", "true: chamber energy balance (gas mass and internal energy per chamber, heat "
                              "exchange with the walls); false: the paper's isentropic chambers (Eq. 2, 4)", "bool"),
        h_w=_p(H_W_DEFAULT, "W/(m2.K)", "Wall heat-transfer coefficient of every chamber (thermal = true); "
                                        "default: puts the air spring's isothermal-to-adiabatic stiffness "
                                        "transition at 0.01 Hz", "nonneg"),
        T_w=_p(0.0, "K", f"Wall temperature (thermal = true); 0: the chambers' static temperature {T0_name}",
               "nonneg"),
    )
    for suffix, what in chambers:
        out[f"A_w_{suffix}"] = _p(0.0, "m2", f"Wall area through which {what} exchanges heat (thermal = true); "
                                             f"0: from its geometry (see thermal.wall_areas)", "nonneg", display="cm2")
    return out


_THERMAL_BPR = _thermal_fields("T_D0", (("S", "the spring chamber S"), ("DA", "damper chamber DA"),
                                        ("DB", "damper chamber DB")))
_THERMAL_FAV = _thermal_fields("T_0", (("S", "the spring chamber S"), ("A", "the reservoir A")))


#: tyre of the two-mass quarter-cars (``components.Tyre``, point contact). Defaults: an unsprung mass of
#: 10 % of the 500 kg sprung mass and a passenger-car radial tyre's vertical stiffness, as in the TU Delft
#: vehicle-dynamics course's quarter-car (B. Shyrokau, 2022: m_s = 410 kg, m_u = 45 kg, k_t = 230 kN/m);
#: tyre damping is small and commonly neglected in quarter-car studies (c_t = 0).
_TYRE = dict(
    m_u=_p(50.0, "kg", "Unsprung mass (wheel, hub, brake, part of the links)"),
    k_t=_p(2.3e5, "N/m", "Vertical stiffness of the tyre (point contact)", display="kN/m"),
    c_t=_p(0.0, "N.s/m", "Vertical damping of the tyre (point contact)", "nonneg"),
)



@dataclass(frozen=True)
class BPRParams(_Pneumatic):
    """By-pass resistance suspension: air spring S plus a double-acting damper (DA, DB) with a by-pass resistance.

    Parameters
    ----------
    M : float [kg]  quarter-car sprung mass (quarter-car FMU only)
    A_S, V_S0, P_S0 : spring piston area [m2], static volume [m3], static absolute pressure [Pa]
    A_D, V_D0, P_D0, T_D0 : damper piston area [m2], each chamber's static volume [m3],
        static absolute pressure [Pa] and temperature [K]
    R : float [s Pa/kg]  linear fluidic resistance (Eq. 9)
    h_S, h_D : float [m]  semi-strokes of the spring and damper cylinders
    resistance : int  1 linear R, 2 laminar pipe (D, L, mu), 3 ISO 6358 orifice (C, b, b_lam)
    linearized : bool  true: the paper's linear model (Eq. 4, 9); false: Eq. 2 per chamber
    thermal : bool  true: energy balance per chamber with wall heat transfer ``h_w`` [W/(m2 K)] to walls at
        ``T_w`` [K] through ``A_w_S``, ``A_w_DA``, ``A_w_DB`` [m2] (0: ``thermal.wall_temperature``,
        ``thermal.wall_areas``)
    """

    M: float = _p(500.0, "kg", "Quarter-car sprung mass")
    A_S: float = _p(_BPR["A_S"], "m2", "Piston area of the spring cylinder S", display="cm2")
    V_S0: float = _p(_BPR["V_S0"], "m3", "Static volume of the spring chamber S", display="L")
    P_S0: float = _p(_BPR["P_S0"], "Pa", "Static absolute pressure of the spring chamber S", "gt_patm", display="bar")
    A_D: float = _p(_BPR["A_D"], "m2", "Piston area of the damper cylinder", display="cm2")
    V_D0: float = _p(_BPR["V_D0"], "m3", "Static volume of each damper chamber DA, DB", display="L")
    P_D0: float = _p(_BPR["P_D0"], "Pa", "Static absolute pressure of the damper chambers", "gt_patm", display="bar")
    T_D0: float = _p(_BPR["T_D0"], "K", "Static temperature of the damper chambers", display="degC")
    R: float = _p(_BPR["R"], "Pa.s/kg", "Linear fluidic resistance of the by-pass (resistance = 1)")
    h_S: float = _p(0.1, "m", "Semi-stroke of the spring cylinder", display="mm")
    h_D: float = _p(0.1, "m", "Semi-stroke of the damper cylinder", display="mm")
    resistance: int = _p(RESISTANCE_LINEAR, "", "Resistance law: 1 linear R, 2 laminar pipe, 3 ISO 6358 orifice",
                         "resistance")
    D: float = _p(pipe_diameter_for(_BPR["R"], PIPE_LENGTH, c.MU_AIR, _RHO0), "m",
                  "Laminar pipe diameter (resistance = 2)", display="mm")
    L: float = _p(PIPE_LENGTH, "m", "Laminar pipe length (resistance = 2)", display="mm")
    mu: float = _p(c.MU_AIR, "Pa.s", "Dynamic viscosity of air (resistance = 2)")
    C: float = _p(ORIFICE_C_DEFAULT["BPR"], "m3/(s.Pa)", "ISO 6358 sonic conductance (resistance = 3)")
    b: float = _p(c.B_CRIT, "1", "ISO 6358 critical pressure ratio (resistance = 3)", "unit_interval")
    b_lam: float = _p(c.B_LAM, "1", "ISO 6358 laminar flow pressure ratio: above it the flow is linear in the "
                                    "pressure difference (resistance = 3)", "laminar_ratio")
    linearized: bool = _p(True, "", "true: the paper's linearized model; false: nonlinear chambers (Eq. 2, or the "
                                    "energy balance with thermal = true)", "bool")
    gamma: float = _GAS["gamma"]
    R_g: float = _GAS["R_g"]
    P_atm: float = _GAS["P_atm"]
    g: float = _GAS["g"]
    end_stops: bool = _STOPS["end_stops"]
    stop_clearance: float = _STOPS["stop_clearance"]
    k_stop: float = _STOPS["k_stop"]
    k3_stop: float = _STOPS["k3_stop"]
    c_stop: float = _STOPS["c_stop"]
    thermal: bool = _THERMAL_BPR["thermal"]
    h_w: float = _THERMAL_BPR["h_w"]
    T_w: float = _THERMAL_BPR["T_w"]
    A_w_S: float = _THERMAL_BPR["A_w_S"]
    A_w_DA: float = _THERMAL_BPR["A_w_DA"]
    A_w_DB: float = _THERMAL_BPR["A_w_DB"]

    @property
    def _resistance_P0(self) -> float:
        return self.P_D0

    @property
    def _resistance_T0(self) -> float:
        return self.T_D0

    def _cross_checks(self) -> List[Violation]:
        out = self._gas_checks()
        out += self._travel("h_S", self.h_S, self.A_S, self.V_S0, "V_S0", "A_S")
        out += self._travel("h_D", self.h_D, self.A_D, self.V_D0, "V_D0", "A_D")
        out += self._stop_checks({"h_S": self.h_S, "h_D": self.h_D})
        return out or self._derived_checks("BPR")


@dataclass(frozen=True)
class FAVParams(_Pneumatic):
    """Fixed auxiliary volume suspension: air spring S joined to a reservoir A through a resistance.

    Parameters
    ----------
    M : float [kg]  quarter-car sprung mass (quarter-car FMU only)
    A_S, V_S0 : spring piston area [m2] and static volume [m3]
    V_A0 : float [m3]  reservoir volume
    P_0, T_0 : static absolute pressure [Pa] and temperature [K] of spring and reservoir
    R : float [s Pa/kg]  linear fluidic resistance (Eq. 9)
    h_S : float [m]  semi-stroke of the spring cylinder
    thermal : bool  true: energy balance per chamber with wall heat transfer ``h_w`` [W/(m2 K)] to walls at
        ``T_w`` [K] through ``A_w_S``, ``A_w_A`` [m2] (0: ``thermal.wall_temperature``, ``thermal.wall_areas``)
    """

    M: float = _p(500.0, "kg", "Quarter-car sprung mass")
    A_S: float = _p(_FAV["A_S"], "m2", "Piston area of the spring cylinder S", display="cm2")
    V_S0: float = _p(_FAV["V_S0"], "m3", "Static volume of the spring chamber S", display="L")
    V_A0: float = _p(_FAV["V_A0"], "m3", "Volume of the auxiliary reservoir A", display="L")
    P_0: float = _p(_FAV["P_0"], "Pa", "Static absolute pressure of spring and reservoir", "gt_patm", display="bar")
    T_0: float = _p(_FAV["T_0"], "K", "Static temperature of spring and reservoir", display="degC")
    R: float = _p(_FAV["R"], "Pa.s/kg", "Linear fluidic resistance between S and A (resistance = 1)")
    h_S: float = _p(0.1, "m", "Semi-stroke of the spring cylinder", display="mm")
    resistance: int = _p(RESISTANCE_LINEAR, "", "Resistance law: 1 linear R, 2 laminar pipe, 3 ISO 6358 orifice",
                         "resistance")
    D: float = _p(pipe_diameter_for(_FAV["R"], PIPE_LENGTH, c.MU_AIR, _RHO0), "m",
                  "Laminar pipe diameter (resistance = 2)", display="mm")
    L: float = _p(PIPE_LENGTH, "m", "Laminar pipe length (resistance = 2)", display="mm")
    mu: float = _p(c.MU_AIR, "Pa.s", "Dynamic viscosity of air (resistance = 2)")
    C: float = _p(ORIFICE_C_DEFAULT["FAV"], "m3/(s.Pa)", "ISO 6358 sonic conductance (resistance = 3)")
    b: float = _p(c.B_CRIT, "1", "ISO 6358 critical pressure ratio (resistance = 3)", "unit_interval")
    b_lam: float = _p(c.B_LAM, "1", "ISO 6358 laminar flow pressure ratio: above it the flow is linear in the "
                                    "pressure difference (resistance = 3)", "laminar_ratio")
    linearized: bool = _p(True, "", "true: the paper's linearized model; false: nonlinear chambers (Eq. 2, or the "
                                    "energy balance with thermal = true)", "bool")
    gamma: float = _GAS["gamma"]
    R_g: float = _GAS["R_g"]
    P_atm: float = _GAS["P_atm"]
    g: float = _GAS["g"]
    end_stops: bool = _STOPS["end_stops"]
    stop_clearance: float = _STOPS["stop_clearance"]
    k_stop: float = _STOPS["k_stop"]
    k3_stop: float = _STOPS["k3_stop"]
    c_stop: float = _STOPS["c_stop"]
    thermal: bool = _THERMAL_FAV["thermal"]
    h_w: float = _THERMAL_FAV["h_w"]
    T_w: float = _THERMAL_FAV["T_w"]
    A_w_S: float = _THERMAL_FAV["A_w_S"]
    A_w_A: float = _THERMAL_FAV["A_w_A"]

    @property
    def _resistance_P0(self) -> float:
        return self.P_0

    @property
    def _resistance_T0(self) -> float:
        return self.T_0

    def _cross_checks(self) -> List[Violation]:
        out = self._gas_checks() + self._travel("h_S", self.h_S, self.A_S, self.V_S0, "V_S0", "A_S")
        out += self._stop_checks({"h_S": self.h_S})
        return out or self._derived_checks("FAV")


@dataclass(frozen=True)
class PassiveParams(_Validated):
    """Passive reference: linear metal spring and oil damper (Eq. 34).

    Parameters
    ----------
    M : float [kg]  sprung mass
    omega_n : float [rad/s]  natural frequency (default 1.4 Hz = 8.796 rad/s)
    zeta : float [1]  damping ratio (default 0.35)
    h_S : float [m]  semi-stroke (travel limit)
    """

    M: float = _p(500.0, "kg", "Quarter-car sprung mass")
    omega_n: float = _p(2.0 * math.pi * 1.4, "rad/s", "Natural frequency of the passive suspension", display="Hz")
    zeta: float = _p(0.35, "1", "Damping ratio of the passive suspension", "nonneg")
    h_S: float = _p(0.1, "m", "Semi-stroke of the suspension", display="mm")
    g: float = _GAS["g"]
    end_stops: bool = _STOPS["end_stops"]
    stop_clearance: float = _STOPS["stop_clearance"]
    k_stop: float = _STOPS["k_stop"]
    k3_stop: float = _STOPS["k3_stop"]
    c_stop: float = _STOPS["c_stop"]

    def _cross_checks(self) -> List[Violation]:
        # the derived coefficients follow from fields the other rules have passed
        return self._stop_checks({"h_S": self.h_S}) or derived.passive_violations(self) + _tyre_checks(self)


class _TwoMass:
    """Two-mass quarter-car: the one-mass design plus a wheel of mass m_u on a point-contact tyre.

    The static equilibrium carries M g on the suspension (levelled as in the one-mass car) and
    (M + m_u) g on the tyre.
    """


def _tyre_checks(p) -> List[Violation]:
    """The rule of the tyre terms, for a two-mass design (none for another)."""
    return derived.tyre_violations(p) if isinstance(p, _TwoMass) else []


@dataclass(frozen=True)
class BPRParams2(BPRParams, _TwoMass):
    """BPR two-mass quarter-car: :class:`BPRParams` plus ``m_u`` [kg], ``k_t`` [N/m], ``c_t`` [N s/m]."""

    m_u: float = _TYRE["m_u"]
    k_t: float = _TYRE["k_t"]
    c_t: float = _TYRE["c_t"]


@dataclass(frozen=True)
class FAVParams2(FAVParams, _TwoMass):
    """FAV two-mass quarter-car: :class:`FAVParams` plus ``m_u`` [kg], ``k_t`` [N/m], ``c_t`` [N s/m]."""

    m_u: float = _TYRE["m_u"]
    k_t: float = _TYRE["k_t"]
    c_t: float = _TYRE["c_t"]


@dataclass(frozen=True)
class PassiveParams2(PassiveParams, _TwoMass):
    """Passive two-mass quarter-car: :class:`PassiveParams` (k = M omega_n^2, c = 2 zeta omega_n M) plus the tyre."""

    m_u: float = _TYRE["m_u"]
    k_t: float = _TYRE["k_t"]
    c_t: float = _TYRE["c_t"]


def levelling_violations(p) -> List[Violation]:
    """Quarter-car rule: the static force balances the weight, (P - P_atm) A_S = M g, within 1e-6.

    The paper's architectures keep the static height by adjusting the pressure
    (Section 2); a quarter-car whose pressure does not carry its mass is not at
    the equilibrium its outputs are measured from.
    """
    if isinstance(p, PassiveParams):
        return []
    name, P = ("P_S0", p.P_S0) if isinstance(p, BPRParams) else ("P_0", p.P_0)
    F0 = (P - p.P_atm) * p.A_S
    W = p.M * p.g
    if abs(F0 - W) > 1e-6 * W:
        level = p.P_atm + W / p.A_S
        return [Violation(name, P, "Pa", f"(P - P_atm)*A_S = M*g (levelled static equilibrium); "
                                         f"with M = {p.M!r} kg, A_S = {p.A_S!r} m2 that is {name} = {level!r} Pa")]
    return []

