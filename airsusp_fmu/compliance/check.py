"""Contract checks that apply to any FMI 2.0 co-simulation FMU: ``airsusp-fmu check FMU``.

Each check is a function ``check_*(fmu) -> CheckResult`` that loads the FMU
through fmpy's ``FMU2Slave`` and calls its raw ``fmi2*`` functions, so every
call's own status is seen (fmpy's wrappers raise on fmi2Discard and worse).
:func:`run_checks` runs them all. A result is ``pass``, ``fail`` or ``skip``
(with the reason: the FMU does not claim the capability, or a tool is absent).

The checks:

- ``fmpy-validate``: fmpy's strict modelDescription validation;
- ``compliance-checker``: the FMU Compliance Checker (``fmuCheck``) where it is
  found, 0 warnings and 0 errors (a pythonfmu FMU gets libpython preloaded);
- ``nan-inputs``: a NaN for each Real input is refused with fmi2Error and a
  log message (at the fmi2SetReal or at the fmi2DoStep that would use it);
- ``min-max``: a value outside each parameter's or input's declared min/max is
  refused with fmi2Error and a message (at the set, or at
  fmi2ExitInitializationMode / fmi2DoStep);
- ``state-round-trip``: when ``canGetAndSetFMUstate``: a saved state restored
  (and, when ``canSerializeFMUstate``, serialized into a fresh instance) gives
  bit-identical outputs;
- ``step-cut``: for an FMU that claims exact steps (the vendor annotation
  below), cutting each communication step in two halves and in 30 %/70 % gives
  the same outputs to the tolerance it claims;
- ``reset``: after fmi2Reset, the same run gives bit-identical outputs;
- ``many-instances``: ten instances stepped interleaved, each with its own
  inputs, equal one instance run alone (unless the FMU can be instantiated
  only once per process).

An FMU claims exact steps with this vendor annotation (our build writes it)::

    <VendorAnnotations>
      <Tool name="airsusp-fmu">
        <ExactSteps relativeTolerance="1e-12">
          <When variable="linearized" value="true"/>   <!-- zero or more conditions on parameters -->
          <InputRamp value="u" slope="du"/>            <!-- inputs a step reads as u + du (t - t_k) -->
        </ExactSteps>
      </Tool>
    </VendorAnnotations>

"Exact" means the result at a communication point does not depend on how the
interval before it was cut, for inputs that are held over each step (or follow
the declared ramps), to ``relativeTolerance`` of each output's largest magnitude.
"""
from __future__ import annotations

import atexit
import ctypes
import math
import os
import re
import shutil
import subprocess
import sysconfig
import tempfile
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
STATUS_NAMES = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")

#: the vendor-annotation tool name under which an FMU claims exact steps
ANNOTATION_TOOL = "airsusp-fmu"
#: steps of the excitation run most checks use
N_STEPS = 60
#: instances of the many-instances check
N_INSTANCES = 10


class NotAnFMUError(ValueError):
    """The path is not an FMI 2.0 co-simulation FMU (a usage error)."""


@dataclass
class CheckResult:
    """One check: ``status`` is ``"pass"``, ``"fail"`` or ``"skip"``; ``detail`` says what was seen or why skipped."""

    name: str
    status: str
    detail: str = ""
    problems: List[str] = field(default_factory=list)

    def line(self) -> str:
        return f"[{self.status.upper():4}] {self.name:<19} {self.detail}"


def _result(name: str, problems: List[str], ok_detail: str) -> CheckResult:
    if problems:
        more = f" (+{len(problems) - 1} more)" if len(problems) > 1 else ""
        return CheckResult(name, "fail", problems[0] + more, problems)
    return CheckResult(name, "pass", ok_detail)


# =========================================================================== the FMU and its variables
@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    type: str
    causality: str
    variability: str
    start: Optional[float]
    min: Optional[float]
    max: Optional[float]


@dataclass
class ExactSteps:
    """An FMU's exact-step claim (see the module docs)."""

    tolerance: float
    when: Dict[str, str]
    ramps: Dict[str, str]  # value input -> slope input


