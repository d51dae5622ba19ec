"""Reproduce the paper's Figures 4, 5, 7, 9, 10, 11, 12 and 13: FMU sweep points over the closed forms.

``airsusp-fmu paper --out DIR`` (or :func:`reproduce`) writes, per figure,
``figN.png`` and ``figN.csv``, and a ``report.md`` with the largest deviation
of the FMU points from the closed form per figure. It builds the FMUs it
needs into the FMU folder (default ``build/fmus``) when they are missing.

What each figure shows:

- Fig. 4: |F/x| of the BPR damper alone (Eq. 11). The FMU points are the
  BPRStrut with its spring piston area set to 1e-9 m^2, which leaves a
  spring stiffness of order 1e-13 N/m, i.e. the damper alone.
- Fig. 5, 7: |F/x| in dB of the complete BPR (Eq. 16) and FAV (Eq. 24) struts.
- Fig. 9: |H(j chi)| and phase for lambda = 3.5 and several psi, with the
  limits psi -> 0 (Eq. 28) and psi -> infinity (Eq. 29) drawn from the closed
  form; every curve passes through (chi*, H*) (Eq. 32).
- Fig. 10: the invariant point (chi*, H*) as lambda varies; FMU points:
  |H| measured at chi* for psi*/2, psi* and 2 psi* at four lambda.
- Fig. 11: transmissibility of the designed BPR, FAV and the passive reference.
- Fig. 12: the designed BPR and FAV at 293 K and 393 K
  (:func:`airsusp_fmu.design.what_if_temperature`).
- Fig. 13: the designed BPR with P_D0 nominal, doubled and halved
  (:func:`airsusp_fmu.design.what_if_damper_pressure`).

The quarter-car designs are those of :func:`airsusp_fmu.design.design` with
the paper's requirements (M = 500 kg, P0 = 6 bar, h = 0.1 m,
omega_chi* = 8.8 rad/s, H* = 1.4, T0 = 293 K).
"""
from .figures import FIGURES, Curve
from .report import FigureReport, PaperReport, reproduce

__all__ = ["FIGURES", "reproduce", "PaperReport", "FigureReport", "Curve"]
