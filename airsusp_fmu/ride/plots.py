"""The ride comparison's figure: comfort against road holding against working space.

Compute first, plot second: :func:`plot_comparison` draws a
:class:`~airsusp_fmu.ride.compare.Comparison` that has already run, on a
``matplotlib.figure.Figure`` (Agg canvas, no pyplot).
"""
from __future__ import annotations

from typing import Optional

__all__ = ["plot_comparison"]

_COLOURS = {"BPR": "tab:blue", "FAV": "tab:orange", "passive": "tab:green"}
_LINES = {0: "-", 1: "--"}


def _panels(comparison):
    """The figure's panels: (y metric, y label, scale) — road holding when the cars have a tyre, then working space."""
    tyre = any(r.metrics is not None and r.metrics.tyre_load_rms_ratio is not None for r in comparison.runs)
    panels = []
    if tyre:
        panels.append(("tyre_load_rms_ratio", "road holding: RMS dynamic tyre load / static load [1]", 1.0))
    panels.append(("stroke_rms", "working space: RMS stroke [mm]", 1e3))
    return panels


def plot_comparison(comparison, title: Optional[str] = None):
    """Each suspension's trade-off curve: Wk-weighted RMS body acceleration against road holding and working space.

    One curve per suspension and swept parameter (solid: the damping element,
    R or zeta; dashed: the BPR's P_D0), points labelled by their factor on the
    design value, the design point (factor 1) filled. A run the FMU stopped is
    left out (the tables list it).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .compare import SUSPENSIONS
    from ..sweeps.plots import new_figure

    panels = _panels(comparison)
    fig, axes = new_figure(1, len(panels), figsize=(6.0 * len(panels), 4.8), sharex=True)
    for ax, (key, label, scale) in zip(axes[0], panels):
        for s in SUSPENSIONS:
            for j, p in enumerate(s.sweeps):
                runs = [r for r in comparison.curve(s.label, p) if r.metrics is not None]
                if not runs:
                    continue
                x = [r.metrics.a_w for r in runs]
                y = [getattr(r.metrics, key) * scale for r in runs]
                ax.plot(x, y, _LINES.get(j, ":"), marker="o", color=_COLOURS.get(s.label), markerfacecolor="white",
                        label=f"{s.label}: {p} x factor")
                for r, xi, yi in zip(runs, x, y):
                    if r.case.factor == 1.0:
                        ax.plot([xi], [yi], "o", color=_COLOURS.get(s.label), markersize=8)
                    ax.annotate(f"{r.case.factor:g}", (xi, yi), textcoords="offset points", xytext=(4, 4),
                                fontsize=7, color=_COLOURS.get(s.label))
        ax.set_xlabel("comfort: Wk-weighted RMS body acceleration a_w [m/s2]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    if axes[0][0].get_legend_handles_labels()[0]:      # every run stopped: no curve, so no legend
        axes[0][0].legend(fontsize=8)
    else:
        axes[0][0].text(0.5, 0.5, "every run stopped (see the tables)", transform=axes[0][0].transAxes,
                        ha="center", va="center")
    fig.suptitle(title or f"{comparison.road.describe()}; filled: the design (factor 1)", fontsize=10)
    return fig
