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
from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .closed_forms import one_mass as analytic
from .sweeps.batch import SweepTask, available_cpus, run_sweeps
from .host.files import atomic_write
from .host.tables import csv_text
from .host.locate import resolve_fmu
from .sweeps.measure import STEPS_HERMITE, STEPS_LINEAR
from .physics import PassiveParams, __version__
from .physics.table1 import chi_star, h_star, psi_star
from .sweeps.plots import FMU_MARKER, new_figure, save
from .sweeps.result import SweepResult, align_branch
from .host.settings import check_settings

__all__ = ["FIGURES", "reproduce", "PaperReport", "FigureReport", "Curve"]

#: figures reproduced, with their content
FIGURES: Dict[str, str] = {
    "4": "BPR damper alone: |F/x| (Eq. 11)",
    "5": "complete BPR strut: |F/x| in dB (Eq. 16)",
    "7": "complete FAV strut: |F/x| in dB (Eq. 24)",
    "9": "|H(j chi)| and phase, lambda = 3.5, several psi (Eq. 27-29)",
    "10": "invariant point (chi*, H*) as lambda varies (Eq. 32)",
    "11": "designed BPR, FAV and passive reference (Eq. 27, 34)",
    "12": "designed BPR and FAV at 293 K and 393 K",
    "13": "designed BPR with P_D0 nominal, doubled and halved",
}
#: spring piston area [m2] that turns the BPR strut into its damper alone (Fig. 4)
DAMPER_ONLY_A_S = 1e-9
LAMBDA_FIG9 = 3.5


@dataclass
class Curve:
    """One curve of a figure: FMU points or a closed-form line, with named columns (arrays)."""

    label: str
    source: str  # "fmu" or "closed form"
    columns: Dict[str, np.ndarray]


@dataclass
class FigureReport:
    """A reproduced figure: its files and the largest deviation of its FMU points from the closed form."""

    number: str
    content: str
    png: Path
    csv: Path
    points: int
    max_deviation: float          # relative magnitude [1]
    max_deviation_at: str
    max_phase_deviation: float    # [deg]
    max_phase_deviation_at: str


@dataclass
class PaperReport:
    """All figures, the report file and the run time [s]."""

    out: Path
    figures: List[FigureReport]
    report: Path
    seconds: float
    jobs: int


# =========================================================================== designs
def _designs():
    from .design import design
    d = design(mass=500.0, pressure=6e5, stroke=0.1, omega_chi=8.8, h_star=1.4, temperature=293.0)
    return d.bpr.parameters, d.fav.parameters


def _bpr_table1(omega_n: float, psi: float, lam: float):
    from .design import bpr_from_table1
    return bpr_from_table1(omega_n, psi, lam)


# =========================================================================== plan
@dataclass
class _Plan:
    number: str
    tasks: List[Tuple[str, SweepTask]] = field(default_factory=list)   # (key, task)
    finish: Optional[Callable] = None


def _hz(omega):
    return np.asarray(omega, dtype=float) / (2 * np.pi)


