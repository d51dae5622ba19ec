"""The variables of the airsusp FMUs: each one's spec, from the physics metadata, and the modelDescription.

One source for the interface of every FMU of the pythonfmu kind (the native build reads the same
specs from a staged slave):

- :class:`VarSpec`: a variable's name, type, causality, unit, display unit, start, min, max and
  rule; the parameters' come from the physics dataclasses' field metadata
  (:func:`parameter_specs`), the outputs' ranges from ``physics.outputs``;
- the inputs and outputs each FMU declares (:data:`QUARTER_CAR_INPUTS`, :func:`quarter_car_outputs`, ...),
  which the FMU scripts name;
- :func:`annotate`: what pythonfmu 0.7.0 leaves out of the modelDescription (units, pythonfmu issue
  #33; InitialUnknowns, #131, #193) and the exact-step claim that ``airsusp-fmu check`` tests.

Only the standard library and the bundled ``airsusp_physics`` are imported.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Dict, List, Optional, Sequence
from xml.etree.ElementTree import Element, SubElement

import airsusp_physics as physics
from airsusp_physics.rules import RULES
from airsusp_physics.units import UNITS

#: display unit shown by default for the inputs' and outputs' units (parameters use their field metadata)
OUTPUT_DISPLAY = {"m": "mm", "Pa": "bar", "kg/s": "g/s", "K": "degC"}
#: the SI base units in the order of the FMI 2.0 BaseUnit attributes
_BASE_ORDER = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class VarSpec:
    """One FMU variable: name, type, causality, unit, description, bounds."""

    def __init__(self, name: str, kind: str, causality: str, unit: str = "", description: str = "",
                 start: Any = None, vmin: Optional[float] = None, vmax: Optional[float] = None,
                 display: Optional[str] = None, rule: Optional[str] = None):
        self.name, self.kind, self.causality = name, kind, causality
        self.rule = rule
        self.unit, self.description, self.start = unit, description, start
        self.min, self.max, self.display = vmin, vmax, display


#: parameters every FMU declares (the interface contract), whether or not they enter its model
COMMON_PARAMETERS = ("gamma", "R_g", "P_atm", "g")


def _spec_of_field(f, value, note: str = "") -> VarSpec:
    md = f.metadata
    rule = md.get("rule")
    desc = md["description"] + (f"; {note}" if note else "")
    if rule == "bool":
        return VarSpec(f.name, "Boolean", "parameter", description=desc, start=value)
    r = RULES[rule]
    if r.kind == "integer":
        return VarSpec(f.name, "Integer", "parameter", description=desc, start=value, vmin=r.fmi_min,
                       vmax=r.fmi_max, rule=rule)
    desc += f" (rule: {r.text})"
    return VarSpec(f.name, "Real", "parameter", md["unit"] or "1", desc, value, r.fmi_min, r.fmi_max,
                   md.get("display"), rule)


def parameter_specs(params_cls, exclude: Sequence[str] = (), unused: Optional[Dict[str, str]] = None
                    ) -> List[VarSpec]:
    """VarSpecs of a physics parameter dataclass from its field metadata, plus the common parameters.

    ``unused`` maps a parameter name to why it does not enter this FMU's model; a common
    parameter the dataclass lacks takes its metadata from ``BPRParams`` (the gas constants).
    """
    unused = unused or {}
    note = {n: f"not used by this FMU: {why}" for n, why in unused.items()}
    defaults = params_cls()
    specs = [_spec_of_field(f, getattr(defaults, f.name), note.get(f.name, ""))
             for f in dataclasses.fields(params_cls) if f.name not in exclude]
    have = {sp.name for sp in specs}
    common = {f.name: f for f in dataclasses.fields(physics.BPRParams)}
    for name in COMMON_PARAMETERS:
        if name not in have:
            specs.append(_spec_of_field(common[name], getattr(physics.BPRParams(), name), note[name]))
    return specs


#: (parameter class, exclude, unused) -> its parameter_specs: pythonfmu runs an FMU's script (so makes its slave
#: class) anew for every instance, this module once per process; the VarSpecs are only read
_PARAMETER_SPECS: Dict[tuple, List[VarSpec]] = {}


def shared_parameter_specs(params_cls, exclude: Sequence[str], unused: Dict[str, str]) -> List[VarSpec]:
    """:func:`parameter_specs`, made once per process for each interface."""
    key = (params_cls, tuple(exclude), tuple(sorted(unused.items())))
    specs = _PARAMETER_SPECS.get(key)
    if specs is None:
        specs = _PARAMETER_SPECS.setdefault(key, parameter_specs(params_cls, exclude, unused))
    return specs


def interface_specs(params_cls, exclude: Sequence[str], unused: Dict[str, str], inputs: Sequence[tuple],
                    outputs: Sequence[tuple], boolean_outputs: Sequence[tuple]) -> List[VarSpec]:
    """Every variable of an FMU in the order of its value references: the parameters
    (:func:`shared_parameter_specs`), the two inputs (a value and its rate), the Real outputs (each with the
    range ``physics.outputs`` declares) and the Boolean outputs."""
    specs = list(shared_parameter_specs(params_cls, exclude, unused))
    (wn, wu, wd), (dn, du, dd) = inputs
    specs.append(VarSpec(wn, "Real", "input", wu, wd, 0.0, display=OUTPUT_DISPLAY.get(wu)))
    specs.append(VarSpec(dn, "Real", "input", du, dd, 0.0))
    for name, unit, desc in outputs:
        vmin, vmax = physics.outputs.declared_range(name)
        specs.append(VarSpec(name, "Real", "output", unit, desc, None, vmin, vmax, display=OUTPUT_DISPLAY.get(unit)))
    specs += [VarSpec(name, "Boolean", "output", description=desc) for name, desc in boolean_outputs]
    return specs


# ---------------------------------------------------------------------- modelDescription
def xml_number(v: float) -> str:
    """An XML number: integers without a fraction ("0", "1000"), others as the shortest round-trip repr."""
    v = float(v)
    return str(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)


def annotate(root: Element, specs: Dict[str, VarSpec], inputs: Sequence[tuple], switched: bool) -> Element:
    """Add to pythonfmu's modelDescription ``root`` what it leaves out: each Real's start (shortest repr: it reads
    back to the same double; pythonfmu writes 16 digits), unit, displayUnit, min and max, the UnitDefinitions,
    the InitialUnknowns and, unless the model has ``switched`` modes, the exact-step claim."""
    used = set()
    for sv in root.find("ModelVariables"):
        spec = specs[sv.get("name")]
        child = sv[0]
        if spec.kind == "Real":
            if spec.start is not None:
                child.set("start", repr(float(spec.start)))
            child.set("unit", spec.unit)
            used.add(spec.unit)
            if spec.display:
                child.set("displayUnit", spec.display)
        if spec.min is not None:
            child.set("min", xml_number(spec.min))
        if spec.max is not None:
            child.set("max", xml_number(spec.max))
    # UnitDefinitions go right after CoSimulation (FMI 2.0 schema order)
    root.insert(list(root).index(root.find("CoSimulation")) + 1, _unit_definitions(sorted(used)))
    initial = SubElement(root.find("ModelStructure"), "InitialUnknowns")
    for i, sv in enumerate(root.find("ModelVariables")):
        if sv.get("causality") == "output":
            SubElement(initial, "Unknown", {"index": str(i + 1)})
    if not switched:
        root.insert(list(root).index(root.find("ModelVariables")), _exact_steps_claim(specs, inputs))
    return root


def _unit_definitions(units: Sequence[str]) -> Element:
    """The UnitDefinitions of ``units``: each one's SI base-unit exponents and display units (``physics.units``)."""
    out = Element("UnitDefinitions")
    for name in units:
        exps, displays = UNITS[name]
        u = SubElement(out, "Unit", {"name": name})
        SubElement(u, "BaseUnit", {k: str(exps[k]) for k in _BASE_ORDER if k in exps})
        for dname, (factor, offset) in displays.items():
            attrs = {"name": dname, "factor": xml_number(factor)}
            if offset:
                attrs["offset"] = xml_number(offset)
            SubElement(u, "DisplayUnit", attrs)
    return out


