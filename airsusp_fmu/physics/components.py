"""Section 3.1 components: chamber (variable volume or fixed reservoir), piston, fluidic resistances.

Standard library only. Sign conventions: a chamber's volume is
``V = V0 + sigma * A * x`` for a strut extension ``x`` [m]; ``sigma`` is +1 for
a chamber that grows when the strut extends, -1 for one that shrinks, 0 for a
fixed reservoir. A resistance's flow is positive from its first port to its
second [kg/s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

from . import constants as c
from .floats import ieee_div, ieee_pow


@dataclass(frozen=True)
class Chamber:
    """Volume with one inlet (Fig. 2a): adiabatic, perfect gas.

    Parameters
    ----------
    name : str
        Output name of its pressure (``P_S``, ``P_DA``, ...).
    A : float [m2]
        Piston area (0 for a reservoir).
    sigma : int
        +1, -1 or 0: how the volume follows the strut extension.
    V0, P0, T0 : float [m3], [Pa], [K]
        Static volume, absolute pressure and temperature.
    h : float [m]
        Semi-stroke of the cylinder (``inf`` for a reservoir).
    h_name : str
        Parameter name of the semi-stroke, for messages (``h_S``, ``h_D``).
    """

    name: str
    A: float
    sigma: int
    V0: float
    P0: float
    T0: float
    h: float = math.inf
    h_name: str = "h"

    # --- kinematics
    def volume(self, x: float) -> float:
        """Volume [m3] at strut extension ``x`` [m]."""
        return self.V0 + self.sigma * self.A * x

    # --- Eq. 2, nonlinear
    def temperature(self, P: float, gamma: float) -> float:
        """Adiabatic temperature [K] at pressure ``P`` [Pa]: T0 (P/P0)^((gamma-1)/gamma)."""
        return self.T0 * (P / self.P0) ** ((gamma - 1.0) / gamma)

    def pressure_rate(self, P: float, x: float, dx: float, G_in: float, gamma: float, R_g: float) -> float:
        """dP/dt [Pa/s] by Eq. 2 for inflow ``G_in`` [kg/s], extension ``x`` [m], rate ``dx`` [m/s]."""
        V = self.volume(x)
        return (-gamma * self.sigma * self.A * P * dx + gamma * R_g * self.temperature(P, gamma) * G_in) / V

    # Eq. 2 keeps the gas on the isentrope through (P0, T0): rho = rho0 (P/P0)^(1/gamma). With the
    # gas mass m = rho V as state, dm/dt = G_in and P = P0 (m / (rho0 V))^gamma; differentiating
    # gives Eq. 2 exactly, and a jump of x (a road held over a step) is an exact adiabatic compression.
    def density0(self, R_g: float) -> float:
        """Static density P0 / (R_g T0) [kg/m3]."""
        return self.P0 / (R_g * self.T0)

    def mass0(self, R_g: float) -> float:
        """Static gas mass rho0 V0 [kg]."""
        return self.density0(R_g) * self.V0

    def pressure(self, m: float, x: float, gamma: float, R_g: float) -> float:
        """Absolute pressure [Pa] of gas mass ``m`` [kg] at extension ``x`` [m] on the isentrope of Eq. 2."""
        return self.pressure_in(m, self.volume(x), gamma, R_g)

    def pressure_in(self, m: float, V: float, gamma: float, R_g: float) -> float:
        """:meth:`pressure` [Pa] of gas mass ``m`` [kg] at the chamber's volume ``V`` [m3] (computed by the caller)."""
        return self.P0 * (m / (self.density0(R_g) * V)) ** gamma

    def isentrope(self, m: float, V: float, gamma: float, R_g: float) -> Tuple[float, float]:
        """(P [Pa], T [K]) of gas mass ``m`` [kg] at volume ``V`` [m3] on the isentrope of Eq. 2.

        With the density ratio r = m / (rho0 V), P = P0 r^gamma (:meth:`pressure_in`, the same bits) and
        T = T0 r^(gamma-1) = T0 r^gamma / r, which equals :meth:`temperature` at P: one power for both (the
        nonlinear models' right-hand side spends most of its time in powers).
        """
        r = m / (self.density0(R_g) * V)
        s = r ** gamma
        return self.P0 * s, self.T0 * s / r

    # --- Eq. 4, linear: dp/dt = -k_x dx + k_G G_in with p = P - P0
    def linear_stiffness(self, gamma: float) -> float:
        """gamma P0 sigma A / V0 [Pa/m]: pressure change per unit extension at no flow (Eq. 4)."""
        return gamma * self.P0 * self.sigma * self.A / self.V0

    def linear_capacity(self, gamma: float, R_g: float) -> float:
        """gamma R_g T0 / V0 [Pa/kg]: pressure change per unit mass inflow (Eq. 4)."""
        return gamma * R_g * self.T0 / self.V0

    # --- Eq. 5-6, piston equilibrium
    def force(self, P: float, P_atm: float) -> float:
        """Force [N] the chamber's piston exerts along the extension: sigma A (P - P_atm) (Eq. 5)."""
        return self.sigma * self.A * (P - P_atm)

    def force_rate(self, dP: float) -> float:
        """d/dt of :meth:`force` [N/s] at the pressure rate ``dP`` [Pa/s]: sigma A dP/dt."""
        return self.sigma * self.A * dP