def _plan_fig4(points, bpr):
    co = analytic.coefficients(bpr)
    w = np.geomspace(0.05 * co["omega_D"], 20 * co["omega_D"], points)
    sv = bpr.replace(A_S=DAMPER_ONLY_A_S)
    p = _Plan("4", [("damper", SweepTask("BPRStrut", _hz(w), amplitude=0.01, start_values=sv, label="BPR damper"))])

    def finish(res):
        r = res["damper"]
        wd = np.geomspace(w[0], w[-1], 300)
        Hd = analytic.damper_stiffness(bpr, wd)
        Ha = analytic.damper_stiffness(bpr, r.omega_rad_s)
        fmu = _fmu_curve("BPR damper", r, Ha)
        line = _line("Eq. 11", wd, Hd)
        fig, axes = _mag_phase()
        am, ap = axes
        am.loglog(wd, np.abs(Hd), "C0-", label="Eq. 11 (closed form)")
        am.loglog(wd, co["beta_D"] * wd, "k--", lw=0.8, label=r"$\beta_D\,\omega$")
        am.loglog(wd, np.full_like(wd, co["k_D"]), "k:", lw=0.8, label=r"$k_D$")
        am.axvline(co["omega_D"], color="0.6", lw=0.8)
        am.loglog(r.omega_rad_s, r.magnitude, color="C0", label="BPRStrut, spring removed (FMU points)", **FMU_MARKER)
        am.set_ylim(np.abs(Hd).min() / 3, co["k_D"] * 3)
        ap.semilogx(wd, align_branch(np.degrees(np.unwrap(np.angle(Hd))), r.phase_deg), "C0-")
        ap.semilogx(r.omega_rad_s, r.phase_deg, color="C0", **FMU_MARKER)
        _finish_axes(axes, "|F/x| [N/m]", f"Fig. 4: BPR damper alone (omega_D = {co['omega_D']:.4g} rad/s)")
        return fig, [line, fmu], [(fmu, "BPR damper")]
    p.finish = finish
    return p


def _plan_strut(number, name, params, points):
    co = analytic.coefficients(params)
    w = np.geomspace(0.1 * co["omega_zero"], 10 * co["omega_pole"], points)
    arch = name[:3]
    p = _Plan(number, [("strut", SweepTask(name, _hz(w), amplitude=0.01, start_values=params,
                                            label=f"{arch} strut"))])
    eq = "Eq. 16" if arch == "BPR" else "Eq. 24"

    def finish(res):
        r = res["strut"]
        wd = np.geomspace(w[0], w[-1], 300)
        Hd = analytic.dynamic_stiffness(params, wd)
        fmu = _fmu_curve(f"{name} FMU", r, r.analytic)
        line = _line(eq, wd, Hd)
        fig, (am, ap) = _mag_phase()
        db = lambda m: 20 * np.log10(m)
        am.semilogx(wd, db(np.abs(Hd)), "C0-", label=f"{eq} (closed form)")
        lo, hi = ("k_S", "k_S + k_D") if arch == "BPR" else ("k_SA", "k_S")
        am.semilogx(wd, np.full_like(wd, db(co["k_low"])), "k:", lw=0.8, label=f"{lo} = {co['k_low']:.4g} N/m")
        am.semilogx(wd, np.full_like(wd, db(co["k_high"])), "k--", lw=0.8, label=f"{hi} = {co['k_high']:.4g} N/m")
        for c in (co["omega_zero"], co["omega_pole"]):
            am.axvline(c, color="0.6", lw=0.8)
        am.semilogx(r.omega_rad_s, db(r.magnitude), color="C0", label=f"{name} (FMU points)", **FMU_MARKER)
        ap.semilogx(wd, align_branch(np.degrees(np.unwrap(np.angle(Hd))), r.phase_deg), "C0-")
        ap.semilogx(r.omega_rad_s, r.phase_deg, color="C0", **FMU_MARKER)
        _finish_axes((am, ap), "|F/x| [dB re 1 N/m]",
                     f"Fig. {number}: complete {arch} strut (corners {co['omega_zero']:.4g}, "
                     f"{co['omega_pole']:.4g} rad/s)")
        return fig, [line, fmu], [(fmu, f"{name}")]
    p.finish = finish
    return p


