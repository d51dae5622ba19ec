"""Tier 3: the built FMUs through the raw FMI caller, as an external co-simulation master drives them.

The master feeds a sampled sine road with the chord slope du = (u_{k+1} - u_k)/h,
so the FMU integrates the exact piecewise-linear interpolant of the samples:
at 200 steps per period its first harmonic has gain 1 - (omega h)^2/12 = 1 - 8.2e-5
and no phase shift, well inside the tolerances below.
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from airsusp_fmu.closed_forms import one_mass
from airsusp_fmu.compliance.raw import ERROR, OK, WARNING, FMIStatusError, RawInstance
from airsusp_fmu.physics import BPRParams, FAVParams, QuarterCar, chi_star, h_star

from helpers import settle_time, steady_response

pytestmark = pytest.mark.fmu

STEPS_PER_PERIOD = 200


class Master:
    """A minimal co-simulation master over the raw caller: start values by name; a call that answers worse
    than fmi2Warning raises :class:`FMIStatusError` (its status and the FMU's messages), as a master stops."""

    def __init__(self, path, name="inst", start=None, logging=False):
        self.raw = RawInstance(path, name, logging=logging)
        self.md = read_model_description(str(path))
        self.vr = self.raw.vr
        self.outputs = [v.name for v in self.raw.binary.variables if v.causality == "output"]
        self.raw.initialize(start or {}, start=0.0)

    @property
    def fmu(self):
        """fmpy's FMU2Slave of the same instance, for the calls this master does not wrap (fmpy raises on an error)."""
        return self.raw.slave

    @property
    def t(self):
        return self.raw.time

    @t.setter
    def t(self, value):
        self.raw.time = value

    def _ok(self, status, function):
        return self.raw.require(status, function)

    def set(self, name, value):
        self._ok(self.raw.set(name, value), "Set")

    def set_real(self, **values):
        self._ok(self.raw.set_real(**values), "SetReal")

    def get(self, *names):
        status, values = self.raw.get_reals(names)
        self._ok(status, "GetReal")
        return values

    def step(self, h, t=None, **inputs):
        """Set ``inputs`` by name, then fmi2DoStep by ``h`` from ``t`` (default the running time)."""
        if inputs:
            self.set_real(**inputs)
        self._ok(self.raw.do_step(self.t if t is None else t, h), "DoStep")

    def restart(self, start=None):
        """fmi2Reset and initialize again: a run that starts over at t = 0 must (the instance keeps its time)."""
        self._ok(self.raw.reset(), "Reset")
        self.raw.initialize(start or {}, start=0.0)

    def get_state(self):
        status, state = self.raw.get_state()
        self._ok(status, "GetFMUstate")
        return state

    def set_state(self, state):
        self._ok(self.raw.set_state(state), "SetFMUstate")

    def free_state(self, state):
        self._ok(self.raw.free_state(state), "FreeFMUstate")

    def serialize(self, state):
        status, blob = self.raw.serialize(state)
        self._ok(status, "SerializeFMUstate")
        return blob

    def deserialize(self, blob):
        status, state = self.raw.deserialize(blob)
        self._ok(status, "DeSerializeFMUstate")
        return state

    def free(self):
        # in state error the standard allows only reset and free: fmi2Terminate answers fmi2Error there
        assert self.raw.terminate() in (OK, WARNING, ERROR)
        self.raw.free()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.free()


def steady_gain(master, omega, amplitude=1e-3, settle_s=25.0, fit_periods=4, inputs=("u", "du"), out="z"):
    """Complex out/input amplitude ratio after settling, fitted over whole periods (an fmpy master's loop)."""
    value, rate = inputs

    def step(t, h, u, du):
        master.step(h, t, **{value: u, rate: du})
    return steady_response(step, lambda u, du: master.get(out)[0], amplitude, omega, STEPS_PER_PERIOD,
                           settle_s, fit_periods)


# ----------------------------------------------------------------------------- compliance
@pytest.mark.parametrize("name", ["BPRQuarterCar", "FAVQuarterCar", "PassiveQuarterCar", "BPRStrut", "FAVStrut"])
def test_fmpy_validate_is_clean(fmu_paths, name):
    assert validate_fmu(str(fmu_paths[name])) == []


def test_fmpy_validate_command_line(fmu_paths):
    # what a CI compliance job runs: `fmpy validate X.fmu` (here as python -m fmpy)
    res = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmu_paths["BPRQuarterCar"])],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "No problems found" in res.stdout


