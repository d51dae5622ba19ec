"""The Model Exchange interface of a native FMU: its continuous states, their derivatives and events.

The native FMUs declare ``<ModelExchange>`` beside ``<CoSimulation>`` (one binary, as the
Reference-FMUs do). The continuous states are the C assembly's state vector in its order
(``fmu_src/model/exchange.c``): body and wheel positions and velocities, then one state per
chamber (its gas mass [kg], or ``q = p + c x`` [Pa] when ``linearized = true``), then on a pneumatic
model the dissipated work ``E_diss`` [J] (its rate the dissipated power [W]), taken from the Python
assembly of the same parameters, which the C mirrors (:mod:`airsusp_fmu.physics.assemblies`). A state
that is an output already (``z``, ``v``, ``z_u``, ``E_diss``) is that output; the others are local
variables, and each has a ``der(...)`` local with the ``derivative`` attribute.

The Derivatives' dependencies are the model's structure (which states and inputs each equation
reads, over every mode: stops engaged or not, tyre on the road or not); the tests compare them
with the Jacobian the FMU returns. The event indicators are the two end stops' and the tyre's
(:data:`EVENT_INDICATORS`), declared whether or not ``end_stops`` is on (the count cannot follow a
parameter): with the stops off their indicators stay 1.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple
from xml.etree import ElementTree as ET

#: the event indicators of each assembly (``airsusp_n_event_indicators`` in C gives the same counts)
EVENT_INDICATORS = {"QuarterCar": ("bump stop", "rebound stop"), "PassiveQuarterCar": ("bump stop", "rebound stop"),
                    "QuarterCar2": ("bump stop", "rebound stop", "tyre contact"), "Strut": (), "SprungBody": ()}
#: the FMI 3.0 variable of each event indicator (FMI 3.0 gives each a value reference): name, unit, description
EVENT_INDICATOR_VARIABLES = {
    "bump stop": ("event_indicator_bump_stop", "m", "Event indicator of the bump stop: x - stop_clearance, "
                  "positive while engaged (1 with end_stops = false)"),
    "rebound stop": ("event_indicator_rebound_stop", "m", "Event indicator of the rebound stop: -x - "
                     "stop_clearance, positive while engaged (1 with end_stops = false)"),
    "tyre contact": ("event_indicator_tyre_contact", "m", "Event indicator of the tyre's contact: its margin, "
                     "positive while the tyre touches the road"),
}
#: the mechanical states before the chambers' (the sprung body's time is the host's, not a state)
MECHANICAL = {"QuarterCar": ("z", "v"), "PassiveQuarterCar": ("z", "v"), "QuarterCar2": ("z", "v", "z_u", "v_u"),
              "Strut": (), "SprungBody": ("z", "v")}
_MECHANICAL_TEXT = {"z": ("m", "Body displacement from static equilibrium (a continuous state)"),
                    "v": ("m/s", "Body velocity (a continuous state)"),
                    "z_u": ("m", "Wheel displacement from static equilibrium (a continuous state)"),
                    "v_u": ("m/s", "Wheel velocity (a continuous state)")}


@dataclass(frozen=True)
class State:
    """One continuous state: its variable's name, unit ('' when it depends on a parameter), description."""
    name: str
    unit: str
    description: str


def assembly_name(slave) -> str:
    return slave.assembly.__name__


def states(slave) -> List[State]:
    """The continuous states of ``slave``'s model, in the order of the C assembly's state vector."""
    kind = assembly_name(slave)
    assembly = slave.assembly(slave.params_cls())
    # the sprung body's last entry is its road's time (the host's); a pneumatic assembly's is E_diss, the
    # dissipated work: the co-simulation step's quadrature, the last continuous state here (its rate the power)
    quadrature = bool(getattr(assembly, "quadrature", False))
    n = len(assembly.initial_state()) - (1 if kind == "SprungBody" else 0) - int(quadrature)
    out = [State(m, *_MECHANICAL_TEXT[m]) for m in MECHANICAL[kind]]
    chambers = [c.name[2:] if c.name.startswith("P_") else c.name
                for c in getattr(getattr(assembly, "net", None), "chambers", ())]
    rest = n - len(out)
    for i in range(rest):
        label = chambers[i] if rest == len(chambers) else str(i)
        out.append(State(f"chamber_{label}", "", f"State of chamber {label} (a continuous state): its gas mass "
                                                   f"[kg], or q = p + c x [Pa] with linearized = true"))
    if quadrature:
        out.append(State("E_diss", "J", "Work dissipated at the resistance (a continuous state)"))
    return out


def dependencies(slave) -> List[Tuple[List[str], List[str]]]:
    """For each state's derivative, the (states, inputs) it depends on in some mode (a superset is allowed)."""
    kind = assembly_name(slave)
    names = [s.name for s in states(slave)]
    chambers = [n for n in names if n.startswith("chamber_")]
    w, dw = [n for n, _, _ in slave.inputs]
    mech = list(MECHANICAL[kind])
    out = []
    for name in names:
        if name in ("z", "z_u"):  # a position's rate is its velocity
            out.append(([{"z": "v", "z_u": "v_u"}[name]], []))
        elif kind == "SprungBody":  # M v' = F - M g
            out.append(([], [w]))
        elif kind == "Strut":  # the chambers' flows at the extension x
            out.append((chambers, [w]))
        elif name.startswith("chamber_") or name == "E_diss":  # flows (and their power) at the pressures of
            # the masses and the stroke
            out.append((chambers + (["z", "z_u"] if kind == "QuarterCar2" else ["z"]),
                        [] if kind == "QuarterCar2" else [w]))
        elif kind == "QuarterCar2" and name == "v":  # the suspension (and stop) force on the body
            out.append((mech + chambers, []))
        else:  # v of a one-mass car (the road under the stroke), v_u (the tyre on the road)
            out.append((mech + chambers, [w, dw]))
    return out


