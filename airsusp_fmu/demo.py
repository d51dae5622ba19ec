"""A short demo: build the FMUs if needed, sweep the BPR and FAV quarter-cars, print them next to Eq. 27.

Run it with ``python -m airsusp_fmu.demo [--fmu-dir DIR]``.
"""
from __future__ import annotations

import argparse
import math
import sys
from typing import List, Optional


from .closed_forms.one_mass import coefficients
from .export.build import BuildError
from .physics import AirsuspError, BPRParams, FAVParams, chi_star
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
        # the result's phases: unwrapped over the sweep, the closed form's on the FMU's branch
        for f, chi, m, ma, dev, ph, pha in zip(res.frequency_hz, CHIS, res.magnitude, res.analytic_magnitude,
                                               res.deviation, res.phase_deg, res.analytic_phase_deg):
            lines.append(f"  {f:8.4f} {chi:6.3f} {m:9.5f} {ma:9.5f} {100 * dev:8.4f} {ph:10.3f} {pha:11.3f}")
    return lines


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m airsusp_fmu.demo", description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", default=None, help="folder of built FMUs (default build/fmus, built if missing)")
    args = ap.parse_args(argv)
    try:
        lines = run(args.fmu_dir)
    except (AirsuspError, BuildError, OSError) as exc:   # a folder of the other kind, no compiler, ...
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 1
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
