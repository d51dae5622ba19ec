"""Assemblies the FMUs run: the quarter-car (Eq. 25-26, no tyre) and the strut (force element).

Each assembly holds its state and advances it over a communication step
[t, t + h] with a ramp input ``w(t + tau) = w0 + dw0 tau`` (the road ``u, du``
for a quarter-car, the extension ``x, dx`` for a strut):

- linearized: the inputs are two extra states (w' = dw, dw' = 0), so the step
  is ``expm(A h)``, exact for any h;
- nonlinear: Dormand-Prince 5(4) sub-steps to ``rtol`` (default 1e-9; 2e-10
  with the ISO 6358 orifice, see ``default_rtol``) with
  per-state absolute tolerances. The chamber states are gas masses, from which
  Eq. 2's isentropes give the pressures, so a jump of the input (a value held
  over a step) compresses the chambers exactly.

States are plain lists of floats (see ``get_state``/``set_state``), so an FMU
can save and restore them exactly.
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence

from .architectures import Network, network_for
from .errors import InputError, ParameterError, StrokeLimitError, Violation
from .components import EndStop, Tyre
from .constants import RESISTANCE_ORIFICE
from .integrators import ExactLinearStep, dopri45, hybrid_step
from .linalg import affine_map, expm, linear_matrix, matvec
from .params import PassiveParams, levelling_violations
from .rules import violation
from .table1 import passive_coefficients

#: default relative tolerance of the nonlinear sub-steps
RTOL = 1e-9
#: ... with the ISO 6358 orifice (Eq. 7): its flow is steep and kinked near zero pressure difference (2 % of
#: the choked flow over the last 1e-4 of pressure ratio), so m_flow amplifies a gas mass's relative error
#: about 1e4 times; at 1e-9 it was off by up to 2.4e-4 of its peak against an independent integration, at
#: 2e-10 within 1e-4 (tests/test_nonlinear_accuracy.py) for about 1.15 times the evaluations
RTOL_ORIFICE = 2e-10


def default_rtol(params) -> float:
    """Relative tolerance of the nonlinear sub-steps: :data:`RTOL_ORIFICE` with the orifice, else :data:`RTOL`."""
    return RTOL_ORIFICE if getattr(params, "resistance", None) == RESISTANCE_ORIFICE else RTOL


def _finite(name: str, value: float, unit: str) -> float:
    problem = violation(name, value, unit, "finite")
    if problem is not None:
        raise InputError(problem)
    return float(value)


class _Assembly:
    """Common machinery: a state vector, an exact or adaptive step, ramp inputs."""

    input_names = ("w", "dw")
    input_units = ("m", "m/s")
    _out_map = None  # (names, C, d) of the linearized outputs, probed on first use
    stop = None      # components.EndStop when the end stops are on
    piecewise = False  # True: steps go through hybrid_step (tyre contact, end stops)

    def check_inputs(self, w: float, dw: float) -> None:
        """Raise :class:`InputError` for a non-finite input."""
        if not (math.isfinite(w) and math.isfinite(dw)):
            _finite(self.input_names[0], w, self.input_units[0])
            _finite(self.input_names[1], dw, self.input_units[1])

    def outputs(self, w: float, dw: float) -> Dict[str, float]:
        """Outputs [SI] at the current state for the input ``w``, rate ``dw`` (see ``_evaluate_outputs``).

        Linearized outputs are affine in (state, w, dw): they are evaluated as
        ``C [y, w, dw] + d``, with C and d probed once from ``_evaluate_outputs``.
        """
        if not self.linearized or self.stop is not None:  # the stops' force is not affine
            return self._evaluate_outputs(self.y, w, dw)
        if self._out_map is None:
            n = len(self.y)
            self._out_map = affine_map(lambda s: self._evaluate_outputs(s[:n], s[n], s[n + 1]), n + 2)
        names, C, d = self._out_map
        vals = matvec(C, list(self.y) + [w, dw])
        return {k: v + dk for k, v, dk in zip(names, vals, d)}

    def _energy_outputs(self, y, P) -> Dict[str, float]:
        """Q_w, E_diss, then the chambers' pressures ``P`` [Pa] and temperatures (``Network.energy_outputs``)."""
        T = self.net.linear_temperatures(P) if self.linearized else self.net.isentropic_temperatures(P)
        return self.net.energy_outputs(P, T, 0.0, 0.0)

    def get_state(self) -> List[float]:
        return list(self.y) + [self.h_try]

    def set_state(self, s: Sequence[float]) -> None:
        s = [float(v) for v in s]
        if len(s) != len(self.y) + 1:
            raise ValueError(f"state of length {len(s)}, expected {len(self.y) + 1}")
        self.y, self.h_try = s[:-1], s[-1]

    def reset(self) -> None:
        self.y = self.initial_state()
        self.h_try = 0.0

    def step(self, h: float, w: float, dw: float) -> None:
        """Advance over ``h`` [s] with the input ramp ``w + dw tau`` [m, m/s]."""
        problem = violation("communicationStepSize", h, "s", "positive")
        if problem is not None:
            raise InputError(problem)
        self.check_inputs(w, dw)
        h_try = self.h_try
        if self.piecewise:
            y_new, h_try = self._piecewise_step(h, w, dw)
        elif self.linearized:
            y_new = self._stepper.step(list(self.y) + [w, dw], h)[:-2]
        else:
            y_new, h_try, _ = dopri45(lambda t, y: self._rhs(y, w + dw * t, dw), 0.0, self.y, h,
                                      self.rtol, self._atol, self.h_try)
        self._check_end(y_new, w + dw * h)   # a refused step leaves the whole state as it was
        self.y, self.h_try = y_new, h_try

    # ------------------------------------------------------------------ piecewise-smooth steps
    #: bisection width [s] to which a contact or end-stop change is located
    EVENT_TOL = 1e-10

    def _piecewise_step(self, h: float, w: float, dw: float):
        """One step of a model with modes (tyre contact, end stops), each mode's change located in time.

        A mode whose dynamics are linear (a linearized model, no stop engaged) is advanced by
        its exact propagator; any other by Dormand-Prince to ``rtol``. See ``hybrid_step``.
        """
        # equal pieces h / n <= max_piece: every piece of a step without a mode change reuses one
        # cached propagator (the last one differs from h / n by rounding only)
        n = max(1, math.ceil(h / self._max_piece * (1.0 - 1e-12))) if math.isfinite(self._max_piece) else 1
        self._piece = h / n

        def advance(mode, t, y, tau, hint):
            return self._advance(mode, t, y, tau, hint, w, dw)
        y, hint, _ = hybrid_step(advance, lambda t, y: self._mode(y, w + dw * t, dw), self.y, h,
                                 self._piece, self.EVENT_TOL, self.h_try)
        return y, hint

    def _advance(self, mode, t, y, tau, hint, w, dw):
        if self.linearized and self._mode_is_linear(mode):
            A, stepper = self._linear_mode(mode)
            # the regular pieces reuse a cached propagator; a bisection's trial lengths and the rest
            # of a step after a mode change do not
            P = (stepper.propagator(self._piece) if abs(tau - self._piece) <= 1e-13 * self._piece
                 else expm([[a * tau for a in row] for row in A]))
            n = len(y)
            return matvec(P, list(y) + [w + dw * t, dw, 1.0])[:n], hint
        y1, hint1, _ = dopri45(lambda tt, yy: self._rhs_mode(yy, w + dw * (t + tt), dw, mode, 1.0), 0.0, y, tau,
                               self.rtol, self._atol_pw, hint)
        return y1, hint1

    def _linear_mode(self, mode):
        """(A, ExactLinearStep) of a linear mode on the state [y, u, du, 1] (the 1 carries constant loads)."""
        cache = self.__dict__.setdefault("_linear_modes", {})
        if mode not in cache:
            n = len(self.y)
            A = linear_matrix(lambda s: self._rhs_mode(s[:n], s[n], s[n + 1], mode, s[n + 2]) + [s[n + 1], 0.0, 0.0],
                              n + 3)
            cache[mode] = (A, ExactLinearStep(A))
        return cache[mode]

    def _mode_is_linear(self, mode) -> bool:
        return mode[1] == 0   # no end stop engaged

    def _setup_stops(self, params, mass: float, k_other: float) -> None:
        """The end stops of ``params`` (None when off) and the longest piece [s] of a piecewise step.

        A piece is 1/16 of the shortest period 2 pi sqrt(mass / k) of ``mass`` [kg] on the stiffest
        contact (``k_other`` [N/m] plus the stop's stiffness at the cylinder's end), so a contact
        that begins and ends within one piece cannot be missed.
        """
        self.stop = end_stop_for(params)
        k = k_other
        if self.stop is not None:
            d = max(getattr(params, "h_S", 0.1), getattr(params, "h_D", 0.0)) - self.stop.clearance
            k += self.stop.k + 3.0 * self.stop.k3 * d * d + self.stop.c * math.sqrt(max(k, 1.0) / mass)
        self._max_piece = 2.0 * math.pi * math.sqrt(mass / k) / 16.0 if k > 0.0 else math.inf