@dataclass
class FMUInfo:
    path: Path
    unzipdir: str
    guid: str
    identifier: str
    generation_tool: str
    variables: List[Variable]
    can_get_set_state: bool
    can_serialize: bool
    once_per_process: bool
    start: float
    step: float
    exact_steps: Optional[ExactSteps]

    def of(self, causality: str, kind: Optional[str] = None) -> List[Variable]:
        return [v for v in self.variables if v.causality == causality and (kind is None or v.type == kind)]


def _number(text: Optional[str]) -> Optional[float]:
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        return None


def _exact_steps(xml: bytes) -> Optional[ExactSteps]:
    import xml.etree.ElementTree as ET
    root = ET.fromstring(xml)
    for tool in root.iterfind("VendorAnnotations/Tool"):
        claim = tool.find("ExactSteps") if tool.get("name") == ANNOTATION_TOOL else None
        if claim is not None:
            return ExactSteps(float(claim.get("relativeTolerance", "1e-12")),
                              {w.get("variable"): w.get("value") for w in claim.iterfind("When")},
                              {r.get("value"): r.get("slope") for r in claim.iterfind("InputRamp")})
    return None


#: folders this process extracted FMUs into, removed when it exits (a loaded library stays mapped)
_EXTRACTED: List[str] = []


@atexit.register
def _remove_extracted() -> None:
    for folder in _EXTRACTED:
        shutil.rmtree(folder, ignore_errors=True)


def load(path) -> FMUInfo:
    """Read and extract ``path``; raise :class:`NotAnFMUError` when it is not an FMI 2.0 co-simulation FMU."""
    from fmpy import extract, read_model_description
    path = Path(path)
    if not path.is_file() or not zipfile.is_zipfile(path):
        raise NotAnFMUError(f"{path}: not an FMU (no such file, or not a zip archive)")
    try:
        md = read_model_description(str(path))
        with zipfile.ZipFile(path) as z:
            xml = z.read("modelDescription.xml")
    except Exception as exc:  # fmpy raises plain exceptions for a bad modelDescription
        raise NotAnFMUError(f"{path}: not an FMU ({exc})") from exc
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise NotAnFMUError(f"{path}: FMI {md.fmiVersion} without co-simulation; these checks are for FMI 2.0 CS")
    cs = md.coSimulation
    de = md.defaultExperiment
    variables = [Variable(v.name, v.valueReference, v.type, v.causality, v.variability,
                          _number(v.start) if v.type in ("Real", "Integer") else v.start,
                          _number(v.min), _number(v.max)) for v in md.modelVariables]
    step = float(de.stepSize) if de is not None and de.stepSize else 1e-3
    start = float(de.startTime) if de is not None and de.startTime else 0.0
    unzipdir = extract(str(path))
    _EXTRACTED.append(unzipdir)
    return FMUInfo(path, unzipdir, md.guid, cs.modelIdentifier, md.generationTool or "", variables,
                   bool(cs.canGetAndSetFMUstate), bool(cs.canSerializeFMUstate),
                   bool(cs.canBeInstantiatedOnlyOncePerProcess), start, step, _exact_steps(xml))