def _exact_steps_claim(specs: Dict[str, VarSpec], inputs: Sequence[tuple]) -> Element:
    """The exact-step claim `airsusp-fmu check` tests (step-cut): a linear model's step is the exact solution for
    the ramp input, so its result does not depend on how an interval is cut (a model with switched modes, e.g. a
    tyre that lifts off, flagged by Boolean outputs, makes no claim)."""
    vendor = Element("VendorAnnotations")
    claim = SubElement(SubElement(vendor, "Tool", {"name": "airsusp-fmu"}), "ExactSteps",
                       {"relativeTolerance": "1e-12"})
    if "linearized" in specs:
        SubElement(claim, "When", {"variable": "linearized", "value": "true"})
    if "end_stops" in specs:  # an engaged stop is nonlinear: exact only without the stops
        SubElement(claim, "When", {"variable": "end_stops", "value": "false"})
    (value, _, _), (slope, _, _) = inputs
    SubElement(claim, "InputRamp", {"value": value, "slope": slope})
    return vendor


# ---------------------------------------------------------------------- interfaces
QUARTER_CAR_INPUTS = (("u", "m", "Road displacement under the wheel"),
                      ("du", "m/s", "Road velocity; over a step the road is u + du (t - t_k)"))
STRUT_INPUTS = (("x", "m", "Strut extension from its static length (x = z - u in a quarter-car)"),
                ("dx", "m/s", "Strut extension rate; over a step the extension is x + dx (t - t_k)"))
