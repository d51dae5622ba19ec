"""Batches: process pool results equal to serial, dask.distributed on a loopback LocalCluster, errors from workers."""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.sweeps.batch import SweepTask, run_sweeps, sweep_batch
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


def test_dask_local_cluster_equals_serial(fmu_paths, serial):
    distributed = require_module("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        results = run_sweeps(_tasks(fmu_paths), client=client)
        also = sweep(fmu_paths["BPRQuarterCar"], FREQS, client=client)   # the API's client argument
    _same(results, serial)
    assert np.array_equal(also.response, serial[0].response)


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
