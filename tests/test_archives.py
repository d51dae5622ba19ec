"""Untrusted FMU archives are refused from their zip directory, before any tool or extraction sees them.

The rules (:mod:`airsusp_fmu.host.archive`): no absolute member name, no ``..`` component, no
backslash, no link (or device, FIFO), no duplicate or encrypted member, and a total declared
uncompressed size under a bound (1 GiB, or the keyword / environment variable). The crafted
archives are copies of a real FMU (which passes every check) with one bad member added, and each
entry point is tried with each: the API (check_archive, resolve_fmu, read_description, extract,
FMU, the compliance checks, the cross-check, the raw caller) and every command that opens a user's
FMU (check, info, simulate, sweep, ride, cross-check). The FMU Compliance Checker, given the slip
archive directly, writes outside its folder; ``airsusp-fmu check`` must no longer let it.
"""
from __future__ import annotations

import pickle
import re
import shutil
import stat
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from airsusp_fmu.host import archive
from airsusp_fmu.host.archive import ArchiveLimitError, UnsafeArchiveError, check_archive, unzipped_size_bound

HUGE = 0xF0000000  # 3.75 GiB declared by a one-byte member (4 GiB - 1 would mean zip64)


# --------------------------------------------------------------------------- crafting
def _add(src: Path, dest: Path, member: zipfile.ZipInfo, data: bytes) -> Path:
    """A copy of the archive ``src`` at ``dest`` with ``member`` (holding ``data``) added last."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            zout.writestr(item, zin.read(item.filename))
        zout.writestr(member, data)
    return dest


def _patch(path: Path, name: str, local_at: int, central_at: int, fmt: str, value: int) -> None:
    """Overwrite one field of ``name``'s local header (at ``local_at``) and central directory entry (``central_at``)."""
    raw = bytearray(path.read_bytes())
    encoded = name.encode()
    for signature, field_at, name_len_at, name_at in ((b"PK\x03\x04", local_at, 26, 30),
                                                      (b"PK\x01\x02", central_at, 28, 46)):
        at = raw.find(signature)
        while at >= 0:
            n = struct.unpack_from("<H", raw, at + name_len_at)[0]
            if raw[at + name_at:at + name_at + n] == encoded:
                struct.pack_into(fmt, raw, at + field_at, value)
            at = raw.find(signature, at + 4)
    path.write_bytes(bytes(raw))


def _declare_size(path: Path, name: str, size: int) -> None:
    """Make the local header and the central directory declare ``size`` uncompressed bytes for ``name``."""
    _patch(path, name, 22, 24, "<I", size)


def _mark_encrypted(path: Path, name: str) -> None:
    """Set the general-purpose flag bit 0 (encrypted) of ``name``."""
    _patch(path, name, 6, 8, "<H", 0x1)


