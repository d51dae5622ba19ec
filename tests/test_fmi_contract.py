"""Tier 3: the FMI 2.0 error contract of the built FMUs, call by call, through fmpy's raw fmi2* functions.

Every refused call returns fmi2Error with a log message, never fmi2Fatal, a crash or a
silent fmi2OK; the instance then stays usable (fmi2Reset, or fmi2SetFMUstate of a state
saved before). fmi2Discard only where a shorter step succeeds.
"""
from __future__ import annotations

import ctypes
import math
import re
import struct
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import fmi2Real

from airsusp_fmu.export.build import BuildError, _model_guid, check_pythonfmu_version
from airsusp_fmu.export.common import include_dir
from airsusp_fmu.physics import FAVParams, Strut

from airsusp_fmu.compliance.raw import (DISCARD, ERROR, LAST_SUCCESSFUL_TIME, OK, TERMINATED, RawInstance,
                                        printf_formatted)
from fmu_kinds import KINDS, fmu_of

pytestmark = pytest.mark.fmu


def _usable_after_reset(f: RawInstance) -> None:
    """fmi2Reset brings an instance in state error back: it initializes and steps."""
    assert f.call("Reset") == OK
    f.initialize()
    assert f.do_step(0.0, 0.01) == OK
    st, values = f.get_values("Real", f.outputs)
    assert st == OK and all(math.isfinite(v) for v in values)


# ----------------------------------------------------------------------------- value references
@pytest.mark.parametrize("kind", ["Real", "Integer", "Boolean", "String"])
@pytest.mark.parametrize("direction", ["get", "set"])
def test_unknown_value_reference_is_an_error_not_fatal(fmu_paths, kind, direction):
    with RawInstance(fmu_paths["BPRQuarterCar"]) as f:
        f.initialize()
        if direction == "get":
            st, _ = f.get_values(kind, [9999])
        else:
            st = f.set_values(kind, [9999], ["x" if kind == "String" else 1])
        assert st == ERROR
        assert any("9999 is not a value reference of this FMU" in m for m in f.errors()), f.messages
        _usable_after_reset(f)


def test_wrong_type_and_output_references_are_errors(fmu_paths):
    with RawInstance(fmu_paths["FAVStrut"]) as f:
        f.initialize()
        st, _ = f.get_values("Integer", [f.vr["F"]])
        assert st == ERROR and any(f"{f.vr['F']} (F) is a Real, not an Integer" in m for m in f.errors())
        _usable_after_reset(f)
        assert f.set_real(F=1.0) == ERROR
        assert any("(F) is an output: it cannot be set" in m for m in f.errors())
        _usable_after_reset(f)


# ----------------------------------------------------------------------------- serialized states
def _blob(f: RawInstance) -> bytes:
    st, state = f.get_state()
    assert st == OK
    st, blob = f.serialize(state)
    assert st == OK and f.free_state(state) == OK
    return blob


#: airsusp_state.h's airsusp_serial_header (x86-64): magic, version, machine state, time, last successful
#: time, GUID hash, size of the bytes after it, their checksum
SERIAL_HEADER = struct.Struct("<8sIiddQQQ")
STEP_COMPLETE = 1 << 3  # FMI2SM_STEP_COMPLETE
#: AIRSUSP_SERIAL_VERSION of airsusp_state.h, which both kinds write
SERIAL_VERSION = int(re.search(r"#define AIRSUSP_SERIAL_VERSION (\d+)u",
                               (include_dir() / "airsusp_state.h").read_text())[1])


def fnv1a(data: bytes) -> int:
    """FNV-1a, 64 bit: offset basis 14695981039346656037, prime 1099511628211 (mod 2**64)."""
    h = 14695981039346656037
    for byte in data:
        h = ((h ^ byte) * 1099511628211) % 2 ** 64
    return h


