"""Build the native kind of every FMU: the same model in C, for hosts without Python.

One source of truth for the interface: the modelDescription and the C tables of
variables, rules and rule texts (``airsusp_interface.c``) are generated from the
Python slave of the same name (its variable specs, from the physics dataclasses'
field metadata) and from the rule table (``physics.rules``, each rule's
``c_test``). The modelDescription is the slave's own ``to_xml`` with the same
options the pythonfmu build uses, so only the GUID, the generation tool and the
binaries differ between the two kinds.

Each FMU holds ``binaries/linux64/<name>.so`` (gcc or ``$CC``),
``binaries/win64/<name>.dll`` (MinGW-w64's ``x86_64-w64-mingw32-gcc``, when
installed) and the C sources in ``sources/``, listed in the modelDescription, so
a host on another platform can compile it (``fmpy.build.build_platform_binary``).
``sources/`` is flat (FMI 2.0 gives a host one include folder, ``sources/``): the model
(``fmu_src/model``), the FMI layer (``fmu_src/fmi2``), the headers (``fmu_src/include``)
and the two generated files side by side: ``airsusp_physics.h`` (the constants, output
orders and parameter struct of :mod:`airsusp_fmu.physics`, :mod:`.physics_header`) and the
FMU's ``airsusp_interface.c`` (``airsusp_this_fmu``, declared in ``airsusp_interface.h``). The FMI layer
reads the FMU only through ``airsusp_this_fmu``, so the build compiles it once, with the model (one
translation unit, :data:`MODEL_UNIT`), for all FMUs, and per FMU only ``airsusp_interface.c``.
"""
from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
import warnings
import zipfile
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence, Tuple
from xml.dom import minidom
from xml.etree import ElementTree as ET

from . import fmu_docs, model_exchange, physics_header
from .common import (FMU_NAMES, STAMP, BuildError, build_each, files_hash, fmu_source_dir, include_dir, load_slave,
                     physics_dir, read_stamp, slave_dir, stage)
from .native_sources import (FMI_LAYER, FMI_LAYER_PARTS, GENERATED_SOURCE, INTERFACE_HEADER, MODEL_SOURCES,  # noqa: F401
                             SOURCE_FILES, build_command)
from .objects import object_cache, object_key, touch

#: the native FMUs live in this subfolder of the build folder, under the same names
from ..catalog import fmu_path  # noqa: E402
#: the headers from ``fmu_src/include`` in every native FMU's ``sources/``: the model's, the serialized
#: state's, the interface's, the state machine and the FMI 2.0 standard headers (2-clause BSD, Modelica
#: Association)
MODEL_HEADERS = ("airsusp_model.h", "airsusp_state.h", INTERFACE_HEADER)
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
STATE_MACHINE_HEADER = "fmi2_state_machine.h"
#: the messages of a misused call, the same in both kinds (the status layer includes it too)
MESSAGES_HEADER = "fmi2_messages.h"
#: the one translation unit the build compiles the model from (:func:`model_unit`): every source of
#: ``fmu_src/model`` included in order, so the compiler can inline the components' small functions into the
#: nonlinear right-hand side and the integrator's stages (docs/engine.md: Speed); a host compiling ``sources/``
#: compiles them one by one, to the same numbers
MODEL_UNIT = "airsusp_model_unit.c"
#: the warnings every compiler must be silent under
WARNINGS = ("-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror")
#: the options the pythonfmu build declares (build.build_one): the native twin declares the same
CAPABILITIES = dict(needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                    canHandleVariableCommunicationStepSize=True, canInterpolateInputs=False)
WIN64_CC = "x86_64-w64-mingw32-gcc"
#: the compiler each platform's binary needs, and where a user gets it, for the left-out-binary warning
CC_SOURCE = {"linux64": "gcc or $CC on Linux (Debian package gcc)",
             "win64": f"{WIN64_CC}, MinGW-w64 (Debian package gcc-mingw-w64-x86-64)"}


class MissingPlatformWarning(UserWarning):
    """A native FMU is built without one platform's binary, for want of its compiler (the FMU stays valid:
    a host on that platform can compile it from ``sources/``)."""


