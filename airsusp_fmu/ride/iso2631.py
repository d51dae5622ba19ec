"""ISO 2631-1 (1997) whole-body vibration: the frequency weightings Wk and Wd and the vibration measures.

Pure functions on numpy arrays (no I/O, no plotting), in the style of
:mod:`scipy.signal`.

Weightings
----------
ISO 2631-1 Annex A (the same parameters as ISO 8041 Table 3.1) defines each
weighting as the product of four analogue filters, with ``p = j 2 pi f``:

- band limiting, a 2nd-order Butterworth high pass at f1 and low pass at f2
  (Q = 1/sqrt(2))::

      Hh(p) = 1 / (1 + sqrt(2) w1/p + (w1/p)^2)
      Hl(p) = 1 / (1 + sqrt(2) p/w2 + (p/w2)^2)

- the acceleration-velocity transition::

      Ht(p) = (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2)

- the upward step::

      Hs(p) = (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2) * (w5/w6)^2

with ``wi = 2 pi fi``; a parameter at infinity drops its factor (Wd has no
upward step). :data:`WEIGHTINGS` holds the parameters: Wk (vertical,
seated/standing/recumbent z) f1 = 0.4, f2 = 100, f3 = f4 = 12.5 Hz, Q4 = 0.63,
f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91; Wd (horizontal x, y)
f1 = 0.4, f2 = 100, f3 = f4 = 2 Hz, Q4 = 0.63.

Weighting a sampled signal
--------------------------
:func:`weight` offers two methods:

- ``"iir"`` (default): each analogue section is mapped to a digital biquad by
  the bilinear transform prewarped at the section's own characteristic
  frequency (f1, f2, f4, f6), and the sections run as second-order sections
  from rest (a signal that starts at rest needs no start-up). The bilinear
  map compresses frequency, ``f_analogue = fs/pi tan(pi f / fs)``, so the
  digital magnitude departs from the analogue one as f approaches fs/2:
  :func:`digital_deviation` returns the largest relative magnitude deviation
  over a band. Measured (Wk and Wd alike): from 0.1 Hz to 80 Hz
  the deviation is 0.35 % at fs = 2000 Hz, 1.4 % at 1000 Hz, 9 % at 400 Hz;
  up to 20 Hz it is 0.02 %, 0.06 % and 0.4 %. The method needs
  fs > 2 f2 = 200 Hz (the band limit must lie below the Nyquist frequency).
- ``"fft"``: the discrete Fourier transform of the signal is multiplied by the
  analogue response at each bin frequency and transformed back. Exact for a
  signal periodic over its record (whole periods of a sine), at any sampling
  rate; for a random record it wraps the end onto the start (the standard's
  filters are causal, this is not).

Measures
--------
On a weighted acceleration ``a_w(t)`` sampled at ``fs`` over ``T = N / fs``:

- :func:`weighted_rms` ``a_w = sqrt(1/T int a_w^2 dt)`` [m/s2] (ISO 2631-1 6.2.1);
- :func:`crest_factor` ``max |a_w(t)| / a_w`` [1] (6.2.1);
- :func:`vibration_dose_value` ``VDV = (int a_w^4 dt)^(1/4)`` [m/s1.75] (6.3.2);

the integrals as sums over the samples times ``1 / fs``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Tuple

import numpy as np

from ..physics.errors import ParameterError, Violation
from ..physics.rules import Rule, check, greater_than

__all__ = ["WeightingParameters", "WEIGHTINGS", "METHODS", "analog_sections", "frequency_response", "magnitude",
           "digital_sos", "digital_deviation", "weight", "weighted_rms", "crest_factor", "vibration_dose_value"]

INF = math.inf


@dataclass(frozen=True)
class WeightingParameters:
    """The parameters of one ISO 2631-1 frequency weighting (ISO 2631-1 Table A.2, ISO 8041 Table 3.1).

    Attributes
    ----------
    name : str
    f1, f2 : float [Hz]
        High-pass and low-pass corners of the band limiting (2nd-order Butterworth).
    f3, f4 : float [Hz]
        Acceleration-velocity transition (inf: no such factor).
    Q4 : float [1]
    f5, f6 : float [Hz]
        Upward step (inf: no step).
    Q5, Q6 : float [1]
    direction : str
        What the weighting is for.
    """

    name: str
    f1: float
    f2: float
    f3: float
    f4: float
    Q4: float
    f5: float = INF
    Q5: float = 1.0
    f6: float = INF
    Q6: float = 1.0
    direction: str = ""


#: the principal weightings of ISO 2631-1 for comfort in a vehicle seat
WEIGHTINGS: Dict[str, WeightingParameters] = {
    "Wk": WeightingParameters("Wk", f1=0.4, f2=100.0, f3=12.5, f4=12.5, Q4=0.63, f5=2.37, Q5=0.91, f6=3.35,
                              Q6=0.91, direction="vertical (z-axis) acceleration"),
    "Wd": WeightingParameters("Wd", f1=0.4, f2=100.0, f3=2.0, f4=2.0, Q4=0.63,
                              direction="horizontal (x- and y-axis) acceleration"),
}

#: the ways :func:`weight` applies a weighting to a sampled signal
METHODS = ("iir", "fft")

# A section: (numerator, denominator) in powers of s, highest first, and the frequency [rad/s]
# the bilinear transform is prewarped at.
Section = Tuple[np.ndarray, np.ndarray, float]


def _parameters(weighting: str) -> WeightingParameters:
    try:
        return WEIGHTINGS[weighting]
    except (KeyError, TypeError):
        raise ParameterError([Violation("weighting", weighting, "", f"one of {', '.join(WEIGHTINGS)}")],
                             "ISO 2631-1") from None


def analog_sections(weighting: str = "Wk") -> List[Section]:
    """The analogue filter sections of a weighting, as polynomials in s [rad/s].

    Parameters
    ----------
    weighting : str
        ``"Wk"`` or ``"Wd"``.

    Returns
    -------
    list of (b, a, w_warp)
        ``H(s) = prod b(s) / a(s)`` (coefficients highest power first, as
        :func:`scipy.signal.freqs`), each with the frequency w_warp [rad/s]
        its bilinear transform is prewarped at.
    """
    p = _parameters(weighting)
    w1, w2 = 2 * math.pi * p.f1, 2 * math.pi * p.f2
    r2 = math.sqrt(2.0)
    secs: List[Section] = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, r2 * w1, w1 * w1]), w1),           # high pass
        (np.array([w2 * w2]), np.array([1.0, r2 * w2, w2 * w2]), w2),                 # low pass
    ]
    if math.isfinite(p.f4):
        w3, w4 = 2 * math.pi * p.f3, 2 * math.pi * p.f4
        num = np.array([1.0 / w3, 1.0]) if math.isfinite(p.f3) else np.array([1.0])
        secs.append((num, np.array([1.0 / w4 ** 2, 1.0 / (p.Q4 * w4), 1.0]), w4))   # a-v transition
    if math.isfinite(p.f5):
        w5, w6 = 2 * math.pi * p.f5, 2 * math.pi * p.f6
        num = (w5 / w6) ** 2 * np.array([1.0 / w5 ** 2, 1.0 / (p.Q5 * w5), 1.0])
        secs.append((num, np.array([1.0 / w6 ** 2, 1.0 / (p.Q6 * w6), 1.0]), w6))   # upward step
    return secs


def _frequencies(f, name: str = "f") -> np.ndarray:
    f = np.asarray(f, dtype=float)
    bad = ~np.isfinite(f) | (f < 0)
    if np.any(bad):
        i = int(np.flatnonzero(bad.ravel())[0])
        raise ParameterError([Violation(f"{name}[{i}]" if f.ndim else name, float(f.ravel()[i]), "Hz",
                                        "finite and >= 0")], "ISO 2631-1")
    return f


def frequency_response(weighting: str, f) -> np.ndarray:
    """The analogue weighting ``W(j 2 pi f)`` [1] (complex) at frequencies ``f`` [Hz] (finite, >= 0)."""
    f = _frequencies(f)
    s = 2j * math.pi * f
    h = np.ones_like(s)
    for b, a, _ in analog_sections(weighting):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


def magnitude(weighting: str, f) -> np.ndarray:
    """``|W(j 2 pi f)|`` [1] at frequencies ``f`` [Hz]: the weighting factor ISO 2631-1 Table 3 tabulates."""
    return np.abs(frequency_response(weighting, f))


#: the highest sample rate [Hz] of the IIR method: above it the bilinear sections' poles crowd z = 1 and their
#: coefficients lose the weighting (measured with digital_deviation, Wk from 0.1 to 80 Hz: 1.2e-4 at 1e6 Hz,
#: 1.3 % at 1e7, 100 % at 1e8; from 1e10 the sections are no longer second order)
IIR_MAX_SAMPLE_RATE = 1e6


def _sample_rate(sample_rate: float, weighting: str, method: str = "iir") -> float:
    """``sample_rate`` [Hz] after its rule: > 0, and for the IIR method above 2 f2 (the band limit below Nyquist)
    and at most :data:`IIR_MAX_SAMPLE_RATE`."""
    fs = float(check("sample_rate", sample_rate, "Hz", "positive", where="ISO 2631-1"))
    if method == "iir":
        f2 = _parameters(weighting).f2
        check("sample_rate", sample_rate, "Hz",
              greater_than(2 * f2, f"twice the band limit f2 = {f2:g} Hz of {weighting}, for the IIR method; "
                                   "method='fft' takes any rate"), where="ISO 2631-1")
        top = Rule(f"<= {IIR_MAX_SAMPLE_RATE}", (
            f"at most {IIR_MAX_SAMPLE_RATE:g} Hz for the IIR method: above it the bilinear sections' poles crowd "
            f"z = 1 and their coefficients lose the weighting (1.3 % at 1e7 Hz, 100 % at 1e8 Hz); method='fft' "
            "takes any rate"), lambda v, c: v <= IIR_MAX_SAMPLE_RATE, fmi_max=IIR_MAX_SAMPLE_RATE)
        check("sample_rate", sample_rate, "Hz", top, where="ISO 2631-1")
    return fs


def _bilinear_prewarped(b: np.ndarray, a: np.ndarray, w_warp: float, fs: float) -> np.ndarray:
    """One analogue section as a digital biquad row ``[b0 b1 b2 1 a1 a2]``, exact at ``w_warp`` [rad/s]."""
    from scipy.signal import bilinear

    # s = K (z - 1)/(z + 1) with K = w / tan(w / (2 fs)); scipy's bilinear uses K = 2 fs'.
    fs_warped = w_warp / math.tan(w_warp / (2.0 * fs)) / 2.0
    bz, az = bilinear(b, a, fs=fs_warped)  # every denominator is of degree 2: three coefficients each
    return np.concatenate([bz / az[0], az / az[0]])


def digital_sos(weighting: str, sample_rate: float) -> np.ndarray:
    """The weighting as digital second-order sections at ``sample_rate`` [Hz] (> 2 f2 = 200 Hz).

    Each analogue section of :func:`analog_sections` by the bilinear transform
    prewarped at its own characteristic frequency; the rows are
    :func:`scipy.signal.sosfilt` sections.
    """
    fs = _sample_rate(sample_rate, weighting, "iir")
    return np.vstack([_bilinear_prewarped(b, a, w, fs) for b, a, w in analog_sections(weighting)])


def digital_deviation(weighting: str, sample_rate: float, fmin: float = 0.1, fmax: float = 80.0,
                      n: int = 400) -> float:
    """Largest relative deviation [1] of the IIR weighting's magnitude from the analogue one over [fmin, fmax] [Hz]."""
    from scipy.signal import sosfreqz

    fs = _sample_rate(sample_rate, weighting, "iir")
    f = np.geomspace(fmin, min(fmax, 0.499 * fs), n)
    _, h = sosfreqz(digital_sos(weighting, fs), worN=f, fs=fs)
    ref = magnitude(weighting, f)
    return float(np.max(np.abs(np.abs(h) / ref - 1.0)))


