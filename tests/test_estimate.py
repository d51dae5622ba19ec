"""The error estimate of a sweep (airsusp_fmu.sweeps.estimate) on measurements whose parts are known.

The estimate is the settle rule's remaining transient plus the interpolation term: the weights of the road's
interpolation harmonics m omega, m = 1 + k N (k = +-1, +-2, ...), which the output's samples fold onto the
fundamental (about pi^2 / (3 N^2) in all at theta = 2 pi / N), times their response, taken as at most the
largest response measured at or above the frequency, and, where a closed form gives the harmonics' own
response, at least the folded sum it gives.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm, solve

from airsusp_fmu.sweeps.estimate import coarse_error, error_estimate, largest_at_or_above, modelled_interpolation_error
from airsusp_fmu.sweeps.phasors import (RawSweep, fourier_kernels, hat_fit_corrected, hermite_fit_corrected,
                                       interpolation_error, output_coefficient)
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
    i = interpolation_error(2 * np.pi / 64, hermite=True)          # 8.1e-4
    # below resonance scaled by the peak above it (1.4 / 1); above it, each by itself (the old scaling by the
    # sweep's top, 1.4 / 0.01 at 50 Hz, said 7 %)
    assert est == pytest.approx([1e-6 + 1.4 * i, 1e-6 + i, 1e-6 + i, 1e-6 + i], rel=1e-12)
    failed = error_estimate(_raw(f, [1.0, np.nan, -0.1, 0.01j], [1e-6, np.inf, 1e-6, 1e-6]), spec, None)
    assert failed[1] == np.inf and failed[0] == pytest.approx(1e-6 + i, rel=1e-12)   # the lost peak is not there


# ---------------------------------------------------------------- every interpolation harmonic, exactly
_WN, _ZETA = 2 * np.pi * 2.0, 0.7      # a base-excited oscillator: 2 Hz, heavily damped (|H| peaks at 1.18)


def _base_excited(omega, wn=_WN, zeta=_ZETA):
    """z/u of z'' = -2 zeta wn (z' - u') - wn^2 (z - u): (wn^2 + 2 zeta wn s) / (s^2 + 2 zeta wn s + wn^2)."""
    s = 1j * np.asarray(omega, dtype=float)
    return (wn ** 2 + 2 * zeta * wn * s) / (s ** 2 + 2 * zeta * wn * s + wn ** 2)


def _periodic_samples(f, N, wn=_WN, zeta=_ZETA):
    """The oscillator's exact periodic steady state under the chord road at the ends of its N steps: the road
    samples (N + 1, the first repeated) and z, v; each step exact, the matrix exponential of the state [z, v]
    with the ramp [u, du]."""
    h = 1.0 / (f * N)
    M = np.zeros((4, 4))
    M[0, 1], M[1] = 1.0, [-wn ** 2, -2 * zeta * wn, wn ** 2, 2 * zeta * wn]
    M[2, 3] = 1.0
    step = expm(M * h)
    F, G = step[:2, :2], step[:2, 2:]
    road = 0.01 * np.sin(2 * np.pi * np.arange(N + 1) / N)
    road[-1] = road[0]
    ramps = np.column_stack([road[:-1], np.diff(road) / h])
    T, c = np.eye(2), np.zeros(2)
    for r in ramps:                                   # x_N = T x_0 + c; periodic: x_0 = x_N
        T, c = F @ T, F @ c + G @ r
    x, samples = solve(np.eye(2) - T, c), []
    for r in ramps:
        x = F @ x + G @ r
        samples.append(x)
    z, v = np.array(samples).T
    return road, z, v, h


def _dft(samples, N):
    """The samples' coefficient at the fundamental, the samples at the ends of the N steps."""
    return np.sum(samples * np.exp(-2j * np.pi * np.arange(1, N + 1) / N) / N)


def _hermite_phasor(f, N, wn=_WN, zeta=_ZETA):
    """The stepped sine's phasor (measure._stepped's fit) of the oscillator's exact periodic steady state."""
    road, z, v, h = _periodic_samples(f, N, wn, zeta)
    kernels = tuple(k[0] for k in fourier_kernels(2 * np.pi / N))
    return output_coefficient(_dft(z, N), _dft(v, N), h, kernels) / (kernels[2] * _dft(road[1:], N))