def native_path(fmu_dir: Path, name: str) -> Path:
    """Where the native FMU of ``name`` is for a build folder ``fmu_dir``: ``fmu_dir/native/<name>.fmu``."""
    return fmu_path(fmu_dir, name, "native")


def model_dir() -> Path:
    """``fmu_src/model``: the C physics, module by module as ``airsusp_fmu/physics``."""
    return fmu_source_dir() / "model"


def fmi2_dir() -> Path:
    """``fmu_src/fmi2``: the native FMI 2.0 co-simulation layer."""
    return fmu_source_dir() / "fmi2"


def source_path(name: str) -> Path:
    """Where the C source or header ``name`` of a native FMU's ``sources/`` lives in ``fmu_src``."""
    if name == FMI_LAYER or name in FMI_LAYER_PARTS:
        return fmi2_dir() / name
    if name in MODEL_SOURCES:
        return model_dir() / name
    return include_dir() / name


def source_hash() -> str:
    """SHA-256 of everything a native FMU is made from: C sources, headers, slaves, physics."""
    return files_hash([*model_dir().glob("*.[ch]"), *fmi2_dir().glob("*.[ch]"), *include_dir().glob("*.h"),
                       *slave_dir().glob("*.py"), *physics_dir().glob("*.py"), Path(__file__),
                       Path(physics_header.__file__), Path(model_exchange.__file__), *fmu_docs.SOURCES])


def is_current(fmu: Path) -> bool:
    """True when the native ``fmu`` was built from the present sources (its stamp matches :func:`source_hash`)."""
    stamp = read_stamp(fmu)
    return stamp is not None and stamp.get("kind") == "native" and stamp.get("source_hash") == source_hash()


# ---------------------------------------------------------------------- interface from the slave
def model_description(slave, guid: str) -> bytes:
    """The slave's modelDescription.xml with a new GUID, this generation tool and ``<SourceFiles>``, and the
    Model Exchange interface of the same model (:mod:`.model_exchange`)."""
    from .. import __version__
    root = slave.to_xml({k: v for k, v in CAPABILITIES.items()})
    root.set("guid", guid)
    root.set("generationTool", f"airsusp-fmu {__version__} native (C99)")
    cs = root.find("CoSimulation")
    files = ET.SubElement(cs, "SourceFiles")
    for f in SOURCE_FILES:
        ET.SubElement(files, "File", {"name": f})
    model_exchange.add_to_model_description(root, slave, SOURCE_FILES)
    text = minidom.parseString(ET.tostring(root, encoding="unicode")).toprettyxml(indent="\t", encoding="UTF-8")
    return text