def reservoir(name: str, V0: float, P0: float, T0: float) -> Chamber:
    """A fixed volume (FAV's auxiliary volume): a chamber with no piston."""
    return Chamber(name=name, A=0.0, sigma=0, V0=V0, P0=P0, T0=T0)


# --------------------------------------------------------------------------- resistances
@dataclass(frozen=True)
class LinearResistance:
    """Eq. 9: G = (P_1 - P_2) / R, ``R`` [s Pa/kg]."""

    R: float
    #: the flow reads no temperature (the laminar pipe and the orifice read the upstream one)
    reads_temperature = False

    def flow(self, P1: float, T1: float, P2: float, T2: float, R_g: float) -> float:
        return (P1 - P2) / self.R

    def linear_R(self, P0: float, T0: float, R_g: float) -> float:
        return self.R

    def static_R(self, P0: float, T0: float, R_g: float) -> float:
        """Resistance [s Pa/kg] to a small flow about the static state: R."""
        return self.R


def sutherland_viscosity(mu0: float, T0: float, T: float) -> float:
    """Dynamic viscosity [Pa s] of air at ``T`` [K] from ``mu0`` [Pa s] at ``T0`` [K], Sutherland's law:
    mu0 (T/T0)^(3/2) (T0 + S) / (T + S), S = ``constants.SUTHERLAND_S_AIR`` = 110.4 K."""
    S = c.SUTHERLAND_S_AIR
    return mu0 * (T / T0) ** 1.5 * (T0 + S) / (T + S)


@dataclass(frozen=True)
class LaminarPipe:
    """Eq. 8: G = rho_U pi D^4 / (128 mu L) (P_U - P_D), rho_U the upstream density P_U / (R_g T_U).

    ``D``, ``L`` [m], ``mu`` [Pa s]. Flow runs either way; the upstream side is
    the one at the higher pressure, so G is continuous (and zero) at P_1 = P_2.
    ``T_mu`` [K] > 0: ``mu`` is the viscosity at ``T_mu`` and the flow uses
    :func:`sutherland_viscosity` at the upstream temperature (the chambers' energy
    balance); 0 (default): ``mu`` at every temperature (the paper's isentropic model).
    """

    #: the flow reads the upstream (higher-pressure) port's temperature
    reads_temperature = True

    D: float
    L: float
    mu: float
    T_mu: float = 0.0

    def _k(self) -> float:
        return math.pi * self.D ** 4 / (128.0 * self.mu * self.L)

    def flow(self, P1: float, T1: float, P2: float, T2: float, R_g: float) -> float:
        if self.T_mu > 0.0:
            Pu, Tu = (P1, T1) if P1 >= P2 else (P2, T2)
            mu = sutherland_viscosity(self.mu, self.T_mu, Tu)
            return Pu / (R_g * Tu) * math.pi * self.D ** 4 / (128.0 * mu * self.L) * (P1 - P2)
        rho_u = P1 / (R_g * T1) if P1 >= P2 else P2 / (R_g * T2)
        return rho_u * self._k() * (P1 - P2)

    def reynolds(self, G: float) -> float:
        """Reynolds number 4 |G| / (pi D mu) [1] of a mass flow ``G`` [kg/s] (laminar up to ``RE_LAMINAR``)."""
        return 4.0 * abs(G) / (math.pi * self.D * self.mu)

    def linear_R(self, P0: float, T0: float, R_g: float) -> float:
        """Equivalent linear resistance [s Pa/kg] at the static state P0, T0 (``_k``'s bits; a pipe beyond doubles
        gives inf, 0 or nan, as in C, for the rule that refuses it to name)."""
        return ieee_div(R_g * T0, P0 * ieee_div(math.pi * ieee_pow(self.D, 4), 128.0 * self.mu * self.L))

    def static_R(self, P0: float, T0: float, R_g: float) -> float:
        """Resistance [s Pa/kg] to a small flow about the static state: :meth:`linear_R`."""
        return self.linear_R(P0, T0, R_g)