# =========================================================================== raw instance: each call's own status
class Instance:
    """One instance through fmpy's FMU2Slave; ``messages`` holds (status, text) as the FMU logged them."""

    _CTYPES = None

    def __init__(self, info: FMUInfo, name: str = "check"):
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, calloc, free)
        self.info = info
        self.messages: List[Tuple[int, str]] = []
        self.slave = FMU2Slave(guid=info.guid, unzipDirectory=info.unzipdir, modelIdentifier=info.identifier,
                               instanceName=name)
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self._log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb
        self.slave.instantiate(loggingOn=True, callbacks=cb)
        if not self.slave.component:
            raise RuntimeError(f"fmi2Instantiate returned NULL: {self.texts()}")
        self.time = info.start

    def _log(self, env, instance, status, category, message):
        self.messages.append((int(status), (message or b"").decode(errors="replace")))

    def texts(self, at_least: int = OK) -> List[str]:
        return [m for s, m in self.messages if s >= at_least]

    def call(self, function: str, *args) -> int:
        return int(getattr(self.slave.dll, "fmi2" + function)(self.slave.component, *args))

    def enter_init(self) -> int:
        from fmpy.fmi2 import fmi2Boolean, fmi2Real
        st = self.call("SetupExperiment", fmi2Boolean(0), fmi2Real(0.0), fmi2Real(self.info.start),
                       fmi2Boolean(0), fmi2Real(0.0))
        return max(st, self.call("EnterInitializationMode"))

    def exit_init(self) -> int:
        return self.call("ExitInitializationMode")

    def initialize(self, values: Optional[Dict[Variable, object]] = None) -> None:
        statuses = [self.enter_init()] + [self.set(v, x) for v, x in (values or {}).items()] + [self.exit_init()]
        if max(statuses) > OK:
            raise RuntimeError(f"initialization returned {STATUS_NAMES[max(statuses)]}: {self.texts(WARNING)}")

    def set(self, var: Variable, value) -> int:
        from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2ValueReference
        ctype = {"Real": fmi2Real, "Integer": fmi2Integer, "Enumeration": fmi2Integer, "Boolean": fmi2Boolean}
        kind = "Integer" if var.type == "Enumeration" else var.type
        return self.call("Set" + kind, (fmi2ValueReference * 1)(var.vr), ctypes.c_size_t(1),
                         (ctype[var.type] * 1)(value))

    def get_reals(self, variables: Sequence[Variable]) -> Tuple[int, List[float]]:
        from fmpy.fmi2 import fmi2Real, fmi2ValueReference
        out = (fmi2Real * len(variables))()
        vrs = (fmi2ValueReference * len(variables))(*[v.vr for v in variables])
        return self.call("GetReal", vrs, ctypes.c_size_t(len(variables)), out), list(out)

    def do_step(self, h: float) -> int:
        from fmpy.fmi2 import fmi2Boolean, fmi2Real
        st = self.call("DoStep", fmi2Real(self.time), fmi2Real(h), fmi2Boolean(1))
        if st <= WARNING:
            self.time += h
        return st

    def get_state(self):
        from fmpy.fmi2 import fmi2FMUstate
        state = fmi2FMUstate()
        return self.call("GetFMUstate", ctypes.byref(state)), state

    def serialize(self, state) -> Tuple[int, bytes]:
        size = ctypes.c_size_t()
        st = self.call("SerializedFMUstateSize", state, ctypes.byref(size))
        if st != OK:
            return st, b""
        buf = ctypes.create_string_buffer(size.value)
        return self.call("SerializeFMUstate", state, buf, size), buf.raw

    def deserialize(self, blob: bytes):
        from fmpy.fmi2 import fmi2FMUstate
        state = fmi2FMUstate()
        buf = ctypes.create_string_buffer(blob, len(blob))
        return self.call("DeSerializeFMUstate", buf, ctypes.c_size_t(len(blob)), ctypes.byref(state)), state

    def free(self) -> None:
        if self.slave.component:
            self.slave.freeInstance()
            self.slave.component = None


# =========================================================================== a deterministic excitation
def excitation(info: FMUInfo, k: int, scale: float = 1.0, t_offset: float = 0.0) -> Dict[Variable, float]:
    """Real inputs at communication point ``k``: start + a sine of 1 % of max(1, |start|), kept in min/max.

    A declared ramp's slope input gets the value input's derivative, so the ramp is the sine's tangent.
    """
    out: Dict[Variable, float] = {}
    h = info.step
    by_name = {v.name: v for v in info.variables}
    slopes = set(info.exact_steps.ramps.values()) if info.exact_steps else set()
    for i, v in enumerate(info.of("input", "Real")):
        if v.name in slopes:
            continue
        base, amp = (v.start or 0.0), 0.01 * scale * max(1.0, abs(v.start or 0.0))
        phase = 2 * math.pi * (k * h + t_offset) / (40 * h) + i
        x = base + amp * math.sin(phase)
        out[v] = min(max(x, v.min if v.min is not None else -math.inf), v.max if v.max is not None else math.inf)
        if info.exact_steps and v.name in info.exact_steps.ramps:
            out[by_name[info.exact_steps.ramps[v.name]]] = amp * math.cos(phase) * 2 * math.pi / (40 * h)
    return out


