"""The native SprungBody against its pythonfmu twin, and the toolchain case with native FMUs.

- the two modelDescriptions agree (only GUID, generation tool, date and SourceFiles differ);
- trajectories under a force ramp, at uniform and uneven steps, agree to 1e-12 relative
  (both run the same closed form);
- a non-finite force gives the same status and the same message on both kinds;
- the SSP system of native FMUs (body and strut) gives the pythonfmu system's result in libcosim.
"""
from __future__ import annotations

import math
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

from airsusp_fmu.host.locate import extract as extract_once
from airsusp_fmu.export import native as build_native

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "toolchain"
sys.path.insert(0, str(EXAMPLE))
import toolchain  # noqa: E402
from tools import require_module  # noqa: E402

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="session")
def pairs(fmu_paths, body_fmu):
    """{name: (pythonfmu path, native path)} of the session's body and BPR strut."""
    built = {"SprungBody": body_fmu, "BPRStrut": fmu_paths["BPRStrut"]}
    return {n: (p, build_native.native_path(p.parent, n)) for n, p in built.items()}


def _interface(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    for key in ("guid", "generationTool", "generationDateAndTime", "numberOfEventIndicators"):
        root.attrib.pop(key, None)
    cs = root.find("CoSimulation")
    for sf in cs.findall("SourceFiles"):
        cs.remove(sf)
    for me in root.findall("ModelExchange"):  # the native kind adds Model Exchange (its states, derivatives
        root.remove(me)                       # and ModelStructure parts below); the co-simulation interface
    for local in [v for v in root.find("ModelVariables") if v.get("causality") == "local"]:
        root.find("ModelVariables").remove(local)  # is the same
    ms = root.find("ModelStructure")
    for part in ("Derivatives", "InitialUnknowns"):
        for e in ms.findall(part):
            ms.remove(e)
    for e in root.iter():
        e.text = (e.text or "").strip() or None
        e.tail = None
    return ET.tostring(root)


def test_native_body_declares_the_same_interface(pairs):
    py, nat = pairs["SprungBody"]
    assert _interface(py) == _interface(nat)


class _Run:
    def __init__(self, path):
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        self.log = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, st, cat, msg: self.log.append((st, msg.decode())))
        cb.allocateMemory, cb.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
        self._cb = cb
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract_once(Path(path)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="twin")
        self.fmu.instantiate(callbacks=cb)
        self.fmu.setupExperiment(startTime=0.3)
        self.fmu.enterInitializationMode()
        self.fmu.setReal([self.vr["M"], self.vr["t0"]], [420.0, 0.4])
        self.fmu.exitInitializationMode()

    def trajectory(self, steps):
        t, rows = 0.3, []
        for k, h in enumerate(steps):
            F = 420.0 * 9.81 + 900.0 * math.sin(7.0 * t)
            F1 = 420.0 * 9.81 + 900.0 * math.sin(7.0 * (t + h))
            self.fmu.setReal([self.vr["F"], self.vr["dF"]], [F, (F1 - F) / h])
            self.fmu.doStep(t, h)
            t += h
            rows.append(self.fmu.getReal([self.vr[n] for n in self.outputs]))
        return np.array(rows)


def test_native_body_trajectory_equals_the_python_one(pairs):
    rng = np.random.default_rng(3)
    for steps in ([1e-3] * 400, list(rng.uniform(1e-5, 5e-3, 300))):
        py, nat = (_Run(p).trajectory(steps) for p in pairs["SprungBody"])
        scale = np.max(np.abs(py), axis=0)
        assert np.all(np.abs(py - nat) <= 1e-12 * scale), np.max(np.abs(py - nat) / scale, axis=0)
        assert np.max(np.abs(py[:, 5])) > 0.01  # the bump was crossed: the road is compared too


def test_native_body_refuses_a_bad_force_like_the_python_one(pairs):
    seen = []
    for path in pairs["SprungBody"]:
        run = _Run(path)
        n = len(run.log)
        with pytest.raises(FMICallException) as e:
            run.fmu.setReal([run.vr["F"]], [math.inf])
        seen.append((e.value.status, [m for st, m in run.log[n:] if st >= 1]))
    assert seen[0] == seen[1] and seen[0][1] == ["F = inf N violates the rule: a finite number"], seen


def test_ssp_of_native_fmus_runs_like_the_python_one(pairs, tmp_path):
    require_module("libcosimpy")
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    result = []
    for kind in (0, 1):
        fmus = {n: p[kind] for n, p in pairs.items()}
        ssp = toolchain.write_ssp(tmp_path / f"q{kind}.ssp", fmus)
        result.append(np.array(toolchain.run_ssp(ssp, 1e-3, 1.0, outputs=("z",))[1]["z"]))
    assert np.max(np.abs(result[0] - result[1])) <= 1e-11 * np.max(np.abs(result[0]))
