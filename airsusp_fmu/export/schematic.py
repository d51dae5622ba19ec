"""The schematic of an architecture, drawn from its composition: the FMU's icon ``model.png``.

A :class:`Composition` lists what the physics composes (the cylinders and their
chambers, the reservoirs, the resistances between chambers, or the passive
spring and damper) and whether the model holds the mass and the road; the
drawing places one element per cylinder or reservoir between the road (or the
strut's lower mount) and the body, so a new architecture draws without new
drawing code. Matplotlib with the Agg backend, no display needed.
"""
from __future__ import annotations

import io
from dataclasses import dataclass, field
from typing import Dict, List, Tuple

#: the icon's size [in] and resolution [dpi]: 400 x 400 pixels
SIZE_IN = 4.0
DPI = 100

_BOTTOM, _TOP = 1.6, 7.6     # the lower mount (road side) and the upper mount (body side)
_CYL_LO, _CYL_HI = 2.2, 5.8  # a cylinder's barrel
_PISTON = 4.0


@dataclass(frozen=True)
class Composition:
    """What to draw.

    Attributes
    ----------
    title : str
        The model's name.
    cylinders : list of tuple of str
        Per cylinder, the labels of its chambers: one (a single-acting cylinder, the chamber that grows when
        the strut extends, below the piston) or two (double-acting: the growing one, then the shrinking one).
    reservoirs : list of str
        Labels of the fixed volumes.
    links : list of (str, str)
        Resistances between two chambers (by label).
    passive : bool
        A metal spring and an oil damper instead of chambers.
    mass, road : bool
        Whether the model holds the sprung mass and the road (a strut holds neither).
    force_element : bool
        The suspension is another model (a sprung body's strut FMU), drawn as a box.
    """

    title: str
    cylinders: List[Tuple[str, ...]] = field(default_factory=list)
    reservoirs: List[str] = field(default_factory=list)
    links: List[Tuple[str, str]] = field(default_factory=list)
    passive: bool = False
    mass: bool = True
    road: bool = True
    force_element: bool = False


def _zigzag(ax, x, y0, y1, width=0.35, turns=6, **kw):
    import numpy as np
    ys = np.linspace(y0, y1, 2 * turns + 3)
    xs = np.full_like(ys, x)
    xs[1:-1] = x + width * np.where(np.arange(1, len(ys) - 1) % 2, 1, -1)
    xs[1], xs[-2] = x, x
    ax.plot(xs, ys, color="black", lw=1.5, **kw)


def _resistance(ax, x, y):
    """The resistance symbol: a restriction (two facing arcs) with R beside it."""
    from matplotlib.patches import Rectangle
    ax.add_patch(Rectangle((x - 0.22, y - 0.14), 0.44, 0.28, fc="white", ec="black", lw=1.2, zorder=3))
    ax.plot([x - 0.22, x + 0.22], [y - 0.14, y + 0.14], color="black", lw=1.0, zorder=4)
    ax.text(x + 0.3, y, "R", va="center", fontsize=9)


def _cylinder(ax, x, chambers, ports):
    """A cylinder at ``x``: barrel on the lower mount, piston rod to the upper mount; records chamber ports."""
    from matplotlib.patches import Rectangle
    w = 0.9
    ax.add_patch(Rectangle((x - w / 2, _CYL_LO), w, _CYL_HI - _CYL_LO, fc="#dde8f4", ec="black", lw=1.5))
    ax.plot([x, x], [_BOTTOM, _CYL_LO], color="black", lw=2)
    ax.add_patch(Rectangle((x - w / 2, _PISTON - 0.12), w, 0.24, fc="#777777", ec="black", zorder=3))
    ax.plot([x, x], [_PISTON, _TOP], color="black", lw=3, zorder=2)
    below, above = ((_CYL_LO + _PISTON) / 2, (_PISTON + _CYL_HI) / 2)
    for label, y in zip(chambers, (below, above)):
        ax.text(x - 0.07, y, label, ha="right", va="center", fontsize=9, weight="bold")
        ports[label] = (x + w / 2, y)


def _reservoir(ax, x, label, ports):
    from matplotlib.patches import FancyBboxPatch
    ax.add_patch(FancyBboxPatch((x - 0.5, 2.4), 1.0, 1.4, boxstyle="round,pad=0.05", fc="#dde8f4", ec="black",
                                lw=1.5))
    ax.text(x, 3.1, label, ha="center", va="center", fontsize=10, weight="bold")
    ports[label] = (x - 0.55, 3.1)


def _link(ax, a, b, k):
    """A pipe with a resistance from port ``a`` to port ``b`` (a by-pass when both are on one cylinder)."""
    (xa, ya), (xb, yb) = a, b
    if abs(xa - xb) < 1e-9:  # chambers of one cylinder: a by-pass outside the barrel
        xo = xa + 0.45 + 0.3 * k
        ax.plot([xa, xo, xo, xb], [ya, ya, yb, yb], color="#1f4e9c", lw=1.5)
        _resistance(ax, xo, (ya + yb) / 2)
    else:
        ax.plot([xa, xb], [ya, yb], color="#1f4e9c", lw=1.5)
        _resistance(ax, (xa + xb) / 2, (ya + yb) / 2)