class QuarterCar(_Assembly):
    """Sprung mass M on a pneumatic suspension, road displacement at the base (Eq. 25-26).

    State: z [m], v [m/s] of the mass (from static equilibrium), then per
    chamber q_i [Pa] (linearized, q = p + c x) or the gas mass m_i [kg] (nonlinear).
    """

    input_names = ("u", "du")

    def __init__(self, params, rtol: Optional[float] = None):
        problems = levelling_violations(params)
        if problems:
            raise ParameterError(problems, "quarter-car")
        self.params = params
        self.net: Network = network_for(params)
        self.M = params.M
        self.g = params.g
        self.linearized = bool(params.linearized)
        self.rtol = default_rtol(params) if rtol is None else rtol
        n = len(self.net.chambers)
        self._atol = [1e-12, 1e-10] + [1e-12 * m0 for m0 in self.net.static_masses()]
        if self.linearized:
            qf = self.net.linear_q_rates()
            net = self.net

            def f(s):
                z, v, q, u, du = s[0], s[1], s[2:2 + n], s[2 + n], s[3 + n]
                x = z - u
                F = net.force(net.linear_pressures(q, x)) - net.static_force
                return [v, F / self.M] + qf(q, x) + [du, 0.0]
            self.A = linear_matrix(f, n + 4)
            self._stepper = ExactLinearStep(self.A)
            self._qf = qf
        self._setup_stops(params, self.M, 0.0)
        self.piecewise = self.stop is not None
        self._atol_pw = self._atol if not self.linearized else [1e-12, 1e-10] + [1e-6] * n
        self.reset()

    def initial_state(self) -> List[float]:
        if self.linearized:
            return [0.0, 0.0] + [0.0] * len(self.net.chambers)
        return [0.0, 0.0] + self.net.static_masses()

    def _mode(self, y, u, du):
        return (True, self.stop.side(y[0] - u))

    def _rhs_mode(self, y, u, du, mode, one):
        """Eq. 25-26 plus the engaged stop of ``mode`` (linearized: Eq. 4 in the q states)."""
        z, v = y[0], y[1]
        x = z - u
        if self.linearized:
            F = self.net.force(self.net.linear_pressures(y[2:], x)) - self.net.static_force
            rates = self._qf(y[2:], x)
        else:
            P = self.net.pressures(y[2:], x)
            F = self.net.force(P) - self.M * self.g * one
            rates = self.net.mass_rates(P)
        if mode[1]:
            F += self.stop.force_on(mode[1], x, v - du)
        return [v, F / self.M] + rates

    def _rhs(self, y, u, du):
        z, v = y[0], y[1]
        P = self.net.pressures(y[2:], z - u)
        F = self.net.force(P) - self.M * self.g
        return [v, F / self.M] + self.net.mass_rates(P)

    def check_inputs(self, u: float, du: float) -> None:
        """Finite road, and a stroke z - u within every cylinder's semi-stroke at the current state."""
        super().check_inputs(u, du)
        self.net.check_stroke(self.y[0] - u, "stroke")

    def _check_end(self, y, u_end):
        self.net.check_stroke(y[0] - u_end, "stroke")

    def _evaluate_outputs(self, y, u: float, du: float) -> Dict[str, float]:
        """Outputs for state ``y``, road ``u`` [m], ``du`` [m/s].

        ``F`` [N] is the dynamic force on the mass (total strut force minus M g).
        """
        x = y[0] - u
        P = self.net.linear_pressures(y[2:], x) if self.linearized else self.net.pressures(y[2:], x)
        if self.linearized:
            F = self.net.force(P) - self.net.static_force
            flows = self.net.linear_flows(P)
        else:
            F = self.net.force(P) - self.M * self.g
            flows = self.net.flows(P)
        F_stop = self.stop.force(x, y[1] - du) if self.stop is not None else 0.0
        F += F_stop
        out = {"z": y[0], "v": y[1], "a": F / self.M, "F": F, "stroke": x, "m_flow": flows[0], "F_stop": F_stop}
        out.update(self._energy_outputs(y, P))
        return out