def test_model_description_declares_what_a_host_needs(fmu_paths):
    md = read_model_description(str(fmu_paths["BPRQuarterCar"]))
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and not cs.needsExecutionTool
    assert not cs.canInterpolateInputs       # pythonfmu cannot take input derivatives
    assert md.defaultExperiment is not None and md.defaultExperiment.stepSize
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description
        if v.type == "Real":
            assert v.unit in units, v.name
    assert {v.name: v.displayUnit for v in md.modelVariables}["P_S0"] == "bar"


# ----------------------------------------------------------------------------- transmissibility
@pytest.mark.parametrize("arch", ["BPR", "FAV"])
def test_linear_transmissibility_matches_eq27(fmu_paths, arch):
    params = BPRParams() if arch == "BPR" else FAVParams()
    co = one_mass.coefficients(params)
    # the transient has fallen to e^-12 = 6e-6 of its start (12 time constants of the slowest mode of the
    # linearized model's A): far below the 0.5 % compared
    settle = settle_time(QuarterCar(params).A)
    with Master(fmu_paths[f"{arch}QuarterCar"]) as m:
        for chi in (0.5, 1.0, chi_star(6.0), 1.8, 3.0):
            m.restart()
            H = steady_gain(m, chi * co["omega_n"], settle_s=settle)
            Ha = one_mass.transmissibility_dimensionless(chi, co["psi"], co["lambda"])
            # Eq. 27/31: within 0.5 % in magnitude and 0.5 degrees in phase
            assert abs(H) == pytest.approx(abs(Ha), rel=5e-3), chi
            assert abs(math.degrees(np.angle(H / Ha))) < 0.5, chi


@pytest.mark.parametrize("arch", ["BPR", "FAV"])
@pytest.mark.parametrize("r_factor", [0.3, 1.0, 3.0])
def test_invariant_point_for_any_R(fmu_paths, arch, r_factor):
    params = BPRParams() if arch == "BPR" else FAVParams()
    R = params.R * r_factor
    co = one_mass.coefficients(params.replace(R=R))
    settle = settle_time(QuarterCar(params.replace(R=R)).A)   # the transient at e^-12 of its start
    with Master(fmu_paths[f"{arch}QuarterCar"], start={"R": R}) as m:
        H = steady_gain(m, chi_star(co["lambda"]) * co["omega_n"], settle_s=settle)
    # Eq. 32: |H(j chi*)| = (lambda + 1)/(lambda - 1) = 1.4 for lambda = 6, whatever R (psi)
    assert abs(H) == pytest.approx(h_star(co["lambda"]), rel=5e-3)


@pytest.mark.parametrize("arch,resistance", [("BPR", 1), ("FAV", 1), ("BPR", 2), ("FAV", 2)])
def test_nonlinear_at_1mm_within_1pct_of_linear(fmu_paths, arch, resistance):
    params = BPRParams() if arch == "BPR" else FAVParams()
    co = one_mass.coefficients(params)
    with Master(fmu_paths[f"{arch}QuarterCar"], start={"linearized": False, "resistance": resistance}) as m:
        for chi in (1.0, chi_star(6.0)):
            m.restart({"linearized": False, "resistance": resistance})
            # settled as the linearized model to e^-12 (its modes are the nonlinear one's within 1 % at 1 mm)
            H = steady_gain(m, chi * co["omega_n"], amplitude=1e-3, settle_s=settle_time(QuarterCar(params).A),
                            fit_periods=2)
            Ha = one_mass.transmissibility_dimensionless(chi, co["psi"], co["lambda"])
            # nonlinear model at 1 mm road amplitude: |H| within 1 % of the linear Eq. 27
            assert abs(H) == pytest.approx(abs(Ha), rel=1e-2), chi


