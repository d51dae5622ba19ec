"""The C files of a native FMU: which are translation units and which are parts included into one, and the
command that compiles an unzipped FMU's ``sources/`` by hand (the FMU's documentation page gives it)."""
from __future__ import annotations

__all__ = ["MODEL_SOURCES", "INTERFACE_HEADER", "GENERATED_SOURCE", "SOURCE_FILES", "FMI_LAYER", "FMI_LAYER_PARTS",
           "build_command"]

#: the C sources of every native FMU, compiled in this order: the model (``fmu_src/model``), then the
#: FMI layer (``fmu_src/fmi2``, :data:`FMI_LAYER`)
MODEL_SOURCES = ("errors.c", "components.c", "linalg.c", "integrators.c", "params.c", "table1.c",
                 "architectures.c", "assemblies.c", "body.c", "exchange.c", "fmi2_cs.c")
#: the interface of each FMU as the FMI layer reads it: the header (``fmu_src/include``) and the source the
#: build generates for each FMU
INTERFACE_HEADER = "airsusp_interface.h"
GENERATED_SOURCE = "airsusp_interface.c"
#: the C files a host compiles into a native FMU (its ``<SourceFiles>``): the model, the FMI layer and the
#: FMU's generated interface
SOURCE_FILES = (*MODEL_SOURCES, GENERATED_SOURCE)
FMI_LAYER = "fmi2_cs.c"  # the FMI layer, compiled once for every FMU (it reads the FMU's airsusp_this_fmu)
#: the parts of the FMI layer that ``fmi2_cs.c`` includes: its values, its get and set calls, its FMU state and
#: the Model Exchange half (one translation unit shares the instance and the generated tables), so they are in
#: ``sources/`` but not ``<SourceFiles>`` entries
FMI_LAYER_PARTS = ("fmi2_values.c", "fmi2_get_set.c", "fmi2_fmu_state.c", "fmi2_me.c")


def build_command(name: str) -> str:
    """The command that compiles the ``sources/`` of the unzipped native FMU ``name`` by hand (POSIX ``cc``):
    exactly the translation units of :data:`SOURCE_FILES`, the ``<SourceFiles>`` list, because the FMI
    layer's parts (:data:`FMI_LAYER_PARTS`) are ``.c`` files in ``sources/`` that compile only inside
    ``fmi2_cs.c`` (``sources/*.c`` would compile them alone too)."""
    files = " ".join(f"sources/{f}" for f in SOURCE_FILES)
    return f"cc -std=c99 -O2 -shared -fPIC -I sources -o {name}.so {files} -lm"
