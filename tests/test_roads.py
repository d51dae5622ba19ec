"""Road inputs: u and du consistent for every road, ISO 8608 PSD and variance, CSV roads, spec parsing."""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.host import roads as R
from airsusp_fmu.physics import ParameterError

pytestmark = pytest.mark.closed_form

SPECS = [
    "sine:amplitude=0.01,frequency=1.5,phase=0.3",
    "stepped:amplitude=0.01,frequencies=0.5/1/2,cycles=3",
    "chirp:amplitude=0.01,f0=0.5,f1=10,duration=5",
    "chirp:amplitude=0.01,f0=10,f1=0.5,duration=5,method=log",
    "logchirp:f0=0.5,f1=10,duration=5",
    "multisine:frequencies=0.7/1.3/2.9,amplitude=0.003",
    "step:height=0.02,t0=0.5,rise=0.05",
    "bump:height=0.05,length=0.5,speed=10,t0=0.2",
    "pothole:depth=0.03,length=0.8,speed=5,t0=0.2",
    "iso8608:class=C,speed=20,length=100,seed=1",
]


@pytest.mark.parametrize("spec", SPECS)
def test_du_is_the_derivative_of_u(spec):
    """Central differences of u agree with du to 1e-6 of max|du| everywhere but at the kinks of du."""
    road = R.parse_road(spec)
    T = road.duration or 4.0
    t = np.linspace(0.0, T, 40001)[1:-1]
    e = 1e-6
    fd = (road.u(t + e) - road.u(t - e)) / (2 * e)
    du = road.du(t)
    scale = np.max(np.abs(du))
    assert scale > 0
    err = np.abs(fd - du) / scale
    # du may jump (stepped sine segment ends, bump edges): allow those few points only
    assert np.mean(err < 1e-6) > 0.999, spec
    assert np.all(np.isfinite(road.u(t))) and np.all(np.isfinite(du))


def test_stepped_sine_whole_cycles_and_continuous():
    road = R.SteppedSine(0.01, [0.5, 1.0, 2.0], cycles=3)
    assert road.duration == pytest.approx(3 / 0.5 + 3 / 1.0 + 3 / 2.0)
    for b in road.starts[1:].tolist() + [road.duration]:
        assert abs(road.u(np.array([b - 1e-9]))[0]) < 1e-9 and abs(road.u(np.array([b + 1e-9]))[0]) < 1e-9
    assert road.u(np.array([0.0]))[0] == 0.0


def test_chirp_instantaneous_frequency():
    """Zero crossings of a linear chirp are spaced as its instantaneous frequency says."""
    road = R.Chirp(0.01, f0=1.0, f1=5.0, duration=10.0)
    t = np.linspace(0, 10, 200001)
    u = road.u(t)
    zc = t[1:][np.diff(np.sign(u)) != 0]
    f_mid = 0.5 / np.diff(zc)
    t_mid = 0.5 * (zc[1:] + zc[:-1])
    assert np.allclose(f_mid, 1.0 + 0.4 * t_mid, rtol=2e-3)


def test_events_start_and_end_at_rest():
    step = R.SmoothedStep(0.02, t0=0.5, rise=0.1)
    assert step.u(np.array([0.0, 0.49, 0.61, 5.0])).tolist() == pytest.approx([0, 0, 0.02, 0.02])
    bump = R.CosineBump(0.05, length=0.5, speed=10.0, t0=0.2)
    assert bump.u(np.array([0.2 + 0.025]))[0] == pytest.approx(0.05)     # crest at mid crossing
    assert bump.u(np.array([0.0, 0.3, 1.0])).tolist() == pytest.approx([0, 0, 0])
    hole = R.Pothole(0.03, length=0.5, speed=10.0, t0=0.2)
    assert hole.u(np.array([0.225]))[0] == pytest.approx(-0.03)


# --------------------------------------------------------------------------- ISO 8608
def test_iso8608_class_values():
    """G_d(n0) is the class's geometric mean, 16e-6 * 4**k m^3; PSD ~ n^-2."""
    for k, c in enumerate("ABCDEFGH"):
        assert R.iso8608_gd0(c) == pytest.approx(16e-6 * 4 ** k)
    assert R.iso8608_gd0("b") == pytest.approx(64e-6)
    assert R.iso8608_psd(0.2, "A") == pytest.approx(16e-6 / 4)
    with pytest.raises(ParameterError, match="A to H"):
        R.iso8608_gd0("Z")


