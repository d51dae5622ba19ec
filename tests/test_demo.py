"""The README's demo prints the FMU transmissibility next to Eq. 27."""
import re

import pytest

from airsusp_fmu import demo

pytestmark = pytest.mark.fmu


def test_demo_table_agrees_with_eq27(fmu_dir, capsys):
    assert demo.main(["--fmu-dir", str(fmu_dir)]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines() if re.match(r"\s+\d+\.\d+\s+\d", line)]
    assert len(rows) == 2 * len(demo.CHIS)
    for f, chi, h_fmu, h_eq, dev, ph_fmu, ph_eq in rows:
        # |H| within 0.5 % and phase within 0.5 deg of Eq. 27, as printed
        assert abs(float(h_fmu) / float(h_eq) - 1) < 5e-3
        assert abs(float(ph_fmu) - float(ph_eq)) < 0.5
    assert "1.40000" in out          # |H(j chi*)| = H* = 1.4 for both designs


def test_demo_refuses_a_folder_of_the_other_kind_in_one_line(fmu_dir, capsys):
    # fmu_dir/native holds the native kind under the names the demo opens as the pythonfmu kind
    assert demo.main(["--fmu-dir", str(fmu_dir / "native")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("python -m airsusp_fmu.demo: error: ") and "native kind of BPRQuarterCar" in err
    assert "Traceback" not in err
