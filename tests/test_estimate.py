"""The error estimate of a sweep (airsusp_fmu.sweeps.estimate) on measurements whose parts are known.

The estimate is the settle rule's remaining transient plus the interpolation term: 2 (sin(theta/2) /
(pi - theta/2))^2 (about 2 / N^2 at theta = 2 pi / N) of the response to the road's interpolation harmonics,
near N -+ 1 times the frequency, taken as at most the largest response measured at or above the frequency.
"""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.sweeps.estimate import error_estimate, largest_at_or_above
from airsusp_fmu.sweeps.phasors import RawSweep, interpolation_error
from airsusp_fmu.sweeps.spec import ResponseSpec

pytestmark = pytest.mark.closed_form


def test_largest_at_or_above_follows_frequency_not_order():
    f = np.array([3.0, 0.5, 1.0, 10.0, 2.0])
    mag = np.array([0.4, 1.0, 1.4, 0.05, np.nan])           # a failed frequency counts as nothing measured
    assert list(largest_at_or_above(f, mag)) == [0.4, 1.4, 1.4, 0.05, 0.4]


def _raw(f, H, settle, N=64):
    n = len(f)
    return RawSweep(frequency_hz=np.asarray(f, float), H=np.asarray(H, complex), settle=np.asarray(settle, float),
                    converged=np.ones(n, bool), periods=np.full(n, 3), theta=np.full(n, 2 * np.pi / N),
                    N=np.full(n, N), failure=np.full(n, "", dtype=object), lifted=np.zeros(n, bool))


def test_a_response_falling_above_resonance_is_estimated_by_what_lies_above_it():
    # a low-pass |H|: 1, 1.4 (resonance), 0.1, 0.01; settled to 1e-6 each
    f, H = [0.5, 1.0, 5.0, 50.0], [1.0, 1.4j, -0.1, 0.01j]
    spec = ResponseSpec(input="u", rate="du", output="z", derivative="v", quantity="transmissibility z/u", unit="1")
    est = error_estimate(_raw(f, H, [1e-6] * 4), spec, None)
    i = interpolation_error(2 * np.pi / 64, hermite=True)          # 5.0e-4
    # below resonance scaled by the peak above it (1.4 / 1); above it, each by itself (the old scaling by the
    # sweep's top, 1.4 / 0.01 at 50 Hz, said 7 %)
    assert est == pytest.approx([1e-6 + 1.4 * i, 1e-6 + i, 1e-6 + i, 1e-6 + i], rel=1e-12)
    failed = error_estimate(_raw(f, [1.0, np.nan, -0.1, 0.01j], [1e-6, np.inf, 1e-6, 1e-6]), spec, None)
    assert failed[1] == np.inf and failed[0] == pytest.approx(1e-6 + i, rel=1e-12)   # the lost peak is not there