@pytest.mark.parametrize("kind", KINDS)
def test_serialized_state_has_the_header_both_kinds_share(fmu_paths, kind):
    """Both kinds write airsusp_state.h's header with the standard FNV-1a of the GUID and of the bytes after
    it (the pythonfmu kind's status layer used an offset basis one digit short before)."""
    path = fmu_of(fmu_paths, kind, "BPRStrut")
    with RawInstance(path) as f:
        f.initialize()
        assert f.do_step(0.0, 0.01) == OK
        blob = _blob(f)
    magic, version, state, time, last, guid_hash, size, checksum = SERIAL_HEADER.unpack_from(blob)
    assert (magic, version, state) == (b"AIRSUSPS", SERIAL_VERSION, STEP_COMPLETE)
    assert time == pytest.approx(0.01, rel=1e-12) and last == pytest.approx(0.01, rel=1e-12)
    assert guid_hash == fnv1a(read_model_description(str(path)).guid.encode())
    assert size == len(blob) - SERIAL_HEADER.size and checksum == fnv1a(blob[SERIAL_HEADER.size:])


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("corrupt,why", [
    (lambda b: b"not a state", "shorter than the header"),
    (lambda b: bytes(64) + b, "no airsusp state header"),
    (lambda b: b[:-3], "its length does not match"),
    (lambda b: b[:-10] + bytes([b[-10] ^ 1]) + b[-9:], "checksum does not match"),
])
def test_deserializing_bytes_that_are_no_state_is_an_error(fmu_paths, corrupt, why, kind):
    with RawInstance(fmu_of(fmu_paths, kind, "FAVQuarterCar")) as f:
        f.initialize()
        blob = _blob(f)
        st, state = f.deserialize(corrupt(blob))
        assert st == ERROR and not state.value
        assert any("fmi2DeSerializeFMUstate" in m and why in m for m in f.errors()), f.messages
        _usable_after_reset(f)
        st, state = f.deserialize(blob)                        # the intact bytes still restore
        assert st == OK and f.set_state(state) == OK and f.free_state(state) == OK


@pytest.mark.parametrize("kind", KINDS)
def test_state_of_another_fmu_is_refused(fmu_paths, kind):
    with RawInstance(fmu_of(fmu_paths, kind, "BPRStrut"), "a") as a, \
            RawInstance(fmu_of(fmu_paths, kind, "FAVStrut"), "b") as b:
        a.initialize()
        b.initialize()
        st, _ = b.deserialize(_blob(a))
        assert st == ERROR and any("a state of another FMU" in m for m in b.errors())


# ----------------------------------------------------------------------------- call sequence
def test_do_step_after_terminate_is_refused(fmu_paths):
    with RawInstance(fmu_paths["PassiveQuarterCar"]) as f:
        f.initialize()
        assert f.do_step(0.0, 0.01) == OK
        assert f.call("Terminate") == OK
        assert f.do_step(0.01, 0.01) == ERROR
        assert "fmi2DoStep: not allowed in state terminated (allowed in: stepComplete)" in f.errors()[-1]
        st, (z,) = f.get_reals(["z"])                              # outputs can still be read
        assert st == OK and math.isfinite(z)
        _usable_after_reset(f)


def test_cancel_step_and_unprovided_functions_are_errors(fmu_paths):
    with RawInstance(fmu_paths["BPRStrut"]) as f:
        f.initialize()
        assert f.call("CancelStep") == ERROR
        assert "fmi2CancelStep: not allowed in state stepComplete" in f.errors()[-1]
        _usable_after_reset(f)
        vr = (ctypes.c_uint * 1)(f.vr["F"])
        order = (ctypes.c_int * 1)(1)
        value = (fmi2Real * 1)(0.0)
        assert f.call("GetRealOutputDerivatives", vr, ctypes.c_size_t(1), order, value) == ERROR
        assert "not provided by this FMU" in f.errors()[-1]


