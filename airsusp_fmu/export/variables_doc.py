"""``docs/variables.md`` and the README's table of FMUs, generated from the FMUs' variable specs.

The rows are :func:`airsusp_fmu.export.fmu_docs.variable_rows`, the same rows the
build writes into every FMU's ``documentation/index.html``, read from the slaves
whose ``to_xml`` is the modelDescription: the page cannot say something the FMUs
do not declare. ``tests/test_variables_doc.py`` fails when the committed page or
the README's table is not what this module makes today.

Regenerate both after a change to an FMU's interface::

    python -m airsusp_fmu.export.variables_doc docs/variables.md --readme README.md
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from ..catalog import ALL_NAMES, BODY_NAMES, FMU_KINDS
from . import fmu_docs

#: the columns of each FMU's table: the documentation page's, with the display unit after the unit
COLUMNS = ("name", "causality", "type", "unit", "display", "start", "min", "max", "rule", "description")
#: how a kind is called in the tables
KIND_LABELS = {"python": "pythonfmu", "native": "native"}
#: the command that writes the page and the README's table (quoted in the page and in the test's messages)
COMMAND = "python -m airsusp_fmu.export.variables_doc docs/variables.md --readme README.md"


def load_slaves(names: Sequence[str] = ALL_NAMES, staged: Optional[Path] = None) -> List[object]:
    """One slave instance per FMU name, from ``staged`` FMU resources (staged afresh when None)."""
    from .common import load_slave, stage
    if staged is not None:
        return [load_slave(n, Path(staged)) for n in names]
    with tempfile.TemporaryDirectory(prefix="airsusp_vardoc_") as tmp:
        folder = stage(Path(tmp) / "stage")
        return [load_slave(n, folder) for n in names]


def _cell(text: str) -> str:
    """A Markdown table cell: pipes escaped, code spans for nothing else."""
    return text.replace("|", "\\|")


def anchor(name: str) -> str:
    """The anchor a code host gives the heading ``## name`` (lower case; the names are identifiers)."""
    return name.lower()


def _names(slave, causality: str) -> List[str]:
    return [s.name for s in slave.specs.values() if s.causality == causality]


def _rows(slave) -> List[Dict[str, str]]:
    rows = fmu_docs.variable_rows(slave)
    for row in rows:
        spec = slave.specs[row["name"]]
        row["display"] = (spec.display or "") if spec.kind == "Real" else ""
        row["name"] = f"`{row['name']}`"
        suffix = f" (rule: {row['rule']})"        # the rule column says it; the modelDescription repeats it
        if row["description"].endswith(suffix):
            row["description"] = row["description"][:-len(suffix)]
    return rows


def fmu_section(slave) -> str:
    """The Markdown section of one FMU: its description and every variable in value-reference order."""
    name = slave.modelName
    head = "| " + " | ".join(COLUMNS) + " |\n|" + "---|" * len(COLUMNS) + "\n"
    body = "".join("| " + " | ".join(_cell(r[c]) for c in COLUMNS) + " |\n" for r in _rows(slave))
    note = " Built on request (`--only " + name + "`)." if name in BODY_NAMES else ""
    return f"## {name}\n\n{slave.model_description}.{note}\n\n{head}{body}"


def variables_markdown(slaves: Sequence[object]) -> str:
    """The whole of ``docs/variables.md`` for ``slaves`` (in catalog order)."""
    index = ", ".join(f"[{s.modelName}](#{anchor(s.modelName)})" for s in slaves)
    kinds = " and ".join(KIND_LABELS[k] for k in FMU_KINDS)
    intro = (
        "# FMU variables\n\n"
        f"<!-- Generated: `{COMMAND}`. Do not edit by hand; tests/test_variables_doc.py fails when it is stale. -->\n\n"
        f"Every variable of every FMU, as its modelDescription and its `documentation/index.html` declare it "
        f"(both kinds, {kinds}, declare the same variables). Generated from the FMUs' variable specs (the "
        "physics dataclasses' field metadata and the rule table) by "
        f"`{COMMAND}`.\n\n"
        "Units are SI; `display` is the display unit a host may show (the modelDescription's "
        "UnitDefinitions give its factor and offset). `start` is the default; an empty start is computed at "
        "initialization. Parameters are `fixed`: set them before `fmi2ExitInitializationMode`. A value "
        "outside `min`/`max` or its rule is refused with fmi2Error and a message naming the variable, its "
        "value, its unit and the rule. `min` and `max` are closed bounds (FMI declares no other kind); a rule "
        "with an open bound refuses the bound itself: `M` = 0 equals `M`'s min but breaks its rule, finite "
        "and > 0 (so do `gamma` = 1 and `b` = 1).\n\n"
        f"FMUs: {index}.\n\n")
    return intro + "\n".join(fmu_section(s) for s in slaves)


def fmu_table(slaves: Sequence[object], link: str = "docs/variables.md") -> str:
    """The README's table of FMUs: name (linked to its section of ``link``), kinds, inputs, outputs."""
    kinds = ", ".join(KIND_LABELS[k] for k in FMU_KINDS)
    lines = ["| FMU | kinds | inputs | outputs |", "|---|---|---|---|"]
    for s in slaves:
        ins, outs = (", ".join(f"`{n}`" for n in _names(s, c)) for c in ("input", "output"))
        built = f"{kinds} (on request)" if s.modelName in BODY_NAMES else kinds
        lines.append(f"| [{s.modelName}]({link}#{anchor(s.modelName)}) | {built} | {ins} | {outs} |")
    return "\n".join(lines) + "\n"


#: the markers around the README's table of FMUs
TABLE_START, TABLE_END = "<!-- fmu-table -->\n", "<!-- /fmu-table -->"


def with_table(readme: str, table: str) -> str:
    """``readme`` with the text between its table markers replaced by ``table``."""
    start, end = readme.find(TABLE_START), readme.find(TABLE_END)
    if start < 0 or end < start:
        raise ValueError(f"the README has no {TABLE_START.strip()} ... {TABLE_END} block to put the table in")
    return readme[:start + len(TABLE_START)] + table + readme[end:]


def _write(path: str, text: str) -> None:
    """Write ``text`` to ``path`` (``-``: stdout) through a temporary file in the same folder."""
    if path == "-":
        sys.stdout.write(text)
        return
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m airsusp_fmu.export.variables_doc [--table] PATH [--readme README]``."""
    ap = argparse.ArgumentParser(prog="python -m airsusp_fmu.export.variables_doc",
                                 description="Write docs/variables.md (or, with --table, the README's table of "
                                             "FMUs) from the FMUs' variable specs. PATH '-' is stdout.")
    ap.add_argument("path", metavar="PATH", help="where to write (e.g. docs/variables.md; - for stdout)")
    ap.add_argument("--table", action="store_true", help="write the README's table of FMUs instead of the page")
    ap.add_argument("--readme", metavar="README", default=None,
                    help="also put the table of FMUs between the markers of this README (e.g. README.md)")
    args = ap.parse_args(argv)
    if args.path != "-" and not Path(args.path).parent.is_dir():
        ap.error(f"PATH = {args.path}: its folder does not exist")
    readme = None
    if args.readme is not None:
        try:
            readme = Path(args.readme).read_text(encoding="utf-8")
            with_table(readme, "")
        except (OSError, ValueError) as exc:
            ap.error(f"--readme {args.readme}: {exc}")
    slaves = load_slaves()
    _write(args.path, fmu_table(slaves) if args.table else variables_markdown(slaves))
    if readme is not None:
        _write(args.readme, with_table(readme, fmu_table(slaves)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
