"""The linear quarter-car's frequency response: the peak of |H(j omega)| and the steady chamber pressures.

Both come from the closed forms and the core's own linear network (the code
the linearized FMUs run); the Section 5 procedure checks the peak against H*,
the resistance geometry matches the orifice on the pressure waveforms.
"""
from __future__ import annotations

from typing import Any, Dict, Tuple

import numpy as np

from ..closed_forms import one_mass
from ..physics.architectures import network_for
from .inverse import table1_forward

__all__ = ["peak_transmissibility", "pressure_phasors"]


def peak_transmissibility(p) -> Tuple[float, float]:
    """Maximum of |H(j omega)| of a design and where it is: ``(H_max [1], omega_peak [rad/s])``.

    A log grid over chi in [0.05, 20] refined by a bounded scalar search on the
    closed form (Eq. 27 via :func:`airsusp_fmu.closed_forms.one_mass.transmissibility`).
    """
    from scipy.optimize import minimize_scalar

    wn = table1_forward(p)["omega_n"]
    chi = np.geomspace(0.05, 20.0, 4001)
    H = np.abs(one_mass.transmissibility(p, chi * wn))
    i = int(np.argmax(H))
    lo, hi = chi[max(i - 1, 0)], chi[min(i + 1, len(chi) - 1)]
    res = minimize_scalar(lambda x: -abs(complex(one_mass.transmissibility(p, x * wn))), bounds=(lo, hi),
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
    H = complex(one_mass.transmissibility(p, omega))
    X = (H - 1.0) * road_amplitude
    Q = np.linalg.solve(1j * omega * np.eye(n) - Aq, bx * X)
    cx = np.array([ch.linear_stiffness(net.gamma) for ch in net.chambers])
    P = Q - cx * X
    force = sum(ch.sigma * ch.A * pk for ch, pk in zip(net.chambers, P))
    return {"H": H, "X": X, "p": list(P), "names": net.pressure_names, "P0": [ch.P0 for ch in net.chambers],
            "T0": [ch.T0 for ch in net.chambers], "force": force, "network": net}
