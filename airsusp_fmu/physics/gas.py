"""The chambers' gas models an assembly integrates: one class per (linearized, thermal) choice.

Standard library only. Each model holds a :class:`~.architectures.Network` and gives, from its chamber
states ``yc`` at strut extension ``x`` [m] (rate ``dx`` [m/s]), the absolute pressures, temperatures,
flows, state rates and the rate of work dissipated at the resistances:

- :class:`IsentropicGas` (nonlinear, thermal = false): gas masses m_i [kg] on the isentropes of Eq. 2;
- :class:`EnergyBalanceGas` (nonlinear, thermal = true): masses m_i then internal energies U_i [J],
  P_i = (gamma-1) U_i / V_i, T_i = U_i / (m_i c_v), the enthalpy of a flow carried at its upstream
  temperature, the wall heat h_w A_w_i (T_w - T_i);
- :class:`LinearIsentropicGas` (linearized, thermal = false): q_i = p_i + c_i x [Pa] (Eq. 4, 9);
- :class:`LinearThermalGas` (linearized, thermal = true): mass perturbations dm_i [kg] then temperature
  perturbations theta_i [K], m0 c_v dtheta/dt = -P0 sigma A dx/dt + R_g T0 G_in - h_w A_w theta,
  p_i / P0 = dm_i / m0 + theta_i / T0 - sigma A x / V0 (with h_w = 0 exactly Eq. 4).

The dissipated work (output ``E_diss``) is the isentropic enthalpy drop of each link's flow,
|G| c_p T_up (1 - (P_down / P_up)^((gamma-1)/gamma)); in the linearized models its quadratic limit
(p_a - p_b)^2 / (R rho0), rho0 the upstream chamber's static density.
"""
from __future__ import annotations

import math
from typing import List, Sequence, Tuple

from .errors import IntegrationError, StrokeLimitError, Violation


def gas_model(net, linearized: bool):
    """The gas model of ``net`` (thermal when the network has walls)."""
    if linearized:
        return LinearThermalGas(net) if net.walls is not None else LinearIsentropicGas(net)
    return EnergyBalanceGas(net) if net.walls is not None else IsentropicGas(net)


def _net_inflow(net, G: Sequence[float]) -> List[float]:
    G_in = [0.0] * len(net.chambers)
    for ln, gl in zip(net.links, G):
        G_in[ln.a] -= gl
        G_in[ln.b] += gl
    return G_in


class IsentropicGas:
    """Eq. 2 per chamber, gas masses as states (``Network.pressures``, ``Network.mass_rates``)."""

    linear = False

    def __init__(self, net):
        self.net = net
        self.n = len(net.chambers)
        k = (net.gamma - 1.0) / net.gamma
        self._cp = net.gamma * net.R_g / (net.gamma - 1.0)
        self._k = k

    def initial(self) -> List[float]:
        return self.net.static_masses()

    def atol(self) -> List[float]:
        return [1e-12 * m0 for m0 in self.net.static_masses()]

    def pressures(self, yc, x: float) -> List[float]:
        return self.net.pressures(yc, x)

    def temperatures(self, yc, P) -> List[float]:
        return self.net.isentropic_temperatures(P)

    def flows(self, yc, P) -> List[float]:
        return self.net.flows(P)

    def rates(self, yc, x: float, dx: float) -> Tuple[List[float], List[float], float]:
        """(P [Pa], d yc/dt, dE_diss/dt [W]) at the chamber states ``yc``."""
        net = self.net
        P = net.pressures(yc, x)
        T = net.isentropic_temperatures(P)
        G = [ln.law.flow(P[ln.a], T[ln.a], P[ln.b], T[ln.b], net.R_g) for ln in net.links]
        return P, _net_inflow(net, G), self.dissipation(P, T, G)

    def dissipation(self, P, T, G) -> float:
        """sum over links of |G| c_p T_up (1 - (P_down/P_up)^((gamma-1)/gamma)) [W]."""
        out = 0.0
        for ln, g in zip(self.net.links, G):
            up, down = (ln.a, ln.b) if g >= 0.0 else (ln.b, ln.a)
            out += abs(g) * self._cp * T[up] * (1.0 - (P[down] / P[up]) ** self._k)
        return out

    def pressure_rates(self, yc, P, x: float, dx: float) -> List[float]:
        return self.net.pressure_rates(P, x, dx)

    def wall_heat(self, T) -> float:
        return 0.0