@dataclass(frozen=True)
class Orifice:
    """Eq. 7, ISO 6358: sonic conductance ``C`` [m3/(s Pa)], critical pressure ratio ``b`` [1].

    Choked for P_D/P_U <= b, subsonic above; both directions. The ISO law has
    an infinite slope at P_D/P_U -> 1; above the laminar flow pressure ratio
    ``b_lam`` [1] (default 0.999, ``constants.B_LAM``) the flow is linear in the
    pressure difference, continued from the subsonic flow at b_lam to zero, so
    the law stays continuous and Lipschitz through zero pressure difference
    (with b = 0.5 it changes the flow only where it is below 6.3 % of the choked
    flow: sqrt(1 - ((b_lam - b) / (1 - b))^2)).
    """

    #: the flow reads the upstream (higher-pressure) port's temperature
    reads_temperature = True

    C: float
    b: float
    b_lam: float = c.B_LAM

    def _one_way(self, Pu: float, Tu: float, Pd: float) -> float:
        choked = self.C * Pu * c.RHO_ANR * math.sqrt(c.T_ANR / Tu)
        r = Pd / Pu
        if r <= self.b:
            return choked
        if r <= self.b_lam:
            return choked * math.sqrt(1.0 - ((r - self.b) / (1.0 - self.b)) ** 2)
        g_edge = choked * math.sqrt(1.0 - ((self.b_lam - self.b) / (1.0 - self.b)) ** 2)
        return g_edge * (1.0 - r) / (1.0 - self.b_lam)

    def flow(self, P1: float, T1: float, P2: float, T2: float, R_g: float) -> float:
        if P1 >= P2:
            return self._one_way(P1, T1, P2)
        return -self._one_way(P2, T2, P1)

    def linear_R(self, P0: float, T0: float, R_g: float) -> float:  # pragma: no cover - guarded by params
        raise ValueError("the ISO 6358 orifice has no linearization at zero pressure difference")

    def static_R(self, P0: float, T0: float, R_g: float) -> float:
        """Resistance [s Pa/kg] to a small flow about the static state: the inverse slope of the laminar region's
        flow, (1 - b_lam) / (C rho_ANR sqrt(T_ANR / T0) sqrt(1 - ((b_lam - b) / (1 - b))^2)). Not a linearization
        (the law's own slope at zero pressure difference is infinite): the resistance an orifice design's Table 1
        coefficients are checked with (``derived``), so the refusal names C, b, b_lam."""
        edge = math.sqrt(1.0 - ieee_pow((self.b_lam - self.b) / (1.0 - self.b), 2))
        return ieee_div(1.0 - self.b_lam, self.C * c.RHO_ANR * math.sqrt(c.T_ANR / T0) * edge)


