"""Transmissibility (quarter-car) and dynamic stiffness (strut) from time-domain FMU runs.

Two methods, one result type (:class:`SweepResult`):

``method="stepped"`` (:func:`stepped_point`), one simulation per frequency
    The road ``A sin(omega t)`` is fed as its samples at N steps per period
    with the chord slope as the rate, the piecewise-linear road the FMU
    integrates exactly. After every period the response phasor is fitted over
    that whole period; the run stops when the transient is below ``tol``,
    judged from the period-to-period change and its decay rate (geometric
    extrapolation of what remains), not after a fixed time.

``method="multisine"`` (:func:`multisine_sweep`), one simulation for all frequencies
    A periodic multisine (Schroeder phases) whose lines sit on the requested
    frequencies rounded to a common grid f0 (the result carries the grid
    frequencies actually used). Phasors are fitted over one-period windows
    sliding by 1/8 period until two consecutive windows agree to ``tol``.

Fitting over whole periods makes the fit exact for a periodic response. The
response phasor is the continuous-time Fourier coefficient of the output:
for ``z`` it is computed from the samples of ``z`` and of its derivative
``v`` (cubic Hermite reconstruction between samples, error O((omega h)^4));
for an output without a derivative output (the strut's ``F_dyn``) from the
piecewise-linear reconstruction. The road's coefficient is that of the
piecewise-linear road the FMU actually received (``sinc^2(omega h / 2)`` times
the DFT of its samples). What remains is the response to the road's
interpolation harmonics, of relative size about ``(pi / N)^2``, covered by
the error estimate.

For the linearized models (``linearized = true``, resistance 1 or 2) and the
passive reference, the result carries the closed form (Eq. 27 / 34 for the
quarter-car, Eq. 16 / 24 for the strut) and the deviation from it.

Amplitude is a parameter: the nonlinear models (``linearized = false``)
depend on it. For the multisine, each of the n lines has amplitude
``amplitude / sqrt(n)``, so the road has the RMS of a sine of ``amplitude``.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import analytic
from .fmu import FMU, FMUDiscard, StartValueError, write_csv
from .physics import ParameterError, PassiveParams, Violation

__all__ = ["SweepResult", "sweep", "stepped_point", "measure_stepped", "multisine_sweep", "multisine_plan",
           "log_frequencies", "DEFAULT_TOL", "DEFAULT_AMPLITUDE", "steps_for", "ConvergenceWarning",
           "response_spec", "closed_form", "closed_form_of", "linear_params", "assemble", "merge_raw"]

#: default settle tolerance: estimated remaining transient relative to the response [1]
DEFAULT_TOL = 2e-5
#: default road amplitude [m]
DEFAULT_AMPLITUDE = 0.01
#: steps per period with a derivative output (Hermite reconstruction) and without
STEPS_HERMITE = 64
STEPS_LINEAR = 256
#: sliding windows per multisine period
MULTISINE_BLOCKS = 8

#: output -> the output that is its time derivative
_DERIVATIVE = {"z": "v", "v": "a", "stroke": None}

_GL_X, _GL_W = np.polynomial.legendre.leggauss(20)
_S = (_GL_X + 1.0) / 2.0
_W = _GL_W / 2.0


class ConvergenceWarning(UserWarning):
    """A frequency (or multisine) did not settle to the tolerance within the allowed periods."""


# =========================================================================== helpers
def log_frequencies(fmin: float = 0.1, fmax: float = 10.0, n: int = 30) -> np.ndarray:
    """``n`` log-spaced frequencies [Hz] from ``fmin`` to ``fmax``, both included."""
    problems = []
    for name, v in (("fmin", fmin), ("fmax", fmax)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            problems.append(Violation(name, v, "Hz", "finite and > 0"))
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        problems.append(Violation("n", n, "", "an integer >= 1"))
    if not problems and fmax < fmin:
        problems.append(Violation("fmax", fmax, "Hz", f">= fmin = {fmin!r} Hz"))
    if problems:
        raise ParameterError(problems, "sweep")
    if n == 1:
        return np.array([float(fmin)])
    return np.geomspace(fmin, fmax, int(n))


def _kernels(theta) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fourier weights of the interpolation kernels at theta = omega h.

    Returns ``(P0, P1, PL)``: cubic Hermite value and slope kernels and the
    piecewise-linear (hat) kernel, each ``int phi(s) exp(-j theta s) ds`` over [-1, 1].
    """
    th = np.atleast_1d(np.asarray(theta, dtype=float))[:, None]
    s = _S[None, :]
    ep, en = np.exp(-1j * th * s), np.exp(-1j * th * (s - 1.0))
    h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
    h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    P0 = np.sum(_W * (h00 * ep + h01 * en), axis=1)
    P1 = np.sum(_W * (h10 * ep + h11 * en), axis=1)
    PL = np.sinc(th[:, 0] / (2 * np.pi)) ** 2
    return P0, P1, PL


