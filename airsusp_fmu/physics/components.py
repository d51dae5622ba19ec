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

from . import constants as c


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
        return self.P0 * (m / (self.density0(R_g) * self.volume(x))) ** gamma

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


def reservoir(name: str, V0: float, P0: float, T0: float) -> Chamber:
    """A fixed volume (FAV's auxiliary volume): a chamber with no piston."""
    return Chamber(name=name, A=0.0, sigma=0, V0=V0, P0=P0, T0=T0)


# --------------------------------------------------------------------------- resistances
@dataclass(frozen=True)
class LinearResistance:
    """Eq. 9: G = (P_1 - P_2) / R, ``R`` [s Pa/kg]."""

    R: float

    def flow(self, P1: float, T1: float, P2: float, T2: float, R_g: float) -> float:
        return (P1 - P2) / self.R

    def linear_R(self, P0: float, T0: float, R_g: float) -> float:
        return self.R


@dataclass(frozen=True)
class LaminarPipe:
    """Eq. 8: G = rho_U pi D^4 / (128 mu L) (P_U - P_D), rho_U the upstream density P_U / (R_g T_U).

    ``D``, ``L`` [m], ``mu`` [Pa s]. Flow runs either way; the upstream side is
    the one at the higher pressure, so G is continuous (and zero) at P_1 = P_2.
    """

    D: float
    L: float
    mu: float

    def _k(self) -> float:
        return math.pi * self.D ** 4 / (128.0 * self.mu * self.L)

    def flow(self, P1: float, T1: float, P2: float, T2: float, R_g: float) -> float:
        rho_u = P1 / (R_g * T1) if P1 >= P2 else P2 / (R_g * T2)
        return rho_u * self._k() * (P1 - P2)

    def reynolds(self, G: float) -> float:
        """Reynolds number 4 |G| / (pi D mu) [1] of a mass flow ``G`` [kg/s] (laminar up to ``RE_LAMINAR``)."""
        return 4.0 * abs(G) / (math.pi * self.D * self.mu)

    def linear_R(self, P0: float, T0: float, R_g: float) -> float:
        """Equivalent linear resistance [s Pa/kg] at the static state P0, T0."""
        return R_g * T0 / (P0 * self._k())


@dataclass(frozen=True)
class Orifice:
    """Eq. 7, ISO 6358: sonic conductance ``C`` [m3/(s Pa)], critical pressure ratio ``b`` [1].

    Choked for P_D/P_U <= b, subsonic above; both directions. The ISO law has
    an infinite slope at P_D/P_U -> 1; over the last ``r_lin`` of pressure ratio
    (1 - P_D/P_U < r_lin, default 1e-4) the flow is continued linearly to zero,
    so the law stays continuous and Lipschitz through zero pressure difference
    (a regularization that changes the flow only where it is below 2% of the
    choked flow).
    """

    C: float
    b: float
    r_lin: float = 1e-4

    def _one_way(self, Pu: float, Tu: float, Pd: float) -> float:
        choked = self.C * Pu * c.RHO_ANR * math.sqrt(c.T_ANR / Tu)
        r = Pd / Pu
        if r <= self.b:
            return choked
        if 1.0 - r >= self.r_lin:
            return choked * math.sqrt(1.0 - ((r - self.b) / (1.0 - self.b)) ** 2)
        rl = 1.0 - self.r_lin
        g_edge = choked * math.sqrt(1.0 - ((rl - self.b) / (1.0 - self.b)) ** 2)
        return g_edge * (1.0 - r) / self.r_lin

    def flow(self, P1: float, T1: float, P2: float, T2: float, R_g: float) -> float:
        if P1 >= P2:
            return self._one_way(P1, T1, P2)
        return -self._one_way(P2, T2, P1)

    def linear_R(self, P0: float, T0: float, R_g: float) -> float:  # pragma: no cover - guarded by params
        raise ValueError("the ISO 6358 orifice has no linearization at zero pressure difference")
