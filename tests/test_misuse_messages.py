"""Both kinds word a misused call the same, letter for letter, and return the same status.

A call at the wrong time (the state machine), a step from another time, a garbage or foreign FMU
state, bytes that are not a serialized state, a NULL argument, a function the FMU does not provide:
the pythonfmu kind's status layer and the native kind's FMI layer format these from one table of
messages (``fmi2_messages.h``); a value reference a call cannot use is worded from the slave's
``VR_MESSAGES``, which the build generates into the native FMU's interface header. So a master's log reads the same whichever kind it loaded. The test
drives each case on a fresh instance of each kind and compares, call by call, the status and every
message the host's logger received (fmpy's logger callback). Only the size of a kind's own
serialized state may differ (pickled Python behind the header in one, a C struct in the other).
"""
from __future__ import annotations

import ctypes
import random
import re
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import fmi2Boolean, fmi2FMUstate, fmi2Real

from airsusp_fmu.compliance.raw import DISCARD, OK, RawInstance
from fmu_kinds import fmu_of

pytestmark = pytest.mark.fmu

def Probe(path) -> RawInstance:
    """A raw instance that keeps, per call, (call, status, the messages of status fmi2Warning and worse it logged)."""
    return RawInstance(path, name="probe", trace=True)


def _garbage(n, seed=15):
    rng = random.Random(seed)
    return bytes(rng.randrange(256) for _ in range(n))


def _garbage_state():
    buf = ctypes.create_string_buffer(_garbage(512), 512)
    return buf, ctypes.cast(buf, fmi2FMUstate)


def _serialized(p):
    st, state = p.get_state()
    assert st == OK
    st, blob = p.serialize(state)
    assert st == OK
    p.free_state(state)
    return blob


def _set_garbage_state(p):
    p.initialize()
    buf, state = _garbage_state()
    p.set_state(state)


def _free_garbage_state(p):
    p.initialize()
    buf, state = _garbage_state()
    p.free_state(state)


def _size_of_garbage_state(p):
    p.initialize()
    buf, state = _garbage_state()
    size = ctypes.c_size_t()
    p.call("SerializedFMUstateSize", state, ctypes.byref(size))


def _serialize_garbage_state(p):
    p.initialize()
    buf, state = _garbage_state()
    out = ctypes.create_string_buffer(4096)
    p.call("SerializeFMUstate", state, out, ctypes.c_size_t(4096))


def _serialize_into_a_short_buffer(p):
    p.initialize()
    st, state = p.get_state()
    out = ctypes.create_string_buffer(16)
    p.call("SerializeFMUstate", state, out, ctypes.c_size_t(16))
    p.free_state(state)


def _deserialize(make_blob):
    def case(p):
        p.initialize()
        p.deserialize(make_blob(p))
    return case


def _corrupted(p):
    blob = bytearray(_serialized(p))
    blob[-3] ^= 0xFF
    return bytes(blob)


def _foreign(p):
    other = Probe(p.path_of_twin)
    other.initialize()
    blob = _serialized(other)
    other.free()
    return blob


def _set_overwritten_garbage(p):
    p.initialize()
    buf, state = _garbage_state()
    holder = fmi2FMUstate(state.value)
    p.call("GetFMUstate", ctypes.byref(holder))


def _null_values(p):
    p.initialize()
    p.call("SetReal", None, ctypes.c_size_t(2), None)
    p.call("GetReal", None, ctypes.c_size_t(2), None)


def _status(kind_fn, kind):
    def case(p):
        p.initialize()
        p.do_step(0.0, 1e-3)
        value = {"Status": ctypes.c_int, "RealStatus": fmi2Real, "IntegerStatus": ctypes.c_int,
                 "BooleanStatus": fmi2Boolean, "StringStatus": ctypes.c_char_p}[kind_fn]()
        p.call("Get" + kind_fn, ctypes.c_int(kind), ctypes.byref(value))
    return case