class EnergyBalanceGas(IsentropicGas):
    """The chambers' energy balance: states m_0..m_{n-1}, then U_0..U_{n-1} (see the module)."""

    def __init__(self, net):
        super().__init__(net)
        self._cv = net.R_g / (net.gamma - 1.0)
        w = net.walls
        self._hA = [w.h_w * a for a in w.areas]
        self._T_w = w.T_w

    def initial(self) -> List[float]:
        m0 = self.net.static_masses()
        return m0 + [m * self._cv * ch.T0 for m, ch in zip(m0, self.net.chambers)]

    def atol(self) -> List[float]:
        m0 = self.net.static_masses()
        return [1e-12 * m for m in m0] + [1e-12 * m * self._cv * ch.T0 for m, ch in zip(m0, self.net.chambers)]

    def state(self, yc, x: float) -> Tuple[List[float], List[float]]:
        """(P [Pa], T [K]) of the states: P = (gamma-1) U / V, T = U / (m c_v)."""
        n, P, T = self.n, [], []
        for i, ch in enumerate(self.net.chambers):
            V, m, U = ch.volume(x), yc[i], yc[n + i]
            if V <= 0.0:
                raise StrokeLimitError(Violation("x", x, "m", f"the volume of chamber {ch.name[2:]} stays > 0"))
            if not (m > 0.0 and U > 0.0):
                raise IntegrationError(f"gas mass {m!r} kg or internal energy {U!r} J of chamber {ch.name[2:]} "
                                       f"left the physical range (> 0)")
            P.append((self.net.gamma - 1.0) * U / V)
            T.append(U / (m * self._cv))
        return P, T

    def pressures(self, yc, x: float) -> List[float]:
        return self.state(yc, x)[0]

    def temperatures(self, yc, P) -> List[float]:
        n = self.n
        return [yc[n + i] / (yc[i] * self._cv) for i in range(n)]

    def flows(self, yc, P) -> List[float]:
        T = self.temperatures(yc, P)
        return [ln.law.flow(P[ln.a], T[ln.a], P[ln.b], T[ln.b], self.net.R_g) for ln in self.net.links]

    def rates(self, yc, x: float, dx: float):
        net, n = self.net, self.n
        P, T = self.state(yc, x)
        G = [ln.law.flow(P[ln.a], T[ln.a], P[ln.b], T[ln.b], net.R_g) for ln in net.links]
        dm = _net_inflow(net, G)
        dU = [-p * ch.sigma * ch.A * dx + hA * (self._T_w - t)
              for ch, p, t, hA in zip(net.chambers, P, T, self._hA)]
        for ln, g in zip(net.links, G):
            H = g * self._cp * (T[ln.a] if g >= 0.0 else T[ln.b])   # enthalpy at the upstream temperature
            dU[ln.a] -= H
            dU[ln.b] += H
        return P, dm + dU, self.dissipation(P, T, G)

    def pressure_rates(self, yc, P, x: float, dx: float) -> List[float]:
        """dP/dt = ((gamma-1) dU/dt - P dV/dt) / V [Pa/s]."""
        _, r, _ = self.rates(yc, x, dx)
        g1 = self.net.gamma - 1.0
        return [(g1 * r[self.n + i] - p * ch.sigma * ch.A * dx) / ch.volume(x)
                for i, (ch, p) in enumerate(zip(self.net.chambers, P))]

    def wall_heat(self, T) -> float:
        """Heat from the gas to the walls [W]: sum of h_w A_w_i (T_i - T_w)."""
        return sum(hA * (t - self._T_w) for hA, t in zip(self._hA, T))


