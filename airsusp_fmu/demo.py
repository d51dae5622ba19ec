"""A short demo: build the FMUs if needed, sweep the BPR and FAV quarter-cars, print them next to Eq. 27.

Run it with ``python -m airsusp_fmu.demo [--fmu-dir DIR]``.
"""
from __future__ import annotations

import argparse
import math
import sys
from typing import List, Optional

import numpy as np

from .closed_forms.one_mass import coefficients
from .physics import BPRParams, FAVParams, chi_star
from .sweeps.sweep import sweep

#: dimensionless frequencies chi = omega / omega_n of the demo, chi* (the invariant point) among them
CHIS = (0.5, 1.0, chi_star(6.0), 2.0, 3.0)


def run(fmu_dir: Optional[str] = None) -> List[str]:
    """Sweep both quarter-cars at ``CHIS`` and return the printed table's lines."""
    lines = []
    for name, params in (("BPRQuarterCar", BPRParams()), ("FAVQuarterCar", FAVParams())):
        co = coefficients(params)
        freqs = [chi * co["omega_n"] / (2 * math.pi) for chi in CHIS]
        res = sweep(name, freqs, fmu_dir=fmu_dir, jobs=1)
        lines.append(f"{name}: omega_n = {co['omega_n']:.4f} rad/s, lambda = {co['lambda']:.4g}, "
                     f"psi = {co['psi']:.4f}  (FMU, stepped sine, vs Eq. 27)")
        lines.append(f"  {'f [Hz]':>8} {'chi':>6} {'|H| FMU':>9} {'|H| Eq.27':>9} {'dev [%]':>8} "
                     f"{'phase FMU':>10} {'Eq.27 [deg]':>11}")
        for f, chi, H, Ha in zip(res.frequency_hz, CHIS, res.response, res.analytic):
            lines.append(f"  {f:8.4f} {chi:6.3f} {abs(H):9.5f} {abs(Ha):9.5f} {100 * (abs(H) / abs(Ha) - 1):8.4f} "
                         f"{np.degrees(np.angle(H)):10.3f} {np.degrees(np.angle(Ha)):11.3f}")
    return lines


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m airsusp_fmu.demo", description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", default=None, help="folder of built FMUs (default build/fmus, built if missing)")
    args = ap.parse_args(argv)
    print("\n".join(run(args.fmu_dir)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
