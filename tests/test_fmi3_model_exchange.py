"""Tier 3: the FMI 3.0 native FMUs' Model Exchange interface against their FMI 2.0 Model Exchange and co-simulation.

The FMI 3.0 FMU (``<build>/fmi3/<Name>.fmu``) declares ``<ModelExchange>`` beside ``<CoSimulation>``; its
Model Exchange calls run the FMI 2.0 layer's (one C engine). So fmpy's CVode (BDF, rtol 1e-10 or 1e-11,
absolute tolerances rtol times the FMU's nominals) on the held road of test_model_exchange gives the FMI 2.0
Model Exchange trajectory (the same solver on the same right-hand sides: a difference of 0 is expected; the
test allows 1e-12 of each output's largest magnitude) and the co-simulation one within 1e-8 (linear modes)
or 1e-6 (nonlinear). fmusim runs every FMI 3.0 FMU as Model Exchange. Event indicators are Float64 locals
(FMI 3.0 names each by a value reference) that read as fmi3GetEventIndicators does.
"""
from __future__ import annotations

import ctypes
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description

from airsusp_fmu.catalog import FMU_NAMES
from airsusp_fmu.export.native import native_path
from fmi3_raw import ERROR, OK, Raw3
from test_model_exchange import CASES, _co_simulation, _model_exchange, _on_grid, fmusim_held_run
from tools import require_tool

pytestmark = pytest.mark.fmu


@pytest.mark.parametrize("name,start,rtol,tol", [CASES[0], CASES[1], CASES[3]])
def test_fmi3_model_exchange_is_the_fmi2_one_and_the_co_simulation(fmu_dir, fmi3_paths, name, start, rtol, tol):
    fmi2 = native_path(fmu_dir, name)
    names, cs = _co_simulation(fmi2, start)
    me2 = _model_exchange(fmi2, start, names, rtol=rtol)
    me3 = _model_exchange(fmi3_paths[name], start, names, rtol=rtol)
    assert np.array_equal(me2["time"], me3["time"])  # the same steps, events and communication points
    rows = _on_grid(me3)
    for j, n in enumerate(names):
        scale = max(np.max(np.abs(cs[:-1, j])), 1e-300)
        same = np.max(np.abs(me3[n] - me2[n])) / scale
        err = np.max(np.abs(me3[n][rows] - cs[:-1, j])) / scale
        assert same <= 1e-12, f"{name} {start}: {n}: FMI 3.0 ME differs from FMI 2.0 ME by {same:.2e}"
        assert err <= tol, f"{name} {start}: {n}: FMI 3.0 ME differs from co-simulation by {err:.2e}"


def test_fmusim_runs_fmi3_model_exchange(fmi3_paths, tmp_path):
    # as test_model_exchange's fmusim test for FMI 2.0: every FMU to 0.8 s (before the linearized cars' pressure
    # warning on the bump, where fmusim stops), finite values, on the held road
    exe = require_tool("fmusim")
    for name in FMU_NAMES:
        out = fmusim_held_run(exe, fmi3_paths[name], tmp_path)
        assert out["time"][-1] == pytest.approx(0.8) and all(np.all(np.isfinite(out[n])) for n in out.dtype.names)


def test_model_structure_names_states_derivatives_and_event_indicators(fmu_dir, fmi3_paths, tmp_path):
    for name in FMU_NAMES:
        # the declared states are the C model's: a nominal for each, none zero (the pneumatic models had
        # declared their E_diss quadrature as one more state, which the C model did not have: nominal 0; E_diss is
        # a state now, with the static load's work over 1 mm as its nominal)
        m = Raw3(extract(str(fmi3_paths[name]), unzipdir=str(tmp_path / name)), "me3", model_exchange=True)
        assert m.enter(0.0) == OK
        status, nominals = m.vector("GetNominalsOfContinuousStates", m.n_states)
        assert status == OK and all(v > 0 for v in nominals), (name, nominals)
        m.free()
        md2 = read_model_description(str(native_path(fmu_dir, name)))
        md3 = read_model_description(str(fmi3_paths[name]))
        assert md3.modelExchange.modelIdentifier == md3.coSimulation.modelIdentifier == name
        assert md3.modelExchange.needsCompletedIntegratorStep is True
        assert (md3.modelExchange.providesDirectionalDerivative
                == md2.modelExchange.providesDirectionalDerivative), name
        assert [d.variable.name for d in md3.derivatives] == [d.variable.name for d in md2.derivatives]
        assert md3.numberOfEventIndicators == md2.numberOfEventIndicators
        time_vr = next(v.valueReference for v in md3.modelVariables if v.name == "time")
        indicators = [v for v in md3.modelVariables if v.name.startswith("event_indicator_")]
        assert [(v.valueReference, v.causality, v.type) for v in indicators] == [
            (time_vr + 1 + i, "local", "Float64") for i in range(md2.numberOfEventIndicators)]


@pytest.fixture(scope="module")
def unzipped(fmi3_paths, tmp_path_factory):
    return {name: Path(extract(str(fmi3_paths[name]), unzipdir=str(tmp_path_factory.mktemp(name))))
            for name in ("FAVQuarterCar2", "FAVStrut")}


