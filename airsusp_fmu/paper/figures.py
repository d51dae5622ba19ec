"""The figures' plans: what each of the paper's figures sweeps, through which FMU, and how it is drawn.

Each planner returns a :class:`FigurePlan`: the sweep tasks (run together by
:func:`~airsusp_fmu.paper.report.reproduce` through the one batch executor) and a
``finish`` function that turns their results into the figure and its :class:`Curve` s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..closed_forms import one_mass
from ..physics import PassiveParams
from ..physics.table1 import chi_star, h_star, psi_star
from ..sweeps.batch import SweepTask
from ..sweeps.plots import FMU_MARKER, new_figure
from ..sweeps.phase import align_branch, phase_deviation_deg, relative_to, unwrapped_phase_deg
from ..sweeps.result import SweepResult

__all__ = ["FIGURES", "DAMPER_ONLY_A_S", "LAMBDA_FIG9", "Curve", "FigurePlan", "Designs", "PLANNERS", "paper_designs"]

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


# =========================================================================== designs
def paper_designs():
    from ..design import design
    d = design(mass=500.0, pressure=6e5, stroke=0.1, omega_chi=8.8, h_star=1.4, temperature=293.0)
    return d.bpr.parameters, d.fav.parameters


def _bpr_table1(omega_n: float, psi: float, lam: float):
    from ..design import bpr_from_table1
    return bpr_from_table1(omega_n, psi, lam)


# =========================================================================== plan
@dataclass
class FigurePlan:
    number: str
    tasks: List[Tuple[str, SweepTask]] = field(default_factory=list)   # (key, task)
    finish: Optional[Callable] = None


def _hz(omega):
    return np.asarray(omega, dtype=float) / (2 * np.pi)


def _plan_fig4(points, bpr):
    co = one_mass.coefficients(bpr)
    w = np.geomspace(0.05 * co["omega_D"], 20 * co["omega_D"], points)
    sv = bpr.replace(A_S=DAMPER_ONLY_A_S)
    p = FigurePlan("4", [("damper", SweepTask("BPRStrut", _hz(w), amplitude=0.01, start_values=sv, label="BPR damper"))])

    def finish(res):
        r = res["damper"]
        wd = np.geomspace(w[0], w[-1], 300)
        Hd = one_mass.damper_stiffness(bpr, wd)
        Ha = one_mass.damper_stiffness(bpr, r.omega_rad_s)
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
        ap.semilogx(wd, align_branch(unwrapped_phase_deg(Hd), r.phase_deg), "C0-")
        ap.semilogx(r.omega_rad_s, r.phase_deg, color="C0", **FMU_MARKER)
        _finish_axes(axes, "|F/x| [N/m]", f"Fig. 4: BPR damper alone (omega_D = {co['omega_D']:.4g} rad/s)")
        return fig, [line, fmu], [(fmu, "BPR damper")]
    p.finish = finish
    return p


def _plan_strut(number, name, params, points):
    co = one_mass.coefficients(params)
    w = np.geomspace(0.1 * co["omega_zero"], 10 * co["omega_pole"], points)
    arch = name[:3]
    p = FigurePlan(number, [("strut", SweepTask(name, _hz(w), amplitude=0.01, start_values=params,
                                            label=f"{arch} strut"))])
    eq = "Eq. 16" if arch == "BPR" else "Eq. 24"

    def finish(res):
        r = res["strut"]
        wd = np.geomspace(w[0], w[-1], 300)
        Hd = one_mass.dynamic_stiffness(params, wd)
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
        ap.semilogx(wd, align_branch(unwrapped_phase_deg(Hd), r.phase_deg), "C0-")
        ap.semilogx(r.omega_rad_s, r.phase_deg, color="C0", **FMU_MARKER)
        _finish_axes((am, ap), "|F/x| [dB re 1 N/m]",
                     f"Fig. {number}: complete {arch} strut (corners {co['omega_zero']:.4g}, "
                     f"{co['omega_pole']:.4g} rad/s)")
        return fig, [line, fmu], [(fmu, f"{name}")]
    p.finish = finish
    return p


def _plan_fig9(points, bpr):
    lam = LAMBDA_FIG9
    wn = one_mass.coefficients(bpr)["omega_n"]
    ps = psi_star(lam)
    psis = [0.15, ps, 1.0, 3.0]
    cs, Hs = chi_star(lam), h_star(lam)
    chi = np.unique(np.concatenate([np.geomspace(0.2, 5.0, points), [cs]]))
    p = FigurePlan("9")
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
            H = one_mass.transmissibility_dimensionless(cd, q, lam)
            style = "--" if q in (0.0, math.inf) else "-"
            am.semilogx(cd, np.abs(H), style, color=f"C{i}", lw=1.1, label=f"{lab} (closed form)")
            ap.semilogx(cd, unwrapped_phase_deg(H), style, color=f"C{i}", lw=1.1)
            c = _line(lab, cd * wn, H)
            c.columns["chi"] = cd
            c.columns["psi"] = np.full(cd.size, q)
            curves.append(c)
            key = f"psi={q:.6g}"
            if key in res:
                r = res[key]
                x = r.omega_rad_s / wn
                Ha = one_mass.transmissibility_dimensionless(x, q, lam)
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
    wn = one_mass.coefficients(bpr)["omega_n"]
    p = FigurePlan("10")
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
        ax.plot(cd, np.abs(one_mass.transmissibility_dimensionless(cd, q, lam)), color=color, lw=0.8,
                alpha=0.35 + 0.3 * j)
        Ha = one_mass.transmissibility_dimensionless(np.array([cs]), q, lam)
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
    p = FigurePlan(number, [(k, SweepTask(name, f, start_values=sv, label=lab)) for k, name, sv, lab in variants])

    def finish(res):
        fig, (am, ap) = _mag_phase()
        fd = np.geomspace(fmin, fmax, 400)
        curves, fmus = [], []
        for i, (k, name, sv, lab) in enumerate(variants):
            r = res[k]
            H = r.closed_form(2 * np.pi * fd)
            am.loglog(fd, np.abs(H), color=f"C{i}", lw=1.1, label=f"{lab} (closed form)")
            ap.semilogx(fd, align_branch(unwrapped_phase_deg(H), r.phase_deg), color=f"C{i}", lw=1.1)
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
                                        "analytic_phase_deg": unwrapped_phase_deg(H)})


def _fmu_curve(label: str, r: SweepResult, Ha) -> Curve:
    Ha = np.asarray(Ha, dtype=complex)
    ph = r.phase_deg
    return Curve(label, "fmu", {
        "frequency_hz": r.frequency_hz, "omega_rad_s": r.omega_rad_s, "magnitude": r.magnitude,
        "phase_deg": ph, "analytic_magnitude": np.abs(Ha),
        "analytic_phase_deg": align_branch(unwrapped_phase_deg(Ha), ph),
        "deviation": relative_to(r.magnitude - np.abs(Ha), Ha),
        "phase_deviation_deg": phase_deviation_deg(r.response, Ha), "error_estimate": r.error_estimate})


def _concat_curves(label: str, parts: Sequence[Curve]) -> Curve:
    """One FMU curve from several (each a point or a run of points), columns joined in order."""
    keys = [k for k in parts[0].columns]
    return Curve(label, "fmu", {k: np.concatenate([np.atleast_1d(c.columns[k]) for c in parts]) for k in keys})


# =========================================================================== entry point
@dataclass(frozen=True)
class Designs:
    """What the figure planners share: FMU points per curve and the designed BPR and FAV."""

    points: int
    bpr: Any
    fav: Any


def _plan_fig11(d: Designs) -> FigurePlan:
    return _plan_quarter("11", [
        ("BPR", "BPRQuarterCar", d.bpr, "BPR (designed)"),
        ("FAV", "FAVQuarterCar", d.fav, "FAV (designed)"),
        ("passive", "PassiveQuarterCar", PassiveParams(), "passive reference (1.4 Hz, zeta = 0.35)")],
        d.points, "designed BPR, FAV and the passive reference")


def _plan_fig12(d: Designs) -> FigurePlan:
    from ..design import what_if_temperature
    hot = what_if_temperature(393.0, bpr=d.bpr, fav=d.fav)
    return _plan_quarter("12", [
        ("BPR293", "BPRQuarterCar", d.bpr, "BPR, 293 K"), ("BPR393", "BPRQuarterCar", hot["BPR"], "BPR, 393 K"),
        ("FAV293", "FAVQuarterCar", d.fav, "FAV, 293 K"), ("FAV393", "FAVQuarterCar", hot["FAV"], "FAV, 393 K")],
        d.points, "designed BPR and FAV at 293 K and 393 K")


def _plan_fig13(d: Designs) -> FigurePlan:
    from ..design import what_if_damper_pressure
    return _plan_quarter("13", [
        (f"x{fac:g}", "BPRQuarterCar", what_if_damper_pressure(fac, bpr=d.bpr),
         f"BPR, P_D0 x {fac:g} ({d.bpr.P_D0 * fac / 1e5:g} bar)") for fac in (1.0, 2.0, 0.5)],
        d.points, "designed BPR with P_D0 nominal, doubled and halved")


#: figure number -> its planner (what to sweep, and how to draw it)
PLANNERS: Dict[str, Callable[[Designs], FigurePlan]] = {
    "4": lambda d: _plan_fig4(d.points, d.bpr),
    "5": lambda d: _plan_strut("5", "BPRStrut", d.bpr, d.points),
    "7": lambda d: _plan_strut("7", "FAVStrut", d.fav, d.points),
    "9": lambda d: _plan_fig9(d.points, d.bpr),
    "10": lambda d: _plan_fig10(d.bpr),
    "11": _plan_fig11,
    "12": _plan_fig12,
    "13": _plan_fig13,
}