def _alias_bound(theta) -> np.ndarray:
    """Relative size of the response to the road's first interpolation harmonics, 2 sinc^2 at omega_s - omega."""
    th = np.asarray(theta, dtype=float)
    return 2.0 * (np.sin(th / 2) / (np.pi - th / 2)) ** 2


def response_spec(fmu: FMU, output: Optional[str] = None) -> Dict[str, Any]:
    """What a sweep measures on ``fmu``: input, output, its derivative output, quantity name and unit."""
    u, du = fmu.input_pair
    if output is None:
        output = {"quarter-car": "z", "strut": "F_dyn"}.get(fmu.kind)
        if output is None:
            output = fmu.outputs[0]
    if output not in fmu.outputs:
        raise StartValueError([Violation(output, None, "", f"an output of {fmu.name}")], fmu.name, fmu.outputs)
    deriv = _DERIVATIVE.get(output)
    if deriv not in fmu.outputs:
        deriv = None
    if fmu.kind == "quarter-car" and output == "z":
        quantity, unit = "transmissibility z/u", "1"
    elif fmu.kind == "strut" and output == "F_dyn":
        quantity, unit = "dynamic stiffness F_dyn/x", "N/m"
    else:
        uo, ui = fmu.unit(output), fmu.unit(u)
        quantity, unit = f"{output}/{u}", uo if ui in ("", "1") else f"{uo}/{ui}" if uo != ui else "1"
    return {"input": u, "rate": du, "output": output, "derivative": deriv, "quantity": quantity, "unit": unit}


def steps_for(spec: Dict[str, Any]) -> int:
    """Default steps per period: 64 with a derivative output (Hermite), 256 without."""
    return STEPS_HERMITE if spec["derivative"] else STEPS_LINEAR


def linear_params(fmu: FMU, start_values: Any = None):
    """The parameter dataclass when the FMU runs a linear model with a closed form, else None."""
    try:
        params = fmu.params(start_values)
    except (ParameterError, ValueError):
        return None
    if params is None:
        return None
    if not isinstance(params, PassiveParams) and (not params.linearized or params.resistance not in (1, 2)):
        return None
    return params


def closed_form_of(params, kind: str, output: str, omega) -> Optional[np.ndarray]:
    """Closed form of ``output`` per unit input at ``omega`` [rad/s] for a linear design, or None.

    Quarter-car ``z/u``: Eq. 27 (BPR, FAV) or Eq. 34 (passive); strut
    ``F_dyn/x``: Eq. 16 (BPR) or Eq. 24 (FAV).
    """
    if params is None:
        return None
    omega = np.asarray(omega, dtype=float)
    if kind == "quarter-car" and output == "z":
        return analytic.transmissibility(params, omega)
    if kind == "strut" and output == "F_dyn" and not isinstance(params, PassiveParams):
        return analytic.dynamic_stiffness(params, omega)
    return None


