"""Part (a) of the thermal study: the air spring's effective polytropic index and dynamic stiffness against
frequency (the Pelz-Buttenbender transition), closed form, with FMU points where thermal strut FMUs exist.

:func:`stiffness_spectrum` computes a :class:`StiffnessSpectrum` from
:mod:`airsusp_fmu.closed_forms.thermal`; :func:`fmu_stiffness_points` measures the strut's
K = -F_dyn/x of a linearized thermal strut FMU (``thermal = true``) by a stepped-sine sweep and
puts the closed form beside each point.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Mapping, Optional, Sequence

import numpy as np

from ..closed_forms import thermal as cf
from ..physics import BPRParams, FAVParams
from ..physics.errors import AirsuspError
from ..host.settings import band_violation, setting_violations
from ..physics.rules import raise_all

__all__ = ["StiffnessSpectrum", "StrutPoints", "stiffness_spectrum", "fmu_stiffness_points", "ThermalFMUError",
           "STRUTS", "require_thermal", "FMIN_HZ", "FMAX_HZ"]

#: the band of the study [Hz]: four decades below the Pelz band's centre to the ride band's top
FMIN_HZ, FMAX_HZ = 1e-4, 10.0
#: the strut FMU of each architecture
STRUTS = {"BPR": "BPRStrut", "FAV": "FAVStrut"}
#: what a thermal FMU has (THERMAL.md's interface): the parameters and, per architecture, the outputs
THERMAL_PARAMETERS = ("thermal", "h_w")


class ThermalFMUError(AirsuspError, ValueError):
    """An FMU without the chamber energy balance (no ``thermal``, ``h_w`` parameters or temperature outputs)."""


def require_thermal(fmu, outputs: Sequence[str] = ()) -> None:
    """Raise :class:`ThermalFMUError` unless ``fmu`` has the parameters ``thermal``, ``h_w`` and ``outputs``."""
    missing = [n for n in THERMAL_PARAMETERS if n not in fmu.variables] + [o for o in outputs if o not in fmu.outputs]
    if missing:
        raise ThermalFMUError(f"{fmu.name} ({fmu.path}) has no {', '.join(missing)}: it is not a thermal FMU "
                              f"(the chamber energy balance, parameter thermal = true); build the FMUs of a "
                              f"version that has it")


@dataclass(frozen=True)
class StiffnessSpectrum:
    """The closed-form transition curves of both architectures over ``frequency_hz``.

    Attributes
    ----------
    frequency_hz : ndarray [Hz]
    h_w : float [W/(m2.K)]
    tau : dict
        ``{"BPR": {chamber: tau [s]}, "FAV": {...}}``.
    n_eff : dict
        ``{"BPR": ndarray, "FAV": ndarray}``: |n(j omega)| of the spring chamber S [1].
    spring : dict
        The air spring S alone, k(j omega) [N/m] complex.
    strut : dict
        The whole suspension, K(j omega) = -F_dyn/x [N/m] complex (BPR with its damper, FAV with its reservoir).
    params : dict
        The designs.
    points : dict
        ``{"BPR": StrutPoints, ...}`` FMU measurements where made.
    """

    frequency_hz: np.ndarray
    h_w: float
    tau: Dict[str, Dict[str, float]]
    n_eff: Dict[str, np.ndarray]
    spring: Dict[str, np.ndarray]
    strut: Dict[str, np.ndarray]
    params: Dict[str, object]
    points: Dict[str, "StrutPoints"] = field(default_factory=dict)

    def transition_hz(self, arch: str) -> float:
        """Where the spring's n_eff passes sqrt(gamma) [Hz]: 1 / (2 pi tau_S sqrt(gamma))."""
        return cf.transition_frequency(self.tau[arch]["S"], self.params[arch].gamma) / (2 * np.pi)

    def table(self) -> np.ndarray:
        """One row per frequency: ``f`` [Hz], per architecture ``n_eff_<A>`` [1], ``k_spring_<A>`` |k| [N/m],
        ``loss_spring_<A>`` arg k [deg], ``K_strut_<A>`` |K| [N/m], ``phase_strut_<A>`` [deg] (a structured array)."""
        cols = {"f": self.frequency_hz}
        for a in self.n_eff:
            cols[f"n_eff_{a}"] = self.n_eff[a]
            cols[f"k_spring_{a}"] = np.abs(self.spring[a])
            cols[f"loss_spring_{a}"] = np.degrees(np.angle(self.spring[a]))
            cols[f"K_strut_{a}"] = np.abs(self.strut[a])
            cols[f"phase_strut_{a}"] = np.degrees(np.angle(self.strut[a]))
        out = np.empty(len(self.frequency_hz), dtype=[(k, float) for k in cols])
        for k, v in cols.items():
            out[k] = v
        return out

    @staticmethod
    def units(name: str) -> str:
        """The unit of a :meth:`table` column."""
        return {"f": "Hz", "n_eff": "1", "k_spring": "N/m", "K_strut": "N/m"}.get(name.rsplit("_", 1)[0], "deg")


