"""pythonfmu FMUs of different builds side by side in one host process.

A host runs every pythonfmu FMU in its one Python interpreter, where a module name is imported once:
an FMU that imported ``airsusp_physics`` by that name would run whatever module of that name the
process already holds (another build's). The build gives the project's modules inside the FMU
private names carrying the source hash; these tests poison the plain names in a fresh process and
run the FMUs, and check the archive holds no import by a plain name.
"""
from __future__ import annotations

import re
import subprocess
import sys
import zipfile

import pytest

from airsusp_fmu.export.build import module_suffix

pytestmark = pytest.mark.fmu

POISON = r'''
import sys, types

def _refuse(name):
    raise ImportError("poisoned: this FMU used another build's module")

for n in ("airsusp_physics", "airsusp_slave", "airsusp_variables", "BPRStrut", "SprungBody"):
    m = types.ModuleType(n)
    m.__getattr__ = _refuse            # PEP 562: every attribute of the module refuses
    sys.modules[n] = m

from fmpy import simulate_fmu
for path in sys.argv[1:]:
    r = simulate_fmu(path, stop_time=0.05, output_interval=0.01, fmi_call_logger=None)
    print(path, len(r))
'''


def test_fmus_run_beside_modules_of_the_same_plain_names(fmu_paths, body_fmu):
    paths = [str(fmu_paths["BPRStrut"]), str(fmu_paths["BPRQuarterCar"]), str(body_fmu)]
    res = subprocess.run([sys.executable, "-c", POISON, *paths], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    assert [ln.split()[-1] for ln in res.stdout.splitlines()] == ["6"] * 3, res.stdout


@pytest.mark.parametrize("name", ["BPRStrut", "FAVQuarterCar2", "PassiveQuarterCar"])
def test_archive_imports_only_private_names(fmu_paths, name):
    suffix = module_suffix()
    with zipfile.ZipFile(fmu_paths[name]) as z:
        names = z.namelist()
        assert z.read("resources/slavemodule.txt").decode() == name + suffix
        assert {f"resources/{m}{suffix}.py" for m in (name, "airsusp_slave", "airsusp_variables")} <= set(names)
        assert f"resources/airsusp_physics{suffix}/__init__.py" in names
        assert not any(n.startswith(("resources/airsusp_physics/", f"resources/{name}.py", "resources/airsusp_slave.py",
                                     "resources/airsusp_variables.py")) for n in names)
        plain = re.compile(r"^\s*(import|from)\s+airsusp_(physics|slave|variables)\b(?!_)", re.M)
        for n in names:
            if n.startswith("resources/") and n.endswith(".py"):
                assert not plain.search(z.read(n).decode()), n


def test_instantiations_leave_one_entry_of_the_fmu_folder_on_the_host_path(fmu_paths, tmp_path):
    # pythonfmu's loader puts the FMU's resources folder at the front of sys.path at every instantiation: 1000
    # instances in one host process made 1000 copies, searched at every later import; the slave keeps one
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    path = str(fmu_paths["BPRQuarterCar"])
    md = read_model_description(path)
    unzipdir = extract(path, unzipdir=str(tmp_path / "fmu"))
    before = list(sys.path)
    try:
        for k in range(5):
            slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                              instanceName=f"i{k}")
            slave.instantiate()
            slave.freeInstance()
        added = [p for p in sys.path if p not in before]
        assert len(added) == 1 and added[0].startswith(str(tmp_path)), added
    finally:
        sys.path[:] = before