def test_every_interpolation_harmonic_is_counted_far_below_resonance():
    # f = 0.005 Hz at N = 64: the harmonics m f, m = 1 + 64 k, lie at 0.32, 0.64, 0.96, ... Hz, where |H| is
    # near 1 and their errors add; the first pair alone (2 (sin(theta/2) / (pi - theta/2))^2 = 5.0e-4) left
    # 1.24 times the estimate uncovered
    f, N = 0.005, 64
    theta, w = 2 * np.pi / N, 2 * np.pi * f
    measured, exact = _hermite_phasor(f, N), _base_excited(w)
    err = abs(measured - exact) / abs(exact)
    P0, P1, _ = (k[0] for k in fourier_kernels(theta))
    m = 1.0 + N * np.concatenate([np.arange(1, 4001), -np.arange(1, 4001)])
    folded = exact * (P0 + 1j * theta * P1) + np.sum(_harmonic(m, w) * (P0 + 1j * m * theta * P1) / m ** 2)
    # the phasor is the folded harmonics (4,000 pairs: the rest, as |H| ~ 2 zeta wn / omega far above, is 4e-8)
    assert abs(folded - measured) <= 1e-7 * abs(exact)
    sweep = np.concatenate([[f], np.geomspace(0.01, 100.0, 400)])
    spec = ResponseSpec(input="u", rate="du", output="z", derivative="v", quantity="transmissibility z/u", unit="1")
    est = error_estimate(_raw(sweep, _base_excited(2 * np.pi * sweep), np.zeros(sweep.size)), spec, None)[0]
    assert err <= est <= 1.6 * err
    first_pair = 2.0 * (np.sin(theta / 2) / (np.pi - theta / 2)) ** 2
    assert err > 1.2 * first_pair * np.max(np.abs(_base_excited(2 * np.pi * sweep))) / abs(exact)


def _harmonic(m, w):
    """H at m w for signed m: a negative m is the conjugate frequency."""
    H = _base_excited(np.abs(m) * w)
    return np.where(m < 0, np.conj(H), H)


def test_the_corrected_hat_fit_keeps_only_the_harmonics_beyond_what_is_passed_on():
    # the stroke y = z - u passes -1 of the road on at once (D = -1) and nearly cancels it at 0.05 Hz: y/u =
    # H - 1 = -s^2 / (s^2 + 2 zeta wn s + wn^2), |y/u| = 6.2e-4. Its piecewise-linear fit sinc^2 DFT(y) /
    # (sinc^2 DFT(u)) is D + sinc^2(theta / 2) sum_m G(m w) / m^2 (G = H, the part not passed on), 8 % off at
    # N = 256; corrected (D + (fit - D) / sinc^2) it is H - 1 + sum_{k != 0} G(m w) / m^2, the harmonics alone
    f, N, D = 0.05, 256, -1.0
    theta, w = 2 * np.pi / N, 2 * np.pi * f
    road, z, _, _ = _periodic_samples(f, N)
    kernels = tuple(k[0] for k in fourier_kernels(theta))
    fit = output_coefficient(_dft(z - road[1:], N), None, 0.0, kernels) / (kernels[2] * _dft(road[1:], N))
    corrected = hat_fit_corrected(fit, theta, f, D)
    exact = _base_excited(w) - 1.0
    m = 1.0 + N * np.concatenate([np.arange(1, 4001), -np.arange(1, 4001)])
    folded = exact + np.sum(_harmonic(m, w) / m ** 2)        # G(m w) ~ 2 zeta wn / (m w): the rest is 1e-12
    assert abs(corrected - folded) <= 1e-8 * abs(exact)
    err, before = abs(corrected - exact) / abs(exact), abs(fit - exact) / abs(exact)
    assert before > 0.05 and err < before / 5, (before, err)
    # the estimate: the harmonics' weights (1 / sinc^2 - 1, 5.0e-5) times the largest |H - D| at or above the
    # frequency (the resonance's 1.18, where the harmonics at 12.8 Hz and up see 0.22 and less: it covers them
    # with room)
    sweep = np.concatenate([[f], np.geomspace(0.1, 100.0, 400)])
    H = _base_excited(2 * np.pi * sweep) - 1.0
    H[0] = corrected
    est = coarse_error(_raw(sweep, H, np.zeros(sweep.size), N=N), D)[0]
    weights = 1.0 / np.sinc(theta / (2 * np.pi)) ** 2 - 1.0
    assert est == pytest.approx(weights * np.max(np.abs(H - D)) / abs(corrected), rel=1e-12)
    assert err <= est, (err, est)