def _plan_fig9(points, bpr):
    lam = LAMBDA_FIG9
    wn = analytic.coefficients(bpr)["omega_n"]
    ps = psi_star(lam)
    psis = [0.15, ps, 1.0, 3.0]
    cs, Hs = chi_star(lam), h_star(lam)
    chi = np.unique(np.concatenate([np.geomspace(0.2, 5.0, points), [cs]]))
    p = _Plan("9")
    for q in psis:
        params = _bpr_table1(wn, q, lam)
        p.tasks.append((f"psi={q:.6g}", SweepTask("BPRQuarterCar", _hz(chi * wn), start_values=params,
                                                  label=f"psi = {q:.3g}")))

    def finish(res):
        fig, (am, ap) = _mag_phase()
        cd = np.geomspace(0.1, 10.0, 600)
        curves, fmus = [], []
        lines = [(0.0, "psi -> 0 (Eq. 28)")] + [(q, f"psi = {q:.3g}" + (" = psi*" if q == ps else "")) for q in psis] \
            + [(math.inf, "psi -> inf (Eq. 29)")]
        for i, (q, lab) in enumerate(lines):
            H = analytic.transmissibility_dimensionless(cd, q, lam)
            style = "--" if q in (0.0, math.inf) else "-"
            am.semilogx(cd, np.abs(H), style, color=f"C{i}", lw=1.1, label=f"{lab} (closed form)")
            ap.semilogx(cd, np.degrees(np.unwrap(np.angle(H))), style, color=f"C{i}", lw=1.1)
            c = _line(lab, cd * wn, H)
            c.columns["chi"] = cd
            c.columns["psi"] = np.full(cd.size, q)
            curves.append(c)
            key = f"psi={q:.6g}"
            if key in res:
                r = res[key]
                x = r.omega_rad_s / wn
                Ha = analytic.transmissibility_dimensionless(x, q, lam)
                am.semilogx(x, r.magnitude, color=f"C{i}", label="FMU points" if not fmus else None, **FMU_MARKER)
                ap.semilogx(x, align_branch(r.phase_deg, np.degrees(np.angle(Ha))), color=f"C{i}", **FMU_MARKER)
                f = _fmu_curve(lab + " (FMU)", r, Ha)
                f.columns["chi"], f.columns["psi"] = x, np.full(x.size, q)
                curves.append(f)
                fmus.append((f, lab))
        am.plot([cs], [Hs], "k*", markersize=11, label=f"(chi*, H*) = ({cs:.3f}, {Hs:.3f})")
        am.set_ylim(0.02, 12)
        _finish_axes((am, ap), "|H(j chi)| [1]", f"Fig. 9: lambda = {lam}, omega_n = {wn:.4g} rad/s",
                     xlabel="chi = omega / omega_n [1]")
        return fig, curves, fmus
    p.finish = finish
    return p


#: Fig. 10: lambda values, and the factors of psi* measured at each
FIG10_LAMBDAS = (2.0, 3.5, 6.0, 10.0)
FIG10_FACTORS = (0.5, 1.0, 2.0)


def _plan_fig10(bpr):
    wn = analytic.coefficients(bpr)["omega_n"]
    p = _Plan("10")
    for lam in FIG10_LAMBDAS:
        for fac in FIG10_FACTORS:
            params = _bpr_table1(wn, fac * psi_star(lam), lam)
            p.tasks.append((f"{lam}/{fac}", SweepTask("BPRQuarterCar", [chi_star(lam) * wn / (2 * np.pi)],
                                                      start_values=params,
                                                      label=f"lambda = {lam:g}, psi = {fac:g} psi*")))

    def finish(res):
        fig, axes = new_figure(1, 2, figsize=(11.0, 4.6), sharex=False)
        a1, a2 = axes[0]
        ld = np.geomspace(1.2, 20.0, 300)
        Hd, Cd = (ld + 1) / (ld - 1), np.sqrt(2 * ld / (ld + 1))
        a1.semilogx(ld, Hd, "C0-", label="H* = (lambda+1)/(lambda-1) (closed form)")
        a1.semilogx(ld, Cd, "C1-", label="chi* = sqrt(2 lambda/(lambda+1)) (closed form)")
        a2.plot(Cd, Hd, "k--", lw=0.9, label="locus of (chi*, H*) (closed form)")
        curves = [Curve("H*, chi* (Eq. 32)", "closed form", {"lambda": ld, "chi": Cd, "analytic_magnitude": Hd})]
        fmus = []
        for i, lam in enumerate(FIG10_LAMBDAS):
            c = _fig10_points(res, lam, a2, f"C{i}")
            curves.append(c)
            fmus.append((c, f"lambda = {lam:g}"))
            a1.semilogx(np.full(len(FIG10_FACTORS), lam), c.columns["magnitude"], color="C0", **FMU_MARKER)
            a2.plot(c.columns["chi"], c.columns["magnitude"], color=f"C{i}", label=f"FMU points, lambda = {lam:g}",
                    **FMU_MARKER)
        _fig10_axes(a1, a2)
        return fig, curves, fmus
    p.finish = finish
    return p