def closed_form(fmu: FMU, start_values: Any, output: str, omega: np.ndarray) -> Optional[np.ndarray]:
    """The closed form of what a sweep of ``fmu`` measures, where one exists (linearized models), else None."""
    return closed_form_of(linear_params(fmu, start_values), fmu.kind, output, omega)


def _settle_estimate(history: List[np.ndarray]) -> np.ndarray:
    """Remaining transient after the last fit, relative: max(last change, geometric tail of the changes).

    Changes at the rounding level (below 1e-13 of the response) count as settled, whatever their ratio.
    """
    c2, c1, c0 = history[-1], history[-2], history[-3]
    d2, d1 = np.abs(c2 - c1), np.abs(c1 - c0)
    scale = np.abs(c2)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = np.where(d1 > 0, d2 / d1, 0.0)
        tail = np.where(rho < 1.0, d2 * rho / (1.0 - rho), np.inf)
        est = np.maximum(d2, tail) / np.where(scale > 0, scale, np.inf)
        est = np.where(d2 <= 1e-13 * scale, d2 / np.where(scale > 0, scale, 1.0), est)
    return np.where(np.isfinite(est), est, np.inf)


# =========================================================================== stepped sine
#: how many times a frequency is restarted with twice the steps per period after a discarded step
DISCARD_RETRIES = 3


def stepped_point(fmu: FMU, frequency: float, amplitude: float = DEFAULT_AMPLITUDE, start_values: Any = None,
                  output: Optional[str] = None, steps_per_period: Optional[int] = None, tol: float = DEFAULT_TOL,
                  min_periods: int = 3, max_periods: int = 400, confirm: int = 2) -> Dict[str, Any]:
    """One stepped-sine frequency: run until settled, fit the last whole period.

    A step the FMU discards (fmi2Discard: a smaller step may succeed)
    restarts the frequency with twice the steps per period, up to
    ``DISCARD_RETRIES`` times; then the :class:`~airsusp_fmu.fmu.FMUDiscard` is raised.

    Parameters
    ----------
    fmu : FMU
        The FMU (reset and initialized here with ``start_values``).
    frequency : float [Hz]
    amplitude : float [m]
        Road (or extension) amplitude.
    steps_per_period : int, optional
        Default :func:`steps_for` (64 for ``z``, 256 for ``F_dyn``).
    tol : float [1]
        Stop when the estimated remaining transient, relative to the
        response, is below ``tol`` at ``confirm`` consecutive periods (or
        below ``tol / 100`` once).
    min_periods, max_periods, confirm : int

    Returns
    -------
    dict
        ``H`` (complex response per unit input [unit of output / unit of input]),
        ``settle`` (estimated remaining transient, relative), ``converged``,
        ``periods`` run, ``theta`` = omega h [rad], ``N`` steps per period.
    """
    spec = response_spec(fmu, output)
    N = int(steps_per_period or steps_for(spec))
    f = float(frequency)
    if not (math.isfinite(f) and f > 0):
        raise ParameterError([Violation("frequency", frequency, "Hz", "finite and > 0")], "sweep")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise ParameterError([Violation("amplitude", amplitude, "m", "finite and > 0")], "sweep")
    for attempt in range(DISCARD_RETRIES + 1):
        try:
            return _stepped(fmu, spec, f, amplitude, start_values, N * 2 ** attempt, tol, min_periods, max_periods,
                            confirm)
        except FMUDiscard:
            if attempt == DISCARD_RETRIES:
                raise