@pytest.mark.parametrize("arch", ["BPR", "FAV"])
def test_strut_dynamic_stiffness_low_and_high_frequency(fmu_paths, arch):
    params = BPRParams() if arch == "BPR" else FAVParams()
    co = one_mass.coefficients(params)
    with Master(fmu_paths[f"{arch}Strut"]) as m:
        w_low = co["omega_zero"] / 50.0
        w_high = co["omega_pole"] * 50.0
        K_low = steady_gain(m, w_low, amplitude=1e-3, settle_s=10 / co["omega_pole"] + 2 * math.pi / w_low,
                            fit_periods=2, inputs=("x", "dx"), out="F_dyn")
        m.restart()
        # the transient is the pole's alone (K(s) has its one pole at -omega_pole), so 10 of its time constants
        # leave e^-10 = 4.5e-5 of it: far below the 0.5 % compared
        K_high = steady_gain(m, w_high, amplitude=1e-3, settle_s=10 / co["omega_pole"],
                             fit_periods=2, inputs=("x", "dx"), out="F_dyn")
    # Eq. 16 / 24: |F/x| -> k_low (BPR k_S, FAV k_SA) well below the zero and k_high (BPR k_S + k_D,
    # FAV k_S) well above the pole; at a factor 50 from the corners the exact value differs from the
    # asymptote by < 0.1 % (BPR) / 2 % (FAV), so compare with the exact Eq. 16/24 to 0.5 % and the asymptote to 3 %
    for K, w, k_asym in ((K_low, w_low, co["k_low"]), (K_high, w_high, co["k_high"])):
        Ka = one_mass.dynamic_stiffness(params, w)
        assert abs(K) == pytest.approx(abs(Ka), rel=5e-3)
        assert abs(math.degrees(np.angle(K / Ka))) < 0.5
        assert abs(K) == pytest.approx(k_asym, rel=3e-2)
    expected = {"BPR": (22586.7, 135520.0), "FAV": (13734.0, 82404.0)}[arch]
    assert co["k_low"] == pytest.approx(expected[0], rel=1e-4)
    assert co["k_high"] == pytest.approx(expected[1], rel=1e-4)


def test_passive_reference(fmu_paths):
    with Master(fmu_paths["PassiveQuarterCar"]) as m:
        w = 2 * math.pi * 1.4
        H = steady_gain(m, w, settle_s=10.0)
    # Eq. 34 at omega = omega_n: (2 zeta j + 1) / (2 zeta j)
    Ha = (2 * 0.35j + 1) / (2 * 0.35j)
    assert abs(H) == pytest.approx(abs(Ha), rel=5e-3)


# ----------------------------------------------------------------------------- any step size
@pytest.mark.parametrize("name", ["BPRQuarterCar", "FAVQuarterCar"])
def test_result_does_not_depend_on_slicing(fmu_paths, name):
    a, b = Master(fmu_paths[name], "a"), Master(fmu_paths[name], "b")
    try:
        a.step(0.12, u=1e-3, du=0.03)
        for k in range(12):
            b.step(0.01, u=1e-3 + 0.03 * 0.01 * k, du=0.03)
        za, zb = a.get("z", "P_S"), b.get("z", "P_S")
    finally:
        a.free(); b.free()
    # linearized: exact integration, equal to 1e-9 relative
    assert za[0] == pytest.approx(zb[0], rel=1e-9)
    assert za[1] == pytest.approx(zb[1], rel=1e-12)


# ----------------------------------------------------------------------------- state
@pytest.mark.parametrize("name,start", [("BPRQuarterCar", {}), ("BPRQuarterCar", {"linearized": False}),
                                        ("FAVStrut", {"linearized": False, "resistance": 3})])
def test_state_save_restore_and_serialize_exact(fmu_paths, name, start):
    m = Master(fmu_paths[name], start=start)
    w, dw = ("u", "du") if "Quarter" in name else ("x", "dx")
    outs = m.outputs
    h = 0.004

    def run(n):
        rows = []
        for _ in range(n):
            t = m.t
            m.step(h, **{w: 0.01 * math.sin(9 * t), dw: 0.09 * math.cos(9 * t)})
            rows.append(m.get(*outs))
        return rows

    try:
        run(60)
        t1 = m.t
        state = m.get_state()
        blob = m.serialize(state)
        first = run(80)
        m.set_state(state)
        m.t = t1
        again = run(80)
        assert again == first                               # to the last bit
        restored = m.deserialize(blob)
        m.set_state(restored)
        m.t = t1
        assert run(80) == first
        m.free_state(state)
        m.free_state(restored)
        # a second instance restored from the serialized bytes continues identically
        other = Master(fmu_paths[name], "other", start=start)
        st2 = other.deserialize(blob)
        other.set_state(st2)
        other.t = t1
        m, keep = other, m
        assert run(80) == first
        other.free()
        m = keep
    finally:
        m.free()