def _fig10_points(res, lam: float, ax, color: str) -> Curve:
    """The FMU points of one lambda at chi*, deviations taken from H* (Eq. 32); their closed-form curves on ``ax``."""
    cs, Hs = chi_star(lam), h_star(lam)
    cd = np.linspace(0.3, 2.2, 300)
    parts = []
    for j, fac in enumerate(FIG10_FACTORS):
        q = fac * psi_star(lam)
        ax.plot(cd, np.abs(analytic.transmissibility_dimensionless(cd, q, lam)), color=color, lw=0.8,
                alpha=0.35 + 0.3 * j)
        Ha = analytic.transmissibility_dimensionless(np.array([cs]), q, lam)
        c = _fmu_curve("", res[f"{lam}/{fac}"], Ha / np.abs(Ha) * Hs)   # magnitude H*: every psi passes there
        c.columns.update(**{"lambda": np.array([lam]), "psi": np.array([q]), "chi": np.array([cs])})
        parts.append(c)
    return _concat_curves(f"lambda = {lam:g} (FMU at chi*)", parts)


def _fig10_axes(a1, a2) -> None:
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter
    a1.xaxis.set_major_locator(FixedLocator([1.5, 2, 3, 5, 10, 20]))
    a1.xaxis.set_major_formatter(ScalarFormatter())
    a1.xaxis.set_minor_formatter(NullFormatter())
    a1.set_xlabel("lambda [1]")
    a1.set_ylabel("H* [1], chi* [1]")
    a1.set_title("Fig. 10: invariant point vs lambda (circles: FMU |H| at chi* for psi*/2, psi*, 2 psi*)",
                 fontsize=9)
    a2.set_xlabel("chi [1]")
    a2.set_ylabel("|H(j chi)| [1]")
    a2.set_ylim(0.5, 4.5)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)


def _plan_quarter(number, variants, points, title, fmin=0.1, fmax=10.0):
    """Quarter-car curves: variants = [(key, fmu name, start values dict, label)]."""
    f = np.geomspace(fmin, fmax, points)
    p = _Plan(number, [(k, SweepTask(name, f, start_values=sv, label=lab)) for k, name, sv, lab in variants])

    def finish(res):
        fig, (am, ap) = _mag_phase()
        fd = np.geomspace(fmin, fmax, 400)
        curves, fmus = [], []
        for i, (k, name, sv, lab) in enumerate(variants):
            r = res[k]
            H = r.closed_form(2 * np.pi * fd)
            am.loglog(fd, np.abs(H), color=f"C{i}", lw=1.1, label=f"{lab} (closed form)")
            ap.semilogx(fd, align_branch(np.degrees(np.unwrap(np.angle(H))), r.phase_deg), color=f"C{i}", lw=1.1)
            am.loglog(r.frequency_hz, r.magnitude, color=f"C{i}", label=f"{lab} (FMU points)", **FMU_MARKER)
            ap.semilogx(r.frequency_hz, r.phase_deg, color=f"C{i}", **FMU_MARKER)
            curves.append(_line(lab, 2 * np.pi * fd, H))
            c = _fmu_curve(lab + " (FMU)", r, r.analytic)
            curves.append(c)
            fmus.append((c, lab))
        _finish_axes((am, ap), "|z/u| [1]", f"Fig. {number}: {title}", xlabel="frequency [Hz]")
        return fig, curves, fmus
    p.finish = finish
    return p