# ----------------------------------------------------------------------------- time
def test_step_that_does_not_start_at_the_instance_time_is_refused(fmu_paths):
    with RawInstance(fmu_paths["FAVQuarterCar"]) as f:
        f.initialize()
        assert f.do_step(5.0, 0.01) == ERROR
        msg = f.errors()[-1]
        assert "currentCommunicationPoint = 5.0 s is not the instance's time 0.0 s" in msg
        _usable_after_reset(f)                                   # now at t = 0.01
        assert f.do_step(0.0, 0.01) == ERROR                     # the same step again
        assert "currentCommunicationPoint = 0.0 s is not the instance's time 0.01 s" in f.errors()[-1]


def test_accumulated_rounding_is_accepted_and_a_restored_state_carries_the_time(fmu_paths):
    with RawInstance(fmu_paths["BPRQuarterCar"]) as f:
        f.initialize()
        h, t = 1e-3, 0.0
        for k in range(300):                                     # a master's running sum vs k h
            assert f.do_step(k * h * (1 + 1e-12), h) == OK, f.errors()
            t += h
        st, saved = f.get_state()
        assert st == OK
        assert f.do_step(300 * h, h) == OK
        assert f.set_state(saved) == OK                          # back to t = 0.3 s
        assert f.do_step(300 * h, h) == OK
        assert f.do_step(300 * h, h) == ERROR                    # 0.301 now: the step is not repeated
        assert f.set_state(saved) == OK                          # from state error, too
        assert f.do_step(0.3, h) == OK
        assert f.free_state(saved) == OK


def test_start_time_of_setup_experiment_is_the_first_communication_point(fmu_paths):
    with RawInstance(fmu_paths["FAVStrut"]) as f:
        f.initialize(start=2.5)
        assert f.do_step(2.5, 0.01) == OK
        assert f.real_status(LAST_SUCCESSFUL_TIME) == (OK, 2.51)
        assert f.do_step(0.0, 0.01) == ERROR


# ----------------------------------------------------------------------------- discard
def test_discarded_step_succeeds_in_halves_after_restoring_the_state(fmu_paths):
    # FAV strut, nonlinear, linear law with R = 300 Pa.s/kg (28000 times below the default): the
    # flow pole is so fast that the explicit sub-steps are stability-limited to ~6 us, so a 0.4 s step
    # needs about 65000 sub-steps, above the 50000 a step may take: fmi2Discard. Each 0.2 s half needs
    # about 33000 and completes.
    start = {"linearized": False, "resistance": 1, "R": 300.0}
    with RawInstance(fmu_paths["FAVStrut"]) as f:
        f.initialize(**start)
        assert f.set_real(x=0.0, dx=0.05) == OK
        st, before = f.get_state()
        assert st == OK
        assert f.do_step(0.0, 0.4) == DISCARD
        assert "retry with a smaller communication step" in f.messages[-1][2]
        assert f.boolean_status(TERMINATED) == (OK, 0)           # the FMU does not ask to stop
        assert f.real_status(LAST_SUCCESSFUL_TIME) == (OK, 0.0)
        assert f.do_step(0.0, 0.2) == ERROR                      # stepFailed: restore first
        assert "not allowed in state stepFailed" in f.errors()[-1]
        assert f.set_state(before) == OK
        for t in (0.0, 0.2):
            assert f.do_step(t, 0.2) == OK, f.errors()
        st, (F,) = f.get_reals(["F"])
        assert st == OK
    model = Strut(FAVParams(linearized=False, resistance=1, R=300.0))
    model.step(0.2, 0.0, 0.05)
    model.step(0.2, 0.01, 0.05)
    assert F == pytest.approx(model.outputs(0.02, 0.05)["F"], rel=1e-12)


