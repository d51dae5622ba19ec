"""A sweep's result: the measured response, its error estimate, and the closed form where one exists.

For the linearized models (``linearized = true``, resistance 1 or 2) and the
passive reference, the result carries the closed form (Eq. 27 / 34 for the
one-mass quarter-car, Eq. 16 / 24 for the strut, and for the two-mass cars the
body, wheel and tyre-load responses of :mod:`airsusp_fmu.closed_forms.two_mass`)
and the deviation from it.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ..closed_forms import one_mass
from ..closed_forms import thermal as thermal_forms
from ..closed_forms import two_mass
from ..host.instance import FMUError, FMUInstance
from .phase import align_branch, phase_deviation_deg, relative_to, unwrapped_phase_deg
from .estimate import coarse_error, error_estimate, modelled_interpolation_error
from .measure import MeasurementError, RawSweep, ResponseSpec, feedthrough
from .phasors import hat_fit_corrected, hermite_fit_corrected
from .spec import RATE_READING_DERIVATIVES
from ..physics import BPRParams2, FAVParams2, ParameterError, PassiveParams, PassiveParams2
from ..host.settings import SWEEP_ACCURACY
from ..host.tables import write_csv

__all__ = ["SweepResult", "ConvergenceWarning", "LiftOffWarning", "tyre_leaves_road", "assemble", "closed_form_of",
           "closed_form", "linear_params", "TWO_MASS_PARAMS", "TWO_MASS_RESPONSES"]


class ConvergenceWarning(UserWarning):
    """A frequency (or multisine) did not settle to the tolerance within the allowed periods."""


class LiftOffWarning(UserWarning):
    """At some frequencies of a stepped sine a two-mass car's tyre leaves the road: the response there is that
    of a car that lifts off, no linear transmissibility (:attr:`SweepResult.lift_off`)."""


def linear_params(fmu: FMUInstance, start_values: Any = None):
    """The design dataclass when the FMU runs a linear model with a closed form, else None.

    A quarter-car that declares a wheel and a tyre (``m_u``, ``k_t``, ``c_t``) gets its
    two-mass class (:data:`TWO_MASS_PARAMS`), whose closed forms include the wheel hop.
    """
    try:
        params = fmu.params(start_values)
        if params is not None:
            params = _with_wheel(fmu, params, start_values)
    except (ParameterError, ValueError):
        return None
    if params is None:
        return None
    if not isinstance(params, PassiveParams) and (not params.linearized or params.resistance not in (1, 2)):
        return None
    return params


def _with_wheel(fmu: FMUInstance, params, start_values: Any):
    """``params`` as its two-mass class when ``fmu`` declares the wheel's and the tyre's parameters."""
    cls = next((c for c in TWO_MASS_PARAMS if c.__mro__[1] is type(params)), None)
    if cls is None or not set(_WHEEL) <= set(fmu.variables):
        return params
    values = fmu.default_start_values()
    values.update(fmu.check_start_values(start_values) if start_values is not None else {})
    return cls.from_mapping(dict(params.as_dict(), **{k: values[k] for k in _WHEEL}))


#: the two-mass cars' design classes (a wheel of mass m_u on a tyre k_t, c_t under the one-mass design)
TWO_MASS_PARAMS = (BPRParams2, FAVParams2, PassiveParams2)
_WHEEL = ("m_u", "k_t", "c_t")
#: output of a two-mass quarter-car -> its closed form per unit road displacement (tyre always in contact)
TWO_MASS_RESPONSES = {"z": two_mass.body_transmissibility, "z_u": two_mass.wheel_transmissibility,
                      "F_tyre": two_mass.tyre_load_transmissibility}


def _thermal_tyre_load(params, omega) -> np.ndarray:
    """F_tyre / U [N/m] with wall heat transfer: K_t (1 - Z_u / U), Z_u / U of :mod:`~airsusp_fmu.closed_forms.thermal`."""
    s = 1j * np.asarray(omega, dtype=float)
    return (params.k_t + params.c_t * s) * (1.0 - thermal_forms.wheel_transmissibility(params, omega))


#: the same with wall heat transfer (a linearized design with ``thermal = true``)
THERMAL_TWO_MASS_RESPONSES = {"z": thermal_forms.body_transmissibility, "z_u": thermal_forms.wheel_transmissibility,
                              "F_tyre": _thermal_tyre_load}


def closed_form_of(params, assembly: str, output: str, omega, sign: float = 1.0) -> Optional[np.ndarray]:
    """Closed form of ``output`` per unit input at ``omega`` [rad/s] for a linear design, or None.

    Quarter-car ``z/u``: Eq. 27 (BPR, FAV) or Eq. 34 (passive) for a one-mass car; for a
    two-mass car (``m_u``, ``k_t``, ``c_t``) ``z/u``, ``z_u/u`` [1] and ``F_tyre/u`` [N/m] of
    :mod:`airsusp_fmu.closed_forms.two_mass` (its wheel hop is not in Eq. 27 / 34). Strut
    ``F_dyn/x``: Eq. 16 (BPR) or Eq. 24 (FAV), times ``sign`` (-1 for K = -F_dyn/x). A design with
    ``thermal = true`` gets those of :mod:`airsusp_fmu.closed_forms.thermal` (the wall heat's).
    """
    if params is None:
        return None
    omega = np.asarray(omega, dtype=float)
    heat = bool(getattr(params, "thermal", False))   # the energy balance: the closed forms with wall heat
    if assembly == "quarter-car" and isinstance(params, TWO_MASS_PARAMS):
        response = (THERMAL_TWO_MASS_RESPONSES if heat else TWO_MASS_RESPONSES).get(output)
        return None if response is None else response(params, omega)
    if assembly == "quarter-car" and output == "z":
        return (thermal_forms if heat else one_mass).transmissibility(params, omega)
    if assembly == "strut" and output == "F_dyn" and not isinstance(params, PassiveParams):
        return sign * (thermal_forms if heat else one_mass).dynamic_stiffness(params, omega)
    return None


def closed_form(fmu: FMUInstance, start_values: Any, output: str, omega: np.ndarray) -> Optional[np.ndarray]:
    """The closed form of what a sweep of ``fmu`` measures, where one exists (linearized models), else None."""
    return closed_form_of(linear_params(fmu, start_values), fmu.assembly, output, omega)


@dataclass
class SweepResult:
    """A transmissibility (quarter-car) or dynamic stiffness (strut) measured through an FMU.

    Attributes
    ----------
    fmu : str
        Model identifier.
    quantity : str
        ``"transmissibility z/u"`` [1], ``"dynamic stiffness F_dyn/x"`` [N/m], or with
        ``stiffness=True`` ``"dynamic stiffness K = -F_dyn/x"`` [N/m].
    unit : str
        Unit of ``magnitude`` (also :attr:`magnitude_unit`).
    method : str
        ``"stepped"`` or ``"multisine"``.
    amplitude : float [m]
        Road (extension) amplitude; for a multisine, the RMS-equivalent sine amplitude.
    frequency_hz : ndarray [Hz]
        In increasing order (the frequencies a sweep was given, sorted), each row of the other arrays at its
        frequency.
    response : ndarray of complex [unit]
        Output phasor per unit input phasor (times ``sign``).
    error_estimate : ndarray [1]
        Estimated relative error of ``response``: remaining transient plus
        the road-interpolation term (:func:`~airsusp_fmu.sweeps.estimate.error_estimate`).
    analytic : ndarray of complex or None [unit]
        The closed form at ``frequency_hz`` (linearized models only).
    converged : ndarray of bool
    periods : ndarray
        Periods simulated per frequency (multisine: per run).
    steps_per_period : ndarray of int
    start_values : dict
        The start values the FMU was run with.
    label : str
    input, output : str
        Input and output variables.
    assembly : str
        ``"quarter-car"`` or ``"strut"``.
    params : parameter dataclass or None
        The design behind the closed form.
    sign : float
        -1 for the dynamic stiffness K = -F_dyn/x, else 1.
    failures : ndarray of str (object) or None
        Per frequency, why the FMU gave no response there (``errors="record"``; ``response`` is
        NaN there), "" where measured; None when every frequency was measured.
    lift_off : ndarray of bool or None
        Per frequency of a stepped sine of a two-mass car, whether its tyre leaves the road: for a linearized
        car from the closed form (:func:`tyre_leaves_road`), for a nonlinear one from the FMU's ``lift_off``
        output at the steps of the period measured; None where not known (no tyre, a multisine).
    coarse_error : ndarray [1] or None
        Per frequency, the ``error_estimate`` of an output fitted from its piecewise-linear reconstruction
        (``response`` corrected by :func:`~airsusp_fmu.sweeps.phasors.hat_fit_corrected`): the road's
        interpolation harmonics in what it does not pass on of the road
        (:func:`~airsusp_fmu.sweeps.estimate.coarse_error`), the remaining transient included; None for an
        output with a derivative output (Hermite fit).
        Above the stated accuracy it marks the frequency :attr:`coarse`.
    """

    fmu: str
    quantity: str
    unit: str
    method: str
    amplitude: float
    frequency_hz: np.ndarray
    response: np.ndarray
    error_estimate: np.ndarray
    analytic: Optional[np.ndarray] = None
    converged: Optional[np.ndarray] = None
    periods: Optional[np.ndarray] = None
    steps_per_period: Optional[np.ndarray] = None
    start_values: Dict[str, Any] = field(default_factory=dict)
    label: str = ""
    input: str = "u"
    output: str = "z"
    assembly: str = "quarter-car"
    params: Any = None
    sign: float = 1.0
    failures: Optional[np.ndarray] = None
    coarse_error: Optional[np.ndarray] = None
    lift_off: Optional[np.ndarray] = None

    # ------------------------------------------------------------------ derived arrays
    @property
    def magnitude_unit(self) -> str:
        """Unit of :attr:`magnitude`: ``"1"`` for z/u, ``"N/m"`` for F_dyn/x (and K)."""
        return self.unit

    @property
    def symbol(self) -> str:
        """The measured ratio as a plot labels it: ``"z/u"``, ``"F_dyn/x"`` or ``"K"``."""
        return "K" if "K = " in self.quantity else self.quantity.split(" ")[-1]

    @property
    def omega_rad_s(self) -> np.ndarray:
        """Angular frequency [rad/s]."""
        return 2 * np.pi * self.frequency_hz

    @property
    def failed(self) -> bool:
        """True when the FMU failed at one frequency or more (their response is NaN, :attr:`failure` says why)."""
        return self.failures is not None and any(bool(m) for m in self.failures)

    @property
    def failure(self) -> str:
        """Why the FMU failed: ``"k of n frequencies failed; at F Hz: <the FMU's reason>"``, "" when none did."""
        if not self.failed:
            return ""
        bad = [i for i, m in enumerate(self.failures) if m]
        first = bad[0]
        return (f"{len(bad)} of {self.frequency_hz.size} frequencies failed; at {self.frequency_hz[first]:.6g} Hz: "
                f"{self.failures[first]}")

    @property
    def unsettled(self) -> np.ndarray:
        """Per frequency: measured, but not settled and estimated above the stated accuracy
        (:data:`~airsusp_fmu.host.settings.SWEEP_ACCURACY`, 0.5 %): no measurement to that accuracy."""
        measured = np.isfinite(self.response)
        conv = np.ones(measured.shape, bool) if self.converged is None else np.asarray(self.converged, bool)
        return measured & ~conv & (np.asarray(self.error_estimate) > SWEEP_ACCURACY)

    @property
    def coarse(self) -> np.ndarray:
        """Per frequency: settled, but estimated above the stated accuracy (0.5 %) by :attr:`coarse_error`, the
        road's piecewise-linear interpolation at its steps per period for an output that nearly cancels what it
        passes on of the road (F_tyre, or a one-mass car's stroke, well below resonance): more
        ``steps_per_period`` lower it as 1 / N^2."""
        measured = np.isfinite(self.response)
        if self.coarse_error is None:
            return np.zeros(measured.shape, bool)
        conv = np.ones(measured.shape, bool) if self.converged is None else np.asarray(self.converged, bool)
        return measured & conv & (np.asarray(self.coarse_error) > SWEEP_ACCURACY)

    def shortfall(self) -> str:
        """"" when every frequency was measured to the stated accuracy; else one line saying how many were
        not and why (the FMU failed there: :attr:`failure`; it did not settle, or its steps were too coarse
        (:attr:`coarse`): the largest error estimate)."""
        parts = [self.failure] if self.failed else []
        bad = np.flatnonzero(self.unsettled)
        if bad.size:
            parts.append(f"{self._count(bad)} did not settle ({self._span(bad)}): estimated error up to "
                         f"{100 * float(np.max(self.error_estimate[bad])):.3g} %, above the stated "
                         f"{100 * SWEEP_ACCURACY:g} % after {int(np.max(self.periods[bad]))} periods")
        bad = np.flatnonzero(self.lift_off) if self.lift_off is not None else np.array([], int)
        if bad.size:
            parts.append(f"{self._count(bad)} ({self._span(bad)}): the tyre leaves the road at {self.amplitude:g} m "
                         f"(the dynamic tyre load reaches the static load), so there the response is no linear "
                         f"transmissibility; a smaller amplitude keeps the tyre on the road")
        bad = np.flatnonzero(self.coarse)
        if bad.size:
            parts.append(f"{self._count(bad)} ({self._span(bad)}) are estimated up to "
                         f"{100 * float(np.max(self.error_estimate[bad])):.3g} % off, above the stated "
                         f"{100 * SWEEP_ACCURACY:g} %, by the road's interpolation at "
                         f"{int(np.min(self.steps_per_period[bad]))} steps per period: more steps_per_period "
                         f"(--steps-per-period) lower it as 1 / N^2")
        return "; ".join(parts)

    def _count(self, index: np.ndarray) -> str:
        return f"{index.size} of {self.frequency_hz.size} frequenc{'y' if self.frequency_hz.size == 1 else 'ies'}"

    def _span(self, index: np.ndarray) -> str:
        f = self.frequency_hz[index]
        return f"{f[0]:.4g} Hz" if f.size == 1 else f"{f.min():.4g}-{f.max():.4g} Hz"

    @property
    def magnitude(self) -> np.ndarray:
        """|response| [:attr:`magnitude_unit`]."""
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of the response [deg], unwrapped along the measured frequencies (NaN where one failed or the
        response is 0: :func:`unwrapped_phase_deg`)."""
        return unwrapped_phase_deg(self.response)

    @property
    def has_analytic(self) -> bool:
        return self.analytic is not None

    def closed_form(self, omega) -> Optional[np.ndarray]:
        """The closed form at any ``omega`` [rad/s] (for dense curves), or None without one."""
        return closed_form_of(self.params, self.assembly, self.output, omega, self.sign)

    @property
    def analytic_magnitude(self) -> Optional[np.ndarray]:
        return None if self.analytic is None else np.abs(self.analytic)

    @property
    def analytic_phase_deg(self) -> Optional[np.ndarray]:
        """Closed-form phase [deg], unwrapped and on the same branch as :attr:`phase_deg` (NaN where the closed
        form is 0)."""
        if self.analytic is None:
            return None
        return align_branch(unwrapped_phase_deg(self.analytic), self.phase_deg)

    @property
    def deviation(self) -> Optional[np.ndarray]:
        """Relative magnitude deviation from the closed form, (|H| - |H_a|) / |H_a| [1]."""
        return None if self.analytic is None else self._per_analytic(self.magnitude - np.abs(self.analytic))

    @property
    def phase_deviation_deg(self) -> Optional[np.ndarray]:
        """Phase deviation from the closed form [deg], in (-180, 180] (NaN where either is 0: no angle)."""
        return None if self.analytic is None else phase_deviation_deg(self.response, self.analytic)

    @property
    def complex_deviation(self) -> Optional[np.ndarray]:
        """|H - H_a| / |H_a| [1]."""
        return None if self.analytic is None else self._per_analytic(np.abs(self.response - self.analytic))

    def _per_analytic(self, value) -> np.ndarray:
        """``value`` / |H_a|, NaN where the closed form is 0 (one that underflowed far above its poles)."""
        return relative_to(value, self.analytic)

    def max_deviation(self) -> Dict[str, float]:
        """Largest |magnitude deviation| [1] and |phase deviation| [deg] over the measured frequencies,
        with their frequencies [Hz]; empty without a closed form or a frequency where a deviation exists."""
        if self.analytic is None:
            return {}
        dm, dp = np.abs(self.deviation), np.abs(self.phase_deviation_deg)
        if not (np.any(np.isfinite(dm)) and np.any(np.isfinite(dp))):
            return {}
        i, j = int(np.nanargmax(dm)), int(np.nanargmax(dp))
        return {"magnitude": float(dm[i]), "magnitude_at_hz": float(self.frequency_hz[i]),
                "phase_deg": float(dp[j]), "phase_at_hz": float(self.frequency_hz[j])}

    # ------------------------------------------------------------------ export
    def to_structured(self, extra: bool = True) -> np.ndarray:
        """Structured array: ``frequency_hz, omega_rad_s, magnitude, phase_deg`` [Hz, rad/s, unit, deg],
        ``analytic_magnitude, analytic_phase_deg`` where a closed form exists, then (``extra``)
        ``error_estimate``, ``deviation``, ``phase_deviation_deg``, ``converged``, ``periods``; and for a
        result that :attr:`failed`, ``failed`` (1 where the FMU failed and the response is NaN, else 0)."""
        cols: List[Tuple[str, np.ndarray]] = [("frequency_hz", self.frequency_hz), ("omega_rad_s", self.omega_rad_s),
                                              ("magnitude", self.magnitude), ("phase_deg", self.phase_deg)]
        if self.analytic is not None:
            cols += [("analytic_magnitude", self.analytic_magnitude), ("analytic_phase_deg", self.analytic_phase_deg)]
        if extra:
            cols.append(("error_estimate", self.error_estimate))
            if self.analytic is not None:
                cols += [("deviation", self.deviation), ("phase_deviation_deg", self.phase_deviation_deg)]
            if self.converged is not None:
                cols.append(("converged", self.converged.astype(float)))
            if self.periods is not None:
                cols.append(("periods", np.asarray(self.periods, dtype=float)))
        if self.failed:
            cols.append(("failed", np.array([1.0 if m else 0.0 for m in self.failures])))
        out = np.empty(self.frequency_hz.size, dtype=[(n, float) for n, _ in cols])
        for n, v in cols:
            out[n] = v
        return out

    #: the unit of each column of :meth:`to_structured` ("magnitude" and "analytic_magnitude": :attr:`unit`)
    COLUMN_UNITS = {"frequency_hz": "Hz", "omega_rad_s": "rad/s", "phase_deg": "deg", "analytic_phase_deg": "deg",
                    "error_estimate": "1", "deviation": "1", "phase_deviation_deg": "deg", "converged": "",
                    "periods": "", "failed": ""}

    def units(self) -> Dict[str, str]:
        """Column of :meth:`to_structured` -> its unit (``""`` for a flag or a count)."""
        return dict(self.COLUMN_UNITS, magnitude=self.unit, analytic_magnitude=self.unit)

    def to_csv(self, path, extra: bool = False, comment: Optional[str] = None,
               metadata: Optional[Dict[str, Any]] = None):
        """CSV with columns ``frequency_hz,omega_rad_s,magnitude,phase_deg`` (+ ``analytic_magnitude,
        analytic_phase_deg`` where a closed form exists; + the diagnostics with ``extra=True``), written
        atomically, and its sidecar ``<path>.json``: each column's unit (:meth:`units`), the FMU, quantity,
        method and amplitude, ``comment`` and ``metadata`` (:func:`~airsusp_fmu.host.tables.write_csv`)."""
        table = self.to_structured(extra=extra)
        units = self.units()
        meta = dict({"fmu": self.fmu, "quantity": self.quantity, "method": self.method,
                     "amplitude": self.amplitude}, **(metadata or {}))
        return write_csv(table, path, comment=comment, units={n: units[n] for n in table.dtype.names},
                         metadata=meta)

    def at(self, index) -> "SweepResult":
        """A result restricted to ``index`` (mask, indices, or one index: a result of one frequency)."""
        if isinstance(index, (int, np.integer)) and not isinstance(index, bool):
            index = [index]                     # a result holds arrays: one frequency is an array of one
        sel = lambda a: None if a is None else np.asarray(a)[index]
        return replace(self, frequency_hz=sel(self.frequency_hz), response=sel(self.response),
                       error_estimate=sel(self.error_estimate), analytic=sel(self.analytic),
                       converged=sel(self.converged), periods=sel(self.periods),
                       steps_per_period=sel(self.steps_per_period), failures=sel(self.failures),
                       coarse_error=sel(self.coarse_error), lift_off=sel(self.lift_off))


def tyre_leaves_road(params, frequency_hz, amplitude: float) -> Optional[np.ndarray]:
    """Per frequency [Hz]: whether a linearized two-mass car's tyre leaves the road in a sine of ``amplitude`` [m],
    or None for another design (no tyre, or no linear model).

    Until it lifts off the car is linear, and its dynamic tyre load A |F_tyre/u| (the closed form of
    :func:`airsusp_fmu.closed_forms.two_mass.tyre_load_transmissibility`) would pass the static load
    (M + m_u) g: the total load would be negative, which a tyre cannot pull.
    """
    if not isinstance(params, TWO_MASS_PARAMS):
        return None
    omega = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    load = (params.M + params.m_u) * params.g
    return float(amplitude) * np.abs(two_mass.tyre_load_transmissibility(params, omega)) >= load


def _lift_off(params, raw: RawSweep, spec: ResponseSpec, method: str, amplitude: float) -> Optional[np.ndarray]:
    """Per frequency of a stepped sine, whether the tyre leaves the road: the closed form's
    :func:`tyre_leaves_road` for a linearized two-mass car, else what the FMU's lift-off flag said in the period
    measured (:attr:`RawSweep.lifted`); None for a multisine or an FMU without a tyre."""
    if method != "stepped":
        return None
    predicted = tyre_leaves_road(params, raw.frequency_hz, amplitude)
    if predicted is not None or spec.lift_off is None:
        return predicted
    return np.asarray(raw.lifted, dtype=bool)


def _passed_on(fmu: FMUInstance, spec: ResponseSpec, start_values, amplitude: float, rate: bool) -> float:
    """:func:`~airsusp_fmu.sweeps.measure.feedthrough` of the input or its rate, or 0 where the FMU refuses
    its probe."""
    try:
        return feedthrough(fmu, spec, start_values or None, amplitude, rate=rate)
    except FMUError:
        return 0.0


def assemble(fmu: FMUInstance, raw: RawSweep, spec: ResponseSpec, method: str, amplitude: float,
             start_values: Dict[str, Any], label: str = "", tol: Optional[float] = None,
             errors: str = "raise") -> SweepResult:
    """A :class:`SweepResult` from a raw measurement (one run or merged chunks) of checked start values.

    Raises
    ------
    MeasurementError
        Never returns an unmarked NaN: a phasor that is not finite is a failure of the
        measurement, raised (``errors="raise"``) or recorded in :attr:`SweepResult.failures`.
    """
    raw = raw.sorted()
    failures = np.array([str(m) for m in raw.failure], dtype=object)
    lost = ~np.isfinite(raw.H) & (failures == "")
    if np.any(lost):
        bad = ", ".join(f"{x:.6g}" for x in raw.frequency_hz[lost][:8])
        text = f"{fmu.name}: the {method} sweep gave no finite response at {bad} Hz"
        if errors != "record":
            raise MeasurementError(text)
        failures[lost] = text
    coarse, D, D_rate, slope_passed_on = None, 0.0, 0.0, 0.0   # a refused probe passes on 0
    if spec.derivative is None:
        D, D_rate = (_passed_on(fmu, spec, start_values, amplitude, rate) for rate in (False, True))
        raw = replace(raw, H=hat_fit_corrected(raw.H, raw.theta, raw.frequency_hz, D, D_rate))
    elif spec.derivative in RATE_READING_DERIVATIVES:
        slope_passed_on = _passed_on(fmu, replace(spec, output=spec.derivative), start_values, amplitude, True)
        raw = replace(raw, H=hermite_fit_corrected(raw.H, raw.theta, slope_passed_on))
    params = linear_params(fmu, start_values or None)
    an = closed_form_of(params, fmu.assembly, spec.output, 2 * np.pi * raw.frequency_hz, spec.sign)
    modelled = None
    if an is not None:   # the harmonics' response at their own frequencies (raw.H is unsigned: sign 1)
        modelled = modelled_interpolation_error(
            raw, lambda omega: closed_form_of(params, fmu.assembly, spec.output, omega),
            spec.derivative is not None, D, D_rate if spec.derivative is None else slope_passed_on)
    if spec.derivative is None:
        coarse = coarse_error(raw, D, D_rate, modelled)
    lift = _lift_off(params, raw, spec, method, amplitude)
    if lift is not None and np.any(lift):
        bad = ", ".join(f"{x:.4g}" for x in raw.frequency_hz[lift][:8])
        warnings.warn(f"{fmu.name}: the tyre leaves the road at {bad} Hz in a {amplitude:g} m sine (the dynamic "
                      f"tyre load reaches the static load): there the response is no linear transmissibility",
                      LiftOffWarning, stacklevel=4)
    conv = np.asarray(raw.converged, dtype=bool)
    unsettled = ~conv & (failures == "")
    if np.any(unsettled):
        bad = ", ".join(f"{x:.4g}" for x in raw.frequency_hz[unsettled][:8])
        warnings.warn(f"{fmu.name}: {method} sweep did not settle to tol = {tol:g} at {bad} Hz; "
                      f"see error_estimate", ConvergenceWarning, stacklevel=4)
    return SweepResult(fmu=fmu.name, quantity=spec.quantity, unit=spec.unit, method=method,
                       amplitude=float(amplitude), frequency_hz=raw.frequency_hz, response=spec.sign * raw.H,
                       error_estimate=error_estimate(raw, spec, coarse, slope_passed_on, modelled), analytic=an, converged=conv,
                       periods=np.asarray(raw.periods), steps_per_period=np.asarray(raw.N),
                       start_values=dict(start_values), label=label, input=spec.input, output=spec.output,
                       assembly=fmu.assembly, params=params if an is not None else None, sign=spec.sign,
                       failures=failures if np.any(failures != "") else None, coarse_error=coarse, lift_off=lift)