# =========================================================================== curves and axes
def _mag_phase():
    fig, axes = new_figure(2, 1, figsize=(7.0, 6.2))
    return fig, (axes[0, 0], axes[1, 0])


def _finish_axes(axes, ylabel, title, xlabel="angular frequency [rad/s]"):
    am, ap = axes
    am.set_ylabel(ylabel)
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel(xlabel)
    am.set_title(title, fontsize=10)
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
    am.legend(fontsize=7)


def _line(label: str, omega, H) -> Curve:
    omega = np.asarray(omega, dtype=float)
    return Curve(label, "closed form", {"frequency_hz": omega / (2 * np.pi), "omega_rad_s": omega,
                                        "analytic_magnitude": np.abs(H),
                                        "analytic_phase_deg": np.degrees(np.unwrap(np.angle(H)))})


def _fmu_curve(label: str, r: SweepResult, Ha) -> Curve:
    Ha = np.asarray(Ha, dtype=complex)
    ph = r.phase_deg
    return Curve(label, "fmu", {
        "frequency_hz": r.frequency_hz, "omega_rad_s": r.omega_rad_s, "magnitude": r.magnitude,
        "phase_deg": ph, "analytic_magnitude": np.abs(Ha),
        "analytic_phase_deg": align_branch(np.degrees(np.unwrap(np.angle(Ha))), ph),
        "deviation": (r.magnitude - np.abs(Ha)) / np.abs(Ha),
        "phase_deviation_deg": np.degrees(np.angle(r.response / Ha)), "error_estimate": r.error_estimate})


def _concat_curves(label: str, parts: Sequence[Curve]) -> Curve:
    """One FMU curve from several (each a point or a run of points), columns joined in order."""
    keys = [k for k in parts[0].columns]
    return Curve(label, "fmu", {k: np.concatenate([np.atleast_1d(c.columns[k]) for c in parts]) for k in keys})


_COLUMN_ORDER = ("lambda", "psi", "chi", "frequency_hz", "omega_rad_s", "magnitude", "phase_deg",
                 "analytic_magnitude", "analytic_phase_deg", "deviation", "phase_deviation_deg", "error_estimate")


def _write_curves(path: Path, curves: Sequence[Curve]) -> None:
    used = [c for c in _COLUMN_ORDER if any(c in cv.columns for cv in curves)]
    with atomic_write(path) as fh:
        w = csv.writer(fh)
        w.writerow(["curve", "source"] + used)
        for cv in curves:
            n = len(next(iter(cv.columns.values())))
            for i in range(n):
                row = [csv_text(cv.label), csv_text(cv.source)]
                for c in used:
                    v = cv.columns.get(c)
                    row.append("" if v is None else f"{float(v[i]):.10g}")
                w.writerow(row)


# =========================================================================== entry point
@dataclass(frozen=True)
class _Designs:
    """What the figure planners share: FMU points per curve and the designed BPR and FAV."""

    points: int
    bpr: Any
    fav: Any


def _plan_fig11(d: _Designs) -> _Plan:
    return _plan_quarter("11", [
        ("BPR", "BPRQuarterCar", d.bpr, "BPR (designed)"),
        ("FAV", "FAVQuarterCar", d.fav, "FAV (designed)"),
        ("passive", "PassiveQuarterCar", PassiveParams(), "passive reference (1.4 Hz, zeta = 0.35)")],
        d.points, "designed BPR, FAV and the passive reference")


def _plan_fig12(d: _Designs) -> _Plan:
    from .design import what_if_temperature
    hot = what_if_temperature(393.0, bpr=d.bpr, fav=d.fav)
    return _plan_quarter("12", [
        ("BPR293", "BPRQuarterCar", d.bpr, "BPR, 293 K"), ("BPR393", "BPRQuarterCar", hot["BPR"], "BPR, 393 K"),
        ("FAV293", "FAVQuarterCar", d.fav, "FAV, 293 K"), ("FAV393", "FAVQuarterCar", hot["FAV"], "FAV, 393 K")],
        d.points, "designed BPR and FAV at 293 K and 393 K")


