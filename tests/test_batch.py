"""Batches: process pool results equal to serial, dask.distributed on a loopback LocalCluster, errors from workers."""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.export.native import native_path
from airsusp_fmu.sweeps.batch import SweepTask, process_map, run_sweeps, sweep_batch
from airsusp_fmu.host.fmu import FMUError, StartValueError
from airsusp_fmu.physics import BPRParams
from airsusp_fmu.sweeps.sweep import sweep
from tools import require_module

pytestmark = pytest.mark.fmu

FREQS = np.geomspace(0.2, 8.0, 6)


def _tasks(fmu_paths):
    return [SweepTask(fmu_paths["BPRQuarterCar"], FREQS, label="bpr"),
            SweepTask(fmu_paths["FAVStrut"], FREQS[:3], label="fav strut"),
            SweepTask(fmu_paths["PassiveQuarterCar"], FREQS[::2], method="multisine", label="passive")]


@pytest.fixture(scope="module")
def serial(fmu_paths):
    return run_sweeps(_tasks(fmu_paths), jobs=1)


def _same(a, b):
    for x, y in zip(a, b):
        assert x.fmu == y.fmu and x.label == y.label and x.method == y.method
        assert np.array_equal(x.frequency_hz, y.frequency_hz)
        assert np.array_equal(x.response, y.response)          # bit for bit: every point starts from a reset


def test_process_pool_equals_serial(fmu_paths, serial):
    pooled = run_sweeps(_tasks(fmu_paths), jobs=2)
    _same(pooled, serial)
    assert serial[0].has_analytic and serial[0].max_deviation()["magnitude"] < 5e-4