def _design_and_kind(slave):
    """The C model's design and assembly for a slave (a BuildError for a model C does not have yet)."""
    physics = sys.modules[type(slave).__module__].physics
    designs = {physics.BPRParams: "AIRSUSP_BPR", physics.FAVParams: "AIRSUSP_FAV",
               physics.PassiveParams: "AIRSUSP_PASSIVE", physics.BPRParams2: "AIRSUSP_BPR",
               physics.FAVParams2: "AIRSUSP_FAV", physics.PassiveParams2: "AIRSUSP_PASSIVE",
               physics.SprungBodyParams: "AIRSUSP_BODY"}
    kinds = {physics.QuarterCar: "AIRSUSP_QUARTER_CAR", physics.Strut: "AIRSUSP_STRUT",
             physics.PassiveQuarterCar: "AIRSUSP_PASSIVE_QUARTER_CAR", physics.QuarterCar2: "AIRSUSP_QUARTER_CAR2",
             physics.SprungBody: "AIRSUSP_SPRUNG_BODY"}
    if slave.params_cls not in designs or slave.assembly not in kinds:
        raise BuildError(f"{slave.modelName}: the C model has no {slave.assembly.__name__} of "
                         f"{slave.params_cls.__name__} (fmu_src/model/assemblies.c needs it first)")
    return physics, designs[slave.params_cls], kinds[slave.assembly]


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_value(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


#: the printf conversion of each field of the slave's VR_MESSAGES
_VR_CONVERSIONS = {"vr": "%u", "last": "%d"}


def _vr_message_fields(slave) -> Dict[str, str]:
    """The C formats of the slave's messages about value references a call cannot use (``VR_MESSAGES``), as
    ``{airsusp_interface field: C string}``."""
    fields = {}
    for key, (text, names) in sys.modules[type(slave).__module__].base.VR_MESSAGES.items():
        if tuple(re.findall(r"\{(\w+)\}", text)) != tuple(names):
            raise BuildError(f"VR_MESSAGES[{key!r}] = {text!r} does not have the fields {names} in that order")
        c_format = re.sub(r"\{(\w+)\}", lambda m: _VR_CONVERSIONS.get(m.group(1), "%s"), text.replace("%", "%%"))
        fields[f"vr_{key}"] = _c_string(c_format)
    return fields


def _output_range_lines(physics, slave, out_names: Sequence[str]) -> Tuple[List[str], Dict[str, str]]:
    """The C tables of the outputs' declared ranges and the excursion warning (``physics.outputs``): (the tables,
    ``{airsusp_interface field: C value}``)."""
    ranges = physics.outputs
    fields = re.findall(r"\{(\w+)\}", ranges.EXCURSION_FORMAT)
    if tuple(fields) != ranges.EXCURSION_FIELDS:
        raise BuildError(f"physics.outputs.EXCURSION_FORMAT has the fields {fields}; the native FMUs pass "
                         f"{list(ranges.EXCURSION_FIELDS)} in that order")
    c_format = re.sub(r"\{\w+\}", "%s", ranges.EXCURSION_FORMAT.replace("%", "%%"))
    units = [slave.specs[n].unit if n in slave.specs else "" for n in out_names]
    lo = [ranges.declared_range(n)[0] for n in out_names]
    hi = [ranges.declared_range(n)[1] for n in out_names]
    lines = [
        "/* by output index: does it declare a range, its min and max, the range as a message states it */",
        "static const int OUTPUT_RANGED[] = {"
        + ", ".join("1" if ranges.declared_range(n) != (None, None) else "0" for n in out_names) + "};",
        "static const double OUTPUT_MIN[] = {" + ", ".join("-HUGE_VAL" if v is None else repr(float(v))
                                                            for v in lo) + "};",
        "static const double OUTPUT_MAX[] = {" + ", ".join("HUGE_VAL" if v is None else repr(float(v))
                                                            for v in hi) + "};",
        "static const char *const OUTPUT_UNITS[] = {" + ", ".join(map(_c_string, units)) + "};",
        "static const char *const OUTPUT_RANGE_TEXT[] = {"
        + ", ".join(_c_string(ranges.range_text(n, u)) for n, u in zip(out_names, units)) + "};", ""]
    return lines, {"output_ranged": "OUTPUT_RANGED", "output_min": "OUTPUT_MIN", "output_max": "OUTPUT_MAX",
                   "output_units": "OUTPUT_UNITS", "output_range_text": "OUTPUT_RANGE_TEXT",
                   "excursion_format": _c_string(c_format),
                   "reason_linearized": _c_string(ranges.REASON_LINEARIZED),
                   "reason_nonlinear": _c_string(ranges.REASON_NONLINEAR)}


def max_variables() -> int:
    """The room the FMI layer has for an FMU's variables: ``AIRSUSP_MAX_VARIABLES`` of ``airsusp_interface.h``."""
    return int(re.search(r"^#define AIRSUSP_MAX_VARIABLES (\d+)", (include_dir() / INTERFACE_HEADER).read_text(),
                         re.M).group(1))


def _variable_rows(slave, specs, rule_index: Dict[str, int], inputs: Sequence[str], out_names: Sequence[str]
                   ) -> List[str]:
    """The rows of the variable table, by value reference, of the slave's own variables."""
    field_names = {f.name for f in dataclasses.fields(slave.params_cls)}
    rows = []
    for s in specs:
        vtype = {"Real": "VAR_REAL", "Integer": "VAR_INTEGER", "Boolean": "VAR_BOOLEAN"}[s.kind]
        caus = {"parameter": "CAUSALITY_PARAMETER", "input": "CAUSALITY_INPUT", "output": "CAUSALITY_OUTPUT"}[s.causality]
        rule = rule_index.get(s.rule, -1) if s.causality == "parameter" else -1
        offset = f"offsetof(airsusp_params, {s.name})" if s.causality == "parameter" else "0"
        index = inputs.index(s.name) if s.causality == "input" else (
            out_names.index(s.name) if s.causality == "output" else 0)
        unit = s.unit if s.kind == "Real" else ""
        rows.append(f"    {{{_c_string(s.name)}, {vtype}, {caus}, {_c_string(unit)}, {rule}, {offset}, {index}, "
                    f"{int(s.name in field_names)}}},")
    return rows


def interface_source(slave, guid: str) -> str:
    """``airsusp_interface.c`` of one FMU: ``airsusp_this_fmu``, its identity, rules, variables and default
    parameters (the fields of ``airsusp_interface``, ``fmu_src/include/airsusp_interface.h``)."""
    physics, design, kind = _design_and_kind(slave)
    rules = sys.modules[type(slave).__module__].physics.rules.RULES
    specs = list(slave.specs.values())
    used = sorted({s.rule for s in specs if s.rule is not None and s.causality == "parameter"})
    rule_index = {r: i for i, r in enumerate(used)}
    missing = [r for r in used if not rules[r].c_test]
    if missing:
        raise BuildError(f"rule(s) {missing} have no c_test: the native FMUs cannot check them")
    defaults = slave.params_cls()
    out_names = list(slave.assembly(defaults).outputs(0.0, 0.0))
    inputs = [n for n, _, _ in slave.inputs]
    me_head, me_rows, me_fields = model_exchange.interface_lines(slave, len(specs))
    n_variables, room = len(specs) + len(me_rows), max_variables()
    if n_variables > room:
        raise BuildError(f"{slave.modelName} has {n_variables} variables; the FMI layer has room for "
                         f"{room} (AIRSUSP_MAX_VARIABLES in {INTERFACE_HEADER})")
    range_lines, range_fields = _output_range_lines(physics, slave, out_names)
    values = {f.name: getattr(defaults, f.name) for f in dataclasses.fields(slave.params_cls)}
    values.update({s.name: s.start for s in specs if s.causality == "parameter"})
    fields = {"model_identifier": _c_string(slave.modelName), "guid": _c_string(guid), "design": design,
              "kind": kind, "rule_text": "RULE_TEXT", "rule_holds": "rule_holds", "input_names": "INPUT_NAMES",
              "n_output_names": str(len(out_names)), "output_names": "OUTPUT_NAMES", **range_fields,
              **_vr_message_fields(slave), **me_fields, "n_variables": str(n_variables),
              "variables": "VARIABLES", "default_params": "default_params"}
    return "\n".join([
        f"/* Generated by airsusp_fmu.export.native from the {slave.modelName} slave and the rule table: do not edit. */",
        "#include <math.h>", "#include <stddef.h>", "", '#include "airsusp_interface.h"', "",
        "static const char *const RULE_TEXT[] = {",
        *([f"    {_c_string(rules[r].text)}, /* {r} */" for r in used] or ['    ""']), "};",
        "static int rule_holds(int rule, double v, const airsusp_params *p) {",
        "    (void)v;", "    (void)p;", "    switch (rule) {",
        *[f"    case {i}: return {rules[r].c_test};" for r, i in rule_index.items()],
        "    default: return 1;", "    }", "}", "",
        f"static const char *const INPUT_NAMES[2] = {{{_c_string(inputs[0])}, {_c_string(inputs[1])}}};",
        "static const char *const OUTPUT_NAMES[] = {" + ", ".join(map(_c_string, out_names)) + "};", "",
        *range_lines, *me_head,
        "/* by value reference: name, type, causality, unit, rule, parameter offset, input/output or state index,",
        "   design field; the Model Exchange states and derivatives last */",
        "static const variable VARIABLES[] = {", *_variable_rows(slave, specs, rule_index, inputs, out_names),
        *me_rows, "};", "",
        "/* the start values, and the defaults of the design's fields the FMU does not declare */",
        "static void default_params(airsusp_params *p) {", *[f"    p->{n} = {_c_value(v)};" for n, v in values.items()],
        "}", "", "const airsusp_interface airsusp_this_fmu = {",
        *[f"    .{name} = {value}," for name, value in fields.items()], "};", ""])


# ---------------------------------------------------------------------- compile and pack
def write_sources(slave, guid: str, dest: Path) -> Path:
    """Lay out ``sources/`` of one FMU in ``dest``: the C model, the FMI layer, the headers."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    for f in (*MODEL_SOURCES, *FMI_LAYER_PARTS, *MODEL_HEADERS, STATE_MACHINE_HEADER, MESSAGES_HEADER, *FMI_HEADERS):
        shutil.copy2(source_path(f), dest / f)
    physics_header.write_physics_header(dest)
    (dest / GENERATED_SOURCE).write_text(interface_source(slave, guid))
    return dest


def compilers() -> Dict[str, Optional[str]]:
    """The compiler of each platform found on this machine (None when absent)."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    return {"linux64": cc if sys.platform.startswith("linux") else None, "win64": shutil.which(WIN64_CC)}


def _is_linux(platform: str) -> bool:
    """Is ``platform`` (an FMI 2.0 folder, ``linux64``, or an FMI 3.0 tuple, ``aarch64-linux``) a Linux one?"""
    return platform == "linux64" or platform.endswith("-linux")


def _platform_flags(platform: str) -> List[str]:
    return ["-fPIC", "-fvisibility=hidden"] if _is_linux(platform) else []


def run_all(cmds: Sequence[List[str]], what: str) -> None:
    """Run compiler commands side by side; any failure or warning is a BuildError."""
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for c in cmds]
    problems = []
    for cmd, proc in zip(cmds, procs):
        _, err = proc.communicate()
        if proc.returncode != 0 or err.strip():
            problems.append(f"{' '.join(cmd)}\n{err}")
    if problems:
        raise BuildError(f"compiling {what} failed or warned:\n" + "\n".join(problems))