def _link(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.create_system = 3
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return info


def crafted(src: Path, folder: Path, kind: str, target: Path) -> Path:
    """A copy of ``src`` with one bad member of ``kind``; the member (where it is a path) aims at ``target``."""
    dest = folder / f"{kind}.fmu"
    if kind == "slip":
        return _add(src, dest, zipfile.ZipInfo("../" * 16 + str(target).lstrip("/")), b"written outside\n")
    if kind == "absolute":
        return _add(src, dest, zipfile.ZipInfo(str(target)), b"written outside\n")
    if kind == "backslash":
        return _add(src, dest, zipfile.ZipInfo("resources\\..\\..\\PWNED.txt"), b"written outside\n")
    if kind == "symlink":
        return _add(src, dest, _link("resources/link"), str(target).encode())
    if kind == "bomb":
        _add(src, dest, zipfile.ZipInfo("resources/huge.bin"), b"x")
        _declare_size(dest, "resources/huge.bin", HUGE)
        return dest
    raise ValueError(kind)


#: kind -> what the message must name: the member and the rule
EXPECTED = {
    "slip": ("../../", "must have no '..' component"),
    "absolute": ("PWNED.txt", "must be relative (no leading '/' or drive letter)"),
    "backslash": ("resources\\\\..", "no backslash"),
    "symlink": ("resources/link", "a symbolic link"),
    "bomb": ("'resources/huge.bin' 3.75 GiB", "total uncompressed size must be at most the bound"),
}
KINDS = tuple(EXPECTED)


@pytest.fixture(scope="module")
def good_fmu(tmp_path_factory):
    """One real FMU (passes every check); the crafted archives are copies of it."""
    from airsusp_fmu.export.build import build_all
    return build_all(tmp_path_factory.mktemp("good"), names=["FAVStrut"], quiet=True, kind="python")["FAVStrut"]


@pytest.fixture(params=KINDS)
def bad(request, good_fmu, tmp_path):
    target = tmp_path / "victim" / "PWNED.txt"
    target.parent.mkdir()
    path = crafted(good_fmu, tmp_path, request.param, target)
    yield request.param, path, target
    assert not target.exists(), "a member was written outside"


def _names_member_and_rule(kind: str, text: str) -> None:
    member, rule = EXPECTED[kind]
    assert member in text and rule in text, text


# --------------------------------------------------------------------------- the rules (no FMU needed)
def _zip(path: Path, members) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        for info, data in members:
            z.writestr(info, data)
    return path


@pytest.mark.closed_form
@pytest.mark.filterwarnings("ignore:Duplicate name")
def test_every_problem_in_one_error_naming_each_member(tmp_path):
    device = zipfile.ZipInfo("dev")
    device.external_attr = (stat.S_IFCHR | 0o644) << 16
    path = _zip(tmp_path / "many.fmu", [(zipfile.ZipInfo("modelDescription.xml"), b"<x/>"),
                                        (zipfile.ZipInfo("C:/Windows/x.dll"), b"x"), (zipfile.ZipInfo("a/../b"), b"x"),
                                        (_link("l"), b"/etc/passwd"), (device, b""),
                                        (zipfile.ZipInfo("secret.txt"), b"x"),
                                        (zipfile.ZipInfo("twice.txt"), b"1"), (zipfile.ZipInfo("twice.txt"), b"2")])
    _mark_encrypted(path, "secret.txt")
    with pytest.raises(UnsafeArchiveError) as err:
        check_archive(path)
    problems = err.value.problems
    assert len(problems) == 6, problems
    text = str(err.value)
    assert "(6 problems)" in text and str(path) in text
    for needle in ("'C:/Windows/x.dll': a member name must be relative", "'a/../b': a member name must have no '..'",
                   "'l' (it is a symbolic link)", "'dev' (it is a character device)", "'secret.txt': a member must "
                   "not be encrypted", "'twice.txt' appears 2 times"):
        assert needle in text, needle
    assert isinstance(err.value, ValueError)
    from airsusp_fmu.physics import AirsuspError
    assert isinstance(err.value, AirsuspError)


@pytest.mark.closed_form
def test_names_that_only_look_odd_pass(tmp_path):
    path = _zip(tmp_path / "ok.fmu", [(zipfile.ZipInfo(n), b"" if n.endswith("/") else b"x") for n in
                                      ("modelDescription.xml", "resources/a..b.txt", "resources/..hidden",
                                       "./documentation/index.html", "binaries/linux64/", "sources/x.c")])
    summary = check_archive(path)
    assert summary.members == 6 and summary.unzipped == 5 and summary.limit == 1 << 30


@pytest.mark.closed_form
def test_the_size_bound_keyword_then_variable_then_1_gib(tmp_path, monkeypatch):
    # 2 MiB of zeros compress to about 2 KiB: the bound is on the uncompressed size the directory declares
    path = tmp_path / "zeros.fmu"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("resources/zeros.bin", bytes(2 << 20))
    assert path.stat().st_size < 20_000
    monkeypatch.delenv(archive.MAX_UNZIPPED_SIZE_VARIABLE, raising=False)
    assert unzipped_size_bound() == 1 << 30
    assert check_archive(path).unzipped == 2 << 20
    with pytest.raises(UnsafeArchiveError, match=r"declare 2 MiB \(2097152 bytes\) uncompressed, the largest "
                                                 r"'resources/zeros.bin' 2 MiB: .* of 1 MiB"):
        check_archive(path, max_unzipped_size="1MiB")
    monkeypatch.setenv(archive.MAX_UNZIPPED_SIZE_VARIABLE, "1 MiB")
    with pytest.raises(UnsafeArchiveError, match="AIRSUSP_FMU_MAX_UNZIPPED_SIZE"):
        check_archive(path)
    assert check_archive(path, max_unzipped_size=3 << 20).limit == 3 << 20      # the keyword wins
    assert unzipped_size_bound("2GiB") == 2 << 30 and unzipped_size_bound("500MB") == 500_000_000
    assert unzipped_size_bound(1e6) == 1_000_000


@pytest.mark.closed_form
@pytest.mark.parametrize("value", ["lots", "-1", "0", "5 parsecs", "nan"])
def test_a_bad_bound_names_the_variable_and_the_rule(monkeypatch, value):
    monkeypatch.setenv(archive.MAX_UNZIPPED_SIZE_VARIABLE, value)
    with pytest.raises(ArchiveLimitError, match=rf"AIRSUSP_FMU_MAX_UNZIPPED_SIZE = '{value}'.*violates the rule"):
        unzipped_size_bound()
    with pytest.raises(ArchiveLimitError, match="max_unzipped_size = .* violates the rule"):
        unzipped_size_bound(value if value != "nan" else float("nan"))


# --------------------------------------------------------------------------- the API
@pytest.mark.fmu
def test_api_entry_points_refuse_before_anything_unpacks(bad, monkeypatch, tmp_path):
    import fmpy
    from airsusp_fmu.compliance import check, crosscheck
    from airsusp_fmu.compliance.raw import RawInstance
    from airsusp_fmu.host.fmu import FMU
    from airsusp_fmu.host.locate import extract, read_description, resolve_fmu
    kind, path, _ = bad

    def no_unpacking(*args, **kwargs):
        raise AssertionError("the archive reached an unpacker")
    monkeypatch.setattr(fmpy, "extract", no_unpacking)
    monkeypatch.setattr(fmpy, "read_model_description", no_unpacking)
    calls = [lambda: check_archive(path), lambda: resolve_fmu(path), lambda: read_description(path),
             lambda: extract(path), lambda: FMU(path), lambda: check.load(path), lambda: RawInstance(path),
             lambda: crosscheck.cross_check(tmp_path / "tree", {"python": {"FAVStrut": path}})]
    for call in calls:
        with pytest.raises(UnsafeArchiveError) as err:
            call()
        _names_member_and_rule(kind, str(err.value))
    assert not (tmp_path / "tree").exists()
    results = check.run_checks(path)
    assert [r.status for r in results] == ["fail"] + ["skip"] * (len(check.NAMES) - 1)
    _names_member_and_rule(kind, results[0].detail)


@pytest.mark.fmu
def test_fmu_keyword_sets_the_bound(good_fmu, tmp_path, monkeypatch):
    from airsusp_fmu.host.fmu import FMU
    monkeypatch.delenv(archive.MAX_UNZIPPED_SIZE_VARIABLE, raising=False)
    size = check_archive(good_fmu).unzipped
    with pytest.raises(UnsafeArchiveError, match="total uncompressed size must be at most the bound"):
        FMU(good_fmu, max_unzipped_size=size - 1)
    with FMU(good_fmu, max_unzipped_size=size) as fmu:    # at the bound: admitted, and it runs
        fmu.initialize()
    monkeypatch.setenv(archive.MAX_UNZIPPED_SIZE_VARIABLE, str(size - 1))
    copy = shutil.copyfile(good_fmu, tmp_path / "copy.fmu")      # not in the cache of admitted archives
    with pytest.raises(UnsafeArchiveError):
        FMU(copy)


# --------------------------------------------------------------------------- the commands
def _run(argv):
    from airsusp_fmu.cli.main import main
    return main(argv)


def _commands(path: Path, out: Path):
    road = "sine:amplitude=0.01,frequency=1"
    return {"info": ["info", str(path)],
            "simulate": ["simulate", str(path), "--road", road, "--duration", "0.1", "--out", str(out)],
            "sweep": ["sweep", str(path), "--n", "2", "--out", str(out)],
            "ride": ["ride", str(path), "--duration", "1", "--json", str(out)]}


@pytest.mark.fmu
@pytest.mark.parametrize("command", ["info", "simulate", "sweep", "ride"])
def test_commands_exit_2_with_one_line_naming_the_member(bad, command, tmp_path, capsys):
    kind, path, _ = bad
    out = tmp_path / "result.csv"
    assert _run(_commands(path, out)[command]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"airsusp-fmu {command}: error: ") and "refused before unpacking" in lines[0]
    _names_member_and_rule(kind, lines[0])
    assert not out.exists()


@pytest.mark.fmu
def test_check_reports_a_failed_archive_check(bad, capsys):
    from airsusp_fmu.compliance.check import NAMES
    kind, path, _ = bad
    assert _run(["check", str(path)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("[FAIL] archive ") and "refused before unpacking" in out[0]
    _names_member_and_rule(kind, out[0])
    assert all(line.startswith("[SKIP]") and "not run: the archive was refused" in line for line in out[1:-1])
    assert len(out) == len(NAMES) + 1 and out[-1].endswith(f"0 passed, 1 failed, {len(NAMES) - 1} skipped")


@pytest.mark.fmu
def test_cross_check_exit_2_and_writes_nothing(bad, tmp_path, monkeypatch, capsys):
    from airsusp_fmu.compliance import crosscheck as xc
    kind, path, _ = bad
    monkeypatch.setattr(xc, "build_kind", lambda k, out: {"FAVStrut": path})
    monkeypatch.setattr(xc, "available_kinds", lambda: ("python",))
    tree = tmp_path / "tree"
    assert _run(["cross-check", "--out", str(tree), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("airsusp-fmu cross-check: error: ")
    _names_member_and_rule(kind, err[0])
    assert not tree.exists() or not any(tree.iterdir())


# --------------------------------------------------------------------------- the Compliance Checker
def _fmucheck() -> str:
    from airsusp_fmu.compliance.tools import find_tool
    exe = find_tool("fmuCheck")
    if exe is None:
        pytest.skip("fmuCheck (the FMU Compliance Checker) not found: set AIRSUSP_FMUCHECK or put it on PATH")
    return exe


@pytest.mark.fmu
def test_fmucheck_no_longer_writes_outside(good_fmu, tmp_path, capsys):
    exe = _fmucheck()
    target = tmp_path / "victim" / "PWNED.txt"
    target.parent.mkdir()
    slip = crafted(good_fmu, tmp_path, "slip", target)
    # the tool alone writes the member outside its folder: the archive is a real attack
    work = tmp_path / "work"
    work.mkdir()
    subprocess.run([exe, "-t", str(work), "-k", "xml", str(slip)], capture_output=True, timeout=120)
    assert target.read_text() == "written outside\n"
    target.unlink()
    # the command refuses it from its zip directory, so the tool never sees it
    assert _run(["check", str(slip)]) == 1
    assert "[FAIL] archive" in capsys.readouterr().out
    assert not target.exists()
    assert _run(["check", str(good_fmu)]) == 0                   # the same FMU without the member passes
    assert "[PASS] compliance-checker" in capsys.readouterr().out


@pytest.mark.fmu
def test_the_variable_bounds_every_command(good_fmu, monkeypatch, capsys):
    # the real FMU unpacks to some hundred KiB: a bound of 64 KiB refuses it, naming its largest member
    monkeypatch.setenv(archive.MAX_UNZIPPED_SIZE_VARIABLE, "64KiB")
    assert _run(["info", str(good_fmu)]) == 2
    err = capsys.readouterr().err
    assert "must be at most the bound of 64 KiB (65536 bytes; set by the keyword max_unzipped_size or " \
           "AIRSUSP_FMU_MAX_UNZIPPED_SIZE)" in err and "the largest '" in err
    assert _run(["check", str(good_fmu)]) == 1
    assert capsys.readouterr().out.startswith("[FAIL] archive ")
    monkeypatch.setenv(archive.MAX_UNZIPPED_SIZE_VARIABLE, "a lot")
    assert _run(["info", str(good_fmu)]) == 2
    assert "AIRSUSP_FMU_MAX_UNZIPPED_SIZE = 'a lot' violates the rule" in capsys.readouterr().err


# --------------------------------------------------------------------------- what pythonfmu's loader needs
def _without(src: Path, dest: Path, drop, edit=None) -> Path:
    """A copy of ``src`` at ``dest`` without the members ``drop(name)`` is true for (``edit(name, data)``: new data)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            if not drop(item.filename):
                data = zin.read(item.filename)
                zout.writestr(item, edit(item.filename, data) if edit else data)
    return dest


def _slave_script(path: Path) -> str:
    with zipfile.ZipFile(path) as z:
        module = z.read("resources/slavemodule.txt").decode().splitlines()[0]
    return f"resources/{module}.py"


def _incomplete(good: Path, folder: Path, which: str) -> Path:
    """``good`` without pythonfmu's ``slavemodule.txt`` or without the module it names."""
    member = "resources/slavemodule.txt" if which == "slavemodule" else _slave_script(good)
    return _without(good, folder / f"no_{which}.fmu", lambda n: n == member)


LOADER_MEMBERS = ("slavemodule", "module")


def _names_the_missing_member(which: str, good: Path, text: str) -> None:
    if which == "slavemodule":
        assert "no member 'resources/slavemodule.txt'" in text and "a pythonfmu FMU must have" in text, text
    else:
        assert f"no member {_slave_script(good)!r}" in text and "must be in resources/" in text, text


@pytest.mark.fmu
@pytest.mark.parametrize("which", LOADER_MEMBERS)
@pytest.mark.parametrize("command", ["simulate", "sweep", "ride"])
def test_a_pythonfmu_fmu_without_its_slave_module_exits_2_not_sigsegv(good_fmu, tmp_path, which, command):
    # pythonfmu's loader crashed the process (SIGSEGV, exit 139, no message) when either member was missing
    path = _incomplete(good_fmu, tmp_path, which)
    out = tmp_path / "r.csv"
    argv = {"simulate": ["simulate", path, "--road", "sine", "--duration", "0.1", "--out", out],
            "sweep": ["sweep", path, "--n", "2", "--jobs", "1", "--out", out],
            "ride": ["ride", path, "--duration", "1", "--out", out]}[command]
    done = subprocess.run([sys.executable, "-m", "airsusp_fmu.cli", *map(str, argv), "-q"], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 2, (done.returncode, done.stderr[-2000:])
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"airsusp-fmu {command}: error: "), done.stderr
    assert "refused before loading" in lines[0]
    _names_the_missing_member(which, good_fmu, lines[0])
    assert not out.exists()


@pytest.mark.fmu
@pytest.mark.parametrize("which", LOADER_MEMBERS)
def test_the_api_raises_incomplete_fmu_error_when_opened(good_fmu, tmp_path, which):
    from airsusp_fmu.host.fmu import FMU, IncompleteFMUError, UnsupportedFMUError
    from airsusp_fmu.host.locate import extract
    path = _incomplete(good_fmu, tmp_path, which)
    for opening in (lambda: FMU(path), lambda: extract(path)):
        with pytest.raises(IncompleteFMUError) as info:
            opening()
        assert isinstance(info.value, UnsupportedFMUError) and info.value.path == str(path)
        _names_the_missing_member(which, good_fmu, str(info.value))
    again = pickle.loads(pickle.dumps(info.value))         # it crosses a process pool intact
    assert type(again) is IncompleteFMUError and str(again) == str(info.value)


@pytest.mark.fmu
def test_a_slavemodule_line_that_is_no_module_name_is_refused(good_fmu, tmp_path):
    from airsusp_fmu.host.members import member_problems
    path = _without(good_fmu, tmp_path / "odd.fmu", lambda n: False,
                    lambda n, d: b"../x\n" if n == "resources/slavemodule.txt" else d)
    problems = member_problems(path)
    assert len(problems) == 1 and "begins with '../x'" in problems[0] and "a Python module name" in problems[0]


@pytest.mark.fmu
def test_a_pythonfmu_fmu_is_recognised_by_what_pythonfmu_puts_in_it(good_fmu, tmp_path):
    """Each sign alone: slavemodule.txt, the embedded pythonfmu package, the loader library, the generationTool."""
    from airsusp_fmu.host.members import loader_of, member_problems
    assert loader_of(good_fmu) == ("linux64", True) and member_problems(good_fmu) == []

    def tool(name, data):
        return re.sub(rb'generationTool="[^"]*"', b'generationTool="someone"', data) if name == "modelDescription.xml" \
            else data
    signs = {"slavemodule.txt": lambda n: n.startswith("resources/pythonfmu/") or n.startswith("binaries/"),
             "pythonfmu package": lambda n: n == "resources/slavemodule.txt" or n.startswith("binaries/"),
             "loader library": lambda n: n == "resources/slavemodule.txt" or n.startswith("resources/pythonfmu/")}
    for sign, drop in signs.items():
        path = _without(good_fmu, tmp_path / "sign.fmu", drop, tool)
        assert loader_of(path)[1], sign
    path = _without(good_fmu, tmp_path / "tool.fmu", lambda n: n == "resources/slavemodule.txt"
                    or n.startswith("resources/pythonfmu/") or n.startswith("binaries/"))
    assert loader_of(path)[1], "generationTool"
    path = _without(good_fmu, tmp_path / "none.fmu", lambda n: n == "resources/slavemodule.txt"
                    or n.startswith("resources/pythonfmu/") or n.startswith("binaries/"), tool)
    assert not loader_of(path)[1]