def _running(folder, start=None):
    """A Model Exchange instance in continuous-time mode (after the initial event update)."""
    m = Raw3(folder, "me3", model_exchange=True)
    for k, v in (start or {}).items():
        kind = m.type[k]
        assert m.set_values(kind, [m.vr[k]], [v]) == OK, m.messages
    assert m.enter(0.0) == OK and m.call("ExitInitializationMode") == OK, m.messages
    assert m.update_discrete_states() == (OK, False, False, False, False, False, 0.0)
    assert m.call("EnterContinuousTimeMode") == OK
    return m


def test_event_indicator_variables_read_as_the_event_indicators(unzipped):
    # a stroke past the 30 mm clearance (the bump stop engaged) and the wheel 50 mm up (in flight)
    m = _running(unzipped["FAVQuarterCar2"], {"end_stops": True, "stop_clearance": 0.03})
    try:
        n, k = m.n_states, m.n_indicators
        status, x = m.vector("GetContinuousStates", n)
        x[0], x[2] = 0.1, 0.05
        assert m.call("SetContinuousStates", (ctypes.c_double * n)(*x), ctypes.c_size_t(n)) == OK
        status, z = m.vector("GetEventIndicators", k)
        names = ["event_indicator_bump_stop", "event_indicator_rebound_stop", "event_indicator_tyre_contact"]
        status_v, values = m.get_values("Float64", [m.vr[v] for v in names])
        assert status == status_v == OK and values == z
        # bump stop x - clearance = (z - z_u) - 0.03 = 0.02 m engaged, rebound -0.08 m, the tyre off the road
        assert z[0] == pytest.approx(0.02, abs=1e-15) and z[1] == pytest.approx(-0.08, abs=1e-15) and z[2] < 0
        assert m.set_float64(event_indicator_bump_stop=0.0) == ERROR
        assert "names %d (event_indicator_bump_stop), an event indicator, which no call sets" % m.vr[names[0]] \
            in m.last()
    finally:
        m.free()


def test_unknown_reference_names_the_fmi3_range_and_no_fmi2_function_is_exported(unzipped):
    m = Raw3(unzipped["FAVQuarterCar2"], "cs3")
    last = max(m.vr.values())  # the last event indicator's: time and the indicators are FMI 3.0 references
    assert m.enter(0.0) == OK
    assert m.get_values("Float64", [last])[0] == OK  # an event indicator, read from a co-simulation instance
    assert m.get_values("Float64", [last + 1])[0] == ERROR
    assert f"{last + 1} is not a value reference of this FMU (0 to {last})" in m.last(), m.last()
    m.free()
    so = unzipped["FAVQuarterCar2"] / "binaries" / "x86_64-linux" / "FAVQuarterCar2.so"
    symbols = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True).stdout
    assert "fmi3UpdateDiscreteStates" in symbols and "fmi2" not in symbols


def test_model_exchange_calls_and_refusals(unzipped):
    strut = unzipped["FAVStrut"]
    # a co-simulation instance has no Model Exchange calls, named in FMI 3.0 terms
    cs = Raw3(strut, "cs3")
    assert cs.enter(0.0) == OK
    assert cs.call("GetNumberOfContinuousStates", ctypes.byref(ctypes.c_size_t())) == ERROR
    assert "instantiate it with fmi3InstantiateModelExchange" in cs.last() and "fmi2" not in cs.last()
    cs.free()
    m = Raw3(strut, "me3", model_exchange=True)
    n = ctypes.c_size_t()
    # two chambers' q, then E_diss
    assert m.call("GetNumberOfContinuousStates", ctypes.byref(n)) == OK and n.value == m.n_states == 3
    assert m.call("GetNumberOfEventIndicators", ctypes.byref(n)) == OK and n.value == 0
    assert m.enter(0.0) == OK
    # FMI 3.0 reads the derivatives in initialization mode (FMI 2.0 does not): the static state's, zero
    # (no flow, no dissipated power)
    status, dx = m.vector("GetContinuousStateDerivatives", 3)
    assert status == OK and dx == [0.0, 0.0, 0.0], m.messages
    assert m.call("ExitInitializationMode") == OK
    assert m.call("DoStep", ctypes.c_double(0.0), ctypes.c_double(1e-3), ctypes.c_bool(True), None, None, None,
                  None) == ERROR
    assert "fmi3DoStep: not allowed in state eventMode (allowed in: stepMode)" in m.last()
    m.free()
    m = _running(strut)
    assert m.set_float64(x=0.01, dx=0.1) == OK
    assert m.call("SetTime", ctypes.c_double(1e-3)) == OK
    status, dx = m.vector("GetContinuousStateDerivatives", 3)
    assert status == OK and any(v != 0.0 for v in dx[:2]) and dx[2] > 0.0   # flows, and the power [W] they dissipate
    assert m.completed_integrator_step() == (OK, False, False)
    assert m.get_values("Float64", [m.vr["time"]]) == (OK, [1e-3])
    assert m.vector("GetContinuousStateDerivatives", 4)[0] == ERROR
    assert "nx = 4, but this FMU has 3" in m.last() and "fmi3GetContinuousStateDerivatives" in m.last(), m.last()
    m.free()


def test_page_speaks_fmi3(unzipped):
    # FMI 3.0 names its types Float64 and Int32 and has no canInterpolateInputs attribute
    page = (unzipped["FAVStrut"] / "documentation" / "index.html").read_text()
    assert "<td class='type'>Float64</td>" in page and "<td class='type'>Real</td>" not in page
    assert "canInterpolateInputs" not in page and "the FMU takes no input derivatives" in page
    assert "fmi3InstantiateModelExchange" in page