def _stepped(fmu, spec, f, amplitude, start_values, N, tol, min_periods, max_periods, confirm):
    fmu.initialize(start_values)
    T = 1.0 / f
    h = T / N
    theta = 2 * np.pi / N
    j = np.arange(N + 1)
    road = amplitude * np.sin(2 * np.pi * j / N)
    road[-1] = road[0]
    inputs = np.column_stack([road[:-1], np.diff(road) / h])
    E = np.exp(-2j * np.pi * np.arange(1, N + 1) / N) / N        # samples at the ends of the N steps
    P0, P1, PL = (k[0] for k in _kernels(theta))
    U = PL * np.dot(road[1:], E)
    outs = [spec["output"]] + ([spec["derivative"]] if spec["derivative"] else [])
    names_in = [spec["input"], spec["rate"]]
    history: List[np.ndarray] = []
    settle, ok_streak, converged, periods = np.inf, 0, False, 0
    for periods in range(1, max_periods + 1):
        y = fmu.run_steps((periods - 1) * T, h, inputs, names_in, outs)
        Dz = np.dot(y[:, 0], E)
        Z = P0 * Dz + h * P1 * np.dot(y[:, 1], E) if spec["derivative"] else PL * Dz
        history.append(np.array([Z / U]))
        if len(history) >= 3 and periods >= min_periods:
            settle = float(_settle_estimate(history)[0])
            ok_streak = ok_streak + 1 if settle <= tol else 0
            if ok_streak >= confirm or (settle <= 0.01 * tol):
                converged = True
                break
    return {"H": complex(history[-1][0]), "settle": settle, "converged": converged, "periods": periods,
            "theta": theta, "N": N}


def measure_stepped(fmu: FMU, frequencies: Sequence[float], amplitude: float = DEFAULT_AMPLITUDE,
                    start_values: Any = None, output: Optional[str] = None, steps_per_period: Optional[int] = None,
                    tol: float = DEFAULT_TOL, max_periods: int = 400, progress: bool = False) -> Dict[str, np.ndarray]:
    """Stepped-sine points at ``frequencies`` [Hz] on one FMU instance (reset between frequencies).

    Returns
    -------
    dict of arrays
        ``frequency_hz``, ``H``, ``settle``, ``converged``, ``periods``, ``theta``, ``N``.
    """
    freqs = np.asarray(frequencies, dtype=float).ravel()
    it = freqs
    if progress:
        from tqdm import tqdm
        it = tqdm(freqs, desc=f"{fmu.name} stepped sine", unit="freq", leave=False)
    rows = [stepped_point(fmu, f, amplitude, start_values, output, steps_per_period, tol, max_periods=max_periods)
            for f in it]
    return {"frequency_hz": freqs, "H": np.array([r["H"] for r in rows], dtype=complex),
            "settle": np.array([r["settle"] for r in rows]), "converged": np.array([r["converged"] for r in rows]),
            "periods": np.array([r["periods"] for r in rows], dtype=int),
            "theta": np.array([r["theta"] for r in rows]), "N": np.array([r["N"] for r in rows], dtype=int)}


# =========================================================================== multisine
def multisine_plan(frequencies: Sequence[float], steps_per_period: int = STEPS_HERMITE,
                   blocks: int = MULTISINE_BLOCKS) -> Dict[str, Any]:
    """The multisine grid for requested ``frequencies`` [Hz].

    The lines are the requested frequencies rounded to multiples k_i f0 of a
    resolution f0 = f_min / m, m the smallest integer that keeps them
    distinct. One period is T0 = 1 / f0; its M samples (a multiple of
    ``blocks``) give at least ``steps_per_period`` steps per period of the
    highest line.

    Returns
    -------
    dict
        ``f0`` [Hz], ``k`` (line numbers), ``frequency_hz`` (the grid
        frequencies used), ``T0`` [s], ``M`` steps per period, ``h`` [s].
    """
    f = np.unique(np.asarray(frequencies, dtype=float).ravel())
    if f.size == 0 or np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise ParameterError([Violation("frequencies", list(f), "Hz", "finite and > 0")], "multisine")
    m = 1
    if f.size > 1:
        gap = float(np.min(np.diff(f)))
        m = max(1, int(math.ceil(f[0] / gap - 1e-9)))
    while True:
        f0 = f[0] / m
        k = np.floor(f / f0 + 0.5).astype(np.int64)
        if np.all(np.diff(k) > 0):
            break
        m += 1
    T0 = 1.0 / f0
    M = int(math.ceil(k[-1] * steps_per_period / blocks)) * blocks
    return {"f0": f0, "k": k, "frequency_hz": k * f0, "T0": T0, "M": M, "h": T0 / M, "blocks": blocks}


