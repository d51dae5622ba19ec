"""The tests' tool table (``tools.py``): a missing tool skips naming its Debian package, and fails under
``AIRSUSP_FMU_STRICT=1``; CI installs what the table names and runs strict."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import tools

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def bare_path(tmp_path, monkeypatch):
    """A PATH with nothing on it, and no tool variables: a machine without any of the tools."""
    monkeypatch.setenv("PATH", str(tmp_path))
    for tool in tools.TOOLS.values():
        if tool.variable:
            monkeypatch.delenv(tool.variable, raising=False)


@pytest.mark.parametrize("name", sorted(n for n, t in tools.TOOLS.items() if not t.library and not t.files))
def test_a_missing_tool_skips_naming_its_package(bare_path, monkeypatch, name):
    monkeypatch.delenv(tools.STRICT_VARIABLE, raising=False)
    with pytest.raises(pytest.skip.Exception) as skipped:
        tools.require_tool(name)
    tool = tools.TOOLS[name]
    assert str(skipped.value).startswith(f"{name} not found ({tool.what}; ")
    assert (f"Debian package {tool.package})" if tool.package else f"set {tool.variable} to its path") \
        in str(skipped.value)


def test_strict_makes_the_same_reason_a_failure(bare_path, monkeypatch):
    monkeypatch.setenv(tools.STRICT_VARIABLE, "1")
    with pytest.raises(pytest.fail.Exception) as failed:
        tools.require_tool("clang")
    assert str(failed.value) == ("clang not found (the second C compiler the native sources must pass; Debian "
                                 "package clang) (AIRSUSP_FMU_STRICT=1: a missing tool is a failure)")
    with pytest.raises(pytest.fail.Exception, match="Python package not_a_package_here not installed"):
        tools.require_module("not_a_package_here")


def test_a_variable_names_the_binary_and_a_wrong_one_is_an_error(bare_path, monkeypatch, tmp_path):
    exe = tmp_path / "my-fmusim"
    exe.write_text("#!/bin/sh\n")
    exe.chmod(0o755)
    monkeypatch.setenv("AIRSUSP_FMUSIM", str(exe))
    assert tools.require_tool("fmusim") == str(exe)
    monkeypatch.setenv("AIRSUSP_FMUSIM", str(tmp_path / "absent"))
    with pytest.raises(tools.ToolError, match="AIRSUSP_FMUSIM = .*absent' is not an executable file"):
        tools.find("fmusim")


def test_the_script_lists_the_packages_of_the_missing_tools(bare_path):
    # run with a bare PATH: every command tool is missing (a library or a package of files may be installed)
    res = subprocess.run([sys.executable, str(ROOT / "tests" / "tools.py")], capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 0, res.stderr
    commands = [t.package for t in tools.TOOLS.values() if t.package and not t.library and not t.files]
    assert [p for p in res.stdout.split() if p in commands] == commands


def test_a_package_of_files_is_found_by_its_files(monkeypatch, tmp_path):
    lib = tmp_path / "libc.so.6"
    tool = tools.TOOLS["libc6-dev-arm64-cross"]
    monkeypatch.setitem(tools.TOOLS, tool.name, tools.Tool(tool.name, tool.package, tool.what, files=(str(lib),)))
    monkeypatch.delenv(tools.STRICT_VARIABLE, raising=False)
    with pytest.raises(pytest.skip.Exception, match=r"\(the aarch64 C library .*; Debian package libc6-dev-arm64-cross\)"):
        tools.require_tool(tool.name)
    lib.write_text("")
    assert tools.require_tool(tool.name) == str(lib)


def test_the_script_prints_no_empty_line():
    # .ci/run reads one package a line: an empty line would be an empty package name for apt-get
    res = subprocess.run([sys.executable, str(ROOT / "tests" / "tools.py")], capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 0 and "" not in res.stdout.splitlines(), res


def test_ci_installs_from_the_table_and_runs_strict():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert any("python3 tests/tools.py" in line and "apt" not in line for line in ci)
    assert "export AIRSUSP_FMU_STRICT=1" in ci