CASES = {
    "doStep before setup": lambda p: p.do_step(0.0, 1e-3),
    "doStep in initialization mode": lambda p: (p.setup(), p.call("EnterInitializationMode"), p.do_step(0.0, 1e-3)),
    "doStep from another time": lambda p: (p.initialize(), p.do_step(5.0, 1e-3)),
    "doStep from the start again": lambda p: (p.initialize(), p.do_step(0.0, 0.25), p.do_step(0.0, 0.25)),
    "doStep past the stop time": lambda p: (p.setup(0.0, 0.01), p.call("EnterInitializationMode"),
                                            p.call("ExitInitializationMode"), p.do_step(0.0, 0.005),
                                            p.do_step(0.005, 0.005), p.do_step(0.01, 0.015)),
    "doStep of a negative size": lambda p: (p.initialize(), p.do_step(0.0, -1e-3)),
    "doStep after terminate": lambda p: (p.initialize(), p.call("Terminate"), p.do_step(0.0, 1e-3)),
    "doStep after an error": lambda p: (p.initialize(), p.do_step(1.0, 1e-3), p.do_step(0.0, 1e-3)),
    "enterInitializationMode twice": lambda p: (p.setup(), p.call("EnterInitializationMode"),
                                                 p.call("EnterInitializationMode")),
    "exitInitializationMode first": lambda p: p.call("ExitInitializationMode"),
    "setupExperiment after initialization": lambda p: (p.initialize(), p.setup()),
    "cancelStep": lambda p: (p.initialize(), p.call("CancelStep")),
    "setupExperiment start not finite": lambda p: p.setup(float("nan")),
    "setupExperiment stop before start": lambda p: p.call("SetupExperiment", fmi2Boolean(0), fmi2Real(0.0),
                                                            fmi2Real(1.0), fmi2Boolean(1), fmi2Real(0.5)),
    "setupExperiment tolerance outside its rule": lambda p: p.call("SetupExperiment", fmi2Boolean(1), fmi2Real(0.1),
                                                                    fmi2Real(0.0), fmi2Boolean(0), fmi2Real(0.0)),
    "setupExperiment tolerance not finite": lambda p: p.call("SetupExperiment", fmi2Boolean(1),
                                                              fmi2Real(float("nan")), fmi2Real(0.0), fmi2Boolean(0),
                                                              fmi2Real(0.0)),
    "setDebugLogging unknown category": lambda p: p.set_debug_logging(True, ["logStatusWarning", "logEvents"]),
    "setFMUstate garbage": _set_garbage_state,
    "setFMUstate NULL": lambda p: (p.initialize(), p.set_state(fmi2FMUstate())),
    "freeFMUstate garbage": _free_garbage_state,
    "serializedFMUstateSize garbage": _size_of_garbage_state,
    "serializeFMUstate garbage": _serialize_garbage_state,
    "serializeFMUstate short buffer": _serialize_into_a_short_buffer,
    "getFMUstate into garbage": _set_overwritten_garbage,
    "getFMUstate NULL": lambda p: (p.initialize(), p.call("GetFMUstate", None)),
    "deSerializeFMUstate garbage": _deserialize(lambda p: _garbage(512)),
    "deSerializeFMUstate too short": _deserialize(lambda p: _garbage(10)),
    "deSerializeFMUstate cut": _deserialize(lambda p: _serialized(p)[:-8]),
    "deSerializeFMUstate corrupted": _deserialize(_corrupted),
    "deSerializeFMUstate of another FMU": _deserialize(_foreign),
    "NULL values": _null_values,
    "getDirectionalDerivative": lambda p: (p.initialize(), p.call("GetDirectionalDerivative", None, 0, None, 0,
                                                                  None, None)),
    "setRealInputDerivatives": lambda p: (p.initialize(), p.call("SetRealInputDerivatives", None, 0, None, None)),
    "getRealOutputDerivatives": lambda p: (p.initialize(), p.call("GetRealOutputDerivatives", None, 0, None, None)),
    "getStatus": _status("Status", 0),
    "getRealStatus doStepStatus": _status("RealStatus", 0),
    "getIntegerStatus": _status("IntegerStatus", 0),
    "getBooleanStatus doStepStatus": _status("BooleanStatus", 0),
    "getStringStatus": _status("StringStatus", 0),
    "getReal of an unknown reference": lambda p: (p.initialize(), p.get_values("Real", [9999])),
    "getReal of an Integer and an unknown reference": lambda p: (p.initialize(),
                                                                 p.get_values("Real", [p.vr["resistance"], 9999])),
    "setReal of an output": lambda p: (p.initialize(), p.set_values("Real", [p.vr["z"]], [0.5])),
    "setInteger of a Real": lambda p: (p.setup(), p.call("EnterInitializationMode"),
                                       p.set_values("Integer", [p.vr["M"]], [1])),
    "setReal of a dimensionless parameter to NaN": lambda p: (p.setup(), p.call("EnterInitializationMode"),
                                                              p.set_values("Real", [p.vr["b"]], [float("nan")])),
    "setReal of a dimensionless parameter after initialization": lambda p: (p.initialize(),
                                                                            p.set_values("Real", [p.vr["b"]], [0.3])),
    "getReal in initialization mode of a road past the stroke": lambda p: (
        p.setup(), p.call("EnterInitializationMode"), p.set_values("Real", [p.vr["u"]], [0.3]),
        p.get_values("Real", [p.vr["stroke"], p.vr["P_DB"]])),   # was -1.92 MPa with fmi2OK
    "getBoolean of a Real": lambda p: (p.initialize(), p.get_values("Boolean", [p.vr["z"]])),
    "getString": lambda p: (p.initialize(), p.get_values("String", [0])),
    "setString": lambda p: (p.initialize(), p.set_values("String", [0, 9999], ["a", "b"])),
}