def multisine_sweep(fmu: FMU, frequencies: Sequence[float], amplitude: float = DEFAULT_AMPLITUDE,
                    start_values: Any = None, output: Optional[str] = None, steps_per_period: Optional[int] = None,
                    tol: float = DEFAULT_TOL, max_periods: int = 20, progress: bool = False) -> Dict[str, np.ndarray]:
    """All frequencies from one run of a periodic multisine (see :func:`multisine_plan`).

    The phasors of every line are fitted over one-period windows that slide
    by 1/8 period; the run stops when the estimated remaining transient of
    every line is below ``tol`` at two consecutive windows (at least 1.25
    periods in all), or after ``max_periods``.

    Returns
    -------
    dict of arrays
        As :func:`measure_stepped`, at the grid frequencies.
    """
    spec = response_spec(fmu, output)
    # per period of the highest line; the lower lines get proportionally more steps
    N = int(steps_per_period or steps_for(spec))
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise ParameterError([Violation("amplitude", amplitude, "m", "finite and > 0")], "sweep")
    plan = multisine_plan(frequencies, N)
    fk, k, M, h, B = plan["frequency_hz"], plan["k"], plan["M"], plan["h"], plan["blocks"]
    n = fk.size
    a = amplitude / math.sqrt(n)
    phases = -np.pi * np.arange(1, n + 1) * np.arange(0, n) / n  # Schroeder
    L = M // B
    w = 2 * np.pi * fk
    theta = w * h
    P0, P1, PL = _kernels(theta)
    outs = [spec["output"]] + ([spec["derivative"]] if spec["derivative"] else [])
    names_in = [spec["input"], spec["rate"]]
    fmu.initialize(start_values)

    def road_at(idx):  # exact samples of the periodic road at step indices
        ph = 2 * np.pi * np.outer(np.mod(idx, M), k) / M + phases
        return a * np.sin(ph).sum(axis=1)

    blocks: List[Tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    history: List[np.ndarray] = []
    settle = np.full(n, np.inf)
    converged, ok_streak = False, 0
    total_blocks = max_periods * B
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=total_blocks, desc=f"{fmu.name} multisine", unit="block", leave=False)
    b = 0
    for b in range(total_blocks):
        idx = np.arange(b * L, (b + 1) * L + 1)
        r = road_at(idx)
        inputs = np.column_stack([r[:-1], np.diff(r) / h])
        y = fmu.run_steps(b * L * h, h, inputs, names_in, outs)
        E = np.exp(-2j * np.pi * np.outer(np.mod(idx[1:], M), k) / M)   # (L, n)
        blocks.append((y[:, 0] @ E, (y[:, 1] @ E) if spec["derivative"] else None, r[1:] @ E))
        if bar is not None:
            bar.update(1)
        if len(blocks) < B:
            continue
        win = blocks[-B:]
        Dz = sum(x[0] for x in win) / M
        Du = sum(x[2] for x in win) / M
        Z = P0 * Dz + h * P1 * (sum(x[1] for x in win) / M) if spec["derivative"] else PL * Dz
        history.append(Z / (PL * Du))
        if len(history) >= 3:
            settle = _settle_estimate(history)
            ok_streak = ok_streak + 1 if np.all(settle <= tol) else 0
            if ok_streak >= 2:
                converged = True
                break
    if bar is not None:
        bar.close()
    periods = (b + 1) / B
    return {"frequency_hz": fk, "H": history[-1], "settle": settle, "converged": np.full(n, converged),
            "periods": np.full(n, periods), "theta": theta, "N": np.round(2 * np.pi / theta).astype(int),
            "plan": plan}