def _plan_fig13(d: _Designs) -> _Plan:
    from .design import what_if_damper_pressure
    return _plan_quarter("13", [
        (f"x{fac:g}", "BPRQuarterCar", what_if_damper_pressure(fac, bpr=d.bpr),
         f"BPR, P_D0 x {fac:g} ({d.bpr.P_D0 * fac / 1e5:g} bar)") for fac in (1.0, 2.0, 0.5)],
        d.points, "designed BPR with P_D0 nominal, doubled and halved")


#: figure number -> its planner (what to sweep, and how to draw it)
PLANNERS: Dict[str, Callable[[_Designs], _Plan]] = {
    "4": lambda d: _plan_fig4(d.points, d.bpr),
    "5": lambda d: _plan_strut("5", "BPRStrut", d.bpr, d.points),
    "7": lambda d: _plan_strut("7", "FAVStrut", d.fav, d.points),
    "9": lambda d: _plan_fig9(d.points, d.bpr),
    "10": lambda d: _plan_fig10(d.bpr),
    "11": _plan_fig11,
    "12": _plan_fig12,
    "13": _plan_fig13,
}


def _check_request(figs: Sequence[str], points: Any) -> None:
    from .physics import Violation
    from .physics.rules import raise_all
    from .host.settings import setting_violations
    unknown = [f for f in figs if f not in FIGURES]
    problems = [Violation("figures", unknown, "", f"figure numbers among {', '.join(FIGURES)}") if unknown else None]
    raise_all(problems + setting_violations({"points": points}, allow_none=False), "paper")


def reproduce(out, fmu_dir=None, jobs: Optional[int] = None, client=None, points: int = 12,
              figures: Optional[Sequence[str]] = None, progress: bool = True, kind: str = "python") -> PaperReport:
    """Reproduce the paper's figures into ``out``: PNG and CSV per figure, and ``report.md``.

    Parameters
    ----------
    out : path
        Output folder (created).
    fmu_dir : path, optional
        FMU folder (default ``build/fmus``); missing or stale FMUs are built there
        (:func:`~airsusp_fmu.host.locate.resolve_fmu`).
    jobs : int or None
        Worker processes, >= 1 (None: one per available CPU).
    client : dask.distributed.Client, optional
    points : int
        FMU sweep points per curve, >= 2.
    figures : sequence of str, optional
        Subset of ``FIGURES`` (default: all).
    progress : bool
    kind : {"python", "native"}
        Which kind of the project's FMUs runs the figures (see :func:`~airsusp_fmu.host.locate.resolve_fmu`).

    Returns
    -------
    PaperReport
    """
    t0 = time.perf_counter()
    figs = [str(f) for f in (figures or FIGURES)]
    _check_request(figs, points)
    check_settings("paper", {"jobs": jobs})
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bpr, fav = _designs()
    plans = [PLANNERS[f](_Designs(points, bpr, fav)) for f in figs]
    paths = {n: resolve_fmu(n, fmu_dir, quiet=not progress, kind=kind) for n in sorted({t.fmu for p in plans for _, t in p.tasks})}
    tasks = [replace(t, fmu=paths[t.fmu]) for p in plans for _, t in p.tasks]
    index = [(i, key) for i, p in enumerate(plans) for key, _ in p.tasks]
    workers = 1 if jobs == 1 else (jobs or available_cpus())
    results = run_sweeps(tasks, jobs=jobs, client=client, progress=progress)
    per_plan: List[Dict[str, SweepResult]] = [dict() for _ in plans]
    for (i, key), r in zip(index, results):
        per_plan[i][key] = r
    reports = [_draw(p, res, out) for p, res in zip(plans, per_plan)]
    seconds = time.perf_counter() - t0
    report = out / "report.md"
    with atomic_write(report) as fh:
        fh.write(_report_text(reports, seconds, workers if client is None else "dask", points))
    return PaperReport(out=out, figures=reports, report=report, seconds=seconds,
                       jobs=workers if client is None else -1)