def _start_values(info: FMUInfo, when: bool) -> Dict[Variable, object]:
    """The parameter values of an exact-step claim (only when ``when``), typed for fmi2Set*."""
    if not when or info.exact_steps is None:
        return {}
    out: Dict[Variable, object] = {}
    for v in info.variables:
        text = info.exact_steps.when.get(v.name)
        if text is None:
            continue
        if v.type == "Boolean":
            out[v] = text.strip().lower() in ("true", "1")
        elif v.type in ("Integer", "Enumeration"):
            out[v] = int(text)
        else:
            out[v] = float(text)
    return out


def run(inst: Instance, steps: int, scale: float = 1.0, cuts: Sequence[float] = (1.0,), k0: int = 0) -> np.ndarray:
    """Step ``steps`` communication intervals with the excitation; outputs at each end (rows).

    Each interval is cut into fractions ``cuts``; held inputs keep their value over the cuts, declared ramps
    are moved along (value + slope * elapsed).
    """
    info = inst.info
    outs = info.of("output", "Real")
    ramps = info.exact_steps.ramps if info.exact_steps else {}
    rows = []
    for k in range(k0, k0 + steps):
        values = excitation(info, k, scale)
        slope_of = {v.name: x for v, x in values.items()}
        elapsed = 0.0
        for c in cuts:
            for v, x in values.items():
                if v.name in ramps:
                    x = x + slope_of[ramps[v.name]] * elapsed
                st = inst.set(v, x)
                if st > OK:
                    raise RuntimeError(f"fmi2SetReal({v.name} = {x!r}) returned {STATUS_NAMES[st]}: "
                                       f"{inst.texts(WARNING)}")
            st = inst.do_step(c * info.step)
            if st > OK:
                raise RuntimeError(f"fmi2DoStep at t = {inst.time!r} returned {STATUS_NAMES[st]}: "
                                   f"{inst.texts(WARNING)}")
            elapsed += c * info.step
        st, y = inst.get_reals(outs)
        if st > OK:
            raise RuntimeError(f"fmi2GetReal returned {STATUS_NAMES[st]}")
        rows.append(y)
    return np.array(rows, dtype=float).reshape(steps, len(outs))


