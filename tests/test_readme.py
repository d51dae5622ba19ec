"""The README is the front door: its two commands must be what CI runs and what exists."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _commands():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"<!-- (main|test)-command -->\s*```(?:bash|sh)?\n(.+?)\n```", text, re.S)
    return dict(blocks)


def test_readme_gives_exactly_the_two_commands():
    cmds = _commands()
    assert set(cmds) == {"main", "test"}
    assert all("\n" not in c for c in cmds.values())   # each is one line to copy


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text()
    assert _commands()["test"] in ci.splitlines()


def test_main_command_uses_existing_entry_points():
    main = _commands()["main"]
    pyproject = (ROOT / "pyproject.toml").read_text()
    if "airsusp-fmu" in main.split("&&")[-1]:
        assert 'airsusp-fmu = "airsusp_fmu.cli:main"' in pyproject
        assert (ROOT / "airsusp_fmu" / "cli.py").is_file()


def test_every_fmu_variable_is_documented(staged_slaves):
    import importlib
    text = (ROOT / "README.md").read_text()
    from airsusp_fmu.catalog import FMU_NAMES
    for name in FMU_NAMES:
        slave = getattr(importlib.import_module(name), name)(instance_name="doc")
        for var in slave.vars.values():
            assert f"`{var.name}`" in text, f"{name}.{var.name} is not in the README's variable tables"