def test_two_instances_are_independent(fmu_paths):
    a = Master(fmu_paths["FAVQuarterCar"], "a")
    b = Master(fmu_paths["FAVQuarterCar"], "b", start={"R": 2e7})
    solo = Master(fmu_paths["FAVQuarterCar"], "solo")
    try:
        for k in range(200):
            u = 1e-3 * math.sin(0.05 * k)
            a.step(0.005, u=u, du=0.0)
            b.step(0.005, u=-u, du=0.0)
            solo.step(0.005, u=u, du=0.0)
        assert a.get("z", "P_S", "P_A") == solo.get("z", "P_S", "P_A")
        assert b.get("z")[0] != a.get("z")[0]
    finally:
        a.free(); b.free(); solo.free()


def test_many_instances_in_one_process(fmu_paths):
    # guards the pythonfmu #228 workaround in fmu_src/pythonfmu/*.py: 25 instances of two FMUs, alive together
    masters = [Master(fmu_paths["BPRQuarterCar" if k % 2 else "BPRStrut"], f"i{k}") for k in range(25)]
    try:
        for m in masters:
            m.step(0.01, **({"u": 1e-3, "du": 0.0} if "u" in m.vr else {"x": 1e-3, "dx": 0.0}))
        z = [m.get("z")[0] for m in masters if "z" in m.vr]
        assert len(set(z)) == 1 and z[0] != 0.0
    finally:
        for m in masters:
            m.free()


# ----------------------------------------------------------------------------- bad input
def _expect_error(call, status=ERROR):
    with pytest.raises(FMIStatusError) as err:
        call()
    assert err.value.status == status
    return err


@pytest.mark.parametrize("name,value,needle", [
    ("A_S", -1.0, "A_S = -1.0 m2 violates the rule: finite and > 0"),
    ("P_D0", 9.0e4, "P_D0 = 90000.0 Pa violates the rule: finite and > P_atm"),
    ("gamma", 0.9, "gamma = 0.9 violates the rule: finite and 1 < value <= 5/3"),
    ("gamma", 1e10, "gamma = 10000000000 violates the rule: finite and 1 < value <= 5/3 (an ideal gas"),
    ("h_D", 0.5, "h_D = 0.5 m violates the rule: A_D*h_D <= V_D0"),
    ("M", 600.0, "P_S0 = 600000.0 Pa violates the rule: (P - P_atm)*A_S = M*g"),
    ("b", 1.5, "b = 1.5 violates the rule: finite and 0 <= b < 1"),
])
def test_bad_parameter_gives_fmi2error_with_message(fmu_paths, name, value, needle):
    with RawInstance(fmu_paths["BPRQuarterCar"], "bad", logging=False) as f:
        assert f.enter_init(0.0) == OK
        assert f.set(name, value) == OK
        assert f.exit_init() == ERROR
        assert any(s == ERROR and needle in m for s, _, m in f.messages), f.messages
        assert f.do_step(0.0, 0.01) == ERROR                     # refuses to step until reset
        assert f.reset() == OK                                     # fmi2Reset clears the error state
        f.initialize(start=0.0)
        assert f.do_step(0.0, 0.01) == OK
        assert f.terminate() == OK


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_nonfinite_road_gives_error(fmu_paths, value):
    with Master(fmu_paths["FAVQuarterCar"]) as m:
        _expect_error(lambda: m.set_real(u=value))
        _expect_error(lambda: m.step(0.01))
        assert not any(math.isnan(x) for x in m.get("z", "F", "P_S"))  # never NaN outputs


def test_strut_extension_beyond_semistroke_gives_error(fmu_paths):
    with Master(fmu_paths["BPRStrut"]) as m:
        _expect_error(lambda: m.set_real(x=0.1001))


def test_quarter_car_stroke_beyond_semistroke_gives_error(fmu_paths):
    with Master(fmu_paths["PassiveQuarterCar"]) as m:          # a road set beyond the semi-stroke
        _expect_error(lambda: m.set_real(u=0.25))
    with Master(fmu_paths["BPRQuarterCar"]) as m:              # a ramp that leaves it during the step
        m.set_real(u=0.0, du=20.0)                              # 20 m/s for 10 ms: 0.2 m of road
        _expect_error(lambda: m.step(0.01))
        assert m.get("z") == [0.0]                              # the state stays at the step's start


def test_parameter_after_initialization_gives_error(fmu_paths):
    with Master(fmu_paths["BPRStrut"]) as m:
        _expect_error(lambda: m.set_real(R=1e7))


def test_resistance_out_of_range_gives_error(fmu_paths):
    with RawInstance(fmu_paths["FAVStrut"], "r", logging=False) as f:   # freed in state error (no terminate)
        f.enter_init(0.0)
        assert f.set("resistance", 0) == ERROR
        assert f.reset() == OK                # after fmi2Error the standard allows no set before fmi2Reset
        f.enter_init(0.0)
        statuses = [f.set("linearized", True), f.set("resistance", 3)]
        statuses.append(f.exit_init() if max(statuses) == OK else max(statuses))
        assert ERROR in statuses and max(statuses) == ERROR, statuses