def _draw(plan: _Plan, res: Dict[str, SweepResult], out: Path) -> FigureReport:
    fig, curves, fmus = plan.finish(res)
    png, csvp = out / f"fig{plan.number}.png", out / f"fig{plan.number}.csv"
    save(fig, png)
    _write_curves(csvp, curves)
    return _figure_report(plan.number, png, csvp, fmus)


def _figure_report(number, png, csvp, fmus) -> FigureReport:
    best_m, at_m, best_p, at_p, n = 0.0, "", 0.0, "", 0
    for c, lab in fmus:
        dev = np.abs(c.columns["deviation"])
        dph = np.abs(c.columns["phase_deviation_deg"])
        n += dev.size
        i, j = int(np.argmax(dev)), int(np.argmax(dph))
        where = lambda k: (f"{lab}, {c.columns['frequency_hz'][k]:.4g} Hz")
        if dev[i] >= best_m:
            best_m, at_m = float(dev[i]), where(i)
        if dph[j] >= best_p:
            best_p, at_p = float(dph[j]), where(j)
    return FigureReport(number, FIGURES[number], png, csvp, n, best_m, at_m, best_p, at_p)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _report_text(reports: Sequence[FigureReport], seconds: float, workers, points: int) -> str:
    lines = [
        "# The paper's figures, reproduced through the FMUs",
        "",
        f"Generated by airsusp-fmu {__version__} in {seconds:.1f} s ({workers} worker processes, "
        f"{points} FMU points per curve).",
        "",
        "FMU points: stepped sine through fmpy (`airsusp_fmu.sweeps.sweep`), road amplitude 0.01 m, "
        f"{STEPS_HERMITE} steps per period for the quarter-car (z from z and v samples), "
        f"{STEPS_LINEAR} for the struts (F_dyn); settled until the estimated transient is below 2e-5. "
        "Closed forms: `airsusp_fmu.closed_forms.one_mass` (Eq. 11, 16, 24, 27-29, 34). Deviation: "
        "(|H_fmu| - |H_closed|) / |H_closed| and the phase of H_fmu / H_closed.",
        "",
        "| Figure | Content | FMU points | largest magnitude deviation | at | largest phase deviation | at |",
        "| --- | --- | ---: | ---: | --- | ---: | --- |",
    ]
    for r in reports:
        lines.append(f"| [{r.number}]({r.png.name}) ([csv]({r.csv.name})) | {_cell(r.content)} | {r.points} | "
                     f"{100 * r.max_deviation:.4f} % | {_cell(r.max_deviation_at)} | {r.max_phase_deviation:.4f} deg | "
                     f"{_cell(r.max_phase_deviation_at)} |")
    worst = max(reports, key=lambda r: r.max_deviation) if reports else None
    lines += ["", f"Largest over all figures: {100 * worst.max_deviation:.4f} % (Fig. {worst.number}), "
                  f"{max(r.max_phase_deviation for r in reports):.4f} deg." if worst else "", ""]
    lines += [
        "Notes",
        "",
        f"- Fig. 4: the damper alone is the BPRStrut FMU with the spring piston area A_S = {DAMPER_ONLY_A_S:g} m2 "
        "(spring stiffness of order 1e-13 N/m); the closed form is Eq. 11.",
        "- Fig. 9 and 10: the BPR designs for a given (psi, lambda) come from "
        "`airsusp_fmu.design.bpr_from_table1` with the designed BPR's omega_n; the limits psi -> 0 and "
        "psi -> infinity are closed forms only (an undamped resonance never settles).",
        "- Fig. 10: FMU points are |H| at chi* for psi*/2, psi* and 2 psi*; the deviation is from H* (Eq. 32), "
        "so it also tests that every psi passes through the invariant point.",
        "- Fig. 12 and 13: `airsusp_fmu.design.what_if_temperature` and `what_if_damper_pressure`.",
        "",
    ]
    return "\n".join(lines)