#: the byte counts of a kind's own serialized state (cut, corrupted, of another FMU, the size it needs)
_STATE_SIZE = re.compile(r"\b\d+(?= bytes are not)|(?<=less than the )\d+(?= that)")
#: the last value reference an unknown one is told of: the native kind has Model Exchange's state and
#: derivative variables after the co-simulation interface's (checked against each modelDescription)
_LAST_VR = re.compile(r"(?<=is not a value reference of this FMU \(0 to )\d+(?=\))")


def _run(path, twin, case):
    p = Probe(path)
    p.path_of_twin = twin
    try:
        CASES[case](p)
        last = str(max(v.valueReference for v in read_model_description(str(path)).modelVariables))
        assert all(n == last for _, _, msgs in p.calls for m in msgs for n in _LAST_VR.findall(m))
        return [(name, status, [_LAST_VR.sub("<last>", _STATE_SIZE.sub("<n>", m)) for m in msgs])
                for name, status, msgs in p.calls]
    finally:
        p.free()


@pytest.mark.parametrize("case", list(CASES))
def test_a_misused_call_reads_the_same_in_both_kinds(fmu_paths, case):
    runs = {kind: _run(fmu_of(fmu_paths, kind, "BPRQuarterCar"), fmu_of(fmu_paths, kind, "FAVStrut"), case)
            for kind in ("python", "native")}
    python, native = runs["python"], runs["native"]
    assert native == python
    refused = [c for c in python if c[1] >= DISCARD]
    assert refused, "the case refuses a call"
    assert all(msgs for _, _, msgs in refused), "every refusal says why"


# ---------------------------------------------------------------------- the table of docs/hosts.md
ROOT = Path(__file__).resolve().parents[1]


def _table_quotes():
    """The code spans of the message column of docs/hosts.md's table of misuses: whole messages (they start
    with the call's name) and the other reasons of a refused serialized state."""
    text = (ROOT / "docs" / "hosts.md").read_text()
    section = text[text.index("## The same messages in both kinds"):]
    section = section[:section.index("\n## ")]
    rows = [line for line in section.splitlines() if line.startswith("| ") and "fmi2" in line]
    return [q for row in rows for q in re.findall(r"`([^`]+)`", row.rsplit(" | ", 1)[1])]


def _messages(path, twin):
    texts = set()
    for case in CASES:
        p = Probe(path)
        p.path_of_twin = twin
        try:
            CASES[case](p)
            texts.update(m for _, _, msgs in p.calls for m in msgs)
        finally:
            p.free()
    return texts


def test_the_table_of_hosts_md_quotes_the_messages_of_the_native_fmu(fmu_paths):
    # its numbers (value references, the range, the state's size) change with the variables and the state
    given = _messages(fmu_of(fmu_paths, "native", "BPRQuarterCar"), fmu_of(fmu_paths, "native", "FAVStrut"))
    quotes = _table_quotes()
    messages = [q for q in quotes if q.startswith("fmi2")]
    assert len(messages) >= 10, quotes
    assert [m for m in messages if m not in given] == []
    # the other reasons a serialized state is refused with, not all made by a case: the native sources say them
    sources = "".join(f.read_text() for f in (ROOT / "fmu_src").rglob("*.[ch]"))
    assert [r for r in quotes if not r.startswith("fmi2") and f'"{r}"' not in sources] == []


def _outputs_the_road_breaks(p):
    """Initialization mode, the nonlinear model, a road beyond the volume of chamber DA; then one fmi2GetReal of
    four outputs."""
    p.setup()
    p.call("EnterInitializationMode")
    p.set_values("Boolean", [p.vr["linearized"]], [False])
    p.set_values("Real", [p.vr["u"]], [0.3])
    return p.get_values("Real", [p.vr[n] for n in ("z", "F", "P_S", "P_DB")])


def test_a_get_call_reports_the_outputs_it_cannot_compute_once(fmu_paths):
    # a host's log gets one message per fmi2GetReal call, not one per output it asked for (four here)
    logs = {}
    for kind in ("python", "native"):
        p = Probe(fmu_of(fmu_paths, kind, "BPRQuarterCar"))
        try:
            status, values = _outputs_the_road_breaks(p)
            name, _, messages = p.calls[-1]
            assert name == "GetReal" and status >= DISCARD and all(v != v for v in values[1:]), (status, values)
            logs[kind] = messages
        finally:
            p.free()
    assert logs["native"] == logs["python"] and len(logs["native"]) == 1, logs
    # (before initialization the road set is checked first: its stroke rule, before the volume it would give)
    assert "stroke = -0.3 m violates the rule: |stroke| <= h_S = 0.1 m" in logs["native"][0]
