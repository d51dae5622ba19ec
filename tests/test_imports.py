"""The package's structure, read with ast: layers import downward only, no import cycle, no private name imported
across modules, small functions and modules, a short top level."""
from __future__ import annotations

import ast
from pathlib import Path
from typing import Dict, List, Set, Tuple

import pytest

pytestmark = pytest.mark.closed_form

PACKAGE = Path(__file__).resolve().parents[1] / "airsusp_fmu"
#: the pythonfmu kind's Python sources (the slave base, the variables, one script per FMU): held to the same sizes
SLAVES = PACKAGE.parent / "fmu_src" / "pythonfmu"
#: longest function, in lines (its docstring aside)
MAX_LINES = 60
#: longest module, in lines, outside declarative tables and numerical kernels
MAX_MODULE_LINES = 500
#: modules that are declarative tables or numerical kernels, exempt from MAX_MODULE_LINES
TABLES_AND_KERNELS: Set[str] = set()
#: at most this many modules at the package's top level besides __init__
MAX_TOP_LEVEL = 6

#: the layers, bottom first; a unit is a subpackage or a top-level module. A unit may import its own layer's
#: units where LAYER_EDGES lists the pair, and any unit of a lower layer; never one of a higher layer.
LAYERS = (
    ("physics", "closed_forms", "catalog", "design"),   # the equations and the FMUs' names: no FMU needed
    ("export",),                                        # building FMUs (pythonfmu and native)
    ("host",),                                          # driving one FMU (builds a named one on demand)
    ("sweeps", "compliance"),                           # measuring; checking any FMU
    ("ride", "thermal"),                                # ride comfort (runs its roads through the sweeps' executor);
                                                        # the heat in the chambers on a drive
    ("paper", "demo"),                                  # the paper's figures, the demo
    ("cli",),                                           # the command line
)
#: the imports allowed inside one layer, (importer, imported)
LAYER_EDGES = {("closed_forms", "physics"), ("design", "physics"), ("design", "closed_forms"), ("demo", "paper")}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> Dict[str, ast.Module]:
    return {_module_name(p): ast.parse(p.read_text(), str(p)) for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(module: str, node: ast.ImportFrom, is_package: bool) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(modules: Dict[str, ast.Module]) -> List[Tuple[str, str, str, int]]:
    """(importer, imported module, imported name or "", line), every import anywhere in a module (lazy ones too)."""
    found = []
    for name, tree in modules.items():
        is_package = (PACKAGE.parent / Path(*name.split("."))).is_dir()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                found += [(name, a.name, "", node.lineno) for a in node.names if a.name.startswith("airsusp_fmu")]
            elif isinstance(node, ast.ImportFrom):
                target = _resolve(name, node, is_package)
                if target.startswith("airsusp_fmu"):
                    for a in node.names:
                        sub = f"{target}.{a.name}"
                        found.append((name, sub if sub in modules else target, a.name, node.lineno))
    return found


def _cycle(graph: Dict[str, Set[str]]) -> List[str]:
    """One import cycle as a list of modules, or [] (depth-first search)."""
    state: Dict[str, int] = {}
    stack: List[str] = []

    def visit(n: str) -> List[str]:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if state.get(m) is None:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return []
    for n in sorted(graph):
        if state.get(n) is None:
            found = visit(n)
            if found:
                return found
    return []


def test_no_import_cycle():
    modules = _modules()
    graph: Dict[str, Set[str]] = {}
    for importer, target, _, _ in _imports(modules):
        # a package's __init__ importing its own submodules is not a cycle of the code that uses them
        if target in modules and target != importer and not target.startswith(importer + "."):
            graph.setdefault(importer, set()).add(target)
    assert _cycle(graph) == []


def test_the_cycle_finder_finds_one():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}}) == []


def test_no_private_name_is_imported_across_modules():
    private = [f"{importer}:{line} imports {name} from {target}"
               for importer, target, name, line in _imports(_modules())
               if name.startswith("_") and not name.startswith("__") and target != importer]
    assert private == []


def _long_functions(tree: ast.Module, module: str) -> List[str]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body[1:] if (node.body and isinstance(node.body[0], ast.Expr)
                                     and isinstance(getattr(node.body[0], "value", None), ast.Constant)) else node.body
            if not body:
                continue
            lines = body[-1].end_lineno - body[0].lineno + 1     # the code, without the docstring
            if lines > MAX_LINES:
                out.append(f"{module}.{node.name}: {lines} lines")
    return out


def test_functions_are_small():
    long = [f for name, tree in _modules().items() for f in _long_functions(tree, name)]
    long += [f for p in sorted(SLAVES.glob("*.py")) for f in _long_functions(ast.parse(p.read_text()), p.stem)]
    assert long == []


def test_the_long_function_finder_finds_one():
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES + 1))
    assert _long_functions(ast.parse(f'def f():\n    """doc"""\n{body}\n'), "m") == [f"m.f: {MAX_LINES + 1} lines"]
    assert _long_functions(ast.parse("def f():\n    return 1\n"), "m") == []


def _unit(module: str) -> str:
    """The layer unit of a module: its subpackage, or the top-level module itself."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _layer_violations(imports) -> List[str]:
    rank = {u: i for i, layer in enumerate(LAYERS) for u in layer}
    bad = []
    for importer, target, _, line in imports:
        a, b = _unit(importer), _unit(target)
        if not a or not b or a == b:
            continue                                    # the package root, or inside one unit
        if a not in rank or b not in rank:
            bad.append(f"{importer}:{line}: {a if a not in rank else b} is in no layer (tests/test_imports.LAYERS)")
        elif rank[b] > rank[a] or (rank[b] == rank[a] and (a, b) not in LAYER_EDGES):
            bad.append(f"{importer}:{line} imports {target}: {a} may not import {b}")
    return bad


def test_layers_import_downward_only():
    assert _layer_violations(_imports(_modules())) == []


def test_the_layer_check_finds_an_upward_import():
    up = [("airsusp_fmu.host.locate", "airsusp_fmu.sweeps.batch", "run", 3),
          ("airsusp_fmu.sweeps.batch", "airsusp_fmu.compliance.check", "x", 4),
          ("airsusp_fmu.paper", "airsusp_fmu.nowhere", "y", 5)]
    assert len(_layer_violations(up)) == 3
    assert _layer_violations([("airsusp_fmu.cli.main", "airsusp_fmu.host.fmu", "FMU", 1)]) == []


def test_every_unit_is_in_a_layer():
    units = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()
             if (p.suffix == ".py" and p.name != "__init__.py") or (p / "__init__.py").is_file()}
    layered = {u for layer in LAYERS for u in layer}
    assert units - layered == set(), "add the new unit to LAYERS"


def test_top_level_is_short():
    top = sorted(p.name for p in PACKAGE.glob("*.py") if p.name != "__init__.py")
    assert len(top) <= MAX_TOP_LEVEL, top


def test_modules_are_small():
    big = [f"{p.relative_to(PACKAGE)}: {n} lines" for p in sorted(PACKAGE.rglob("*.py"))
           if _module_name(p) not in TABLES_AND_KERNELS and (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]
    big += [f"{p.relative_to(SLAVES.parent)}: {n} lines" for p in sorted(SLAVES.glob("*.py"))
            if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]
    assert big == []


def test_every_package_is_installed():
    """pyproject.toml names every package of airsusp_fmu/ (a missing one is absent from a non-editable install)."""
    tomllib = pytest.importorskip("tomllib")              # Python >= 3.11
    listed = set(tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {_module_name(p.parent / "__init__.py") for p in PACKAGE.rglob("__init__.py")}
    assert found - listed == set()
