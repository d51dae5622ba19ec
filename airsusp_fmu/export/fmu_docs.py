"""What ships inside each FMU beside its model: ``documentation/index.html`` and the icon ``model.png``.

Both kinds of FMU (pythonfmu and native) call :func:`fmu_files` with the slave
the build reads its modelDescription from, so the page's variable table comes
from the same variable specs (the physics dataclasses' field metadata and the
rule table) as the modelDescription: the two cannot disagree
(``tests/test_fmu_docs.py`` parses both from every built FMU and compares them).
The icon is the architecture's schematic (:mod:`airsusp_fmu.export.schematic`).
"""
from __future__ import annotations

import html
import math
import sys
from pathlib import Path
from typing import Any, Dict, List

from ..physics.assemblies import RTOL, RTOL_ORIFICE
from ..physics.constants import STOP_METAL_CONTACT, STOP_REFERENCE_CURVE
from ..physics.rules import RULES
from .native_sources import build_command

#: where, inside an FMU, the page and the icon go (FMI 2.0, section 2.1: the icon is model.png at the root)
DOC_ENTRY = "documentation/index.html"
ICON_ENTRY = "model.png"
KINDS = ("python", "native", "fmi3")
#: where each kind's FMU keeps the icon (FMI 2.0: ``model.png``; FMI 3.0: ``terminalsAndIcons/icon.png``)
ICON_ENTRIES = {"python": ICON_ENTRY, "native": ICON_ENTRY, "fmi3": "terminalsAndIcons/icon.png"}
#: the modules the page and the icon are made by: a change to them makes a built FMU stale
SOURCES = (Path(__file__), Path(__file__).with_name("schematic.py"))


def fmu_files(slave, kind: str) -> Dict[str, bytes]:
    """The archive entries (name -> bytes) of the page and the icon of ``slave``'s FMU of ``kind``."""
    from .schematic import schematic_png
    return {DOC_ENTRY: documentation_html(slave, kind).encode("utf-8"),
            ICON_ENTRIES[kind]: schematic_png(composition(slave))}


def design(slave) -> str:
    """The architecture of ``slave``: ``BPR``, ``FAV``, ``passive`` or ``body``."""
    return {"BPRParams": "BPR", "FAVParams": "FAV", "PassiveParams": "passive", "BPRParams2": "BPR",
            "FAVParams2": "FAV", "PassiveParams2": "passive", "SprungBodyParams": "body"}[slave.params_cls.__name__]


def composition(slave):
    """The :class:`~airsusp_fmu.export.schematic.Composition` of ``slave``'s model, read from its physics.

    The chambers, their cylinders (grouped by semi-stroke: a double-acting cylinder's two chambers share
    one) and the resistances come from the network the physics composes for the default parameters.
    """
    from .schematic import Composition
    kind = design(slave)
    holds_mass = slave.assembly.__name__ != "Strut"
    if kind == "passive":
        return Composition(slave.modelName, passive=True)
    if kind == "body":
        return Composition(slave.modelName, force_element=True)
    physics = sys.modules[slave.params_cls.__module__.rpartition(".")[0]]  # the FMU's bundled physics
    net = physics.network_for(slave.params_cls())
    cylinders: Dict[str, List[str]] = {}
    reservoirs = []
    for ch in sorted(net.chambers, key=lambda c: -c.sigma):  # the growing chamber first, below the piston
        label = ch.name[2:]
        (cylinders.setdefault(ch.h_name, []) if ch.sigma != 0 else reservoirs).append(label)
    links = [(net.chambers[ln.a].name[2:], net.chambers[ln.b].name[2:]) for ln in net.links]
    return Composition(slave.modelName, [tuple(c) for c in cylinders.values()], reservoirs, links,
                       mass=holds_mass, road=holds_mass)