@pytest.fixture(scope="module")
def dask_client():
    distributed = require_module("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        yield client


def test_dask_local_cluster_equals_serial(fmu_paths, serial, dask_client):
    results = run_sweeps(_tasks(fmu_paths), client=dask_client)
    also = sweep(fmu_paths["BPRQuarterCar"], FREQS, client=dask_client)   # the API's client argument
    _same(results, serial)
    assert np.array_equal(also.response, serial[0].response)


def _batch_tasks(dask_scheduler):
    return [ts.state for key, ts in dask_scheduler.tasks.items() if str(key).startswith("run_remote")]


def test_a_dask_batch_that_stops_at_a_failure_cancels_what_has_not_finished(fmu_paths, dask_client):
    # a unit that fails at once (0.5 m is beyond the stroke) among twenty nonlinear pythonfmu sweeps of about
    # 1.5 s each. errors="raise" stops at the failure. The exception is kept, as a notebook keeps the last
    # one: its traceback holds the stream, whose as_completed held every future, so the cluster went on
    # measuring the whole batch for no one; the closed stream now cancels what has not finished (the two
    # units already running end on their own: short units waste little)
    import time
    slow = [SweepTask(fmu_paths["BPRQuarterCar"], np.geomspace(0.1, 10.0, 20), start_values={"linearized": False})
            for _ in range(20)]
    with pytest.raises(FMUError) as exc:
        run_sweeps([SweepTask(fmu_paths["BPRQuarterCar"], [1.0], amplitude=0.5)] + slow, client=dask_client)
    assert exc.value.status == 3
    deadline = time.monotonic() + 10.0                     # the twenty sweeps take about 15 s on two workers
    while dask_client.run_on_scheduler(_batch_tasks) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert dask_client.run_on_scheduler(_batch_tasks) == []


def test_a_dask_workers_fmu_cache_keeps_the_last_used_and_the_recently_used(tmp_path, monkeypatch):
    # 16 FMUs used in the last 10 min, 4 half an hour ago, 4 two hours ago; shipping a new one removes only
    # the 4 that are neither among the 16 last used nor used in the last hour (CACHE_IDLE)
    import os
    import tempfile
    import time
    from airsusp_fmu.sweeps.processes import CACHE_IDLE, CACHE_KEEP, materialize
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    root, now = tmp_path / "airsusp_fmu_cache", time.time()
    ages = {f"fresh{i}": 60.0 + i for i in range(CACHE_KEEP)}
    ages.update({f"warm{i}": CACHE_IDLE / 2 + i for i in range(4)})
    ages.update({f"stale{i}": 2 * CACHE_IDLE + i for i in range(4)})
    for digest, age in ages.items():
        (root / digest).mkdir(parents=True)
        (root / digest / "BPRQuarterCar.fmu").write_bytes(b"old")
        os.utime(root / digest, (now - age, now - age))
    path = materialize("BPRQuarterCar", "new", b"new")
    assert open(path, "rb").read() == b"new"
    assert sorted(d.name for d in root.iterdir()) == sorted(["new"] + [d for d in ages if not d.startswith("stale")])
    # a second use writes nothing and marks the folder used
    assert materialize("BPRQuarterCar", "warm3", b"ignored") == str(root / "warm3" / "BPRQuarterCar.fmu")
    assert (root / "warm3" / "BPRQuarterCar.fmu").read_bytes() == b"old"
    assert now - (root / "warm3").stat().st_mtime < 60.0


def test_variants_and_amplitudes(fmu_paths):
    base = BPRParams()
    variants = [base, base.replace(R=2 * base.R)]
    res = sweep_batch(fmu_paths["BPRQuarterCar"], [1.0, 3.0], variants=variants, amplitudes=[0.005, 0.01],
                      labels=["nominal", "2R"], jobs=2)
    assert [r.label for r in res] == ["nominal A = 0.005 m", "nominal A = 0.01 m", "2R A = 0.005 m", "2R A = 0.01 m"]
    assert [r.amplitude for r in res] == [0.005, 0.01, 0.005, 0.01]
    assert np.allclose(res[0].response, res[1].response, rtol=1e-6)      # linear: amplitude does not matter
    assert not np.allclose(res[0].response, res[2].response, rtol=1e-3)  # R does
    assert res[2].start_values["R"] == 2 * base.R
    for r in res:
        assert r.max_deviation()["magnitude"] < 5e-4


def test_worker_failure_comes_back_with_the_fmu_log(fmu_paths):
    task = SweepTask(fmu_paths["BPRQuarterCar"], [1.0, 1.5], amplitude=0.5)     # 0.5 m: beyond the stroke
    with pytest.raises(FMUError) as exc:
        run_sweeps([task, SweepTask(fmu_paths["PassiveQuarterCar"], [1.0])], jobs=2)
    assert "semi-stroke" in exc.value.log_text and exc.value.status == 3


def test_start_values_checked_before_shipping(fmu_paths):
    with pytest.raises(StartValueError, match="valid names"):
        run_sweeps([SweepTask(fmu_paths["BPRQuarterCar"], [1.0], start_values={"RR": 1.0})], jobs=2)


def test_process_map_works_from_a_script_without_a_main_guard(tmp_path):
    # spawn workers re-import the main script unless it is hidden: an unguarded script would run its
    # work again in every worker (and the pool would break); compare fans out through process_map
    import subprocess
    import sys
    script = tmp_path / "plain.py"
    script.write_text("import math\nfrom airsusp_fmu.sweeps.batch import process_map\n"
                      "print('RESULT', process_map(math.sqrt, [(4.0,), (9.0,), (16.0,)], 2))\n")
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.count("RESULT") == 1 and "RESULT [2.0, 3.0, 4.0]" in res.stdout


def test_pools_fork_their_workers_from_one_fork_server_where_there_is_one():
    # a worker is never a fork of this process (its threads and loaded FMUs would carry over): on Linux every
    # pool's workers are forks of one fork server, a child of this process started by its first pool
    import multiprocessing as mp
    import os
    from airsusp_fmu.sweeps.processes import pool_context
    if "forkserver" not in mp.get_all_start_methods():
        assert pool_context().get_start_method() == "spawn"
        return
    assert pool_context().get_start_method() == "forkserver"
    parents = [set(process_map(os.getppid, [()] * 4, 2)) for _ in range(2)]
    assert len(parents[0]) == 1 and parents[0] == parents[1] and os.getpid() not in parents[0]


def test_pool_workers_remove_the_fmus_they_extracted(fmu_paths):
    # a pool worker ends with os._exit, which runs no atexit handler: each parallel sweep left one extracted
    # FMU per worker in the temporary folder; multiprocessing's finalizers, which a worker does run, remove them
    from pathlib import Path
    from airsusp_fmu.host.locate import extract
    folders = process_map(extract, [(Path(fmu_paths["BPRQuarterCar"]),)] * 4, 2)
    assert folders and all(Path(f).name.startswith("airsusp_fmu_") for f in folders)
    assert [f for f in folders if Path(f).exists()] == []


def _make_scratch(folder):
    from airsusp_fmu.host.scratch import remove_at_exit
    remove_at_exit(folder)


def test_a_forked_child_removes_its_own_folders_and_not_its_parents(tmp_path):
    import multiprocessing as mp
    from airsusp_fmu.host.scratch import remove_at_exit
    parents, childs = tmp_path / "parent", tmp_path / "child"
    parents.mkdir()
    childs.mkdir()
    remove_at_exit(str(parents))
    child = mp.get_context("fork").Process(target=_make_scratch, args=(str(childs),))
    child.start()
    child.join(60)
    assert child.exitcode == 0
    assert parents.is_dir() and not childs.exists()


def test_a_batch_with_errors_record_keeps_every_variant(fmu_paths):
    # 40 R variants at 10 mm: above about 1e8 Pa s/m3 the damper locks and the stroke passes h_S = 0.1 m at the
    # locked resonance (2.67 Hz). errors="raise" returns nothing; "record" returns all 40, the failed marked
    R = np.geomspace(2e7, 2e9, 40)
    labels = [f"R = {r:.3g}" for r in R]
    kw = dict(variants=[{"R": r} for r in R], labels=labels, tol=1e-3, jobs=2)
    with pytest.raises(FMUError):
        sweep_batch(fmu_paths["BPRQuarterCar"], [2.67], **kw)
    res = sweep_batch(fmu_paths["BPRQuarterCar"], [2.67], errors="record", **kw)
    assert len(res) == 40 and [r.label for r in res] == labels
    failed = [r for r in res if r.failed]
    assert failed == res.failed and 0 < len(failed) < 40
    assert all(r.start_values["R"] > 1e8 for r in failed) and all(not r.failed for r in res if r.start_values["R"] < 5e7)
    for r in failed:
        assert np.isnan(r.response[0]) and np.isnan(r.magnitude[0]) and r.failures[0]
        assert "h_S = 0.1 m" in r.failure and r.failure.startswith("1 of 1 frequencies failed; at 2.67 Hz:")
    for r in res:
        if not r.failed:
            assert np.isfinite(r.response).all() and r.failures is None and r.magnitude[0] > 1.0
    assert res.summary().startswith(f"{len(failed)} of 40 sweeps failed: {failed[0].label}: 1 of 1 frequencies")
    assert f"and {len(failed) - 5} more" in res.summary()


def test_a_recorded_failure_keeps_the_other_frequencies_and_marks_the_csv(fmu_paths, tmp_path):
    # one sweep, three frequencies, the highest past the end stop: the two others are measured as without it
    values = {"R": 2e9}
    f = [0.5, 2.67, 1.0]
    r = sweep(fmu_paths["BPRQuarterCar"], f, start_values=values, tol=1e-3, jobs=1, errors="record")
    alone = sweep(fmu_paths["BPRQuarterCar"], [0.5, 1.0], start_values=values, tol=1e-3, jobs=1)
    assert r.failed and [bool(m) for m in r.failures] == [False, False, True]     # sorted: 0.5, 1, 2.67 Hz
    assert np.array_equal(r.response[:2], alone.response)
    assert np.isfinite(r.phase_deg[:2]).all() and np.isnan(r.phase_deg[2])
    assert r.max_deviation()["magnitude"] < 5e-3                        # over the measured frequencies
    r.to_csv(tmp_path / "r.csv")
    table = np.genfromtxt(tmp_path / "r.csv", delimiter=",", names=True)
    assert list(table["failed"]) == [0.0, 0.0, 1.0] and np.isnan(table["magnitude"][2])


def test_errors_is_checked_with_the_other_settings(fmu_paths):
    from airsusp_fmu.physics import ParameterError
    with pytest.raises(ParameterError) as exc:
        run_sweeps([SweepTask(fmu_paths["BPRQuarterCar"], [1.0], amplitude=0.0)], jobs=1, errors="ignore")
    assert sorted(v.name for v in exc.value.violations) == ["amplitude", "errors"]
    assert "errors = 'ignore' violates the rule: 'raise' or 'record'" in str(exc.value)


@pytest.mark.parametrize("frequencies,shown", [
    ("1.0", "'1.0'"), ([[1.0, 2.0]], "[[1.0, 2.0]]"), (np.ones((2, 3)), "'an array of shape (2, 3)'"),
    (["a"], "['a']"), ([True], "[True]"), ({1.0: 2.0}, "{1.0: 2.0}"), ([], "[]")])
def test_frequencies_that_are_no_flat_list_of_numbers_are_refused_by_name(fmu_paths, frequencies, shown):
    # a text, a nested list or array, a Boolean, a mapping were converted (or flattened) into frequencies, or
    # failed inside numpy; one number and a flat list or 1-D array of them are what a sweep takes
    from airsusp_fmu.physics import ParameterError
    with pytest.raises(ParameterError) as exc:
        sweep(fmu_paths["BPRQuarterCar"], frequencies, jobs=1)
    assert (f"frequencies = {shown} Hz violates the rule: one number or a non-empty flat list of at most 10000 "
            f"numbers, each finite and > 0") in str(exc.value)


def test_a_frequency_that_is_not_finite_is_shown_as_a_number(fmu_paths):
    from airsusp_fmu.physics import ParameterError
    with pytest.raises(ParameterError, match=r"frequencies\[1\] = nan Hz violates the rule: finite and > 0"):
        sweep(fmu_paths["BPRQuarterCar"], np.array([1.0, np.nan]), jobs=1)
    with pytest.raises(ParameterError, match=r"frequencies = -1.0 Hz violates the rule: finite and > 0"):
        sweep(fmu_paths["BPRQuarterCar"], -1.0, jobs=1)     # one number given alone is named alone
    for one in (2.0, np.float64(2.0), np.array(2.0)):    # one number: one frequency
        assert sweep(fmu_paths["BPRQuarterCar"], one, jobs=1).frequency_hz.tolist() == [2.0]


def test_labels_other_than_one_per_variant_are_refused(fmu_paths):
    # two variants and one label raised IndexError from inside the batch
    from airsusp_fmu.physics import ParameterError
    for labels in (["a"], "ab"):
        with pytest.raises(ParameterError) as exc:
            sweep_batch(fmu_paths["BPRQuarterCar"], [1.0], variants=[{}, {}], labels=labels, jobs=1)
        assert "labels" in str(exc.value) and "one text per variant (here 2)" in str(exc.value)


def test_connect_without_dask_says_how_to_install_it(monkeypatch):
    # the import of distributed fails as on a machine without the extra: an ImportError with the remedy
    import sys
    from airsusp_fmu.sweeps.batch import DaskMissingError, connect
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(DaskMissingError) as exc:
        connect("tcp://127.0.0.1:8786")
    assert isinstance(exc.value, ImportError)
    assert "needs dask.distributed" in str(exc.value) and "pip install 'airsusp-fmu[dask]'" in str(exc.value)


def test_none_for_tol_and_amplitude_means_their_defaults(fmu_dir):
    # driver.md: None means the default; tol=None passed the check and then failed in every worker (float(None))
    path = native_path(fmu_dir, "BPRQuarterCar")
    default = sweep(path, [1.0], jobs=1)
    given = sweep(path, [1.0], tol=None, amplitude=None, jobs=1)
    assert given.response.tolist() == default.response.tolist() and given.amplitude == 0.01
    task = SweepTask(path, [1.0], tol=None, amplitude=None)
    assert (task.tol, task.amplitude) == (2e-5, 0.01)


def test_a_sweeps_result_is_in_increasing_frequency_whatever_the_order_given(fmu_dir):
    # documented now (sweep's docstring, SweepResult.frequency_hz, driver.md): each row is at its own frequency
    path = native_path(fmu_dir, "BPRQuarterCar")
    given = sweep(path, [2.0, 0.5, 1.0], jobs=1)
    one = {f: sweep(path, [f], jobs=1).response[0] for f in (0.5, 1.0, 2.0)}
    assert given.frequency_hz.tolist() == [0.5, 1.0, 2.0]
    assert given.response.tolist() == [one[0.5], one[1.0], one[2.0]]


def test_a_batch_names_what_it_takes_when_given_something_else(fmu_dir):
    # amplitudes=0.01 raised "'float' object is not iterable", variants={"R": 2e7} a misleading start-value
    # error about a text, run_sweeps([1]) AttributeError and run_sweeps(None) TypeError from inside
    from airsusp_fmu.physics import ParameterError
    path = native_path(fmu_dir, "BPRQuarterCar")
    one = sweep_batch(path, [1.0], amplitudes=0.01, jobs=1)      # one number: one amplitude
    assert len(one) == 1 and one[0].amplitude == 0.01
    with pytest.raises(ParameterError, match=r"variants = \{'R': 20000000.0\} violates the rule: a list of "
                                             r"variants, each a mapping of start values or a parameter dataclass"):
        sweep_batch(path, [1.0], variants={"R": 2e7}, jobs=1)
    with pytest.raises(ParameterError, match=r"amplitudes = '0.01' violates the rule: a list of road amplitudes"):
        sweep_batch(path, [1.0], amplitudes="0.01", jobs=1)
    for tasks, shown in (([1], "one holding int"), (None, "a NoneType"), (SweepTask(path, [1.0]), "one SweepTask")):
        with pytest.raises(TypeError, match=r"tasks: a sequence of SweepTask .*, not " + shown):
            run_sweeps(tasks)


def test_every_bad_variant_is_named_by_index_and_label_before_any_sweep(fmu_dir, monkeypatch):
    """A batch stopped at the first bad variant and named neither its index nor its label, and a text variant
    was a bare TypeError: now every variant is checked first and one error lists each bad one with all its
    problems, in both errors modes, before any unit runs."""
    import airsusp_fmu.sweeps.batch as batch
    from airsusp_fmu.sweeps.batch import VariantStartValueError
    monkeypatch.setattr(batch, "_outcomes", lambda *a, **k: pytest.fail("a sweep ran before the variants were checked"))
    path = native_path(fmu_dir, "BPRQuarterCar")
    with pytest.raises(VariantStartValueError) as ei:
        sweep_batch(path, [1.0], variants=[{"R": 1e7}, {"R": -2, "M": -1}, {"Q": 1}, "str"], errors="record",
                    amplitudes=[0.01, 0.02])
    msg = str(ei.value)
    assert msg.startswith("start values of BPRQuarterCar: 3 of 4 variants are invalid")
    assert "variants[1]: R = -2.0 Pa.s/kg violates the rule: R >= 0" in msg and "variants[1]: M = -1.0 kg" in msg
    assert "variants[2]: Q = 1 violates the rule: a variable of BPRQuarterCar" in msg and "valid names: M," in msg
    assert "variants[3] = 'str' violates the rule: a mapping of start values" in msg
    assert "variants[0]" not in msg and msg.count("variants[1]: R") == 1         # once, not once per amplitude
    assert list(ei.value.by_variant) == ["variants[1]", "variants[2]", "variants[3]"]
    assert isinstance(ei.value, StartValueError) and len(ei.value.violations) == 4
    with pytest.raises(VariantStartValueError, match=r"1 of 2 variants is invalid .*\n  - variants\[1\] \('soft'\): "
                                                     r"R = -2.0 Pa.s/kg"):
        sweep_batch(path, [1.0], variants=[{"R": 1e7}, {"R": -2}], labels=["stiff", "soft"])
    with pytest.raises(VariantStartValueError, match=r"2 of 3 tasks are invalid .*\n  - tasks\[0\] \('a'\): R = "
                                                     r"-1.0 .*\n  - tasks\[2\] = \[1\] violates"):
        run_sweeps([SweepTask(path, [1.0], start_values={"R": -1}, label="a"), SweepTask(path, [1.0]),
                    SweepTask(path, [1.0], start_values=[1])])
    with pytest.raises(TypeError, match="start values must be a mapping"):     # one sweep: its own error, as before
        sweep(path, [1.0], start_values="str")


def test_a_client_that_is_no_dask_client_is_named_before_any_work(fmu_dir, monkeypatch):
    """client="tcp://..." raised AttributeError 'str' object has no attribute 'scatter', and client=object()
    without dask.distributed a bare ModuleNotFoundError: now a ParameterError naming client, with the other
    problems, saying what a client is (and how to install dask where it is missing)."""
    import importlib.util
    import sys
    from airsusp_fmu.physics import ParameterError
    path = native_path(fmu_dir, "BPRQuarterCar")
    with pytest.raises(ParameterError) as ei:
        sweep(path, [1.0], client="tcp://127.0.0.1:8786", jobs=0)
    msg = str(ei.value)
    assert "client = 'tcp://127.0.0.1:8786' violates the rule: a dask.distributed.Client, not a scheduler's " \
           "address: airsusp_fmu.sweeps.batch.connect(address) makes one" in msg and "jobs = 0" in msg
    monkeypatch.delitem(sys.modules, "distributed", raising=False)       # a machine without dask.distributed
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "distributed" else real(name, *a))
    with pytest.raises(ParameterError, match=r"client = 'an object of type object' violates the rule: a "
                                             r"dask.distributed.Client \(dask.distributed is not installed here: "
                                             r"pip install 'airsusp-fmu\[dask\]'\)"):
        sweep_batch(path, [1.0], client=object())
