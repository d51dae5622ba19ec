"""The stepped sine's settle rule on phasor sequences whose transient is known exactly.

A linear FMU's period-by-period phasor is c_k = H + sum_i K_i z_i^k, z_i = exp(s_i T) for each transient
mode s_i [1/s] and the period T [s] (airsusp_fmu.sweeps.phasors.extrapolate_modes). Here: a body mode of
about 1 Hz (s = -2 +- 6.3j 1/s, its two conjugate terms with amplitudes of their own) and a fast real mode
(-40 1/s), sampled at 100 Hz (T = 0.01 s), so the remaining transient |c_k - H| / |c_k| is known at every k.
"""
from __future__ import annotations

import numpy as np
import pytest

from airsusp_fmu.sweeps.phasors import extrapolate_modes, settle_estimate, settled, transient_residual

pytestmark = pytest.mark.closed_form

H = 0.3 - 0.2j
T = 0.01
MODES = np.array([-2 + 6.3j, -2 - 6.3j, -40.0])
AMPLITUDES = np.array([1e-3 * (1 + 1j), 1e-3 * (1 - 0.8j), 5e-4])
TOL = 2e-5


def _phasors(n: int):
    z = np.exp(MODES * T)
    return [complex(H + np.sum(AMPLITUDES * z ** k)) for k in range(n)]


def _waiting(seq):
    return float(settle_estimate([np.array([x]) for x in seq[-3:]])[0])


def _limits(seq):
    # the extrapolated limit after each period from the 7th on, as the stepped sine keeps them
    return [extrapolate_modes(seq[:k]) for k in range(7, len(seq) + 1)]


def test_a_slow_mode_in_its_beat_passes_the_waiting_estimate_but_not_the_residual():
    seq = _phasors(85)
    true = abs(seq[-1] - H) / abs(seq[-1])
    # periods 84 and 85: the last change and its tail are below tol twice (the rule's confirm = 2) while the
    # transient left is 67 times tol
    assert _waiting(seq[:-1]) <= TOL and _waiting(seq) <= TOL and true > 50 * TOL
    # the extrapolated limit is exact for three modes: the residual is the transient, to rounding
    assert transient_residual(seq[-1], extrapolate_modes(seq)) == pytest.approx(true, rel=1e-6)
    est, vouched = settled(seq, _limits(seq), extrapolate=False)
    assert est == pytest.approx(true, rel=1e-6) and vouched == seq[-1]
    assert settled(seq, [], extrapolate=False)[0] <= TOL             # without the limits: the old rule, fooled


def test_the_residual_needs_seven_periods_and_a_defined_limit():
    assert _limits(_phasors(6)) == []                          # 2 * 3 + 1 = 7 phasors for e_3
    assert settled(_phasors(6), [], extrapolate=False)[0] == _waiting(_phasors(6))
    assert transient_residual(H, extrapolate_modes([H] * 7)) == 0.0      # no change: the limit is undefined
    assert transient_residual(0j, 1.0 + 0j) == 0.0


@pytest.mark.parametrize("seed", range(8))
def test_rounding_noise_stays_settled(seed):
    # a settled phasor with changes of about 2e-14 of itself (rounding in the fit): e_3 divides by those changes,
    # yet the residual stays at their level, so a sequence at the rounding level still counts as settled
    rng = np.random.default_rng(seed)
    seq = [complex(H * (1 + 2e-14 * complex(*rng.standard_normal(2)))) for _ in range(9)]
    est, _ = settled(seq, _limits(seq), extrapolate=False)
    assert _waiting(seq) < 1e-13 and transient_residual(seq[-1], extrapolate_modes(seq)) < 1e-13 and est < 1e-13


def test_the_c_engine_uses_the_same_constants():
    # the C stepping engine runs the same rule (airsusp_fmu/host/engine/engine.c): its header's constants are
    # these, so the two engines stop at the same period
    import re
    from pathlib import Path

    from airsusp_fmu.sweeps.phasors import EXTRAPOLATION_MODES, ROUNDING_LEVEL
    import airsusp_fmu.host.engine as engine
    header = (Path(engine.__file__).parent / "engine.h").read_text()
    define = dict(re.findall(r"^#define (ENG_\w+) (\S+)", header, re.M))
    assert int(define["ENG_MODES"]) == EXTRAPOLATION_MODES
    assert float(define["ENG_ROUNDING_LEVEL"]) == ROUNDING_LEVEL