def event_indicators(slave) -> List[Tuple[str, str, str]]:
    """The (name, unit, description) of each event indicator's variable, in the C model's order."""
    return [EVENT_INDICATOR_VARIABLES[e] for e in EVENT_INDICATORS[assembly_name(slave)]]


def provides_jacobian(slave) -> bool:
    """The state-space matrices exist for the linearized and passive models (airsusp_has_jacobian)."""
    return assembly_name(slave) != "SprungBody"


def add_to_model_description(root: ET.Element, slave, source_files: Sequence[str]) -> None:
    """Declare Model Exchange in ``root`` (the slave's co-simulation modelDescription, edited in place)."""
    cs = root.find("CoSimulation")
    me = ET.Element("ModelExchange", {"modelIdentifier": cs.get("modelIdentifier"), "needsExecutionTool": "false",
                                      "completedIntegratorStepNotNeeded": "false",
                                      "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
                                      "providesDirectionalDerivative": "true" if provides_jacobian(slave)
                                      else "false"})
    files = ET.SubElement(me, "SourceFiles")
    for f in source_files:
        ET.SubElement(files, "File", {"name": f})
    root.insert(list(root).index(cs), me)
    root.set("numberOfEventIndicators", str(len(EVENT_INDICATORS[assembly_name(slave)])))
    variables = root.find("ModelVariables")
    index = {sv.get("name"): i + 1 for i, sv in enumerate(variables)}
    vr = max(int(sv.get("valueReference")) for sv in variables) + 1
    added = []
    for s in states(slave):
        if s.name not in index:
            _local(variables, s.name, vr, s.unit, s.description)
            index[s.name] = len(variables)
            added.append(index[s.name])
            vr += 1
    for s in states(slave):
        _local(variables, f"der({s.name})", vr, _rate_unit(s.unit), f"Rate of {s.name}",
               derivative=str(index[s.name]))
        index[f"der({s.name})"] = len(variables)
        added.append(len(variables))
        vr += 1
    structure = root.find("ModelStructure")
    derivatives = ET.Element("Derivatives")
    for s, (on_states, on_inputs) in zip(states(slave), dependencies(slave)):
        deps = sorted(index[n] for n in (*on_states, *on_inputs))
        ET.SubElement(derivatives, "Unknown", {"index": str(index[f"der({s.name})"]),
                                               "dependencies": " ".join(map(str, deps))})
    at = list(structure).index(structure.find("Outputs")) + 1 if structure.find("Outputs") is not None else 0
    structure.insert(at, derivatives)
    initial = structure.find("InitialUnknowns")
    for i in added:  # the new states and every derivative: calculated at initialization from the parameters
        ET.SubElement(initial, "Unknown", {"index": str(i)})


def _rate_unit(unit: str) -> str:
    return {"m": "m/s", "m/s": "m/s2", "J": "W"}.get(unit, "")


def _local(variables: ET.Element, name: str, vr: int, unit: str, description: str, derivative: str = "") -> None:
    sv = ET.SubElement(variables, "ScalarVariable", {"name": name, "valueReference": str(vr),
                                                     "description": description, "causality": "local",
                                                     "variability": "continuous", "initial": "calculated"})
    attrs = {"unit": unit} if unit else {}
    if derivative:
        attrs["derivative"] = derivative
    ET.SubElement(sv, "Real", attrs)


def interface_lines(slave, n_variables: int) -> Tuple[List[str], List[str], Dict[str, str]]:
    """The C of ``airsusp_interface.c`` for Model Exchange: (the tables of the state and derivative value
    references and of the event indicators' names, the rows of the state and derivative variables for the
    variable table from value reference ``n_variables`` on, ``{airsusp_interface field: C value}``)."""
    names = [s.name for s in states(slave)]
    specs = slave.specs
    vr, rows, state_vr, der_vr = n_variables, [], [], []
    for i, s in enumerate(states(slave)):
        if s.name in specs:
            state_vr.append(list(specs).index(s.name))
        else:
            state_vr.append(vr)
            rows.append(f'    {{"{s.name}", VAR_REAL, CAUSALITY_STATE, "{s.unit}", -1, 0, {i}, 0}},')
            vr += 1
    for i, s in enumerate(states(slave)):
        der_vr.append(vr)
        rows.append(f'    {{"der({s.name})", VAR_REAL, CAUSALITY_DERIVATIVE, "{_rate_unit(s.unit)}", -1, 0, {i}, 0}},')
        vr += 1
    head = ["/* the names of the event indicators' variables (FMI 3.0 declares them after time), NULL-ended */",
            "static const char *const EVENT_INDICATOR_NAMES[] = {"
            + "".join(f'"{n}", ' for n, _, _ in event_indicators(slave)) + "NULL};",
            "/* the value references of the continuous states and of their derivatives, by state */",
            "static const fmi2ValueReference STATE_VR[] = {" + ", ".join(map(str, state_vr)) + "};",
            "static const fmi2ValueReference DERIVATIVE_VR[] = {" + ", ".join(map(str, der_vr)) + "};", ""]
    fields = {"n_states": str(len(names)), "n_event_indicators": str(len(EVENT_INDICATORS[assembly_name(slave)])),
              "provides_jacobian": str(int(provides_jacobian(slave))),
              "event_indicator_names": "EVENT_INDICATOR_NAMES", "state_vr": "STATE_VR",
              "derivative_vr": "DERIVATIVE_VR"}
    return head, rows, fields