class Strut(_Assembly):
    """The suspension alone, driven by its extension x [m] (x = z - u in a quarter-car).

    Outputs the total force ``F`` = F0 + ``F_dyn`` [N] on the body and its rate ``dF`` [N/s] along the
    step's input ramp x + dx (t - t_k), which a master can pass on to the body as the force's slope.
    """

    input_names = ("x", "dx")

    def __init__(self, params, rtol: Optional[float] = None):
        self.params = params
        self.net: Network = network_for(params)
        self.linearized = bool(params.linearized)
        self.rtol = default_rtol(params) if rtol is None else rtol
        n = len(self.net.chambers)
        self._atol = [1e-12 * m0 for m0 in self.net.static_masses()]
        if self.linearized:
            qf = self._qf = self.net.linear_q_rates()

            def f(s):
                q, x, dx = s[:n], s[n], s[n + 1]
                return qf(q, x) + [dx, 0.0]
            self.A = linear_matrix(f, n + 2)
            self._stepper = ExactLinearStep(self.A)
        self.stop = end_stop_for(params)  # a force of the prescribed extension: no dynamics of its own
        self.reset()

    def initial_state(self) -> List[float]:
        return [0.0] * len(self.net.chambers) if self.linearized else self.net.static_masses()

    def _rhs(self, y, x, dx):
        return self.net.mass_rates(self.net.pressures(y, x))

    def check_inputs(self, x: float, dx: float) -> None:
        super().check_inputs(x, dx)
        self.net.check_stroke(x, "x")

    def _check_end(self, y, x_end):
        self.net.check_stroke(x_end, "x")

    def _evaluate_outputs(self, y, x: float, dx: float) -> Dict[str, float]:
        P = self.net.linear_pressures(y, x) if self.linearized else self.net.pressures(y, x)
        F_stop = self.stop.force(x, dx) if self.stop is not None else 0.0
        F = self.net.force(P) + F_stop
        flows = self.net.linear_flows(P) if self.linearized else self.net.flows(P)
        if self.linearized:
            dP = self.net.linear_pressure_rates(self._qf(y, x), dx)
        else:
            dP = self.net.pressure_rates(P, x, dx)
        dF = self.net.force_rate(dP) + (self.stop.force_rate(x, dx) if self.stop is not None else 0.0)
        out = {"F": F, "F_dyn": F - self.net.static_force, "m_flow": flows[0], "F_stop": F_stop, "dF": dF}
        out.update(self._energy_outputs(y, P))
        return out