# =========================================================================== result
@dataclass
class SweepResult:
    """A transmissibility (quarter-car) or dynamic stiffness (strut) measured through an FMU.

    Attributes
    ----------
    fmu : str
        Model identifier.
    quantity : str
        ``"transmissibility z/u"`` [1] or ``"dynamic stiffness F_dyn/x"`` [N/m].
    unit : str
        Unit of ``magnitude``.
    method : str
        ``"stepped"`` or ``"multisine"``.
    amplitude : float [m]
        Road (extension) amplitude; for a multisine, the RMS-equivalent sine amplitude.
    frequency_hz : ndarray [Hz]
    response : ndarray of complex [unit]
        Output phasor per unit input phasor.
    error_estimate : ndarray [1]
        Estimated relative error of ``response``: remaining transient plus
        the road-interpolation term.
    analytic : ndarray of complex or None [unit]
        The closed form at ``frequency_hz`` (linearized models only).
    converged : ndarray of bool
    periods : ndarray
        Periods simulated per frequency (multisine: per run).
    steps_per_period : ndarray of int
    start_values : dict
        The start values the FMU was run with.
    label : str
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
    kind: str = "quarter-car"
    params: Any = None

    # ------------------------------------------------------------------ derived arrays
    @property
    def omega_rad_s(self) -> np.ndarray:
        """Angular frequency [rad/s]."""
        return 2 * np.pi * self.frequency_hz

    @property
    def magnitude(self) -> np.ndarray:
        """|response| [unit]."""
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of the response [deg], unwrapped along frequency."""
        return np.degrees(np.unwrap(np.angle(self.response)))

    @property
    def has_analytic(self) -> bool:
        return self.analytic is not None

    def closed_form(self, omega) -> Optional[np.ndarray]:
        """The closed form at any ``omega`` [rad/s] (for dense curves), or None without one."""
        return closed_form_of(self.params, self.kind, self.output, omega)

    @property
    def analytic_magnitude(self) -> Optional[np.ndarray]:
        return None if self.analytic is None else np.abs(self.analytic)

    @property
    def analytic_phase_deg(self) -> Optional[np.ndarray]:
        """Closed-form phase [deg], unwrapped and on the same branch as :attr:`phase_deg`."""
        if self.analytic is None:
            return None
        ph = np.degrees(np.unwrap(np.angle(self.analytic)))
        if ph.size:
            ph = ph + 360.0 * np.round((self.phase_deg[0] - ph[0]) / 360.0)
        return ph

    @property
    def deviation(self) -> Optional[np.ndarray]:
        """Relative magnitude deviation from the closed form, (|H| - |H_a|) / |H_a| [1]."""
        if self.analytic is None:
            return None
        return (self.magnitude - np.abs(self.analytic)) / np.abs(self.analytic)

    @property
    def phase_deviation_deg(self) -> Optional[np.ndarray]:
        """Phase deviation from the closed form [deg], in (-180, 180]."""
        if self.analytic is None:
            return None
        return np.degrees(np.angle(self.response / self.analytic))

    @property
    def complex_deviation(self) -> Optional[np.ndarray]:
        """|H - H_a| / |H_a| [1]."""
        if self.analytic is None:
            return None
        return np.abs(self.response - self.analytic) / np.abs(self.analytic)

    def max_deviation(self) -> Dict[str, float]:
        """Largest |magnitude deviation| [1] and |phase deviation| [deg], with their frequencies [Hz]."""
        if self.analytic is None or self.frequency_hz.size == 0:
            return {}
        dm, dp = np.abs(self.deviation), np.abs(self.phase_deviation_deg)
        i, j = int(np.argmax(dm)), int(np.argmax(dp))
        return {"magnitude": float(dm[i]), "magnitude_at_hz": float(self.frequency_hz[i]),
                "phase_deg": float(dp[j]), "phase_at_hz": float(self.frequency_hz[j])}

    # ------------------------------------------------------------------ export
    def to_structured(self, extra: bool = True) -> np.ndarray:
        """Structured array: ``frequency_hz, omega_rad_s, magnitude, phase_deg`` [Hz, rad/s, unit, deg],
        ``analytic_magnitude, analytic_phase_deg`` where a closed form exists, then (``extra``)
        ``error_estimate``, ``deviation``, ``phase_deviation_deg``, ``converged``, ``periods``."""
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
        out = np.empty(self.frequency_hz.size, dtype=[(n, float) for n, _ in cols])
        for n, v in cols:
            out[n] = v
        return out

    def to_csv(self, path, extra: bool = False):
        """CSV with columns ``frequency_hz,omega_rad_s,magnitude,phase_deg`` (+ ``analytic_magnitude,
        analytic_phase_deg`` where a closed form exists; + the diagnostics with ``extra=True``)."""
        return write_csv(self.to_structured(extra=extra), path)

    def at(self, index) -> "SweepResult":
        """A result restricted to ``index`` (mask or indices)."""
        sel = lambda a: None if a is None else np.asarray(a)[index]
        return replace(self, frequency_hz=sel(self.frequency_hz), response=sel(self.response),
                       error_estimate=sel(self.error_estimate), analytic=sel(self.analytic),
                       converged=sel(self.converged), periods=sel(self.periods),
                       steps_per_period=sel(self.steps_per_period))