def test_the_corrected_hat_fit_takes_out_what_the_rate_input_passes_on():
    # the oscillator's damper and spring force y = k (u - z) + c (du - v), read at each step's end with that
    # step's chord slope du: D = k and D_r = c pass on at once, G = -(k + c s) H the rest (H = z/u). The chord
    # slopes' DFT is (1 - exp(-j theta)) / (j theta) times j omega that of the road, half a step late (a phase
    # of theta / 2 on c's part); corrected, the fit is (k + c j w)(1 - H) + sum_{k != 0} G(m w) / m^2
    f, N, k, c = 2.0, 256, 1.0, 2 * _ZETA / _WN          # k, c per unit of the mass: y/u = (k + c s)(1 - H)
    theta, w = 2 * np.pi / N, 2 * np.pi * f
    road, z, v, h = _periodic_samples(f, N)
    y = k * (road[1:] - z) + c * (np.diff(road) / h - v)
    kernels = tuple(kk[0] for kk in fourier_kernels(theta))
    fit = output_coefficient(_dft(y, N), None, h, kernels) / (kernels[2] * _dft(road[1:], N))
    corrected = hat_fit_corrected(fit, theta, f, k, c)
    exact = (k + 1j * w * c) * (1.0 - _base_excited(w))
    m = 1.0 + N * np.concatenate([np.arange(1, 20001), -np.arange(1, 20001)])
    G = -(k + 1j * m * w * c) * _harmonic(m, w)            # -> -c 2 zeta wn far above: the sum converges as 1/m^2
    folded = exact + np.sum(G / m ** 2)
    assert abs(corrected - folded) <= 1e-7 * abs(exact)
    err, before = abs(corrected - exact) / abs(exact), abs(fit - exact) / abs(exact)
    assert before > 1e-2 > 1e-4 > err, (before, err)        # c's half-step delay: 1.2 % at 2 Hz
    sweep = np.concatenate([[f], np.geomspace(2.1, 100.0, 200)])
    H = (k + 2j * np.pi * sweep * c) * (1.0 - _base_excited(2 * np.pi * sweep))
    H[0] = corrected
    assert err <= coarse_error(_raw(sweep, H, np.zeros(sweep.size), N=N), k, c)[0]


def test_the_hermite_fit_takes_out_the_jumps_of_a_derivative_that_reads_the_rate():
    # v of the oscillator, fitted with a = -2 zeta wn (v - du) - wn^2 (z - u) as its derivative: a jumps by
    # D_r (du_next - du), D_r = 2 zeta wn, at every step's end, and its sample there is the value before the
    # jump. Far above resonance v is about D_r u (z/u -> 2 zeta wn / s), so the fit's start slopes are off by
    # 4 sin^2(theta / 2) P1_start D_r / sinc^2 of it: 9.1e-4 at 2 Hz, N = 64. Corrected, what is left is the
    # Hermite fit's error on v - D_r u, whose slope is continuous
    f, N = 2.0, 64
    theta, w = 2 * np.pi / N, 2 * np.pi * f
    road, z, v, h = _periodic_samples(f, N)
    a = -2 * _ZETA * _WN * (v - np.diff(road) / h) - _WN ** 2 * (z - road[1:])
    kernels = tuple(kk[0] for kk in fourier_kernels(theta))
    fit = output_coefficient(_dft(v, N), _dft(a, N), h, kernels) / (kernels[2] * _dft(road[1:], N))
    D_r = 2 * _ZETA * _WN
    exact = 1j * w * _base_excited(w)
    corrected = hermite_fit_corrected(fit, theta, D_r)
    err, before = abs(corrected - exact) / abs(exact), abs(fit - exact) / abs(exact)
    assert before > 5e-4 and err < 1e-6, (before, err)
    assert hermite_fit_corrected(fit, theta, 0.0) == fit
    # the estimate counts the harmonics with |H - D_r|: above resonance it falls with them, and covers the error
    sweep = np.concatenate([[f], np.geomspace(2.1, 100.0, 200)])
    H = 2j * np.pi * sweep * _base_excited(2 * np.pi * sweep)
    H[0] = corrected
    spec = ResponseSpec(input="u", rate="du", output="v", derivative="a", quantity="v/u", unit="1/s")
    est = error_estimate(_raw(sweep, H, np.zeros(sweep.size)), spec, None, D_r)
    assert err <= est[0] and est[-1] < 1e-4 < 8e-4 < interpolation_error(theta, hermite=True), (err, est[0], est[-1])