def test_iso8608_variance_is_the_class_integral():
    road = R.ISO8608Road("D", speed=15, length=100, seed=4)
    assert road.variance == pytest.approx(R.iso8608_variance("D", 0.011, 2.83), rel=1e-12)


def test_iso8608_psd_of_a_synthesized_road():
    """Welch PSD of a 20 km class-C road: the power in each octave band within 10 % of the integral of
    G_d over it, and the sample variance within 10 % of the class value."""
    from scipy.signal import welch
    road = R.ISO8608Road("C", speed=20, length=20000, seed=7, start_at_zero=False)
    dx = 0.1
    x = np.arange(0, 20000, dx)
    u = road.profile(x)
    n, P = welch(u, fs=1 / dx, nperseg=2 ** 14)
    var = R.iso8608_variance("C", 0.011, 2.83)
    assert np.var(u) == pytest.approx(var, rel=0.10)
    for lo in (0.025, 0.05, 0.1, 0.2, 0.4, 0.8):
        hi = 2 * lo
        m = (n >= lo) & (n < hi)
        band = np.sum(P[m]) * (n[1] - n[0])
        expect = R.iso8608_gd0("C") * 0.1 ** 2 * (1 / lo - 1 / hi)
        assert band == pytest.approx(expect, rel=0.10), (lo, band / expect)


def test_iso8608_reproducible_and_speed_scaling():
    a = R.ISO8608Road("B", speed=20, length=50, seed=3)
    b = R.ISO8608Road("B", speed=20, length=50, seed=3)
    c = R.ISO8608Road("B", speed=20, length=50, seed=4)
    t = np.linspace(0, 2.5, 500)
    assert np.array_equal(a.u(t), b.u(t)) and not np.allclose(a.u(t), c.u(t))
    assert a.u(np.array([0.0]))[0] == pytest.approx(0.0, abs=1e-15)       # starts at the static equilibrium
    assert a.duration == pytest.approx(2.5) and a.max_frequency == pytest.approx(20 * 2.83)
    slow = R.ISO8608Road("B", speed=10, length=50, seed=3)
    assert np.allclose(slow.u(2 * t), a.u(t))                             # same profile, half the speed
    assert np.allclose(slow.du(2 * t), a.du(t) / 2)


# --------------------------------------------------------------------------- CSV
def test_csv_road_piecewise_linear(tmp_path):
    p = tmp_path / "road.csv"
    p.write_text("time,u\n0,0\n1,0.01\n2,0.03\n3,0.03\n")
    road = R.parse_road(f"csv:path={p}")
    assert road.u(np.array([0.5, 1.5, 2.5, 9.0])).tolist() == pytest.approx([0.005, 0.02, 0.03, 0.03])
    assert road.du(np.array([0.5, 1.5, 2.5, 9.0])).tolist() == pytest.approx([0.01, 0.02, 0.0, 0.0])
    assert road.duration == 3.0 and road.default_step() == 1.0
    assert isinstance(R.parse_road(str(p)), R.CSVRoad)


def test_csv_road_with_du_is_hermite(tmp_path):
    t = np.linspace(0, 2, 41)
    p = tmp_path / "road.csv"
    np.savetxt(p, np.column_stack([t, 0.01 * np.sin(3 * t), 0.03 * np.cos(3 * t)]), delimiter=",",
               header="time,u,du", comments="")
    road = R.CSVRoad(p)
    tt = np.linspace(0.01, 1.99, 300)
    assert np.allclose(road.u(tt), 0.01 * np.sin(3 * tt), atol=1e-8)
    assert np.allclose(road.du(tt), 0.03 * np.cos(3 * tt), atol=2e-6)
    e = 1e-7
    assert np.allclose((road.u(tt + e) - road.u(tt - e)) / (2 * e), road.du(tt), atol=1e-7)