# --------------------------------------------------------------------------- beyond the paper
@dataclass(frozen=True)
class Tyre:
    """Point-contact tyre: a spring ``k_t`` [N/m] and a damper ``c_t`` [N s/m] that can only push.

    The penetration ``delta = delta0 + u - z_u`` [m] counts from the unloaded contact,
    ``delta0 = static_load / k_t`` being the static deflection under ``static_load``
    [N] (the weight (M + m_u) g of sprung and unsprung masses). The wheel is in
    contact while ``delta > 0`` and the law ``k_t delta + c_t delta'`` pushes (> 0);
    otherwise it carries no load and the wheel flies. :meth:`contact_margin` is one
    continuous function of the state that is > 0 exactly in contact, so an
    integrator can locate lift-off and landing as its zero crossings.
    """

    k_t: float
    c_t: float
    static_load: float

    @property
    def static_deflection(self) -> float:
        """delta0 = static_load / k_t [m]."""
        return self.static_load / self.k_t

    def penetration(self, u: float, z_u: float) -> float:
        """delta [m] for road ``u`` and wheel ``z_u`` [m], both from static equilibrium."""
        return self.static_deflection + u - z_u

    def contact_law(self, u: float, du: float, z_u: float, v_u: float) -> float:
        """k_t delta + c_t delta' [N]: the load while in contact (continued outside it, for event location)."""
        return self.k_t * self.penetration(u, z_u) + self.c_t * (du - v_u)

    def dynamic_law(self, u: float, du: float, z_u: float, v_u: float) -> float:
        """k_t (u - z_u) + c_t (du - v_u) [N]: the contact law minus the static load (linear in the state)."""
        return self.k_t * (u - z_u) + self.c_t * (du - v_u)

    def contact_margin(self, u: float, du: float, z_u: float, v_u: float) -> float:
        """min(delta, law / k_t) [m]: > 0 in contact, <= 0 in flight (continuous in the state)."""
        return min(self.penetration(u, z_u), self.contact_law(u, du, z_u, v_u) / self.k_t)

    def force(self, u: float, du: float, z_u: float, v_u: float) -> float:
        """Total tyre load [N] on the wheel: the contact law in contact, 0 in flight."""
        if self.contact_margin(u, du, z_u, v_u) > 0.0:
            return self.contact_law(u, du, z_u, v_u)
        return 0.0


@dataclass(frozen=True)
class EndStop:
    """Bump and rebound stops: elastomer buffers that engage at ``|x| > clearance`` [m] of stroke.

    Past the clearance, with deflection ``d = |x| - clearance`` [m], the buffer
    pushes back with ``max(0, k d + k3 d^3 + c d')`` [N] (a progressive spring:
    ``k`` [N/m], ``k3`` [N/m3], and a damper ``c`` [N s/m]; it never pulls).
    The force on the body along the extension is minus the sign of x times that:
    the rebound stop (x > 0) pulls the body down, the bump stop (x < 0) pushes it up.
    """

    clearance: float
    k: float
    k3: float
    c: float

    def side(self, x: float) -> int:
        """+1 on the rebound stop, -1 on the bump stop, 0 free."""
        if x > self.clearance:
            return 1
        if x < -self.clearance:
            return -1
        return 0

    def deflection(self, x: float) -> float:
        """d = max(0, |x| - clearance) [m]."""
        return max(0.0, abs(x) - self.clearance)

    def force_on(self, side: int, x: float, dx: float) -> float:
        """Force [N] along the extension of the stop on ``side`` (+1, -1), continued past its engagement."""
        d = side * x - self.clearance
        return -side * max(0.0, self.k * d + self.k3 * d ** 3 + self.c * side * dx)

    def force(self, x: float, dx: float) -> float:
        """Force [N] of the stops on the body along the extension at stroke ``x`` [m], rate ``dx`` [m/s]."""
        s = self.side(x)
        return self.force_on(s, x, dx) if s else 0.0

    def force_rate(self, x: float, dx: float) -> float:
        """d/dt of :meth:`force` [N/s] along the ramp x + dx t (dx held): -(k + 3 k3 d^2) dx while the
        buffer pushes, 0 while free or clamped (the damping c dx is constant along the ramp)."""
        s = self.side(x)
        if not s or self.force_on(s, x, dx) == 0.0:
            return 0.0
        d = s * x - self.clearance
        return -(self.k + 3.0 * self.k3 * d * d) * dx

    def stored_energy(self, x: float) -> float:
        """Elastic energy [J] in the buffer: k d^2 / 2 + k3 d^4 / 4."""
        d = self.deflection(x)
        return 0.5 * self.k * d * d + 0.25 * self.k3 * d ** 4