# ----------------------------------------------------------------------------- NULL and instantiation
@pytest.mark.parametrize("name,args", [
    ("DoStep", (fmi2Real(0.0), fmi2Real(0.01), 1)), ("Reset", ()), ("Terminate", ()),
    ("EnterInitializationMode", ()), ("GetReal", (None, ctypes.c_size_t(0), None)),
    ("SetReal", (None, ctypes.c_size_t(0), None)), ("GetFMUstate", (None,)), ("SetFMUstate", (None,)),
    ("SetDebugLogging", (1, ctypes.c_size_t(0), None)),
])
def test_null_component_is_an_error(fmu_paths, name, args):
    with RawInstance(fmu_paths["FAVStrut"]) as f:
        assert getattr(f.dll, "fmi2" + name)(None, *args) == ERROR
        f.dll.fmi2FreeInstance(None)                             # ignored
        f.initialize()                                           # the real instance is untouched
        assert f.do_step(0.0, 0.01) == OK


def test_model_exchange_instantiation_is_refused_with_a_message(fmu_paths):
    with RawInstance(fmu_paths["FAVStrut"]) as f:
        comp = f.dll.fmi2Instantiate(b"me", 0, f.binary.guid.encode(), b"file:///nowhere", ctypes.byref(f.callbacks),
                                     0, 0)
        assert not comp
        assert "co-simulation only" in f.errors()[-1]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("given", ["{not-its-guid-50%}", None, "the other kind's"])
def test_a_wrong_guid_is_refused_naming_the_given_and_the_fmus_own(fmu_paths, kind, given):
    # pythonfmu's library does not compare the GUID: a host that mixed up two FMUs (here also the two kinds of
    # one model, whose interfaces agree but whose GUIDs differ) got an instance of the wrong one from the
    # pythonfmu kind; both kinds now refuse it with the same message, with the FMU's resources at hand
    path = fmu_of(fmu_paths, kind, "BPRQuarterCar")
    if given == "the other kind's":
        given = read_model_description(str(fmu_of(fmu_paths, KINDS[1 - KINDS.index(kind)], "BPRQuarterCar"))).guid
    with RawInstance(path) as f:                                 # its own GUID is taken
        resources = (Path(f.binary.unzipdir) / "resources").as_uri().encode()
        seen = len(f.messages)
        comp = f.dll.fmi2Instantiate(b"car1", 1, given.encode() if given else None, resources,
                                     ctypes.byref(f.callbacks), 0, 0)  # fmi2CoSimulation
        assert not comp
        shown = f'"{given}"' if given else "NULL"
        own = read_model_description(str(path)).guid
        assert [(m.status, m.category, printf_formatted(m.text)) for m in f.messages[seen:]] == [
            (ERROR, "logStatusError", f'BPRQuarterCar was given fmuGUID = {shown}, which is not its own GUID '
                                      f'"{own}" (the guid of its modelDescription.xml)')]
        f.initialize()                                           # the instance it has is untouched
        assert f.do_step(0.0, 0.01) == OK


@pytest.mark.parametrize("kind", KINDS)
def test_a_null_instance_name_is_an_instance_named_empty_in_both_kinds(fmu_paths, kind):
    # FMI 2.0 asks hosts for a non-NULL instanceName; the native kind took NULL as "", the pythonfmu kind refused
    # it ("instanceName is NULL"), so a host that passes NULL worked with one kind only; both now step
    path = fmu_of(fmu_paths, kind, "BPRQuarterCar")
    with RawInstance(path) as f:
        resources = (Path(f.binary.unzipdir) / "resources").as_uri().encode()
        comp = f.dll.fmi2Instantiate(None, 1, f.binary.guid.encode(), resources, ctypes.byref(f.callbacks), 0, 0)
        assert comp
        try:
            assert f.dll.fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0) == OK
            assert f.dll.fmi2EnterInitializationMode(comp) == OK
            assert f.dll.fmi2ExitInitializationMode(comp) == OK
            assert f.dll.fmi2DoStep(comp, 0.0, 0.01, 1) == OK
        finally:
            f.dll.fmi2FreeInstance(comp)