def test_a_resonance_the_sweep_missed_is_counted_from_the_model_at_the_harmonics():
    # a lightly damped oscillator (12.85 Hz, zeta = 0.002: |H| peaks at about 1 / (2 zeta) = 250) measured at
    # 0.05 Hz, N = 256: of the first harmonic pair, m = 1 +- 256, the one at 12.85 Hz is on the resonance (|H|
    # = 250), the one at 12.75 Hz beside it (62). A sweep with no point near it (0.05 Hz, then 30-100 Hz)
    # bounds the harmonics by the largest |H| at or above the frequency, 1: the weights' sum, 5.0e-5
    f, N, wn, zeta = 0.05, 256, 2 * np.pi * 12.85, 0.002
    theta, w = 2 * np.pi / N, 2 * np.pi * f
    model = lambda omega: _base_excited(omega, wn, zeta)
    sweep = np.concatenate([[f], np.geomspace(30.0, 100.0, 50)])
    H = model(2 * np.pi * sweep)
    # z fitted from its samples alone (no derivative output, nothing passed on: D = 0): the corrected hat fit
    # leaves sum_{k != 0} H(m w) / m^2, about (250 - 62) / 256^2 = 3e-3 of |H(w)| = 1 (the pair's phases differ
    # by about pi); the closed form's folded sum, with its signs, is that error (and the weights beyond the
    # 64th pair at the largest |H| counted, 250: 3.5 % more)
    road, z, v, h = _periodic_samples(f, N, wn, zeta)
    kernels = tuple(k[0] for k in fourier_kernels(theta))
    fit = output_coefficient(_dft(z, N), None, h, kernels) / (kernels[2] * _dft(road[1:], N))
    raw = _raw(sweep, np.concatenate([[hat_fit_corrected(fit, theta, f, 0.0)], H[1:]]), np.zeros(sweep.size), N=N)
    err = abs(raw.H[0] - model(w)) / abs(model(w))
    modelled = modelled_interpolation_error(raw, model, hermite=False)
    assert coarse_error(raw, 0.0)[0] < err / 50, (coarse_error(raw, 0.0)[0], err)
    assert err <= coarse_error(raw, 0.0, modelled=modelled)[0] <= 1.1 * err, (err, modelled[0])
    # the Hermite fit of z with v: H(w) (P0 + j theta P1) + sum_m H(m w) (P0 + j m theta P1) / m^2, the same
    # 3.7e-3 off, and the same 5.0e-5 from the points
    H[0] = _hermite_phasor(f, N, wn, zeta)
    raw = _raw(sweep, H, np.zeros(sweep.size), N=N)
    err = abs(H[0] - model(w)) / abs(model(w))
    spec = ResponseSpec(input="u", rate="du", output="z", derivative="v", quantity="transmissibility z/u", unit="1")
    modelled = modelled_interpolation_error(raw, model, hermite=True)
    assert error_estimate(raw, spec, None)[0] < err / 50
    assert err <= error_estimate(raw, spec, None, modelled=modelled)[0] <= 1.1 * err, (err, modelled[0])
