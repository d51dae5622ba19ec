"""What the warming does to the design: psi, lambda, H* and the peak of |H| at the warmed temperature.

Section 5.3's what-if rules (:func:`airsusp_fmu.design.what_if_temperature`) carry a gas temperature into
the design: the BPR damper heats at constant volume (P_D0 -> P_D0 T / T_D0, T_D0 -> T), the FAV gas at the
load's pressure (T_0 -> T, re-levelled). :func:`drift_rows` tabulates the Table 1 quantities of the
nominal design, of the design at each drive's mixed warmed temperature and at the paper's fixed 393 K
(Fig. 12), with the peak of |H| from Eq. 27 and, beside it, from the thermal closed form with the wall
heat transfer (:func:`airsusp_fmu.closed_forms.thermal.transmissibility`).
"""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np

from ..closed_forms import thermal as cf
from ..design import peak_transmissibility, table1_forward, what_if_temperature
from ..physics import BPRParams, FAVParams

__all__ = ["drift_rows", "thermal_peak", "PAPER_HOT_K", "DRIFT_KEYS", "DRIFT_UNITS"]

#: the paper's fixed hot case (Section 5.3, Fig. 12) [K]
PAPER_HOT_K = 393.0
#: the quantities of a drift row, and their units
DRIFT_KEYS = ("T", "psi", "lambda", "H_star", "H_peak", "omega_peak", "H_peak_wall", "d_psi", "d_lambda",
              "d_H_star", "d_H_peak")
DRIFT_UNITS = {"T": "K", "psi": "1", "lambda": "1", "H_star": "1", "H_peak": "1", "omega_peak": "rad/s",
               "H_peak_wall": "1", "d_psi": "%", "d_lambda": "%", "d_H_star": "%", "d_H_peak": "%"}


def thermal_peak(params, h_w: Optional[float] = None) -> Tuple[float, float]:
    """max over omega of |H(j omega)| with wall heat transfer, and where: ``(H_max [1], omega_peak [rad/s])``.

    A log grid over omega / omega_n in [0.05, 20], refined by a bounded scalar search.
    """
    from scipy.optimize import minimize_scalar
    wn = table1_forward(params)["omega_n"]
    w = wn * np.geomspace(0.05, 20.0, 4001)
    H = np.abs(cf.transmissibility(params, w, h_w))
    i = int(np.argmax(H))
    res = minimize_scalar(lambda x: -abs(complex(cf.transmissibility(params, np.array([x]), h_w)[0])),
                          bounds=(w[max(i - 1, 0)], w[min(i + 1, len(w) - 1)]), method="bounded",
                          options={"xatol": 1e-10})
    return (float(-res.fun), float(res.x)) if -res.fun >= H[i] else (float(H[i]), float(w[i]))


def _row(arch: str, case: str, p, T: float, h_w: Optional[float], nominal: Optional[Dict[str, float]]):
    co = table1_forward(p)
    H, w = peak_transmissibility(p)
    row: Dict[str, Any] = {"architecture": arch, "case": case, "T": float(T), "psi": co["psi"],
                           "lambda": co["lambda"], "H_star": co["H_star"], "H_peak": H, "omega_peak": w,
                           "H_peak_wall": thermal_peak(p, h_w)[0]}
    ref = nominal or row
    for k in ("psi", "lambda", "H_star", "H_peak"):
        row[f"d_{k}"] = 100.0 * (row[k] / ref[k] - 1.0)
    return row


def drift_rows(warmed: Mapping[str, float], bpr: Optional[BPRParams] = None, fav: Optional[FAVParams] = None,
               h_w: Optional[float] = None, hot: float = PAPER_HOT_K,
               labels: Optional[Mapping[str, str]] = None) -> List[Dict[str, Any]]:
    """Rows: per architecture the nominal design, the design at ``warmed[arch]`` [K] and at ``hot`` [K].

    Parameters
    ----------
    warmed : mapping
        ``{"BPR": T [K], "FAV": T [K]}``: each drive's mixed steady temperature (an architecture left out
        has no warmed row).
    bpr, fav : parameter sets, optional
        The nominal designs (default the paper's).
    h_w : float [W/(m2.K)], optional
        Wall coefficient of ``H_peak_wall`` (default the designs').
    hot : float [K]
        The paper's fixed hot case.
    labels : mapping, optional
        ``{arch: case}`` naming a warmed row otherwise called "warmed by the drive".

    Returns
    -------
    list of dict
        ``architecture``, ``case``, then :data:`DRIFT_KEYS` (``d_*``: percent change from the nominal row).
    """
    designs = {"BPR": bpr or BPRParams(), "FAV": fav or FAVParams()}
    rows: List[Dict[str, Any]] = []
    for arch, p in designs.items():
        T0 = p.T_D0 if arch == "BPR" else p.T_0
        nominal = _row(arch, "nominal", p, T0, h_w, None)
        rows.append(nominal)
        label = (labels or {}).get(arch, "warmed by the drive")
        cases = ([(label, warmed[arch])] if arch in warmed else []) + [(f"paper {hot:g} K", hot)]
        for case, T in cases:
            hotter = what_if_temperature(T, bpr=designs["BPR"], fav=designs["FAV"])[arch]
            rows.append(_row(arch, case, hotter, T, h_w, nominal))
    return rows