_PRESSURE_DESC = {"P_S": "Absolute pressure of the spring chamber S", "P_DA": "Absolute pressure of damper chamber DA",
                  "P_DB": "Absolute pressure of damper chamber DB", "P_A": "Absolute pressure of the reservoir A"}


def quarter_car_outputs(pressures=(), flow_desc=""):
    out = [("z", "m", "Sprung-mass displacement from static equilibrium"),
           ("v", "m/s", "Sprung-mass velocity"),
           ("a", "m/s2", "Sprung-mass acceleration"),
           ("F", "N", "Dynamic suspension force on the mass (total minus M g, end stops included)"),
           ("stroke", "m", "Suspension stroke z - u (z - z_u in a two-mass quarter-car)")]
    return out + _pneumatic_outputs(pressures, flow_desc) + [_F_STOP] + _thermal_outputs(pressures)


def strut_outputs(pressures, flow_desc):
    return ([("F", "N", "Total force of the strut on the body (static F0 plus dynamic, end stops included)"),
             ("F_dyn", "N", "Dynamic force of the strut: F - F0")] + _pneumatic_outputs(pressures, flow_desc)
            + [_F_STOP, _DF] + _thermal_outputs(pressures))


def _thermal_outputs(pressures):
    """The chambers' temperatures, then Q_w and E_diss (``physics.outputs``), for a pneumatic suspension."""
    if not pressures:
        return []
    _, unit, desc = physics.outputs.CHAMBER_OUTPUTS[1]
    out = [(physics.outputs.temperature_name(p), unit, desc.format(chamber=p[2:])) for p in pressures]
    return out + [tuple(spec) for spec in physics.outputs.THERMAL_OUTPUTS]


_F_STOP = ("F_stop", "N", "Force of the end stops on the body along the extension (0 while free or with "
                          "end_stops = false; included in F)")
_DF = ("dF", "N/s", "Rate of F along the step's input ramp x + dx (t - t_k), at the end of the step: connect it to "
                    "the body's force-rate input, so a master that holds inputs over a step passes on F + dF (t - t_k)")


def quarter_car2_outputs(pressures=(), flow_desc=""):
    """The one-mass outputs (stroke z - z_u) plus the wheel's and the tyre's (``lift_off`` is Boolean)."""
    one_mass = quarter_car_outputs(pressures, flow_desc)
    n = len(_thermal_outputs(pressures))
    return one_mass[:len(one_mass) - n] + [
        ("z_u", "m", "Wheel (unsprung mass) displacement from static equilibrium"),
        ("F_tyre", "N", "Dynamic tyre load: total minus (M + m_u) g, positive = more load than static; "
                        "-(M + m_u) g while the wheel flies")] + one_mass[len(one_mass) - n:]


TWO_MASS_BOOLEAN_OUTPUTS = (("lift_off", "true while the tyre has left the road (it carries no load)"),)


def _pneumatic_outputs(pressures, flow_desc):
    out = [(p, "Pa", _PRESSURE_DESC[p]) for p in pressures]
    if pressures:
        out.append(("m_flow", "kg/s", flow_desc))
    return out