class LinearIsentropicGas:
    """Eq. 4 and 9 in the states q_i = p_i + c_i x (``Network.linear_q_rates``)."""

    linear = True

    def __init__(self, net):
        self.net = net
        self.n = len(net.chambers)
        self._qf = net.linear_q_rates()
        self.dissipation_links = [(ln, Rl * ln_rho0(net, ln)) for ln, Rl in zip(net.links, net.linear_R())]

    def initial(self) -> List[float]:
        return [0.0] * self.n

    def pressures(self, yc, x: float) -> List[float]:
        return self.net.linear_pressures(yc, x)

    def temperatures(self, yc, P) -> List[float]:
        return self.net.linear_temperatures(P)

    def flows(self, yc, P) -> List[float]:
        return self.net.linear_flows(P)

    def rates(self, yc, x: float, dx: float) -> Tuple[List[float], List[float], float]:
        P = self.pressures(yc, x)
        return P, self._qf(yc, x), self.dissipation(P)

    def dissipation(self, P) -> float:
        """sum over links of (p_a - p_b)^2 / (R rho0) [W]."""
        return sum((P[ln.a] - P[ln.b]) ** 2 / Rr for ln, Rr in self.dissipation_links)

    def pressure_rates(self, yc, P, x: float, dx: float) -> List[float]:
        return self.net.linear_pressure_rates(self._qf(yc, x), dx)

    def wall_heat(self, T) -> float:
        return 0.0


def ln_rho0(net, ln) -> float:
    """Static density [kg/m3] of a link's upstream chamber (its first port: both ports share P0, T0 here)."""
    return net.chambers[ln.a].density0(net.R_g)


class LinearThermalGas(LinearIsentropicGas):
    """The linearized energy balance: states dm_0..dm_{n-1} [kg], then theta_0..theta_{n-1} [K] (see the module)."""

    def __init__(self, net):
        super().__init__(net)
        self._cv = net.R_g / (net.gamma - 1.0)
        self._m0 = net.static_masses()
        self._hA = [net.walls.h_w * a for a in net.walls.areas]
        self._R = net.linear_R()   # the wall is at the static temperature (a rule of the parameters)

    def initial(self) -> List[float]:
        return [0.0] * (2 * self.n)

    def pressures(self, yc, x: float) -> List[float]:
        n = self.n
        return [ch.P0 + ch.P0 * (yc[i] / m0 + yc[n + i] / ch.T0 - ch.sigma * ch.A * x / ch.V0)
                for i, (ch, m0) in enumerate(zip(self.net.chambers, self._m0))]

    def temperatures(self, yc, P) -> List[float]:
        return [ch.T0 + yc[self.n + i] for i, ch in enumerate(self.net.chambers)]

    def _rates_at(self, yc, P, dx: float) -> List[float]:
        net, n = self.net, self.n
        G_in = _net_inflow(net, [(P[ln.a] - P[ln.b]) / Rl for ln, Rl in zip(net.links, self._R)])
        dtheta = [(-ch.P0 * ch.sigma * ch.A * dx + net.R_g * ch.T0 * g - hA * yc[n + i]) / (m0 * self._cv)
                  for i, (ch, g, hA, m0) in enumerate(zip(net.chambers, G_in, self._hA, self._m0))]
        return G_in + dtheta

    def rates(self, yc, x: float, dx: float):
        P = self.pressures(yc, x)
        return P, self._rates_at(yc, P, dx), self.dissipation(P)

    def pressure_rates(self, yc, P, x: float, dx: float) -> List[float]:
        """dp/dt = P0 (d(dm)/dt / m0 + dtheta/dt / T0 - sigma A dx / V0) [Pa/s]."""
        r, n = self._rates_at(yc, P, dx), self.n
        return [ch.P0 * (r[i] / m0 + r[n + i] / ch.T0 - ch.sigma * ch.A * dx / ch.V0)
                for i, (ch, m0) in enumerate(zip(self.net.chambers, self._m0))]

    def wall_heat(self, T) -> float:
        return sum(hA * (t - ch.T0) for hA, t, ch in zip(self._hA, T, self.net.chambers))