def _identical(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _fresh(info: FMUInfo, name: str = "check", when: bool = False) -> Instance:
    inst = Instance(info, name)
    inst.initialize(_start_values(info, when))
    return inst


def _guarded(name: str, body: Callable[[], CheckResult]) -> CheckResult:
    try:
        return body()
    except Exception as exc:  # an FMU that misbehaves is a failed check, not a crash of the checker
        return CheckResult(name, "fail", f"{type(exc).__name__}: {exc}", [str(exc)])


# =========================================================================== the checks
def check_fmpy_validate(info: FMUInfo) -> CheckResult:
    """fmpy's strict validation of the modelDescription (names, structure, units, start values)."""
    from fmpy.validation import validate_fmu
    problems = list(validate_fmu(str(info.path)))
    return _result("fmpy-validate", problems, "fmpy validate reports no problem")


def _refused(inst: Instance, status: int, then: Callable[[], int]) -> Optional[str]:
    """None when the value was refused with fmi2Error and a message (at the set, else at ``then``)."""
    if status == OK:
        status = then()
    if status != ERROR:
        return f"returned {STATUS_NAMES[status] if 0 <= status < 6 else status}, expected fmi2Error"
    if not inst.texts(ERROR):
        return "refused with fmi2Error but logged no message"
    return None


def check_nan_inputs(info: FMUInfo) -> CheckResult:
    """A NaN for each Real input: fmi2Error with a message, at fmi2SetReal or at the next fmi2DoStep."""
    inputs = info.of("input", "Real")
    if not inputs:
        return CheckResult("nan-inputs", "skip", "the FMU has no Real input")
    problems = []
    for v in inputs:
        inst = _fresh(info, "nan")
        try:
            why = _refused(inst, inst.set(v, math.nan), lambda: inst.do_step(info.step))
            if why:
                problems.append(f"{v.name} = nan {why}")
        finally:
            inst.free()
    return _result("nan-inputs", problems, f"NaN refused with fmi2Error and a message for {len(inputs)} input(s)")


def out_of_range_values(v: Variable) -> List[float]:
    """Values just outside ``v``'s declared min and max (below min by max(1, |min|), likewise above max)."""
    out = []
    if v.min is not None and math.isfinite(v.min):
        out.append(v.min - (1 if v.type != "Real" else max(1.0, abs(v.min))))
    if v.max is not None and math.isfinite(v.max):
        out.append(v.max + (1 if v.type != "Real" else max(1.0, abs(v.max))))
    return [int(x) if v.type in ("Integer", "Enumeration") else x for x in out]


def check_min_max(info: FMUInfo) -> CheckResult:
    """A value outside each parameter's or input's min/max: fmi2Error with a message."""
    cases = [(v, x) for v in info.variables if v.causality in ("parameter", "input")
             and v.variability != "constant" for x in out_of_range_values(v)]
    if not cases:
        return CheckResult("min-max", "skip", "no parameter or input declares a min or max")
    problems = []
    for v, x in cases:
        inst = Instance(info, "range")
        try:
            if v.causality == "parameter":
                inst.enter_init()
                why = _refused(inst, inst.set(v, x), inst.exit_init)
            else:
                inst.initialize()
                why = _refused(inst, inst.set(v, x), lambda: inst.do_step(info.step))
            if why:
                problems.append(f"{v.name} = {x!r} (min {v.min}, max {v.max}) {why}")
        finally:
            inst.free()
    return _result("min-max", problems, f"{len(cases)} out-of-range value(s) refused with fmi2Error and a message")


def check_state_round_trip(info: FMUInfo) -> CheckResult:
    """A saved FMU state restored (and serialized into a fresh instance) gives bit-identical outputs."""
    if not info.can_get_set_state:
        return CheckResult("state-round-trip", "skip", "canGetAndSetFMUstate is false")
    inst = _fresh(info, "state")
    other = None
    try:
        run(inst, N_STEPS)
        st, state = inst.get_state()
        if st != OK:
            return CheckResult("state-round-trip", "fail", f"fmi2GetFMUstate returned {STATUS_NAMES[st]}")
        t_saved = inst.time
        first = run(inst, N_STEPS, k0=N_STEPS)
        problems = []
        st = inst.call("SetFMUstate", state)
        inst.time = t_saved
        again = run(inst, N_STEPS, k0=N_STEPS) if st == OK else None
        if st != OK or not _identical(first, again):
            problems.append("after fmi2SetFMUstate the outputs differ" if st == OK
                            else f"fmi2SetFMUstate returned {STATUS_NAMES[st]}")
        what = "restored"
        if info.can_serialize:
            st, blob = inst.serialize(state)
            other = _fresh(info, "state2")
            st2, state2 = other.deserialize(blob) if st == OK else (st, None)
            st3 = other.call("SetFMUstate", state2) if st2 == OK else st2
            other.time = t_saved
            moved = run(other, N_STEPS, k0=N_STEPS) if st3 == OK else None
            if st3 != OK or not _identical(first, moved):
                problems.append("a serialized state in a fresh instance gives other outputs" if st3 == OK
                                else f"serialize/deserialize/set returned {STATUS_NAMES[st3]}")
            what = "restored and serialized into a fresh instance"
        return _result("state-round-trip", problems, f"{what}: bit-identical over {N_STEPS} steps")
    finally:
        inst.free()
        if other is not None:
            other.free()


def check_step_cut(info: FMUInfo) -> CheckResult:
    """For an FMU that claims exact steps: halves and 30 %/70 % cuts give the uncut outputs to its tolerance."""
    claim = info.exact_steps
    if claim is None:
        return CheckResult("step-cut", "skip", f"the FMU claims no exact steps (no <Tool name=\"{ANNOTATION_TOOL}\">"
                                               "<ExactSteps> vendor annotation)")
    results = {}
    for cuts in ((1.0,), (0.5, 0.5), (0.3, 0.7)):
        inst = _fresh(info, "cut", when=True)
        try:
            results[cuts] = run(inst, N_STEPS, cuts=cuts)
        finally:
            inst.free()
    ref = results[(1.0,)]
    scale = np.maximum(np.max(np.abs(ref), axis=0), np.finfo(float).tiny)
    names = [v.name for v in info.of("output", "Real")]
    problems, worst = [], 0.0
    for cuts, y in results.items():
        rel = np.max(np.abs(y - ref), axis=0) / scale
        worst = max(worst, float(np.max(rel, initial=0.0)))
        for name, r in zip(names, rel):
            if not r <= claim.tolerance:
                problems.append(f"cut {'/'.join(f'{c:g}' for c in cuts)}: {name} differs by {r:.3g} of its "
                                f"largest magnitude, claimed {claim.tolerance:g}")
    cond = ", ".join(f"{k} = {v}" for k, v in claim.when.items()) or "as built"
    return _result("step-cut", problems, f"({cond}) cut steps agree to {worst:.2g} relative "
                                         f"(claimed {claim.tolerance:g})")


def check_reset(info: FMUInfo) -> CheckResult:
    """After fmi2Reset and a new initialization, the same run gives bit-identical outputs."""
    inst = _fresh(info, "reset")
    try:
        first = run(inst, N_STEPS)
        st = inst.call("Reset")
        if st != OK:
            return CheckResult("reset", "fail", f"fmi2Reset returned {STATUS_NAMES[st]}")
        inst.time = info.start
        inst.initialize()
        again = run(inst, N_STEPS)
    finally:
        inst.free()
    problems = [] if _identical(first, again) else ["the run after fmi2Reset differs from the first"]
    return _result("reset", problems, f"bit-identical after fmi2Reset over {N_STEPS} steps")


def check_many_instances(info: FMUInfo) -> CheckResult:
    """Ten instances stepped interleaved, each with its own input amplitude, equal each one run alone."""
    if info.once_per_process:
        return CheckResult("many-instances", "skip", "canBeInstantiatedOnlyOncePerProcess is true")
    scales = [1.0 + i / 4 for i in range(N_INSTANCES)]
    insts = [_fresh(info, f"many{i}") for i in range(N_INSTANCES)]
    try:
        rows = [[] for _ in insts]
        for k in range(N_STEPS):
            for i, inst in enumerate(insts):
                rows[i].append(run(inst, 1, scale=scales[i], k0=k)[0])
    finally:
        for inst in insts:
            inst.free()
    problems = []
    for i, s in enumerate(scales):
        alone = _fresh(info, "alone")
        try:
            if not _identical(np.array(rows[i]), run(alone, N_STEPS, scale=s)):
                problems.append(f"instance {i} of {N_INSTANCES} differs from the same run alone")
        finally:
            alone.free()
    return _result("many-instances", problems, f"{N_INSTANCES} interleaved instances equal their runs alone")


# =========================================================================== the FMU Compliance Checker
def find_tool(name: str, explicit: Optional[str] = None) -> Optional[str]:
    """A host binary: ``explicit``, else on PATH, else ``../shared/tools/bin/`` beside a checkout of this project."""
    if explicit:
        return explicit if os.path.isfile(explicit) else None
    found = shutil.which(name)
    if found:
        return found
    sibling = Path(__file__).resolve().parents[3] / "shared" / "tools" / "bin" / name
    return str(sibling) if sibling.is_file() else None


def libpython() -> Optional[str]:
    """This interpreter's shared libpython (what a C host must preload to run a pythonfmu FMU)."""
    name, libdir = sysconfig.get_config_var("LDLIBRARY"), sysconfig.get_config_var("LIBDIR")
    if name and libdir and name.endswith(".so") or (name or "").count(".so."):
        path = Path(libdir) / name
        return str(path) if path.is_file() else None
    return None


def host_environment(info_or_tool: str) -> Dict[str, str]:
    """The environment a C host needs for an FMU made by ``generation_tool`` (libpython for pythonfmu)."""
    env = dict(os.environ)
    if info_or_tool.lower().startswith("pythonfmu"):
        lib = libpython()
        if lib:
            env["LD_PRELOAD"] = lib
    return env


_CHECKER_SUMMARY = re.compile(r"Checker reported:\s*(\d+)\s*Warning\(s\),?\s*(\d+)\s*Error\(s\)", re.I)
_FMU_SUMMARY = re.compile(r"FMU reported:\s*(\d+)\s*warning\(s\) and error\(s\)", re.I)


def run_fmucheck(info: FMUInfo, exe: str, work: Path, input_csv: Optional[Path] = None,
                 stop: Optional[float] = None, step: Optional[float] = None) -> Tuple[int, int, int, str]:
    """Run fmuCheck; ``(exit code, warnings (the checker's plus what the FMU logged), errors, log text)``, -1: no summary."""
    cmd = [exe, "-l", "3", "-e", str(work / "fmucheck.log"), "-o", str(work / "fmucheck_out.csv")]
    if stop is not None:
        cmd += ["-s", repr(stop)]
    if step is not None:
        cmd += ["-h", repr(step), "-n", "0"]
    if input_csv is not None:
        cmd += ["-i", str(input_csv)]
    res = subprocess.run(cmd + [str(info.path)], capture_output=True, text=True, timeout=600,
                         env=host_environment(info.generation_tool), cwd=work)
    log = (work / "fmucheck.log").read_text(errors="replace") if (work / "fmucheck.log").is_file() else ""
    text = res.stdout + res.stderr + log
    m, f = _CHECKER_SUMMARY.search(text), _FMU_SUMMARY.search(text)
    warnings, errors = (int(m.group(1)), int(m.group(2))) if m else (-1, -1)
    if f and int(f.group(1)) and warnings >= 0:  # what the FMU itself logged as a warning or error counts too
        warnings += int(f.group(1))
    return res.returncode, warnings, errors, text


def check_compliance_checker(info: FMUInfo, fmucheck: Optional[str] = None) -> CheckResult:
    """The FMU Compliance Checker, where found: exit 0, 0 warnings and 0 errors."""
    exe = find_tool("fmuCheck", fmucheck)
    if exe is None:
        return CheckResult("compliance-checker", "skip", "fmuCheck not found (give --fmucheck PATH or put it on PATH)")
    with tempfile.TemporaryDirectory(prefix="airsusp_fmucheck_") as tmp:
        code, warnings, errors, text = run_fmucheck(info, exe, Path(tmp))
    preload = " (libpython preloaded)" if "LD_PRELOAD" in host_environment(info.generation_tool) else ""
    if code == 0 and warnings == 0 and errors == 0:
        return CheckResult("compliance-checker", "pass", f"fmuCheck: 0 warnings, 0 errors{preload}")
    tail = " | ".join(line.strip() for line in text.splitlines() if re.search(r"error|warning", line, re.I))[-400:]
    return CheckResult("compliance-checker", "fail", f"fmuCheck exit {code}, {warnings} warning(s), {errors} error(s)"
                       f"{preload}: {tail}", [tail])


# =========================================================================== all of them
CHECKS: Tuple[Tuple[str, Callable[[FMUInfo], CheckResult]], ...] = (
    ("fmpy-validate", check_fmpy_validate),
    ("nan-inputs", check_nan_inputs),
    ("min-max", check_min_max),
    ("state-round-trip", check_state_round_trip),
    ("step-cut", check_step_cut),
    ("reset", check_reset),
    ("many-instances", check_many_instances),
)


def run_checks(path, fmucheck: Optional[str] = None) -> List[CheckResult]:
    """Every check on the FMU at ``path`` (raises :class:`NotAnFMUError` when it is not one)."""
    info = load(path)
    results = [_guarded(name, lambda f=f: f(info)) for name, f in CHECKS]
    results.insert(1, _guarded("compliance-checker", lambda: check_compliance_checker(info, fmucheck)))
    return results


def summary(results: Sequence[CheckResult]) -> str:
    n = {s: sum(r.status == s for r in results) for s in ("pass", "fail", "skip")}
    return f"{n['pass']} passed, {n['fail']} failed, {n['skip']} skipped"


def as_json(path, results: Sequence[CheckResult]) -> Dict[str, object]:
    return {"fmu": str(path), "passed": not any(r.status == "fail" for r in results),
            "summary": summary(results), "checks": [asdict(r) for r in results]}