# ----------------------------------------------------------------------------- logging
def test_debug_logging_forwards_messages_by_category_with_their_status(fmu_paths):
    with RawInstance(fmu_paths["BPRStrut"], logging=False) as f:
        f.initialize()
        assert not [m for s, _, m in f.messages if s == OK]      # no debug message unless asked
        assert f.set_real(x=float("nan")) == ERROR               # errors always reach the host
        assert f.messages[-1] == (ERROR, "logStatusError", "x = nan m violates the rule: a finite number")
        assert f.call("Reset") == OK
        assert f.set_debug_logging(True) == OK                   # all categories
        f.initialize()
        assert (OK, "logAll", "initialized at t = 0.0 s: BPRParams linearized = True, resistance = 1") \
            in f.messages
        n = len(f.messages)
        assert f.call("Reset") == OK
        assert f.set_debug_logging(True, ["logStatusError"]) == OK
        f.initialize()
        assert not [m for s, _, m in f.messages[n:] if s == OK]  # logAll is not among the chosen
        assert f.set_real(dx=float("inf")) == ERROR
        assert f.messages[-1][:2] == (ERROR, "logStatusError")


def test_turbulent_flow_warning_reaches_the_host_with_its_status(fmu_paths):
    with RawInstance(fmu_paths["BPRStrut"], logging=False) as f:
        f.initialize(linearized=False, resistance=2)
        for k in range(40):
            t = 0.005 * k
            assert f.set_real(x=0.01 * math.sin(8.8 * t), dx=0.088 * math.cos(8.8 * t)) == OK
            assert f.do_step(t, 0.005) in (OK, 1)
        warnings = [(c, m) for s, c, m in f.messages if s == 1]
        assert len(warnings) == 1 and warnings[0][0] == "logStatusWarning" and "Reynolds" in warnings[0][1]


@pytest.mark.parametrize("kind", KINDS)
def test_percent_in_a_message_reaches_a_printf_host_exactly(fmu_paths, kind):
    # each kind's C layer doubles every '%' of a message once, so a host that formats the message
    # printf-style (as the FMI logger's signature invites) shows it as it was written; the slave does not
    # touch it
    with RawInstance(fmu_of(fmu_paths, kind, "FAVStrut")) as f:
        assert f.set_debug_logging(True, ["bogus%s%d%%"]) == ERROR
        status, category, raw = f.messages[-1]
        assert (status, category) == (ERROR, "logStatusError")
        assert printf_formatted(raw) == ('fmi2SetDebugLogging: categories[0] = "bogus%s%d%%" is not a log '
                                         'category of this FMU (logStatusWarning, logStatusDiscard, '
                                         'logStatusError, logStatusFatal, logAll)')
        assert raw.count("%") == 2 * "bogus%s%d%%".count("%")


# ----------------------------------------------------------------------------- build
@pytest.mark.parametrize("version", ["0.6.9", "0.7.1", "1.0.0"])
def test_build_refuses_another_pythonfmu_in_one_line(version):
    with pytest.raises(BuildError) as err:
        check_pythonfmu_version(version)
    msg = str(err.value)
    assert "\n" not in msg and f"pythonfmu {version} found" in msg and "pythonfmu==0.7.0" in msg
    check_pythonfmu_version("0.7.0")


@pytest.mark.parametrize("guid", [None, "", "{guid-\u00e9}"])
def test_build_refuses_a_guid_the_status_layer_cannot_hold(tmp_path, guid):
    # the status layer is compiled with the FMU's GUID in it: without a usable one it could not check fmuGUID
    fmu = tmp_path / "X.fmu"
    attribute = "" if guid is None else f' guid="{guid}"'
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", f'<fmiModelDescription fmiVersion="2.0" modelName="X"{attribute}/>')
    with pytest.raises(BuildError) as err:
        _model_guid(fmu)
    assert "\n" not in str(err.value) and str(err.value).startswith("X.fmu: the modelDescription.xml has guid = ")
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", '<fmiModelDescription fmiVersion="2.0" guid="{a-b}"/>')
    assert _model_guid(fmu) == "{a-b}"
