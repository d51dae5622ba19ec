"""Plots of sweep results and simulations: functions take results and return matplotlib Figures.

Compute first, plot second: nothing here runs an FMU. Figures are built with
``matplotlib.figure.Figure`` (Agg canvas), never pyplot, so no window opens
and no global backend is changed; save them with ``fig.savefig(path)``.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any, List, Optional, Sequence

import numpy as np

from ..host.settings import as_list
from ..physics import Violation
from ..physics.rules import plain_number, raise_all
from .phase import align_branch, unwrapped_phase_deg
from .result import SweepResult

__all__ = ["new_figure", "plot_sweep", "plot_simulation", "save", "FMU_MARKER", "FREQUENCY_AXES"]

#: marker style of FMU points drawn over closed-form curves
FMU_MARKER = dict(linestyle="none", marker="o", markersize=5, markerfacecolor="none", markeredgewidth=1.2)
#: the frequency axes :func:`plot_sweep` draws: ``x`` -> its label
FREQUENCY_AXES = {"hz": "frequency [Hz]", "rad/s": "angular frequency [rad/s]"}


def _flag_problems(**flags: Any) -> List[Violation]:
    """The Violation of each ``name = value`` that is not a Boolean (a text "False" would be true)."""
    return [Violation(name, value, "", "a Boolean (True or False)") for name, value in flags.items()
            if not isinstance(plain_number(value), bool)]


def _title_problem(title: Any) -> Optional[Violation]:
    return None if title is None or isinstance(title, str) else Violation("title", title, "", "a text or None")


def _sweep_plot_problems(x: Any, db: Any, phase: Any, closed_form: Any, title: Any, fig: Any) -> List[Violation]:
    """Every problem of :func:`plot_sweep`'s options, each named with what it may be."""
    problems = _flag_problems(db=db, phase=phase, closed_form=closed_form)
    if not isinstance(x, str) or x not in FREQUENCY_AXES:
        problems.append(Violation("x", x, "", "one of " + ", ".join(repr(k) for k in FREQUENCY_AXES)
                                  + " (the frequency axis)"))
    problems.append(_title_problem(title))
    need = 2 if phase is True else 1
    if fig is not None and len(getattr(fig, "axes", ())) < need:
        shown = (f"a Figure with {len(fig.axes)} axes" if hasattr(fig, "axes")
                 else f"an object of type {type(fig).__name__}")
        problems.append(Violation("fig", shown, "", f"None or a matplotlib Figure with at least {need} axes "
                                                    "(magnitude" + (", phase)" if need == 2 else ")")))
    return [p for p in problems if p is not None]


def _simulation_columns(data: np.ndarray, columns: Any, units: Any, title: Any) -> List[str]:
    """The columns :func:`plot_simulation` draws (default: the input value and the first outputs); one
    ParameterError names every problem of ``columns``, ``units`` and ``title``, with the columns there are."""
    names = [n for n in data.dtype.names if n != "time"]
    listed = [columns] if isinstance(columns, str) else (as_list(columns) if columns is not None else None)
    problems: List[Optional[Violation]] = [_title_problem(title)]
    if units is not None and not isinstance(units, Mapping):
        problems.append(Violation("units", units, "", "a mapping of column -> unit, or None"))
    there = ", ".join(names) if names else "none but time"
    if columns is None:
        if not names:
            problems.append(Violation("data", "columns time", "", "a column to draw besides time"))
        outs = [n for n in names[2:] if not n.startswith("P_") and n != "m_flow"]
        listed = names[:1] + outs[:3]
    elif not listed:
        problems.append(Violation("columns", columns, "", f"a column's name or a non-empty list of them ({there})"))
    else:
        unknown = [c for c in listed if not isinstance(c, str) or c not in names]
        again = sorted({c for c in listed if isinstance(c, str) and listed.count(c) > 1})
        problems += [Violation("columns", c, "", f"a column of the result: {there}") for c in unknown]
        problems += [Violation("columns", c, "", "each column once") for c in again]
    raise_all(problems, "plot_simulation")
    return list(listed)