def compile_model_objects(ccs: Dict[str, Optional[str]], work: Path, layer: Optional[Path] = None
                          ) -> Dict[str, List[Path]]:
    """The object files every FMU shares, for every platform with a compiler: the model's and the FMI ``layer``'s
    (``fmu_src/fmi2/fmi2_cs.c`` unless another is given: it knows no FMU, :data:`INTERFACE_HEADER`).

    An object whose :func:`.objects.object_key` an earlier build compiled is taken from
    :func:`.objects.object_cache` (so the FMI 2.0 and FMI 3.0 builds compile the model once); the others are
    compiled side by side, each into a temporary file renamed into place (two builds at once never read a
    half-written object)."""
    layer = Path(layer) if layer is not None else source_path(FMI_LAYER)
    generated = physics_header.write_physics_header(Path(work) / "generated").parent
    include_dirs = [include_dir(), generated, fmi2_dir(), model_dir()]
    cache = object_cache()
    jobs, objects = [], {}
    for platform, cc in ccs.items():
        if cc is None:
            continue
        options = [*WARNINGS, "-O2", *_platform_flags(platform)]
        folder = cache or Path(work) / f"objects-{platform}"
        folder.mkdir(parents=True, exist_ok=True)
        objects[platform] = []
        for src in (model_unit(generated), layer):
            obj = folder / f"{object_key(cc, options, src, include_dirs)[:32]}-{src.stem}.o"
            objects[platform].append(obj)
            if cache is not None and obj.is_file():
                touch(obj)
                continue
            cmd = [cc, *options, *(a for d in include_dirs for a in ("-I", str(d))), "-c", str(src)]
            jobs.append((cmd, obj))
    _compile_into(jobs, "the native model and FMI layer")
    return objects


