"""Result files: checked before the work, written whole or not at all, with the mode a plain open gives."""
from __future__ import annotations

import os
import stat

import pytest

from airsusp_fmu.host.files import OutputPathError, atomic_write, check_output

pytestmark = pytest.mark.closed_form


def test_a_new_file_gets_the_mode_of_a_plain_open(tmp_path):
    umask = os.umask(0o022)
    try:
        with atomic_write(tmp_path / "a.csv") as fh:
            fh.write("x\n")
        with open(tmp_path / "b.csv", "w") as fh:
            fh.write("x\n")
    finally:
        os.umask(umask)
    mode = stat.S_IMODE((tmp_path / "a.csv").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "b.csv").stat().st_mode) == 0o644   # not mkstemp's 0600


def test_a_replaced_file_keeps_its_mode(tmp_path):
    target = tmp_path / "r.csv"
    target.write_text("old\n")
    target.chmod(0o640)
    with atomic_write(target) as fh:
        fh.write("new\n")
    assert target.read_text() == "new\n" and stat.S_IMODE(target.stat().st_mode) == 0o640


def test_a_failed_write_leaves_the_earlier_file_and_no_temporary(tmp_path):
    target = tmp_path / "r.csv"
    target.write_text("earlier\n")
    with pytest.raises(RuntimeError):
        with atomic_write(target) as fh:
            fh.write("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "earlier\n" and sorted(p.name for p in tmp_path.iterdir()) == ["r.csv"]


@pytest.mark.parametrize("make, path, rule", [
    (None, "x.fmu", "names an FMU"),
    ("file", "afile/x.csv", "is a file, not a folder"),
    ("dir", "adir", "is a folder"),
])
def test_outputs_that_must_not_be_written_are_refused_naming_the_option(tmp_path, make, path, rule):
    if make == "file":
        (tmp_path / "afile").write_text("")
    elif make == "dir":
        (tmp_path / "adir").mkdir()
    with pytest.raises(OutputPathError, match=rf"--out .*{rule}"):
        check_output(tmp_path / path, "--out")


def test_an_input_is_never_an_output(tmp_path):
    road = tmp_path / "road.csv"
    road.write_text("time,u\n0,0\n1,0\n")
    with pytest.raises(OutputPathError, match="one of this run's inputs"):
        check_output(road, "--out", inputs=[road])
