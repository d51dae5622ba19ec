"""Shared base of the airsusp FMU slaves: a thin adapter from FMI to ``airsusp_physics``.

What this layer adds to pythonfmu 0.7.0, whose own modelDescription has no units
(pythonfmu issue #33) and no InitialUnknowns (#131, #193), whose FMU state holds
only the registered getters' values, and whose C layer turns any exception in a
slave method into fmi2Fatal (what a host sees of it: docs/hosts.md):

- ``to_xml``: UnitDefinitions, unit/displayUnit/min/max on every Real (an
  output's range from ``physics.outputs``), ModelStructure/InitialUnknowns;
- exact state: ``_get_fmu_state`` saves the assembly's internal state, the
  inputs, the parameters and the flags, not only the registered getters;
- errors: no Python exception leaves a slave method (pythonfmu would turn it
  into fmi2Fatal, lose its text and tear the instance down). A refused value,
  an unknown value reference or a failed step is logged with status fmi2Error
  (or fmi2Discard where a smaller step may help) naming the variable, its
  value, unit and rule; an output that leaves its declared range is logged
  with fmi2Warning, once per excursion; the FMU's native status layer
  (``status_shim.c`` beside this file) returns that status from the FMI call. The layer
  also holds the FMI call sequence (the state machine, the instance's time);
  the slave itself refuses to step an invalid model until fmi2Reset.

Only the standard library, pythonfmu and the bundled ``airsusp_physics`` are
imported, so the FMU runs in any host's Python 3.
"""
from __future__ import annotations

import dataclasses
import math
import traceback
from typing import Any, Dict, List, Optional, Sequence

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status
from xml.etree.ElementTree import Element, SubElement

import airsusp_physics as physics
from airsusp_physics.rules import RULES, violation
from airsusp_physics.units import UNITS

#: display unit shown by default for output units (parameters use their field metadata)
_OUTPUT_DISPLAY = {"m": "mm", "Pa": "bar", "kg/s": "g/s", "K": "degC"}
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


#: why a call cannot use a value reference: (message, its fields in order). One message per call names every
#: bad reference ("fmi2GetReal: " then the problems joined by "; "); the native FMUs' printf formats are
#: generated from this table (a vr is %u, last %d, the others %s)
VR_MESSAGES = {
    "unknown": ("{vr} is not a value reference of this FMU (0 to {last})", ("vr", "last")),
    "type": ("{vr} ({name}) is {var_type}, not {call_type}", ("vr", "name", "var_type", "call_type")),
    "output": ("{vr} ({name}) is an output: it cannot be set", ("vr", "name")),
}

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


def _shared_parameter_specs(params_cls, exclude: Sequence[str], unused: Dict[str, str]) -> List[VarSpec]:
    """:func:`parameter_specs`, made once per process for each interface."""
    key = (params_cls, tuple(exclude), tuple(sorted(unused.items())))
    specs = _PARAMETER_SPECS.get(key)
    if specs is None:
        specs = _PARAMETER_SPECS.setdefault(key, parameter_specs(params_cls, exclude, unused))
    return specs