class PassiveQuarterCar(_Assembly):
    """Passive reference (Eq. 34): M z'' = -k (z - u) - c (z' - du), always linear and exact."""

    input_names = ("u", "du")
    linearized = True

    def __init__(self, params: PassiveParams):
        self.params = params
        co = passive_coefficients(params)
        self.k, self.c, self.M = co["k"], co["c"], params.M
        self.h_S = params.h_S

        def f(s):
            z, v, u, du = s
            return [v, (-self.k * (z - u) - self.c * (v - du)) / self.M, du, 0.0]
        self.A = linear_matrix(f, 4)
        self._stepper = ExactLinearStep(self.A)
        self.rtol = RTOL
        self._setup_stops(params, self.M, self.k)
        self.piecewise = self.stop is not None
        self._atol_pw = [1e-12, 1e-10]
        self.reset()

    def initial_state(self) -> List[float]:
        return [0.0, 0.0]

    def _mode(self, y, u, du):
        return (True, self.stop.side(y[0] - u))

    def _rhs_mode(self, y, u, du, mode, one):
        z, v = y
        F = -self.k * (z - u) - self.c * (v - du)
        if mode[1]:
            F += self.stop.force_on(mode[1], z - u, v - du)
        return [v, F / self.M]

    def check_inputs(self, u: float, du: float) -> None:
        super().check_inputs(u, du)
        self._check_end(self.y, u)

    def _check_end(self, y, u_end):
        x = y[0] - u_end
        if not abs(x) <= self.h_S:
            raise StrokeLimitError(Violation("stroke", x, "m", f"|stroke| <= h_S = {self.h_S!r} m, the semi-stroke"))

    def _evaluate_outputs(self, y, u: float, du: float) -> Dict[str, float]:
        z, v = y
        F_stop = self.stop.force(z - u, v - du) if self.stop is not None else 0.0
        F = -self.k * (z - u) - self.c * (v - du) + F_stop
        return {"z": z, "v": v, "a": F / self.M, "F": F, "stroke": z - u, "F_stop": F_stop}