def assemble(fmu: FMU, raw: Dict[str, np.ndarray], method: str, amplitude: float, start_values: Any,
             output: Optional[str] = None, label: str = "", tol: float = DEFAULT_TOL) -> SweepResult:
    """A :class:`SweepResult` from raw measurements (one run or merged chunks), with closed form and error estimate."""
    spec = response_spec(fmu, output)
    order = np.argsort(raw["frequency_hz"], kind="stable")
    raw = {k: (np.asarray(v)[order] if isinstance(v, np.ndarray) and np.ndim(v) == 1 and len(v) == len(order) else v)
           for k, v in raw.items()}
    f, H = raw["frequency_hz"], raw["H"]
    mag = np.abs(H)
    scale = np.max(mag) / np.where(mag > 0, mag, np.inf) if mag.size else mag
    interp = _alias_bound(raw["theta"]) if spec["derivative"] else (1.0 - _kernels(raw["theta"])[2])
    err = np.where(np.isfinite(raw["settle"]), raw["settle"], 1.0) + interp * np.maximum(scale, 1.0)
    values = fmu.check_start_values(start_values) if start_values is not None else {}
    params = linear_params(fmu, values or None)
    an = closed_form_of(params, fmu.kind, spec["output"], 2 * np.pi * f)
    if an is None:
        params = None
    conv = np.asarray(raw["converged"], dtype=bool)
    if not np.all(conv):
        bad = ", ".join(f"{x:.4g}" for x in f[~conv][:8])
        warnings.warn(f"{fmu.name}: {method} sweep did not settle to tol = {tol:g} at {bad} Hz; "
                      f"see error_estimate", ConvergenceWarning, stacklevel=3)
    return SweepResult(fmu=fmu.name, quantity=spec["quantity"], unit=spec["unit"], method=method,
                       amplitude=float(amplitude), frequency_hz=f, response=H, error_estimate=err, analytic=an,
                       converged=conv, periods=np.asarray(raw["periods"]), steps_per_period=np.asarray(raw["N"]),
                       start_values=dict(values), label=label, input=spec["input"], output=spec["output"],
                       kind=fmu.kind, params=params)


def merge_raw(parts: Sequence[Dict[str, np.ndarray]]) -> Dict[str, np.ndarray]:
    """Concatenate raw measurements of frequency chunks."""
    keys = ("frequency_hz", "H", "settle", "converged", "periods", "theta", "N")
    return {k: np.concatenate([np.atleast_1d(p[k]) for p in parts]) for k in keys}