# ---------------------------------------------------------------------- the model, in words
_ARCHITECTURE = {
    "BPR": "<p>BPR, the by-pass resistance architecture (Section 3.2, Fig. 3): an air spring cylinder S, "
           "closed, in parallel with a double-acting pneumatic damper whose chambers DA (it grows when the strut "
           "extends) and DB (it shrinks) are joined by a by-pass resistance. The spring carries the static load "
           "F0 = (P_S0 - P_atm) A_S (Eq. 15); the damper is at rest at equal pressures, so it carries none.</p>",
    "FAV": "<p>FAV, the fixed auxiliary volume architecture (Section 3.3, Fig. 6): an air spring cylinder S "
           "joined through a resistance to a fixed reservoir A. The spring carries the static load "
           "F0 = (P_0 - P_atm) A_S.</p>",
    "passive": "<p>The passive reference (Eq. 34): a linear metal spring k and a linear oil damper c, "
               "k = M omega_n^2, c = 2 zeta M omega_n.</p>",
    "body": "<p>A rigid sprung body: the mass M of one corner under gravity g, pushed up by a strut force "
            "element (a strut FMU), over a road it carries itself, a cosine bump "
            "u = height (1 - cos(2 pi tau)) / 2, tau = (t - t0) speed / length in [0, 1]. Coupled to a strut FMU "
            "it makes the quarter-car of that strut's architecture (Section 4) with the mass and the "
            "suspension in separate models.</p>",
}
_CHAMBERS = ("<p>Each chamber is an adiabatic volume of perfect gas with one inlet (Section 3.1). Mass "
             "conservation (Eq. 1) and the reversible adiabatic process give the pressure rate, Eq. 2: "
             "dP/dt = -gamma P A/V dy/dt + gamma R_g T0 (P/P0)^((gamma-1)/gamma) G_in / V, with V = V0 + A y. "
             "Linearized about the static state (Eq. 3), it is Eq. 4: (P - P0) s = -gamma P0 A/V0 s y + "
             "gamma R_g T0 / V0 G_in. A piston's equilibrium is Eq. 5: F + F0 = (P - P_atm) A. The flow "
             "through the resistance is linear, G = (P_1 - P_2) / R (Eq. 9, <code>resistance = 1</code>), a "
             "laminar narrow pipe (Eq. 8, <code>resistance = 2</code>) or an ISO 6358 orifice (Eq. 7, "
             "<code>resistance = 3</code>).</p>")
_FORCE = {
    "BPR": "<p>The strut force is the sum of the spring's and the damper's (Eq. 14): the spring alone is the "
           "stiffness k_S (Eq. 13), the damper alone a transfer function from beta_D s to k_D (Eq. 11, 12); "
           "together, Eq. 16: F = -k_S (s/omega_SD + 1)/(s/omega_D + 1) x.</p>",
    "FAV": "<p>Spring (Eq. 18), reservoir (Eq. 19) and resistance (Eq. 20) give Eq. 21, with the static "
           "stiffness k_SA (spring plus reservoir, Eq. 22) and the high-frequency one k_S (spring alone, "
           "Eq. 23); together, Eq. 24: F = -k_SA (s/omega_A + 1)/(s/omega_SA + 1) x.</p>",
}
_ASSEMBLY = {
    "QuarterCar": "<p>Quarter-car (Section 4, Fig. 8; no tyre): the sprung mass M on the suspension, the road "
                  "displacement u at its base. M z'' = F (Eq. 25), F the dynamic force of the suspension at the "
                  "stroke z - u; the transmissibility z/u is Eq. 26 (Eq. 27 in dimensionless form).</p>",
    "Strut": "<p>Strut alone, a force element: the host moves it by its extension x and applies its total "
             "force F = F0 + F_dyn (Eq. 5, 14) to the bodies it owns.</p>",
    "PassiveQuarterCar": "<p>Quarter-car: M z'' = -k (z - u) - c (z' - u') (Eq. 34).</p>",
    "QuarterCar2": "<p>Two-mass quarter-car (beyond the paper, which has no tyre): the sprung mass M on the "
                   "suspension, the suspension on a wheel of mass m_u, the wheel on a point-contact tyre of "
                   "stiffness k_t and damping c_t over the road u. M z'' = F (the suspension's dynamic force at "
                   "the stroke z - z_u), m_u z_u'' = F_tyre - F. The tyre pushes with k_t d + c_t d' while its "
                   "deflection d is positive and that force is; otherwise it carries nothing "
                   "(<code>lift_off</code> true, F_tyre = -(M + m_u) g) and the wheel flies until it lands. A "
                   "step is split where the contact changes.</p>",
    "SprungBody": "<p>Dynamic equilibrium of the body (Section 4, with the static equilibrium F0 = M g of "
                  "Eq. 15 written for the total force): M z'' = F - M g. Over a step the force is the ramp "
                  "F + dF (t - t_k) and the step is the closed form of that motion, exact for any step size. "
                  "Outputs: the strut extension x = z - u and its rate dx = v - du.</p>",
}
_INTEGRATION = {
    True: "<p><code>linearized = true</code> (the default): the paper's linear model (Eq. 4, 9); a "
          "communication step is the matrix exponential of the system with the input ramp as two extra "
          "states, exact for any step size. <code>linearized = false</code>: Eq. 2 per chamber with the gas "
          f"masses as states, adaptive Dormand-Prince 5(4) sub-steps to a relative tolerance of {RTOL:g} "
          f"({RTOL_ORIFICE:g} with the ISO 6358 orifice, whose steep flow near zero pressure difference "
          "amplifies the gas masses' errors), or to the relative tolerance a host gives when it sets up the "
          "experiment (co-simulation, 1e-12 to 1e-3).</p>",
    False: "<p>The system is linear; a communication step is its matrix exponential with the input ramp as "
           "two extra states, exact for any step size.</p>",
}