def _passive(ax, xs):
    from matplotlib.patches import Rectangle
    _zigzag(ax, xs[0], _BOTTOM, _TOP)
    ax.text(xs[0] - 0.6, 4.6, "k", fontsize=11, style="italic")
    x = xs[1]
    ax.plot([x, x], [_BOTTOM, 3.0], color="black", lw=1.5)
    ax.add_patch(Rectangle((x - 0.35, 3.0), 0.7, 2.0, fc="#f4ead8", ec="black", lw=1.5))
    ax.plot([x - 0.3, x + 0.3], [4.2, 4.2], color="black", lw=3)
    ax.plot([x, x], [4.2, _TOP], color="black", lw=1.5)
    ax.text(x + 0.5, 4.0, "c", fontsize=11, style="italic")


def _mounts(ax, comp: Composition, x0: float, x1: float):
    """The body (mass M) or the upper mount, the road (bump) or the lower mount."""
    import numpy as np
    from matplotlib.patches import Rectangle
    if comp.mass:
        ax.add_patch(Rectangle((x0, _TOP), x1 - x0, 1.3, fc="#c9c9c9", ec="black", lw=1.5))
        ax.text((x0 + x1) / 2, _TOP + 0.65, "M", ha="center", va="center", fontsize=13, weight="bold")
        ax.annotate("", xy=(x1 + 0.3, _TOP + 1.3), xytext=(x1 + 0.3, _TOP + 0.2),
                    arrowprops=dict(arrowstyle="->", lw=1.2))
        ax.text(x1 + 0.4, _TOP + 0.8, "z", fontsize=11, style="italic")
    else:
        ax.plot([x0, x1], [_TOP, _TOP], color="black", lw=2.5)
        ax.text((x0 + x1) / 2, _TOP + 0.35, "body (host): F", ha="center", fontsize=9)
    if comp.road:
        xs = np.linspace(x0 - 0.3, x1 + 0.3, 200)
        tau = np.clip((xs - x0 - 0.2) / 1.6, 0, 1)
        ax.plot(xs, _BOTTOM - 0.9 + 0.45 * (1 - np.cos(2 * np.pi * tau)) / 2, color="#5a3d1e", lw=2)
        ax.plot([x0, x1], [_BOTTOM, _BOTTOM], color="black", lw=2.5)
        ax.text(x1 + 0.1, _BOTTOM - 0.8, "u", fontsize=11, style="italic")
    else:
        ax.plot([x0, x1], [_BOTTOM, _BOTTOM], color="black", lw=2.5)
        ax.text((x0 + x1) / 2, _BOTTOM - 0.45, "wheel (host): x, dx", ha="center", fontsize=9)


def draw(comp: Composition):
    """A matplotlib Figure of the schematic (Agg canvas)."""
    from matplotlib.figure import Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    fig = Figure(figsize=(SIZE_IN, SIZE_IN), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    ax.axis("off")
    n = max(1, len(comp.cylinders) + len(comp.reservoirs) + (2 if comp.passive else 0) + comp.force_element)
    xs = [2.2 + 2.6 * i for i in range(n)]
    x0, x1 = 1.0, max(xs[-1] + 1.4, 5.0)
    ports: Dict[str, Tuple[float, float]] = {}
    for x, chambers in zip(xs, comp.cylinders):
        _cylinder(ax, x, chambers, ports)
    for x, label in zip(xs[len(comp.cylinders):], comp.reservoirs):
        _reservoir(ax, x, label, ports)
    for k, (a, b) in enumerate(comp.links):
        _link(ax, ports[a], ports[b], k)
    if comp.passive:
        _passive(ax, xs)
    if comp.force_element:
        _force_element(ax, (x0 + x1) / 2)
    _mounts(ax, comp, x0, x1)
    ax.text(5.0, 9.55, comp.title, ha="center", va="center", fontsize=12, weight="bold")
    return fig


def _force_element(ax, x):
    from matplotlib.patches import Rectangle
    ax.add_patch(Rectangle((x - 1.3, 3.2), 2.6, 1.8, fc="white", ec="black", lw=1.5, ls="--"))
    ax.text(x, 4.1, "strut FMU\nx, dx -> F", ha="center", va="center", fontsize=9)
    ax.plot([x, x], [_BOTTOM, 3.2], color="black", lw=1.5)
    ax.plot([x, x], [5.0, _TOP], color="black", lw=1.5)


#: the PNG of each composition drawn in this process, by its repr: the kinds of one model (pythonfmu, native,
#: FMI 3.0) carry the same icon, and a drawing costs matplotlib about 0.3 s of a build
_DRAWN: Dict[str, bytes] = {}


def schematic_png(comp: Composition) -> bytes:
    """The schematic of ``comp`` as PNG bytes (SIZE_IN x SIZE_IN inches at DPI)."""
    key = repr(comp)
    if key not in _DRAWN:
        buf = io.BytesIO()
        draw(comp).savefig(buf, format="png", dpi=DPI, facecolor="white")
        _DRAWN[key] = buf.getvalue()
    return _DRAWN[key]