def end_stop_for(params):
    """The :class:`EndStop` of a design's parameters, or None when its end stops are off."""
    if not getattr(params, "end_stops", False):
        return None
    return EndStop(params.stop_clearance, params.k_stop, params.k3_stop, params.c_stop)


class QuarterCar2(_Assembly):
    """Two-mass quarter-car: body M on the suspension, wheel m_u on a point-contact tyre over the road.

    State: z, v of the body, z_u, v_u of the wheel [m, m/s] (from static equilibrium), then the
    suspension's chamber states as in :class:`QuarterCar` (none for the passive suspension).
    The suspension carries M g and the tyre (M + m_u) g at rest. The tyre pushes only
    (``components.Tyre``): while it would pull on the road the wheel flies, and it lands when
    it meets the road again; each lift-off and landing (and each end-stop engagement) is
    located within the step (``hybrid_step``). Linearized, every mode is linear and is
    advanced by its exact propagator; a step with a mode change is split at the change.
    """

    input_names = ("u", "du")
    piecewise = True

    def __init__(self, params, rtol: Optional[float] = None):
        problems = levelling_violations(params)
        if problems:
            raise ParameterError(problems, "two-mass quarter-car")
        self.params = params
        self.M, self.m_u, self.g = params.M, params.m_u, params.g
        self.rtol = default_rtol(params) if rtol is None else rtol
        self.tyre = Tyre(params.k_t, params.c_t, (self.M + self.m_u) * self.g)
        self.passive = isinstance(params, PassiveParams)
        if self.passive:
            co = passive_coefficients(params)
            self.k, self.c, self.net, self.linearized = co["k"], co["c"], None, True
            self.h_S, ch_atol = params.h_S, []
        else:
            self.net = network_for(params)
            self.linearized = bool(params.linearized)
            self._qf = self.net.linear_q_rates() if self.linearized else None
            ch_atol = ([1e-6] * len(self.net.chambers) if self.linearized
                       else [1e-12 * m0 for m0 in self.net.static_masses()])
        self._atol_pw = [1e-12, 1e-10, 1e-12, 1e-10] + ch_atol
        self._setup_stops(params, self.m_u, params.k_t)
        self.reset()

    def initial_state(self) -> List[float]:
        if self.passive:
            return [0.0] * 4
        return [0.0] * 4 + ([0.0] * len(self.net.chambers) if self.linearized else self.net.static_masses())

    def _mode(self, y, u, du):
        contact = self.tyre.contact_margin(u, du, y[2], y[3]) > 0.0
        return (contact, self.stop.side(y[0] - y[2]) if self.stop is not None else 0)

    def _suspension(self, ych, x, dx, one):
        """Dynamic suspension force [N] on the body (total minus M g) and the chamber state rates."""
        if self.passive:
            return -self.k * x - self.c * dx, []
        if self.linearized:
            return self.net.force(self.net.linear_pressures(ych, x)) - self.net.static_force, self._qf(ych, x)
        P = self.net.pressures(ych, x)
        return self.net.force(P) - self.M * self.g * one, self.net.mass_rates(P)

    def _rhs_mode(self, y, u, du, mode, one):
        """M z'' = F_s + F_stop, m_u z_u'' = F_tyre - F_s - F_stop (dynamic forces, weights balanced at rest)."""
        z, v, zu, vu = y[0], y[1], y[2], y[3]
        x, dx = z - zu, v - vu
        F, rates = self._suspension(y[4:], x, dx, one)
        if mode[1]:
            F += self.stop.force_on(mode[1], x, dx)
        if mode[0]:
            F_t = self.tyre.dynamic_law(u, du, zu, vu)
        else:
            F_t = -self.tyre.static_load * one
        return [v, F / self.M, vu, (F_t - F) / self.m_u] + rates

    def check_inputs(self, u: float, du: float) -> None:
        """Finite road; the stroke z - z_u within every cylinder's semi-stroke (it does not depend on u)."""
        super().check_inputs(u, du)
        self._check_end(self.y, u)

    def _check_end(self, y, u_end):
        x = y[0] - y[2]
        if self.passive:
            if not abs(x) <= self.h_S:
                raise StrokeLimitError(Violation("stroke", x, "m",
                                                 f"|stroke| <= h_S = {self.h_S!r} m, the semi-stroke"))
        else:
            self.net.check_stroke(x, "stroke")

    def outputs(self, u: float, du: float) -> Dict[str, float]:
        return self._evaluate_outputs(self.y, u, du)  # the tyre's contact makes them piecewise

    def _evaluate_outputs(self, y, u: float, du: float) -> Dict[str, float]:
        """Body outputs as :class:`QuarterCar`'s with stroke z - z_u, plus ``z_u`` [m], ``F_tyre`` [N]
        (dynamic tyre load: total minus (M + m_u) g, so -(M + m_u) g in flight), ``lift_off`` (1.0 flying)
        and ``F_stop`` [N]."""
        z, v, zu, vu = y[0], y[1], y[2], y[3]
        x, dx = z - zu, v - vu
        F_stop = self.stop.force(x, dx) if self.stop is not None else 0.0
        pressures, flow = {}, {}
        if self.passive:
            F = -self.k * x - self.c * dx
        elif self.linearized:
            P = self.net.linear_pressures(y[4:], x)
            F = self.net.force(P) - self.net.static_force
            pressures, flow = self._energy_outputs(y, P), {"m_flow": self.net.linear_flows(P)[0]}
        else:
            P = self.net.pressures(y[4:], x)
            F = self.net.force(P) - self.M * self.g
            pressures, flow = self._energy_outputs(y, P), {"m_flow": self.net.flows(P)[0]}
        F += F_stop
        F_t = self.tyre.force(u, du, zu, vu)
        # the one-mass car's order (z ... stroke, m_flow, F_stop), then the wheel's, then the pressures
        out = {"z": z, "v": v, "a": F / self.M, "F": F, "stroke": x, **flow, "F_stop": F_stop, "z_u": zu,
               "F_tyre": F_t - self.tyre.static_load, "lift_off": 0.0 if F_t > 0.0 else 1.0}
        out.update(pressures)
        return out