@pytest.mark.parametrize("text, needle", [("time,u\n0,0\n", "at least 2"),
                                          ("time,u\n0,0\n0,1\n", "times increase"),
                                          ("a\n1\n2\n", "expected the header time,u")])
def test_csv_road_errors(tmp_path, text, needle):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(R.RoadSpecError, match=needle):
        R.CSVRoad(p)


# --------------------------------------------------------------------------- specs
def test_spec_errors_name_the_valid_choices():
    with pytest.raises(R.RoadSpecError, match="choose from sine, stepped"):
        R.parse_road("wave:amplitude=1")
    with pytest.raises(R.RoadSpecError, match=r"amplitude \[m\], frequency \[Hz\]"):
        R.parse_road("sine:amp=1")
    with pytest.raises(R.RoadSpecError, match="frequency = 'abc'"):
        R.parse_road("sine:frequency=abc")
    with pytest.raises(ParameterError, match="frequency = -1.0 Hz"):
        R.parse_road("sine:frequency=-1")
    with pytest.raises(ValueError):  # every road error is a ValueError
        R.parse_road("iso8608:class=Q")


@pytest.mark.parametrize("spec,message", [
    ("sine:amplitude=0.05,amplitude=0.002", "road sine: amplitude is given 2 times ('amplitude=0.05', "
                                            "'amplitude=0.002': items 1 and 2): each key at most once"),
    ("stepped:amplitude=0.01,frequencies=0.5//2", "road stepped: frequencies = '0.5//2' [Hz, slash-separated "
                                                  "(0.5/1/2)]: item 2 of 3 is empty"),
    ("multisine:frequencies=1/2/,amplitude=0.01", "road multisine: frequencies = '1/2/' [Hz, slash-separated]: "
                                                  "item 3 of 3 is empty"),
    ("sine:amplitude=0.05,,frequency=2", "road sine: item 2 of 3 is empty (KEY=VALUE items separated by single "
                                         "commas)"),
    ("sine:frequency=x,frequency=1,phase=", "road sine: frequency = 'x' is not a valid value (Hz); phase = '' is "
                                            "not a valid value (rad); frequency is given 2 times"),
])
def test_a_key_given_twice_or_an_empty_item_in_a_spec_is_refused_by_name(spec, message):
    # the last of two amplitudes won and an empty frequency was dropped, without a word
    with pytest.raises(R.RoadSpecError) as exc:
        R.parse_road(spec)
    assert str(exc.value).startswith(message)
    assert R.parse_road("sine").frequency == R.parse_road("sine:").frequency == 1.0    # KIND alone: the defaults


#: a value each spec key refuses, by its converter
_BAD_SPEC_VALUE = {float: "nan", int: "-5", str: "zzz"}
_NEEDED = {"stepped": {"amplitude": "0.01", "frequencies": "1"}, "multisine": {"frequencies": "1", "amplitude": "0.01"}}


@pytest.mark.parametrize("kind,key", [(k, key) for k, (_, keys) in R.ROAD_KINDS.items() if k != "csv" for key in keys])
def test_a_bad_value_in_a_spec_is_named_by_the_key_written(kind, key):
    # pothole:depth=-0.05 said "height = -0.05 m violates the rule" (the bump the pothole is made from), and
    # multisine:amplitude=nan said "amplitudes": keys that --help does not list for those roads
    conv = R.ROAD_KINDS[kind][1][key][1]
    bad = "-1" if key == "frequencies" else _BAD_SPEC_VALUE[conv]
    spec = f"{kind}:" + ",".join(f"{k}={v}" for k, v in dict(_NEEDED.get(kind, {}), **{key: bad}).items())
    with pytest.raises(ParameterError) as exc:
        R.parse_road(spec)
    assert [v.name.partition("[")[0] for v in exc.value.violations] == [key], spec
    if kind == "pothole" and key == "depth":
        with pytest.raises(ParameterError, match=r"^road pothole: depth = -0.05 m violates the rule: finite and > 0$"):
            R.parse_road("pothole:depth=-0.05")