def _signal(signal) -> np.ndarray:
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise ParameterError([Violation("signal", f"an array of shape {x.shape}", "m/s2",
                                        "a non-empty one-dimensional array of samples")], "ISO 2631-1")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise ParameterError([Violation(f"signal[{int(bad[0])}]", float(x[bad[0]]), "m/s2", "finite")],
                             "ISO 2631-1")
    return x


def weight(signal, sample_rate: float, weighting: str = "Wk", method: str = "iir") -> np.ndarray:
    """The frequency-weighted acceleration a_w(t) [m/s2] of a uniformly sampled acceleration [m/s2].

    Parameters
    ----------
    signal : array [m/s2]
        Acceleration samples, uniform in time, starting from rest for ``"iir"``.
    sample_rate : float [Hz]
    weighting : str
        ``"Wk"`` (vertical) or ``"Wd"`` (horizontal).
    method : str
        ``"iir"`` (bilinear transform, prewarped, causal: fs > 200 Hz) or
        ``"fft"`` (the analogue response on the DFT bins: exact for a periodic record).

    Returns
    -------
    array [m/s2]
        Same length as ``signal``.
    """
    if method not in METHODS:
        raise ParameterError([Violation("method", method, "", f"one of {', '.join(METHODS)}")], "ISO 2631-1")
    _parameters(weighting)
    fs = _sample_rate(sample_rate, weighting, method)
    x = _signal(signal)
    if method == "iir":
        from scipy.signal import sosfilt
        return sosfilt(digital_sos(weighting, fs), x)
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    return np.fft.irfft(np.fft.rfft(x) * frequency_response(weighting, f), n=x.size)


def weighted_rms(a_w) -> float:
    """The weighted RMS acceleration ``a_w = sqrt(mean(a_w(t)^2))`` [m/s2] of weighted samples [m/s2]."""
    x = _signal(a_w)
    return float(np.sqrt(np.mean(x * x)))


def crest_factor(a_w) -> float:
    """The crest factor ``max |a_w(t)| / a_w`` [1] (ISO 2631-1 6.2.1); a record of zeros has none (ParameterError)."""
    x = _signal(a_w)
    rms = weighted_rms(x)
    if rms == 0.0:
        raise ParameterError([Violation("a_w", 0.0, "m/s2", "finite and > 0 (a crest factor divides by it)")],
                             "ISO 2631-1")
    return float(np.max(np.abs(x)) / rms)


def vibration_dose_value(a_w, sample_rate: float) -> float:
    """The fourth-power vibration dose value ``VDV = (sum a_w^4 / fs)^(1/4)`` [m/s1.75] (ISO 2631-1 6.3.2)."""
    fs = float(check("sample_rate", sample_rate, "Hz", "positive", where="ISO 2631-1"))
    x = _signal(a_w)
    return float((np.sum(x ** 4) / fs) ** 0.25)