@dataclass(frozen=True)
class StrutPoints:
    """K = -F_dyn/x [N/m] of a thermal strut FMU at ``frequency_hz`` [Hz] beside the closed form."""

    fmu: str
    frequency_hz: np.ndarray
    measured: np.ndarray
    closed_form: np.ndarray

    @property
    def relative_error(self) -> np.ndarray:
        """|K_fmu - K_closed| / |K_closed| [1]."""
        return np.abs(self.measured - self.closed_form) / np.abs(self.closed_form)


def _check_band(fmin: float, fmax: float, n: int) -> None:
    """The sweeps' rules of a log-spaced band (:data:`~airsusp_fmu.host.settings.SETTINGS`, then
    :func:`~airsusp_fmu.host.settings.band_violation`)."""
    problems = setting_violations({"fmin": fmin, "fmax": fmax, "n": n}, allow_none=False)
    raise_all(problems or [band_violation(float(fmin), float(fmax), int(n))], "thermal")


def stiffness_spectrum(bpr: Optional[BPRParams] = None, fav: Optional[FAVParams] = None,
                       h_w: Optional[float] = None, fmin: float = FMIN_HZ, fmax: float = FMAX_HZ,
                       n: int = 201) -> StiffnessSpectrum:
    """The transition curves of the paper's designs (or ``bpr``, ``fav``) over ``n`` log-spaced frequencies.

    Parameters
    ----------
    bpr, fav : parameter sets, optional
        Default the paper's Section 5 designs.
    h_w : float [W/(m2.K)], optional
        Wall heat-transfer coefficient; default the designs' ``h_w``.
    fmin, fmax : float [Hz]
        Band, 0 < fmin < fmax.
    n : int
        Frequencies, 2 to 10 000.
    """
    _check_band(fmin, fmax, n)
    params = {"BPR": bpr or BPRParams(), "FAV": fav or FAVParams()}
    f = np.geomspace(fmin, fmax, n)
    w = 2 * np.pi * f
    tau = {a: cf.time_constants(p, h_w) for a, p in params.items()}
    hw = cf.wall_coefficient(params["BPR"], h_w)
    return StiffnessSpectrum(
        frequency_hz=f, h_w=hw, tau=tau,
        n_eff={a: cf.effective_polytropic_index(w, tau[a]["S"], p.gamma) for a, p in params.items()},
        spring={a: cf.spring_stiffness(p, w, h_w) for a, p in params.items()},
        strut={a: cf.strut_stiffness(p, w, h_w) for a, p in params.items()}, params=params)


def fmu_stiffness_points(spectrum: StiffnessSpectrum, frequencies_hz: Sequence[float], fmu_dir=None,
                         kind: str = "python", models: Optional[Mapping[str, str]] = None,
                         amplitude: float = 1e-3, steps_per_period: int = 1024,
                         progress: bool = False) -> StiffnessSpectrum:
    """The spectrum with FMU points: a stepped-sine sweep of each linearized thermal strut FMU.

    Parameters
    ----------
    spectrum : StiffnessSpectrum
        Its designs and h_w are the FMUs' start values (``thermal = true``, ``linearized = true``).
    frequencies_hz : sequence of float [Hz]
    fmu_dir, kind, models :
        Where the FMUs are (:func:`airsusp_fmu.host.fmu.resolve_fmu`); ``models`` overrides :data:`STRUTS`.
    amplitude : float [m]
        Extension amplitude (the linear model does not depend on it).
    steps_per_period : int
        Communication steps per period: the sweep's road-interpolation error is about (pi / N)^2, 1e-5 at
        1024 (the sweep's default 256 gives 1.5e-4).

    Raises
    ------
    ThermalFMUError
        A strut FMU without the thermal interface.
    """
    from ..host.fmu import FMU, resolve_fmu
    from ..sweeps.sweep import sweep
    points = {}
    for arch, name in dict(STRUTS, **(models or {})).items():
        p = spectrum.params[arch]
        with FMU(resolve_fmu(name, fmu_dir, kind=kind), build=False) as fmu:
            require_thermal(fmu)
            values = _start_values(fmu, p, spectrum.h_w)
            res = sweep(fmu, list(frequencies_hz), amplitude=amplitude, start_values=values, stiffness=True,
                        steps_per_period=steps_per_period, jobs=1, progress=progress, label=f"{arch} thermal")
        f = np.asarray(res.frequency_hz, dtype=float)
        points[arch] = StrutPoints(fmu.name, f, np.asarray(res.response), cf.strut_stiffness(p, 2 * np.pi * f,
                                                                                              spectrum.h_w))
    return StiffnessSpectrum(spectrum.frequency_hz, spectrum.h_w, spectrum.tau, spectrum.n_eff, spectrum.spring,
                             spectrum.strut, spectrum.params, points)


def _start_values(fmu, params, h_w: float) -> Dict[str, object]:
    """The design's parameters the FMU has, with ``thermal = true``, ``linearized = true`` and ``h_w``."""
    values = {k: v for k, v in params.as_dict().items() if k in fmu.variables}
    values.update(thermal=True, linearized=True, h_w=float(h_w))
    return values