@pytest.mark.parametrize("name", ["BPRQuarterCar", "FAVStrut"])
def test_fmu_carries_its_documentation(fmu_paths, name):
    import zipfile
    with zipfile.ZipFile(fmu_paths[name]) as z:
        page = z.read("documentation/index.html").decode()
    md = read_model_description(str(fmu_paths[name]))
    for v in md.modelVariables:
        assert f"<code>{v.name}</code>" in page
    assert "LD_PRELOAD" in page and "fmi2Error" in page


def test_start_values_read_back_to_the_same_double(fmu_paths):
    from airsusp_fmu.physics import BPRParams
    md = read_model_description(str(fmu_paths["BPRQuarterCar"]))
    start = {v.name: v.start for v in md.modelVariables if v.type == "Real" and v.start is not None}
    for name, value in BPRParams().as_dict().items():
        if isinstance(value, float):
            assert float(start[name]) == value, name           # bit for bit


def test_repeated_simulate_fmu_in_one_process_unloads_cleanly(fmu_paths):
    # fmpy's simulate_fmu extracts and loads the FMU anew each call; the status layer must unload
    # pythonfmu's library with its own, or copies pile up (measured: 240 mappings after 40 calls
    # without it, and once a heap corruption at exit); with it one copy (about 6 mappings) remains
    code = f"""
import fmpy
for k in range(40):
    r = fmpy.simulate_fmu({str(fmu_paths['FAVQuarterCar'])!r}, stop_time=0.05, output_interval=0.01,
                          start_values={{'R': 8e6 + k}})
print(sum('pythonfmu-export' in line for line in open('/proc/self/maps')), r['z'][-1])
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    mappings = int(res.stdout.split()[0])
    assert mappings < 20


def test_a_name_never_rebuilds_over_a_file_that_is_not_its_own_build(fmu_paths, tmp_path):
    # a name in a folder that held another kind's FMU (a native one where the pythonfmu one belongs, as with
    # fmu_dir=build/fmus/native) or a file of the user's rebuilt it there: the file a user gave was overwritten
    import shutil
    from airsusp_fmu.host.locate import ForeignFMUError, resolve_fmu
    (tmp_path / "native").mkdir()
    own = tmp_path / "native" / "FAVStrut.fmu"            # the pythonfmu FMU where the native one belongs
    shutil.copyfile(fmu_paths["FAVStrut"], own)
    junk = tmp_path / "BPRStrut.fmu"
    junk.write_bytes(b"the user's own file")
    before = own.read_bytes()
    with pytest.raises(ForeignFMUError, match=r"FAVStrut.fmu is the pythonfmu kind of FAVStrut, where the name "
                                              r"'FAVStrut' means its native kind \(kind = 'native'\): it is not "
                                              r"rebuilt over; give its path"):
        resolve_fmu("FAVStrut", fmu_dir=tmp_path, kind="native")
    with pytest.raises(ForeignFMUError, match=r"BPRStrut.fmu is not an FMU built by airsusp-fmu \(it has no build "
                                              r"stamp\)"):
        resolve_fmu("BPRStrut", fmu_dir=tmp_path)
    assert own.read_bytes() == before and junk.read_bytes() == b"the user's own file"
    assert resolve_fmu(own) == own.resolve()              # by its path it opens as it is


def test_fmus_are_stamped_with_their_sources(fmu_paths, tmp_path):
    import json
    import zipfile
    from airsusp_fmu.export.build import STAMP, is_current, source_hash
    from airsusp_fmu.host.fmu import resolve_fmu
    assert all(is_current(p) for p in fmu_paths.values())
    # a copy whose stamp names other sources, in the driver's folder, is rebuilt when opened by name
    stale = tmp_path / "FAVStrut.fmu"
    with zipfile.ZipFile(fmu_paths["FAVStrut"]) as zin, zipfile.ZipFile(stale, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, json.dumps({"source_hash": "old"}) if item.filename == STAMP else data)
    assert not is_current(stale)
    path = resolve_fmu("FAVStrut", fmu_dir=tmp_path)
    assert is_current(path)
    with zipfile.ZipFile(path) as z:
        assert json.loads(z.read(STAMP))["source_hash"] == source_hash()