def _model_section(slave) -> str:
    arch = design(slave)
    parts = [_ARCHITECTURE[arch]]
    if arch in ("BPR", "FAV"):
        parts += [_CHAMBERS, _FORCE[arch], _ASSEMBLY[slave.assembly.__name__], _INTEGRATION[True]]
    elif arch == "passive":
        parts += [_ASSEMBLY[slave.assembly.__name__], _INTEGRATION[False]]
    if "end_stops" in slave.specs:
        parts.append(_END_STOPS)
    else:
        parts.append(_ASSEMBLY[slave.assembly.__name__])
    return "<h2>The model</h2>" + "".join(parts)


def _end_stops_text() -> str:
    """The end-stop paragraph, its reference numbers read from ``physics.constants``."""
    (d_lin, f_lin), (d_end, f_end) = STOP_REFERENCE_CURVE[4], STOP_REFERENCE_CURVE[-1]
    return ("<p>End stops (beyond the paper; <code>end_stops = false</code> by default, which leaves the "
            "model above unchanged): past <code>stop_clearance</code> of stroke either way, with deflection "
            "d, an elastomer buffer pushes back with max(0, k_stop d + k3_stop d^3 + c_stop d'); "
            "<code>F_stop</code> is that force on the body and is part of <code>F</code>. A stroke that "
            "reaches a cylinder's end is still an error. The defaults follow the Adams/Car example bump "
            "stop that Project Chrono's Chrono::Vehicle uses for bump and rebound "
            f"({f_lin / d_lin / 1e3:g} N/mm to {d_lin * 1e3:g} mm, {f_end / 1e3:g} kN at {d_end * 1e3:g} mm, "
            f"metal contact at {STOP_METAL_CONTACT[0] * 1e3:g} mm): k_stop is its initial slope, k3_stop "
            f"puts the law through its {d_end * 1e3:g} mm point, c_stop = 0 as it is elastic, and the "
            "default clearance puts its metal contact at the default semi-stroke.</p>")


_END_STOPS = _end_stops_text()


# ---------------------------------------------------------------------- interface, errors, host
_CONVENTIONS = """<h2>Interface and sign conventions</h2><ul>
<li>SI units throughout (the table's units; display units are for showing values only).</li>
<li>The strut extension x &gt; 0 extends the strut (in a quarter-car x = z - u, the stroke).</li>
<li>A force F &gt; 0 pushes the body up. A strut's <code>F</code> is its total force F0 + F_dyn; a
quarter-car's <code>F</code> is the dynamic force on the mass (total minus M g).</li>
<li>z, v, a are the sprung mass's displacement (z &gt; 0 up), velocity and acceleration from the static
equilibrium; u, du the road under the wheel.</li>
<li>Pressures are absolute [Pa] (<code>P_atm</code> is the atmosphere's); the chambers start at their static
pressures.</li>
<li>Inputs over a communication step [t_k, t_k + h] are the ramp <code>w + dw (t - t_k)</code> of the value and
its rate input; give the chord slope for an exact piecewise-linear input, or leave the rate at 0 for a value
held over the step.</li>
</ul>"""