@pytest.mark.parametrize("spec,needle", [
    ("stepped:amplitude=0.01", "road stepped needs frequencies [Hz, slash-separated (0.5/1/2)]"),
    ("multisine", "road multisine needs frequencies [Hz, slash-separated], amplitude [m per line]"),
    ("multisine:frequencies=1/2", "road multisine needs amplitude [m per line]: e.g. multisine:amplitude=0.01"),
    (None, "road spec = None: a text KIND:key=value"), (5, "road spec = 5: a text KIND:key=value")])
def test_a_spec_without_a_key_its_road_needs_names_the_key(spec, needle):
    # a stepped or multisine spec without its frequencies (or amplitude) raised the constructor's raw TypeError,
    # a traceback on the command line; a spec that is no text raised AttributeError
    with pytest.raises(R.RoadSpecError) as exc:
        R.parse_road(spec)
    assert needle in str(exc.value)


def test_spec_defaults():
    road = R.parse_road("iso8608")
    assert road.road_class == "C" and road.duration == pytest.approx(10.0)
    assert isinstance(R.parse_road("logchirp:f0=1,f1=2"), R.Chirp)


def test_an_iso8608_road_names_every_bad_setting_at_once():
    # the constructor stopped at its first problem: a wrong class hid a negative speed, length and seed
    with pytest.raises(ParameterError) as exc:
        R.ISO8608Road("Z", speed=-1.0, length=0.0, seed=-2)
    assert [v.name for v in exc.value.violations] == ["class", "speed", "length", "seed"]
    with pytest.raises(ParameterError, match=r"n_max = 0.5 cycles/m violates the rule: finite and > 1.0 "):
        R.ISO8608Road(n_min=1.0, n_max=0.5)
    with pytest.raises(ParameterError, match=r"waves = 1000000000 violates the rule: an integer from 1 to 100000"):
        R.ISO8608Road(waves=10**9)             # had the process killed for memory, before any check
    road = R.ISO8608Road(speed=np.float64(10.0), seed=np.int64(3))   # numpy numbers are numbers
    assert type(road.speed) is float and type(road.seed) is int and road.duration == 20.0


@pytest.mark.parametrize("make,names", [
    (lambda: R.Sine(np.nan, -1.0, np.inf), ["amplitude", "frequency", "phase"]),
    (lambda: R.Chirp(np.nan, 0.0, -1.0, 0.0, method="cubic"), ["amplitude", "f0", "f1", "duration", "method"]),
    (lambda: R.SteppedSine(np.nan, [1.0, -2.0], cycles=0), ["amplitude", "cycles", "frequencies[1]"]),
    (lambda: R.Multisine([np.nan], np.nan, [np.inf]), ["frequencies[0]", "amplitudes", "phases[0]"]),
    (lambda: R.SmoothedStep(np.nan, -1.0, 0.0), ["height", "t0", "rise"]),
    (lambda: R.CosineBump(0.0, -1.0, 0.0, -1.0), ["height", "length", "speed", "t0"]),
    (lambda: R.Pothole(0.0, -1.0, 0.0, -1.0), ["depth", "length", "speed", "t0"]),
])
def test_a_road_names_every_bad_setting_at_once(make, names):
    # each road stopped at its first bad setting (a NaN amplitude hid the rest)
    with pytest.raises(ParameterError) as exc:
        make()
    assert [v.name for v in exc.value.violations] == names


@pytest.mark.parametrize("frequencies", [
    "1.0", [[1.0, 2.0]], np.ones((2, 3)), [True], {1.0: 2.0}, [], [1.0, -2.0, np.nan], np.ones(10_001),
    -np.arange(1.0, 16.0)])
def test_the_lines_of_a_road_and_a_sweeps_frequencies_follow_one_rule(frequencies):
    # a road's lines took a text ("1.0"), a Boolean and a nested list, which a sweep refuses; both now check
    # them with host.settings.frequency_list: the same problems, named the same way, wherever they are given
    from airsusp_fmu.host.settings import FREQUENCY_LIST_RULE, frequency_list
    from airsusp_fmu.sweeps.measure import multisine_plan
    values, expected = frequency_list(frequencies)
    assert values is None and expected
    for make in (lambda: R.SteppedSine(0.01, frequencies), lambda: R.Multisine(frequencies, 0.01),
                 lambda: multisine_plan(frequencies)):
        with pytest.raises(ParameterError) as exc:
            make()
        assert [str(v) for v in exc.value.violations] == [str(v) for v in expected]
    if len(expected) == 1 and expected[0].name == "frequencies":
        assert expected[0].rule == FREQUENCY_LIST_RULE