class AirsuspSlave(Fmi2Slave):
    """Base slave. Subclasses set ``params_cls``, ``assembly``, ``inputs``, ``outputs``, ``exclude``, ``unused``."""

    params_cls: type = None
    assembly: type = None
    exclude: Sequence[str] = ()
    #: parameter name -> why it is declared (interface contract) but does not enter the model
    unused: Dict[str, str] = {}
    #: (name, unit, description) of the two inputs: the value and its rate
    inputs: Sequence[tuple] = ()
    #: (name, unit, description) of the Real outputs (the range an output declares comes from physics.outputs)
    outputs: Sequence[tuple] = ()
    #: (name, description) of Boolean outputs (1.0 / 0.0 in the assembly's outputs)
    boolean_outputs: Sequence[tuple] = ()
    model_description: str = ""
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "airsusp-fmu"
        self.description = self.model_description
        self.version = physics.__version__
        self.specs: Dict[str, VarSpec] = {}
        self._values: Dict[str, Any] = {}
        self._initialized = False
        self._failed: Optional[str] = None
        self._re_warned = False
        #: the ranged outputs outside their declared range now (each was warned of once when it left)
        self._ranges = physics.RangeWatch(name for name, _, _ in self.outputs)
        self._time = 0.0
        self._model = None
        self._out_cache: Optional[Dict[str, float]] = None
        # road / extension (value, rate) over the next step: as set by the master, or the end of the last ramp
        self._w_set = 0.0
        self._dw_set = 0.0
        for spec in _shared_parameter_specs(self.params_cls, self.exclude, self.unused):
            self._add(spec)
        (wn, wu, wd), (dn, du, dd) = self.inputs
        self._add(VarSpec(wn, "Real", "input", wu, wd, 0.0, display=_OUTPUT_DISPLAY.get(wu)))
        self._add(VarSpec(dn, "Real", "input", du, dd, 0.0))
        for name, unit, desc in self.outputs:
            vmin, vmax = physics.outputs.declared_range(name)
            self._add(VarSpec(name, "Real", "output", unit, desc, None, vmin, vmax, display=_OUTPUT_DISPLAY.get(unit)))
        for name, desc in self.boolean_outputs:
            self._add(VarSpec(name, "Boolean", "output", description=desc))

    # ------------------------------------------------------------------ registration
    def _add(self, spec: VarSpec) -> None:
        self.specs[spec.name] = spec
        kind = {"Real": Real, "Integer": Integer, "Boolean": Boolean}[spec.kind]
        name = spec.name
        if spec.causality == "output" and spec.kind == "Boolean":  # FMI 2.0: only a Real is continuous
            var = kind(name, causality=Fmi2Causality.output, variability=Fmi2Variability.discrete,
                       description=spec.description, getter=lambda n=name: self._output(n) != 0.0)
        elif spec.causality == "output":
            var = kind(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                       description=spec.description, getter=lambda n=name: self._output(n))
        else:
            self._values[name] = spec.start
            if spec.causality == "parameter":
                caus, varia = Fmi2Causality.parameter, Fmi2Variability.fixed
            else:
                caus, varia = Fmi2Causality.input, Fmi2Variability.continuous
            var = kind(name, causality=caus, variability=varia, description=spec.description, start=spec.start,
                       getter=lambda n=name: self._values[n], setter=lambda v, n=name: self._set_value(n, v))
        self.register_variable(var)

    # ------------------------------------------------------------------ errors
    def _report(self, message: str, status: Fmi2Status = Fmi2Status.error, latch: bool = True) -> None:
        """Log ``message`` with ``status``; the native layer returns that status from the current call.

        The message goes as it is: the native layer escapes it for hosts that format it printf-style.
        """
        self.log(message, status)
        if latch and status >= Fmi2Status.error and self._failed is None:
            self._failed = message

    # ------------------------------------------------------------------ FMI get/set by value reference
    def _variables(self, vrs: Sequence[int], kind: type, function: str, setting: bool) -> bool:
        """True when every reference in ``vrs`` is a variable of ``kind`` (settable, if ``setting``).

        Otherwise one error names every bad reference and why; nothing is read or set, so no
        exception reaches pythonfmu (which would tear the instance down).
        """
        problems = []
        for vr in vrs:
            var = self.vars.get(vr)
            if var is None:
                problems.append(VR_MESSAGES["unknown"][0].format(vr=vr, last=len(self.vars) - 1))
            elif not isinstance(var, kind):
                problems.append(VR_MESSAGES["type"][0].format(vr=vr, name=var.name,
                                                              var_type=_article(type(var).__name__),
                                                              call_type=_article(kind.__name__)))
            elif setting and var.setter is None:
                problems.append(VR_MESSAGES["output"][0].format(vr=vr, name=var.name))
        if problems:
            self._report(f"{function}: " + "; ".join(problems), latch=False)
        return not problems

    def _get(self, vrs, kind, function, default, read):
        return read(vrs) if self._variables(vrs, kind, function, False) else [default] * len(vrs)

    def get_real(self, vrs):
        return self._get(vrs, Real, "fmi2GetReal", float("nan"), super().get_real)

    def get_integer(self, vrs):
        return self._get(vrs, Integer, "fmi2GetInteger", 0, super().get_integer)

    def get_boolean(self, vrs):
        return self._get(vrs, Boolean, "fmi2GetBoolean", False, super().get_boolean)

    def get_string(self, vrs):
        return self._get(vrs, String, "fmi2GetString", "", super().get_string)

    def set_real(self, vrs, values):
        if self._variables(vrs, Real, "fmi2SetReal", True):
            super().set_real(vrs, values)

    def set_integer(self, vrs, values):
        if self._variables(vrs, Integer, "fmi2SetInteger", True):
            super().set_integer(vrs, values)

    def set_boolean(self, vrs, values):
        if self._variables(vrs, Boolean, "fmi2SetBoolean", True):
            super().set_boolean(vrs, values)

    def set_string(self, vrs, values):
        self._variables(vrs, String, "fmi2SetString", True)  # this FMU has no String variable

    # ------------------------------------------------------------------ setters
    def _set_value(self, name: str, value: Any) -> None:
        spec = self.specs[name]
        if self._failed is not None:
            self._report(f"{name} not set: the instance is in the error state ({self._failed}); call fmi2Reset",
                         latch=False)
            return
        if spec.causality == "parameter" and self._initialized:
            self._report(f"{name} = {value!r} {spec.unit} refused: parameters are fixed after initialization; "
                         f"set them before fmi2ExitInitializationMode (or fmi2Reset first)")
            return
        rule = "finite" if spec.kind == "Real" else spec.rule if spec.kind == "Integer" else None
        problem = violation(name, value, spec.unit, rule) if rule is not None else None
        if problem is not None:
            self._report(str(problem))
            return
        if spec.kind == "Boolean":
            value = bool(value)
        elif spec.kind == "Integer":
            value = int(value)
        else:
            value = float(value)
        self._values[name] = value
        self._out_cache = None
        if spec.causality == "input":
            if name == self.inputs[0][0]:
                self._w_set = value
            else:
                self._dw_set = value
            if self._initialized and name == self.inputs[0][0]:
                self._check_input_now()

    def _check_input_now(self) -> None:
        try:
            self._model.check_inputs(self._w_set, self._dw_set)
        except physics.InputError as exc:
            self._report(str(exc))

    # ------------------------------------------------------------------ life cycle
    def setup_experiment(self, start_time: float, stop_time: Optional[float] = None,
                         tolerance: Optional[float] = None) -> None:
        self._time = float(start_time)

    def exit_initialization_mode(self):
        if self._build_model():
            flags = {n: self._values[n] for n in ("linearized", "resistance") if n in self._values}
            self.log(f"initialized at t = {self._time!r} s: {self.params_cls.__name__} "
                     + ", ".join(f"{k} = {v!r}" for k, v in flags.items()), Fmi2Status.ok)

    def _params(self, values: Optional[Dict[str, Any]] = None):
        """The parameter dataclass from ``values`` (default: the current values).

        Raises ParameterError listing every problem. Common parameters that the dataclass lacks
        (declared but unused) are held to their own rules too.
        """
        values = self._values if values is None else values
        names = {f.name for f in dataclasses.fields(self.params_cls)}
        problems = []
        for f in dataclasses.fields(physics.BPRParams):
            if f.name in COMMON_PARAMETERS and f.name not in names and f.name in values:
                v = violation(f.name, values[f.name], f.metadata["unit"], f.metadata["rule"])
                if v is not None:
                    problems.append(v)
        try:
            params = self.params_cls(**{n: v for n, v in values.items() if n in names})
        except physics.ParameterError as exc:
            problems = exc.violations + problems
        if problems:
            raise physics.ParameterError(problems, self.params_cls.__name__)
        return params

    def _assemble(self, latch: bool):
        """Build the assembly from the current parameters; report every violation and return None if invalid."""
        try:
            return self.assembly(self._params())
        except physics.ParameterError as exc:
            for v in exc.violations:
                self._report(str(v), latch=latch)
        except Exception as exc:  # a bug, not a user error: report it with its traceback
            self._report(f"internal error building the model: {exc!r}\n{traceback.format_exc()}", latch=latch)
        return None

    def _build_model(self) -> bool:
        model = self._assemble(latch=True)
        if model is None:
            return False
        self._model = model
        self._initialized = True
        self._out_cache = None
        self._check_input_now()
        return True

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._failed is not None:
            self._report(f"fmi2DoStep refused: the instance is in the error state ({self._failed}); call fmi2Reset",
                         latch=False)
            return False
        if not self._initialized:
            self._report("fmi2DoStep before fmi2ExitInitializationMode")
            return False
        saved = self._model.get_state()
        try:
            self._model.step(step_size, self._w_set, self._dw_set)
        except physics.IntegrationError as exc:
            self._model.set_state(saved)
            self._report(f"step [{_num_text(current_time)}, {_num_text(current_time + step_size)}] s discarded: "
                         f"{exc}; retry with a smaller communication step", Fmi2Status.discard, latch=False)
            return False
        except physics.InputError as exc:  # stroke beyond a semi-stroke, non-finite input or step size
            self._model.set_state(saved)
            self._report(f"at t = {_num_text(current_time + step_size)} s: {exc}")
            return False
        except Exception as exc:
            self._model.set_state(saved)
            self._report(f"internal error in step at t = {_num_text(current_time)} s: {exc!r}\n"
                         f"{traceback.format_exc()}")
            return False
        self._time = current_time + step_size
        # the input now is the end of the ramp used over the step, until the master sets a new one
        self._w_set = self._w_set + self._dw_set * step_size
        self._out_cache = None
        self._watch_outputs()
        self._check_validity()
        return True

    def _watch_outputs(self) -> None:
        """Evaluate the outputs after a step when some declare a range, so the step reports an excursion.

        A failure to evaluate them is left to the read that needs them (it reports it with fmi2Error).
        """
        if not self._ranges.names:
            return
        try:
            out = self._model.outputs(self._w_set, self._dw_set)
        except Exception:
            return
        if all(map(math.isfinite, out.values())):
            self._out_cache = out
            self._report_excursions(out)

    def _report_excursions(self, out: Dict[str, float]) -> None:
        """Warn (fmi2Warning) of every ranged output that just left its declared range (physics.outputs)."""
        for name in self._ranges.update(out):
            text = physics.outputs.excursion_text(name, out[name], self.specs[name].unit, self._time,
                                                  bool(self._values.get("linearized", False)))
            self._report(text, Fmi2Status.warning, latch=False)

    def _check_validity(self) -> None:
        """Warn once (fmi2Warning) when a laminar pipe carries a flow that is not laminar."""
        if self._re_warned or self._values.get("resistance") != physics.RESISTANCE_LAMINAR:
            return
        flow = self._output("m_flow")
        Re = self._model.net.reynolds([flow])[0]
        if Re > physics.constants.RE_LAMINAR:
            self._re_warned = True
            self._report(f"at t = {_num_text(self._time)} s the laminar pipe (D = {_num_text(self._values['D'])} m) "
                         f"carries m_flow = {_num_text(flow)} kg/s, Reynolds number {Re:.4g} > "
                         f"{physics.constants.RE_LAMINAR:g}: Eq. 8 assumes "
                         f"laminar flow; results go on but the resistance law is out of its range "
                         f"(a bundle of capillaries realizes the same R laminarly)", Fmi2Status.warning)

    # ------------------------------------------------------------------ outputs
    def _output(self, name: str) -> float:
        if self._out_cache is None:
            # before initialization the outputs (initial unknowns) are those of the static state
            # of the parameters set so far; invalid parameters are reported, not hidden
            model = self._model if self._initialized else self._assemble(latch=False)
            if model is None:
                return float("nan")
            try:
                out = model.outputs(self._w_set, self._dw_set)
            except Exception as exc:  # reported with status error; the NaN never goes out with fmi2OK
                self._report(f"outputs at t = {_num_text(self._time)} s: {exc}")
                return float("nan")
            if not all(map(math.isfinite, out.values())):
                bad = [k for k, v in out.items() if not math.isfinite(v)]
                (wn, wu, _), (dn, du, _) = self.inputs
                self._report(f"outputs {', '.join(bad)} are not finite at t = {_num_text(self._time)} s for {wn} = "
                             f"{_num_text(self._w_set)} {wu}, {dn} = {_num_text(self._dw_set)} {du}: the inputs are "
                             f"beyond "
                             f"any physical range (rule: every output is finite)")
                return out[name]  # not cached: every read of it reports again
            self._out_cache = out
            if self._initialized:
                self._report_excursions(out)
        return self._out_cache[name]

    # ------------------------------------------------------------------ state (exact)
    def _get_fmu_state(self) -> Dict[str, Any]:
        return {"fmu": type(self).__name__, "values": dict(self._values), "initialized": self._initialized,
                "failed": self._failed, "time": self._time, "w": self._w_set, "dw": self._dw_set,
                "model": self._model.get_state() if self._initialized else None,
                "out_of_range": self._ranges.get_state()}

    def _set_fmu_state(self, state: Dict[str, Any]) -> None:
        """Restore a saved state; one that is not a state of this FMU is refused and changes nothing."""
        try:
            if not isinstance(state, dict) or state.get("fmu") != type(self).__name__:
                raise ValueError(f"saved by {state.get('fmu') if isinstance(state, dict) else None!r}")
            values = dict(state["values"])
            if set(values) != set(self._values):
                raise ValueError("its variables differ from this FMU's")
            model = None
            if state["initialized"]:
                model = self.assembly(self._params(values))
                model.set_state(state["model"])
            failed, time, w, dw = state["failed"], float(state["time"]), float(state["w"]), float(state["dw"])
            out_of_range = [str(n) for n in state["out_of_range"]]
        except Exception as exc:
            self._report(f"fmi2SetFMUstate: not a state of this FMU ({exc!r})")
            return
        self._values, self._failed, self._time, self._w_set, self._dw_set = values, failed, time, w, dw
        self._model, self._initialized, self._out_cache = model, model is not None, None
        self._ranges.set_state(out_of_range)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> Dict[str, Any]:
        """The saved state in ``state``; bytes that are not one give a marker that fmi2SetFMUstate refuses.

        (pythonfmu calls this on the class, where nothing can be logged; an exception here would end
        the instance.)
        """
        try:
            return Fmi2Slave._fmu_state_from_bytes(state)
        except Exception as exc:
            return {"fmu": None, "invalid": repr(exc)}

    # ------------------------------------------------------------------ modelDescription
    def to_xml(self, model_options: Dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        used = set()
        for sv in root.find("ModelVariables"):
            spec = self.specs[sv.get("name")]
            child = sv[0]
            if spec.kind == "Real":
                if spec.start is not None:  # shortest repr: reads back to the same double (pythonfmu writes 16 digits)
                    child.set("start", repr(float(spec.start)))
                child.set("unit", spec.unit)
                used.add(spec.unit)
                if spec.display:
                    child.set("displayUnit", spec.display)
            if spec.min is not None:
                child.set("min", _num(spec.min))
            if spec.max is not None:
                child.set("max", _num(spec.max))
        # UnitDefinitions go right after CoSimulation (FMI 2.0 schema order)
        units = Element("UnitDefinitions")
        for name in sorted(used):
            exps, displays = UNITS[name]
            u = SubElement(units, "Unit", {"name": name})
            SubElement(u, "BaseUnit", {k: str(exps[k]) for k in _BASE_ORDER if k in exps})
            for dname, (factor, offset) in displays.items():
                attrs = {"name": dname, "factor": _num(factor)}
                if offset:
                    attrs["offset"] = _num(offset)
                SubElement(u, "DisplayUnit", attrs)
        index = list(root).index(root.find("CoSimulation")) + 1
        root.insert(index, units)
        structure = root.find("ModelStructure")
        initial = SubElement(structure, "InitialUnknowns")
        for i, sv in enumerate(root.find("ModelVariables")):
            if sv.get("causality") == "output":
                SubElement(initial, "Unknown", {"index": str(i + 1)})
        # the exact-step claim `airsusp-fmu check` tests (step-cut): a linear model's step is the exact
        # solution for the ramp input, so its result does not depend on how an interval is cut (a model
        # with switched modes, e.g. a tyre that lifts off, flagged by Boolean outputs, makes no claim)
        if getattr(self, "boolean_outputs", ()):
            return root
        vendor = Element("VendorAnnotations")
        claim = SubElement(SubElement(vendor, "Tool", {"name": "airsusp-fmu"}), "ExactSteps",
                           {"relativeTolerance": "1e-12"})
        if "linearized" in self.specs:
            SubElement(claim, "When", {"variable": "linearized", "value": "true"})
        if "end_stops" in self.specs:  # an engaged stop is nonlinear: exact only without the stops
            SubElement(claim, "When", {"variable": "end_stops", "value": "false"})
        (value, _, _), (slope, _, _) = self.inputs
        SubElement(claim, "InputRamp", {"value": value, "slope": slope})
        root.insert(list(root).index(root.find("ModelVariables")), vendor)
        return root


def _article(word: str) -> str:
    return ("an " if word[0] in "AEIOU" else "a ") + word


def _num_text(v: float) -> str:
    """A number in a message: as given, or to its significant digits (``0.97``, not ``0.9700000000000006``)."""
    return physics.errors.format_number(float(v))


def _num(v: float) -> str:
    """An XML number: integers without a fraction ("0", "1000"), others as the shortest round-trip repr."""
    v = float(v)
    return str(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)


# ---------------------------------------------------------------------- pythonfmu workaround
def keep_module_alive(module_globals: Dict[str, Any]) -> None:
    """Take one reference to an FMU script's globals; call it at the script's top level.

    pythonfmu 0.7.0 (upstream issue #228): the native loader re-runs the model script for every
    instance and releases a reference to its globals it never took, so a second instance in the
    same process can find its module torn down. One compensating reference per run keeps the
    count right. Remove when a fixed pythonfmu is released
    (tests/test_fmus.py::test_many_instances_in_one_process guards it).
    """
    import ctypes
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(module_globals))


def first_definition(module_globals: Dict[str, Any], cls: type) -> type:
    """The FMU class the script's import defined; bind the script's class name to it at the script's end.

    pythonfmu 0.7.0 re-runs the model script for every instance (with the module's globals and fresh
    locals), looks for the slave class among the locals, and keeps a list of that class's bases it never
    releases. A class made anew by each run was kept alive by that list: about 5.5 kB per instance, so a
    host that instantiates per run grew without bound. Binding the name to the class of the import
    (``module_globals``) lets each run's new class be freed; pythonfmu makes its instance from the class
    of the import either way, so nothing else changes
    (tests/test_reliability.py::test_1000_cycles_no_crash_bounded_memory bounds the growth).
    """
    return module_globals.get(cls.__name__, cls)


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