def model_unit(folder: Path) -> Path:
    """Write :data:`MODEL_UNIT` into ``folder``: the model's sources (:data:`MODEL_SOURCES` but the FMI layer) as
    one translation unit, each included in order."""
    lines = [f"/* {MODEL_UNIT}: the native model as one translation unit (airsusp_fmu/export/native.py) */"]
    lines += [f'#include "{f}"' for f in MODEL_SOURCES if f != FMI_LAYER]
    path = Path(folder) / MODEL_UNIT
    path.write_text("\n".join(lines) + "\n")
    return path


def _compile_into(jobs: Sequence[Tuple[List[str], Path]], what: str) -> None:
    """Run each compile command with ``-o`` a temporary file beside its object, then rename it into place."""
    temps = [obj.with_name(f".{obj.stem}-{uuid.uuid4().hex}.o") for _, obj in jobs]
    try:
        run_all([cmd + ["-o", str(tmp)] for (cmd, _), tmp in zip(jobs, temps)], what)
        for (_, obj), tmp in zip(jobs, temps):
            os.replace(tmp, obj)
    finally:
        for tmp in temps:
            if tmp.exists():
                tmp.unlink()


def link_command(sources: Path, out: Path, platform: str, cc: str, objects: Optional[Sequence[Path]]) -> List[str]:
    """The command that compiles the FMU's interface in ``sources`` (:data:`GENERATED_SOURCE`) and links it with
    the shared ``objects`` (the model's and the FMI layer's) into the shared library ``out``; with no objects,
    it compiles all of :data:`SOURCE_FILES` from ``sources``."""
    cmd = [cc, *WARNINGS, "-O2", "-shared", *_platform_flags(platform), "-I", str(sources)]
    if not _is_linux(platform):
        cmd.append("-static-libgcc")
    if objects is None:
        files = [str(sources / f) for f in SOURCE_FILES]
    else:
        files = [str(sources / GENERATED_SOURCE), *map(str, objects)]
    return cmd + ["-o", str(out), *files, "-lm"]