_ERRORS = """<h2>Errors</h2><ul>
<li>Bad input never yields NaN with fmi2OK, fmi2Fatal, a crash or a silent clamp. Every message names the
variable, its value, its unit and the rule, e.g. <code>P_D0 = 90000.0 Pa violates the rule: finite and &gt; P_atm
(an absolute pressure above atmospheric)</code>.</li>
<li>A parameter that breaks its rule: fmi2Error from fmi2ExitInitializationMode, one message per broken rule.
A non-finite value, a parameter set after initialization, a strut extension beyond a semi-stroke, an output set,
an unknown value reference: fmi2Error from the fmi2Set*/fmi2Get* call.</li>
<li>A stroke beyond a semi-stroke during a step, a step size that is not finite and &gt; 0: fmi2Error from
fmi2DoStep, the state left at the start of the step. A nonlinear step the integrator cannot complete:
fmi2Discard, the state left at the start of the step; a shorter step can then succeed.</li>
<li>After fmi2Error the instance is in state error: restore a saved state (fmi2SetFMUstate) or call fmi2Reset.
After fmi2Discard restore the state saved before the step and retry with a shorter step.</li>
<li>Bytes that are not a serialized state of this FMU: fmi2Error from fmi2DeSerializeFMUstate. A laminar pipe
whose flow is not laminar (Re &gt; 2300): fmi2Warning, once. An output that leaves its declared range (an
absolute pressure below 0 Pa, the linearized model at a large stroke): fmi2Warning with a message, once per
excursion; the step completes and the results go on. An output that would not be finite: fmi2Error from
fmi2GetReal.</li>
</ul>"""

_HOST = {
    "python": "<li>Platform linux64. The model runs in the host process's Python 3 through pythonfmu; it imports "
              "only the standard library and the sources in <code>resources/</code>. Python hosts (fmpy, "
              "libcosimpy) need nothing; C/C++ hosts must preload libpython "
              "(<code>LD_PRELOAD=libpython3.X.so</code>).</li>",
    "fmi3": "<li>Nothing: the model is C (libc and libm only), in <code>binaries/x86_64-linux</code>, "
            "<code>binaries/x86_64-windows</code> and <code>binaries/aarch64-linux</code> (each when the build had "
            "its compiler). On another platform compile <code>sources/</code> as "
            "<code>sources/buildDescription.xml</code> says, e.g. with <code>fmpy.build.build_platform_binary"
            "</code>. The FMI 2.0 native FMU of the same name in FMI 3.0 terms: the same variables and value "
            "references (and <code>time</code>, the independent variable, after them), the same trajectories, "
            "statuses and messages with the FMI 3.0 names. Co-simulation without event mode "
            "(<code>eventModeUsed = false</code>) and without intermediate update; Model Exchange "
            "(<code>fmi3InstantiateModelExchange</code>) with the FMI 2.0 FMU's continuous states, derivatives and "
            "event indicators, each event indicator a Float64 local after <code>time</code>.</li>",
    "native": "<li>Nothing: the model is C (libc and libm only), in <code>binaries/linux64</code> and, when the "
              "build had MinGW-w64, <code>binaries/win64</code>. On another platform compile <code>sources/</code> "
              "(listed in the modelDescription), e.g. with <code>fmpy.build.build_platform_binary</code> or "
              "<code>{build_command}</code> (the files of <code>&lt;SourceFiles&gt;</code>: the other "
              "<code>.c</code> files of <code>sources/</code> are parts that <code>fmi2_cs.c</code> includes). "
              "The same "
              "interface, statuses and messages as the pythonfmu FMU of the same name; only the GUID, the "
              "generation tool, the binaries and the size of a serialized FMU state differ (a state "
              "serialized by one kind is refused by the other).</li>",
}
_HOST_COMMON = """<li>Any step size, in any sequence. State get/set and serialization are exact.</li>
<li>The FMI 2.0 co-simulation state machine holds: a call its state does not allow returns fmi2Error with a
message. fmi2DoStep starts at the instance's time (the startTime, then the end of the last step; the rounding
masters accumulate is accepted).</li>
<li>Input derivatives: canInterpolateInputs is false; use the rate inputs instead of
fmi2SetRealInputDerivatives.</li>
<li>Parameters are fixed: set them before fmi2ExitInitializationMode.</li>
<li>Quarter-cars require the levelled static equilibrium (P - P_atm) A_S = M g within 1e-6. A strut coupled to a
separate body needs M = F0 / g for the body to start at rest; a master connects the body's x and dx to the
strut and the strut's F to the body (leaving dx unconnected makes the coupling error about three times
larger).</li>"""


def _host_section(kind: str, name: str) -> str:
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: choose from {', '.join(KINDS)}")
    common = fmi3_names(_HOST_COMMON) if kind == "fmi3" else _HOST_COMMON
    return f"<h2>What a host needs</h2><ul>{_host_item(kind, name)}{common}</ul>"