# =========================================================================== the entry point
def sweep(fmu, frequencies: Optional[Sequence[float]] = None, *, fmin: float = 0.1, fmax: float = 10.0,
          n: int = 30, amplitude: float = DEFAULT_AMPLITUDE, method: str = "stepped", start_values: Any = None,
          output: Optional[str] = None, steps_per_period: Optional[int] = None, tol: float = DEFAULT_TOL,
          jobs: Optional[int] = None, client=None, fmu_dir=None, progress: bool = False,
          label: str = "") -> SweepResult:
    """Transmissibility (quarter-car FMU) or dynamic stiffness (strut FMU) over frequency.

    Parameters
    ----------
    fmu : FMU, path or model identifier
    frequencies : sequence of float [Hz], optional
        Default ``n`` log-spaced from ``fmin`` to ``fmax`` [Hz].
    amplitude : float [m]
        Road or extension amplitude (the nonlinear models depend on it).
    method : {"stepped", "multisine"}
    start_values : mapping or parameter dataclass, optional
        FMU parameters by name (checked: unknown names and values outside
        min/max are errors).
    output : str, optional
        Default ``z`` (quarter-car) or ``F_dyn`` (strut).
    steps_per_period : int, optional
        Default 64 (``z``) or 256 (``F_dyn``); for a multisine, per period of the highest line.
    tol : float [1]
        Settle tolerance (estimated remaining transient, relative).
    jobs : int or None
        Worker processes (None, the default: one per available CPU; 1: in this
        process, reusing ``fmu`` if it is an open :class:`~airsusp_fmu.fmu.FMU`).
        A multisine is one run, so it runs in one process either way.
    client : dask.distributed.Client, optional
        Run the chunks on this cluster instead.
    progress : bool
        tqdm progress bars.

    Returns
    -------
    SweepResult
    """
    if method not in ("stepped", "multisine"):
        raise ParameterError([Violation("method", method, "", "'stepped' or 'multisine'")], "sweep")
    if frequencies is None:
        frequencies = log_frequencies(fmin, fmax, n)
    freqs = np.asarray(frequencies, dtype=float).ravel()
    if freqs.size == 0 or np.any(~np.isfinite(freqs)) or np.any(freqs <= 0):
        raise ParameterError([Violation("frequencies", list(freqs), "Hz", "a non-empty list of finite values > 0")],
                             "sweep")
    if not (isinstance(amplitude, (int, float)) and math.isfinite(amplitude) and amplitude > 0):
        raise ParameterError([Violation("amplitude", amplitude, "m", "finite and > 0")], "sweep")
    parallel = client is not None or (jobs is None or jobs > 1)
    if parallel:
        from .batch import SweepTask, run_sweeps
        task = SweepTask(fmu=fmu if not isinstance(fmu, FMU) else fmu.path, frequencies=freqs, amplitude=amplitude,
                         method=method, start_values=_plain(fmu, start_values), output=output,
                         steps_per_period=steps_per_period, tol=tol, label=label)
        return run_sweeps([task], jobs=jobs, client=client, fmu_dir=fmu_dir, progress=progress)[0]
    own = not isinstance(fmu, FMU)
    inst = FMU(fmu, fmu_dir=fmu_dir) if own else fmu
    try:
        values = inst.check_start_values(start_values) if start_values is not None else None
        if method == "stepped":
            raw = measure_stepped(inst, freqs, amplitude, values, output, steps_per_period, tol, progress=progress)
        else:
            raw = multisine_sweep(inst, freqs, amplitude, values, output, steps_per_period, tol, progress=progress)
        return assemble(inst, raw, method, amplitude, values, output, label, tol)
    finally:
        if own:
            inst.close()


def _plain(fmu, start_values):
    """Start values as a plain dict (picklable), dataclasses converted."""
    if start_values is None:
        return None
    if isinstance(start_values, dict):
        return dict(start_values)
    import dataclasses
    if dataclasses.is_dataclass(start_values):
        d = start_values.as_dict() if hasattr(start_values, "as_dict") else dataclasses.asdict(start_values)
        if isinstance(fmu, FMU):
            return {k: v for k, v in d.items() if k in fmu.variables}
        name = str(fmu)
        if name.endswith("Strut") or name.endswith("Strut.fmu"):
            d = {k: v for k, v in d.items() if k not in ("M", "g")}
        return d
    return dict(start_values)