def new_figure(nrows: int = 1, ncols: int = 1, figsize=(7.0, 5.0), sharex: bool = True):
    """A Figure on an Agg canvas and its axes array (no pyplot)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    return fig, axes


def save(fig, path, dpi: int = 130):
    """Save ``fig`` as PNG (or by the suffix of ``path``) through a temporary file that replaces ``path``
    only when complete (:func:`~airsusp_fmu.host.files.atomic_write`); returns the path."""
    from pathlib import Path
    from ..host.files import atomic_write
    path = Path(path)
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format=path.suffix.lstrip(".").lower() or "png", dpi=dpi)
    return path


def _failed_index(r: SweepResult) -> np.ndarray:
    """Indices of the frequencies of ``r`` without a measured response: the FMU failed there (recorded in
    :attr:`~airsusp_fmu.sweeps.result.SweepResult.failures`) or the response is not finite."""
    failed = ~np.isfinite(r.response)
    if r.failures is not None:
        failed |= np.array([bool(m) for m in r.failures], dtype=bool)
    return np.flatnonzero(failed)


def _mark_failed(ax, f: np.ndarray, color: str, label: Optional[str] = None) -> None:
    """Crosses on the frequency axis of ``ax`` at the failed frequencies ``f`` [Hz or rad/s].

    A failed frequency has no value to draw (NaN), so without a mark its gap in the curve would read as a
    frequency that was never asked for; the crosses sit at the axis' bottom edge (axes coordinates), so
    they leave the magnitude and phase limits alone.
    """
    ax.plot(f, np.zeros(f.size), transform=ax.get_xaxis_transform(), linestyle="none", marker="x",
            markersize=7, markeredgewidth=1.5, color=color, clip_on=False, label=label)


def _draw_result(axes, r: SweepResult, color: str, x: str, scale, closed_form: bool, phase: bool) -> None:
    """One result of :func:`plot_sweep` on its magnitude axis ``axes[0]`` (and phase axis ``axes[1]``).

    Parameters
    ----------
    axes : sequence of matplotlib.axes.Axes
        Magnitude, then phase (with ``phase``).
    r : SweepResult
        The result drawn.
    color : str
        Matplotlib colour of its points, line and failure marks.
    x : {"hz", "rad/s"}
        Frequency axis.
    scale : callable
        Magnitude [unit] -> what the magnitude axis shows (the magnitude, or dB).
    closed_form, phase : bool
        As :func:`plot_sweep`.
    """
    am = axes[0]
    lab = r.label or r.fmu
    f = r.frequency_hz if x == "hz" else r.omega_rad_s
    failed = _failed_index(r)
    measured = failed.size < f.size       # a legend entry only for points that are drawn
    if measured:
        am.plot(f, scale(r.magnitude), color=color, label=f"{lab}: FMU points (circles)", **FMU_MARKER)
    if failed.size:
        _mark_failed(am, f[failed], color, f"{lab}: {failed.size} of {f.size} frequencies failed "
                                           "(crosses on the frequency axis)")
    if closed_form and r.has_analytic:
        dense = np.geomspace(r.frequency_hz.min(), r.frequency_hz.max(), 300) if r.frequency_hz.size > 1 \
            else r.frequency_hz
        H = r.closed_form(2 * np.pi * dense)
        xd = dense if x == "hz" else 2 * np.pi * dense
        if H is None:
            H, xd = r.analytic, f
        am.plot(xd, scale(np.abs(H)), color=color, linewidth=1.2, label=f"{lab}: closed form (line)")
        if phase:
            ph = align_branch(unwrapped_phase_deg(H), r.phase_deg)
            axes[1].plot(xd, ph, color=color, linewidth=1.2)
    if phase and measured:
        axes[1].plot(f, r.phase_deg, color=color, **FMU_MARKER)
    if phase and failed.size:
        _mark_failed(axes[1], f[failed], color)


def plot_sweep(results, db: bool = False, phase: bool = True, closed_form: bool = True,
               x: str = "hz", title: Optional[str] = None, fig=None):
    """Magnitude (and phase) of one or more :class:`~airsusp_fmu.sweeps.sweep.SweepResult`.

    FMU points are drawn as open circles; where a closed form exists it is
    drawn as a line over a dense grid (``result.closed_form``) and, failing
    that, through the points; the legend says which is which. A frequency the
    FMU failed at (``errors="record"``: its response is NaN) is a cross on the
    frequency axis, and the legend says how many of the result's frequencies
    failed; a result without a measured point has no "FMU points" entry. The
    magnitude axis carries the result's unit
    (:attr:`~airsusp_fmu.sweeps.result.SweepResult.magnitude_unit`).

    Parameters
    ----------
    results : SweepResult or sequence of SweepResult
        What to draw, one colour each (a :class:`~airsusp_fmu.sweeps.batch.SweepBatch` is a list of them).
    db : bool
        Magnitude in dB (20 log10 of the magnitude in its unit).
    phase : bool
        A second axis with the phase [deg].
    closed_form : bool
        Draw the closed-form curves.
    x : {"hz", "rad/s"}
        Frequency axis in Hz or rad/s.
    title : str, optional
        Title of the magnitude axis (default: the first result's FMU, quantity and method).
    fig : matplotlib.figure.Figure, optional
        Draw into this figure's axes (magnitude, then phase) instead of a new one.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    TypeError
        ``results`` holds something other than SweepResults.
    ParameterError
        Every bad option at once: ``x`` not one of ``"hz"``, ``"rad/s"``; ``db``, ``phase`` or
        ``closed_form`` not a Boolean; ``title`` not a text; ``fig`` without the axes to draw in.
    """
    if not isinstance(results, (list, tuple)):
        results = [results]
    others = sorted({type(r).__name__ for r in results if not isinstance(r, SweepResult)})
    if not results or others:
        raise TypeError("plot_sweep draws a SweepResult or a non-empty list of them (sweep(...)'s result), not "
                        + (f"one holding {', '.join(others)}" if others else "an empty list"))
    raise_all(_sweep_plot_problems(x, db, phase, closed_form, title, fig), "plot_sweep")
    if fig is None:
        fig, axes = new_figure(2 if phase else 1, 1, figsize=(7.0, 6.0 if phase else 4.2))
        axes = axes[:, 0]
    else:
        axes = fig.axes
    am = axes[0]
    scale = (lambda m: 20 * np.log10(m)) if db else (lambda m: m)
    for i, r in enumerate(results):
        _draw_result(axes, r, f"C{i % 10}", x, scale, closed_form, phase)
    unit = results[0].magnitude_unit
    am.set_ylabel(f"|{results[0].symbol}| " + (f"[dB re 1 {unit}]" if db else f"[{unit}]"))
    am.set_xscale("log")
    if not db:
        am.set_yscale("log")
    am.grid(True, which="both", alpha=0.3)
    am.legend(fontsize=8)
    if phase:
        axes[1].set_ylabel("phase [deg]")
        axes[1].grid(True, which="both", alpha=0.3)
    axes[-1].set_xlabel(FREQUENCY_AXES[x])
    method = {"stepped": "stepped sine", "multisine": "one multisine run"}.get(results[0].method, results[0].method)
    am.set_title(title or f"{results[0].fmu}: {results[0].quantity} ({method})")
    return fig


def plot_simulation(data: np.ndarray, columns: Optional[Sequence[str]] = None, units: Optional[dict] = None,
                    title: Optional[str] = None):
    """Time histories of a simulation result (structured array, ``time`` first).

    Parameters
    ----------
    data : ndarray
        From :meth:`airsusp_fmu.host.fmu.FMU.simulate`.
    columns : str or sequence of str, optional
        Columns of ``data`` to draw against ``time``, one panel each, each once. Default: the input value
        and the first outputs (at most 4 panels).
    units : dict, optional
        Column -> unit for the axis labels.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    TypeError
        ``data`` is not a simulation's result.
    ParameterError
        Every bad option at once: a column that is not one of ``data``'s (the message lists them), one given
        twice, no column; ``units`` not a mapping; ``title`` not a text.
    """
    if not getattr(getattr(data, "dtype", None), "names", None) or "time" not in data.dtype.names:
        raise TypeError(f"plot_simulation draws a simulation's result (a structured array, time first: "
                        f"FMU.simulate(...)), not {type(data).__name__}")
    columns = _simulation_columns(data, columns, units, title)
    fig, axes = new_figure(len(columns), 1, figsize=(7.5, 1.9 * len(columns) + 0.8))
    for ax, col in zip(axes[:, 0], columns):
        ax.plot(data["time"], data[col], linewidth=1.0)
        u = (units or {}).get(col, "")
        ax.set_ylabel(f"{col} [{u}]" if u else col)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        axes[0, 0].set_title(title)
    return fig
