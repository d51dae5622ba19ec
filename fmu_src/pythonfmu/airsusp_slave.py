"""Shared base of the airsusp FMU slaves: a thin adapter from FMI to ``airsusp_physics``.

What this layer adds to pythonfmu 0.7.0, whose own modelDescription has no units
(pythonfmu issue #33) and no InitialUnknowns (#131, #193), whose FMU state holds
only the registered getters' values, and whose C layer turns any exception in a
slave method into fmi2Fatal (what a host sees of it: docs/hosts.md):

- ``to_xml``: UnitDefinitions, unit/displayUnit/min/max on every Real (an
  output's range from ``physics.outputs``), ModelStructure/InitialUnknowns
  (``airsusp_variables``, which declares every variable from the physics metadata);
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

Only the standard library, pythonfmu, the bundled ``airsusp_physics`` and
``airsusp_variables`` are imported, so the FMU runs in any host's Python 3.
"""
from __future__ import annotations

import dataclasses
import math
import sys
import traceback
from typing import Any, Dict, Optional, Sequence

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status
from xml.etree.ElementTree import Element

import airsusp_physics as physics
from airsusp_physics.rules import violation
from airsusp_variables import COMMON_PARAMETERS, VarSpec, annotate, interface_specs

#: why a call cannot use a value reference: (message, its fields in order). One message per call names every
#: bad reference ("fmi2GetReal: " then the problems joined by "; "); the native FMUs' printf formats are
#: generated from this table (a vr is %u, last %d, the others %s)
VR_MESSAGES = {
    "unknown": ("{vr} is not a value reference of this FMU (0 to {last})", ("vr", "last")),
    "type": ("{vr} ({name}) is {var_type}, not {call_type}", ("vr", "name", "var_type", "call_type")),
    "output": ("{vr} ({name}) is an output: it cannot be set", ("vr", "name")),
}