def _host_item(kind: str, name: str) -> str:
    """The kind's first item of "What a host needs"; the native one gives the build command made from the
    list the build compiles (:func:`.native_sources.build_command`), so the page cannot name other files."""
    if kind != "native":
        return _HOST[kind]
    return _HOST[kind].format(build_command=html.escape(build_command(name)))


def fmi3_names(text: str) -> str:
    """``text`` with the FMI 2.0 names replaced by FMI 3.0's from the one table the FMI 3.0 layer renames its
    messages with (``FMI3MSG_NAMES`` of ``fmu_src/include/fmi3_messages.h``), the same way: at each place
    the first name of the table that starts there."""
    import re
    from .common import include_dir
    header = (include_dir() / "fmi3_messages.h").read_text()
    block = header[header.index("FMI3MSG_NAMES[][2] = {"):]
    pairs = re.findall(r'\{"([^"]+)", "([^"]+)"\}', block[:block.index("};")])
    out, i = [], 0
    while i < len(text):
        hit = next(((old, new) for old, new in pairs if text.startswith(old, i)), None)
        out.append(hit[1] if hit else text[i])
        i += len(hit[0]) if hit else 1
    return "".join(out)


# ---------------------------------------------------------------------- the variable table
def _number(v: Any) -> str:
    """A value as the modelDescription writes it: true/false, an integer, or the shortest round-trip repr."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    v = float(v)
    return str(int(v)) if math.isfinite(v) and v.is_integer() and abs(v) < 1e15 else repr(v)


def _rule_text(spec) -> str:
    if spec.causality == "output":
        return "finite (computed)"
    if spec.causality == "input":
        return RULES["finite"].text
    return RULES[spec.rule].text if spec.rule in RULES else RULES["bool"].text


#: the columns of the variable table, as the test reads them back
COLUMNS = ("name", "causality", "type", "unit", "start", "min", "max", "rule", "description")


#: the type names of FMI 3.0 for the FMI 2.0 ones (Boolean stays)
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32"}


def variable_rows(slave, kind: str = "native") -> List[Dict[str, str]]:
    """One row per FMU variable, in value-reference order, from the slave's variable specs; the type in FMI
    3.0's names (Float64, Int32) for ``kind`` fmi3."""
    rows = []
    for spec in slave.specs.values():
        type_name = FMI3_TYPES.get(spec.kind, spec.kind) if kind == "fmi3" else spec.kind
        rows.append({"name": spec.name, "causality": spec.causality, "type": type_name,
                     "unit": spec.unit if spec.kind == "Real" else "",
                     "start": repr(float(spec.start)) if spec.kind == "Real" and spec.start is not None
                     else _number(spec.start), "min": _number(spec.min), "max": _number(spec.max),
                     "rule": _rule_text(spec), "description": spec.description})
    return rows


def _table(slave, kind: str) -> str:
    head = "".join(f"<th>{c}</th>" for c in COLUMNS)
    def cell(c, text):
        text = html.escape(text)
        return f"<td class='{c}'>" + (f"<code>{text}</code>" if c == "name" else text) + "</td>"
    body = "".join("<tr>" + "".join(cell(c, r[c]) for c in COLUMNS) + "</tr>\n" for r in variable_rows(slave, kind))
    return ("<h2>Variables</h2><p>Every variable of the modelDescription, in value-reference order; start is "
            "the default (empty: computed at initialization).</p>"
            f"<table id='variables' border='1' cellpadding='3'><thead><tr>{head}</tr></thead>\n"
            f"<tbody>\n{body}</tbody></table>")


def documentation_html(slave, kind: str) -> str:
    """``documentation/index.html`` of ``slave``'s FMU of ``kind`` (``python``, ``native`` or ``fmi3``, whose
    page names the FMI 3.0 functions, :func:`fmi3_names`): XHTML-clean."""
    name = html.escape(slave.modelName)
    host = _host_section(kind, slave.modelName)  # refuses an unknown kind first
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'/>"
            f"<title>{name}</title></head><body>\n"
            f"<h1>{name}</h1><p>{html.escape(slave.model_description)}.</p>"
            f"<p><img src='../{ICON_ENTRIES[kind]}' alt='schematic of {name}'/></p>\n"
            f"{_model_section(slave)}\n{_CONVENTIONS}\n{_table(slave, kind)}\n"
            f"{fmi3_names(_ERRORS) if kind == 'fmi3' else _ERRORS}\n{host}\n</body></html>\n")