def build_native_one(name: str, out: Path, staged: Path, work: Path, ccs: Dict[str, Optional[str]],
                     objects: Optional[Dict[str, List[Path]]] = None) -> Path:
    """Build ``out/<name>.fmu``, the native twin of the pythonfmu FMU ``name``."""
    from .. import __version__
    slave = load_slave(name, staged, "native-build")
    guid = "{" + str(uuid.uuid4()) + "}"
    src = write_sources(slave, guid, work / name / "sources")
    binaries, cmds = {}, []
    for platform, cc in ccs.items():
        if cc is None:
            continue
        binaries[platform] = work / name / f"{name}{'.so' if platform == 'linux64' else '.dll'}"
        cmds.append(link_command(src, binaries[platform], platform, cc, (objects or {}).get(platform)))
    run_all(cmds, f"the native FMU {name}")
    if not binaries:
        raise BuildError("no C compiler found for any platform (gcc or $CC, x86_64-w64-mingw32-gcc)")
    fmu = Path(out) / f"{name}.fmu"
    tmp = fmu.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", model_description(slave, guid))
        for entry, data in fmu_docs.fmu_files(slave, "native").items():  # the page and the icon
            z.writestr(entry, data)
        for platform, path in binaries.items():
            z.write(path, f"binaries/{platform}/{path.name}")
        for f in sorted(src.iterdir()):
            z.write(f, f"sources/{f.name}")
        z.writestr(STAMP, json.dumps({"kind": "native", "source_hash": source_hash(), "package_version": __version__,
                                      "platforms": sorted(binaries)}))
    tmp.replace(fmu)
    return fmu


def build_native(out: Path, names: Iterable[str] = FMU_NAMES, check: bool = True, quiet: bool = False
                 ) -> Dict[str, Path]:
    """Build the native FMUs into ``out`` (normally ``<build folder>/native``) and validate each with fmpy.

    Returns
    -------
    dict
        model identifier -> path of the native ``.fmu``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ccs = compilers()
    with tempfile.TemporaryDirectory(prefix="airsusp_native_") as tmp:
        tmp = Path(tmp)
        staged = stage(tmp / "stage")
        objects = compile_model_objects(ccs, tmp / "work")
        built = build_each(names, lambda name: build_native_one(name, out, staged, tmp / "work", ccs, objects),
                           check, quiet, " (native)")
    for text in left_out(ccs):
        warnings.warn(text, MissingPlatformWarning, stacklevel=2)
        if not quiet:
            print(f"note: {text}")
    return built


def left_out(ccs: Dict[str, Optional[str]]) -> List[str]:
    """One sentence for each platform whose binary a build with the compilers ``ccs`` leaves out, and why."""
    return [f"the native FMUs have no {platform} binary: {CC_SOURCE[platform]} not found; they remain valid "
            f"FMUs for {', '.join(p for p, c in ccs.items() if c)} and carry their C sources for other platforms"
            for platform, cc in ccs.items() if cc is None and any(ccs.values())]