def test_a_long_list_of_bad_frequencies_names_ten_then_counts_the_rest():
    from airsusp_fmu.host.settings import frequency_list
    _, problems = frequency_list(-np.arange(1.0, 16.0))
    assert [v.name for v in problems] == [f"frequencies[{i}]" for i in range(10)] + ["frequencies"]
    assert str(problems[-1]) == "frequencies = '5 more values of 15' violates the rule: finite and > 0"
    assert frequency_list(np.float64(2.0)) == ([2.0], [])     # one number is a list of one
    assert frequency_list(np.arange(1.0, 10_001.0))[1] == []   # MAX_FREQUENCIES itself is allowed


def test_a_frequency_given_twice_is_refused_naming_both_indices():
    # sweep(fmu, [1.0, 1.0]) measured 1 Hz twice, stepped:frequencies=1/1 held it twice and multisine:frequencies=1/1
    # gave the line twice its amplitude, where the command line's band rule speaks of distinct frequencies
    from airsusp_fmu.host.settings import frequency_list
    from airsusp_fmu.sweeps.measure import multisine_plan
    _, problems = frequency_list([1.0, 2.0, 1, -1.0, -1.0, 2.0])
    assert [str(v) for v in problems] == [
        "frequencies[3] = -1.0 Hz violates the rule: finite and > 0",
        "frequencies[4] = -1.0 Hz violates the rule: finite and > 0",
        "frequencies[2] = 1.0 Hz violates the rule: each frequency once: frequencies[0] is 1.0 Hz too",
        "frequencies[5] = 2.0 Hz violates the rule: each frequency once: frequencies[1] is 2.0 Hz too"]
    _, problems = frequency_list(np.ones(15))
    assert [v.name for v in problems] == [f"frequencies[{i}]" for i in range(1, 11)] + ["frequencies"]
    assert str(problems[-1]) == "frequencies = '4 more repeated values of 15' violates the rule: each frequency once"
    for make in (lambda: R.parse_road("multisine:frequencies=1/1,amplitude=0.003"),
                 lambda: R.parse_road("stepped:amplitude=0.01,frequencies=0.5/2/0.5"),
                 lambda: multisine_plan([1.0, 1.0])):
        with pytest.raises(ParameterError, match=r"frequencies\[\d\] = \S+ Hz violates the rule: each frequency once: "
                                                 r"frequencies\[0\] is"):
            make()


def test_a_log_spaced_band_fits_its_number_of_frequencies_by_one_rule():
    # sweep(fmin=1, fmax=1, n=3) ran one frequency three times and fmax was ignored with n = 1, where the command
    # line refused the first; both now check host.settings.band_violation
    from airsusp_fmu.sweeps.measure import log_frequencies
    with pytest.raises(ParameterError, match=r"fmax = 1.0 Hz violates the rule: > fmin = 1.0 Hz \(3 distinct "):
        log_frequencies(1.0, 1.0, 3)
    with pytest.raises(ParameterError, match=r"fmax = 2.0 Hz violates the rule: = fmin = 1.0 Hz \(one frequency"):
        log_frequencies(1.0, 2.0, 1)
    assert log_frequencies(2.0, 2.0, 1).tolist() == [2.0]
    with pytest.raises(ParameterError, match=r"fmax = 1 Hz violates the rule: > fmin = 1.0 Hz by enough for 3 "
                                             r"distinct log-spaced frequencies"):
        log_frequencies(1.0, 1.0 + 2 ** -52, 3)   # two of the three would be the same double: a repeated frequency
    assert log_frequencies(1.0, 1.0 + 2 ** -52, 2).tolist() == [1.0, 1.0 + 2 ** -52]
    assert log_frequencies(1.0, 4.0, 3).tolist() == pytest.approx([1.0, 2.0, 4.0], rel=1e-15)