def _one_path_entry(folder: Optional[str]) -> None:
    """Keep one entry of ``folder`` in the host's ``sys.path``.

    pythonfmu's loader puts the resources folder at the front of ``sys.path`` at every instantiation, so a host
    that instantiated the FMU 10,000 times in one process searched 10,000 copies of one folder at each import.
    """
    if folder:
        while sys.path.count(folder) > 1:
            sys.path.remove(folder)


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
        _one_path_entry(self.resources)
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
        self._tolerance: Optional[float] = None   # fmi2SetupExperiment's, when the host defines one
        self._model = None
        self._out_cache: Optional[Dict[str, float]] = None
        self._read: Optional[Dict[str, float]] = None   # in an fmi2GetReal call: its failed outputs (_read_once)
        # road / extension (value, rate) over the next step: as set by the master, or the end of the last ramp
        self._w_set = 0.0
        self._dw_set = 0.0
        for spec in interface_specs(self.params_cls, self.exclude, self.unused, self.inputs, self.outputs,
                                    self.boolean_outputs):
            self._add(spec)
        #: the getters of the Real variables by value reference: a read of those alone (what a host does at every
        #: step) goes straight to them
        self._real_getters = {vr: v.getter for vr, v in self.vars.items() if isinstance(v, Real)}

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
        getters = self._real_getters
        self._read = {} if self._out_cache is None else None   # the outputs of this call: computed once
        try:
            if getters.keys() >= set(vrs):   # the same values as pythonfmu's get_real, without its checks
                return [float(getters[vr]()) for vr in vrs]
            return self._get(vrs, Real, "fmi2GetReal", float("nan"), super().get_real)
        finally:
            self._read = None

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
            unit = f" {spec.unit}" if spec.unit and spec.unit != "1" else ""   # as a violation's text
            self._report(f"{name} = {value!r}{unit} refused: parameters are fixed after initialization; "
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
        # an input the model refuses now (the stroke rule) is not taken: the input keeps its value
        if spec.causality == "input" and self._initialized and name == self.inputs[0][0] \
                and not self._input_holds(value, self._dw_set):
            return
        self._values[name] = value
        self._out_cache = None
        if spec.causality == "input":
            if name == self.inputs[0][0]:
                self._w_set = value
            else:
                self._dw_set = value

    def _input_holds(self, w: float, dw: float) -> bool:
        """True when the model takes the inputs ``w, dw`` at its state; else the refusal is reported."""
        try:
            self._model.check_inputs(w, dw)
        except physics.InputError as exc:
            self._report(str(exc))
            return False
        return True

    # ------------------------------------------------------------------ life cycle
    def setup_experiment(self, start_time: float, stop_time: Optional[float] = None,
                         tolerance: Optional[float] = None) -> None:
        self._time = float(start_time)
        # the host's relative tolerance, if it gives one, replaces the nonlinear sub-steps' default
        # (physics.assemblies.default_rtol); one that breaks its rule is refused, and the default stays
        self._tolerance = None
        if tolerance is not None:
            broken = violation("tolerance", tolerance, "1", "tolerance")
            if broken is not None:
                self._report(f"fmi2SetupExperiment: {broken}")
                return
            self._tolerance = float(tolerance)

    def _assembly_of(self, params):
        """The assembly of ``params``, sub-stepping to the host's tolerance when it set one."""
        return self.assembly(params, rtol=self._tolerance)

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
            return self._assembly_of(self._params())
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
        self._input_holds(self._w_set, self._dw_set)   # an input set in initialization mode: refused now, kept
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
            # a step size the rule refuses has no end: its message is at the step's start
            end = current_time + step_size if math.isfinite(step_size) and step_size > 0.0 else current_time
            self._report(f"at t = {_num_text(end)} s: {exc}")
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
    def _read_once(self, out: Dict[str, float]) -> None:
        """Keep what this fmi2GetReal call read of outputs that failed or are not finite (reported once)."""
        if self._read is not None:   # {"": nan}: tried and failed, nothing to read
            self._read.update(out or {"": float("nan")})

    def _output(self, name: str) -> float:
        if self._out_cache is None:
            if self._read:   # this fmi2GetReal call tried them already and reported why (one message per call)
                return self._read.get(name, float("nan"))
            # before initialization: the static state of the parameters set so far (bad ones reported, not hidden)
            model = self._model if self._initialized else self._assemble(latch=False)
            if model is None:
                self._read_once({})
                return float("nan")
            try:
                if not self._initialized:   # the inputs set so far (after initialization, setting them checks them)
                    model.check_inputs(self._w_set, self._dw_set)
                out = model.outputs(self._w_set, self._dw_set)
            except Exception as exc:  # reported with status error; the NaN never goes out with fmi2OK
                self._report(f"outputs at t = {_num_text(self._time)} s: {exc}")
                self._read_once({})
                return float("nan")
            if not all(map(math.isfinite, out.values())):
                bad = [k for k, v in out.items() if not math.isfinite(v)]
                (wn, wu, _), (dn, du, _) = self.inputs
                self._report(f"outputs {', '.join(bad)} are not finite at t = {_num_text(self._time)} s for {wn} = "
                             f"{_num_text(self._w_set)} {wu}, {dn} = {_num_text(self._dw_set)} {du}: the inputs are "
                             f"beyond "
                             f"any physical range (rule: every output is finite)")
                self._read_once(out)
                return out[name]  # not cached: every read call reports again
            self._out_cache = out
            if self._initialized:
                self._report_excursions(out)
        return self._out_cache[name]

    # ------------------------------------------------------------------ state (exact)
    def _get_fmu_state(self) -> Dict[str, Any]:
        return {"fmu": type(self).__name__, "values": dict(self._values), "initialized": self._initialized,
                "failed": self._failed, "time": self._time, "w": self._w_set, "dw": self._dw_set,
                "tolerance": self._tolerance,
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
            model, tolerance = None, state["tolerance"]
            tolerance = None if tolerance is None else float(tolerance)
            if state["initialized"]:
                model = self.assembly(self._params(values), rtol=tolerance)
                model.set_state(state["model"])
            failed, time, w, dw = state["failed"], float(state["time"]), float(state["w"]), float(state["dw"])
            out_of_range = [str(n) for n in state["out_of_range"]]
        except Exception as exc:
            self._report(f"fmi2SetFMUstate: not a state of this FMU ({exc!r})")
            return
        self._values, self._failed, self._time, self._w_set, self._dw_set = values, failed, time, w, dw
        self._model, self._initialized, self._out_cache, self._tolerance = model, model is not None, None, tolerance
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
        return annotate(super().to_xml(model_options), self.specs, self.inputs, bool(self.boolean_outputs))


def _article(word: str) -> str:
    return ("an " if word[0] in "AEIOU" else "a ") + word


def _num_text(v: float) -> str:
    """A number in a message: as given, or to its significant digits (``0.97``, not ``0.9700000000000006``)."""
    return physics.errors.format_number(float(v))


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


