"""The stepped sine in the C stepping engine (:mod:`airsusp_fmu.host.engine`): the same measurement as
:func:`airsusp_fmu.sweeps.measure.measure_stepped`, whole frequency lists per call into C.

The engine runs the step sequence of the Python path (road ``A sin(2 pi j / N)`` with its chord slope,
each frequency from ``fmi2Reset``, the instance's running time), accumulates the Fourier coefficients
of the output (and its derivative output) per period, and stops on the same settle rule
(:func:`~airsusp_fmu.sweeps.phasors.settled`: ``min_periods``, ``confirm``, ``tol / 100``,
``max_periods``, the residual to the extrapolated limit); a discarded step restarts the frequency with
twice the steps, up to :data:`~airsusp_fmu.sweeps.phasors.DISCARD_RETRIES` times. The interpolation
kernels at theta = omega h are the Python path's (:func:`~airsusp_fmu.sweeps.phasors.fourier_kernels`),
passed in. Results are the Python path's to the bit (tested): the same sums in the same order, the same
written-out division (:func:`~airsusp_fmu.sweeps.phasors.divide`).

A failure stops the call at its frequency: the engine's status, FMI function and log become the
:class:`~airsusp_fmu.host.status.FMUError` the Python path raises there, which is raised, or with
``errors="record"`` kept as that frequency's failure; the engine goes on from the next frequency.
"""
from __future__ import annotations

import functools
from typing import Any, List, Optional, Sequence

import numpy as np

from ..host.engine import chosen_engine, engine_for
from ..host.instance import FMUDiscard, FMUError, FMUInstance
from ..host.start_values import CheckedStartValues
from .phasors import DISCARD_RETRIES, RawSweep, at_frequency, failure_text, fourier_kernels
from .spec import MeasureSettings, ResponseSpec, steps_for

__all__ = ["measure_stepped_c", "uses_c", "stepped_kernels"]

#: max_periods of a stepped frequency when the settings leave it None (as the Python path)
MAX_PERIODS = 400


def uses_c(fmu: FMUInstance, engine: Optional[str]) -> bool:
    """Whether a stepped sine of ``fmu`` with ``engine`` runs in the C engine (see
    :func:`~airsusp_fmu.host.engine.chosen_engine`)."""
    return chosen_engine(fmu, engine) is not None


@functools.lru_cache(maxsize=64)
def stepped_kernels(N: int, retries: int = DISCARD_RETRIES) -> np.ndarray:
    """The interpolation kernels at N, 2N, ... steps per period: rows of Re P0, Im P0, Re P1, Im P1, PL
    (read-only; computed once per N)."""
    rows = []
    for attempt in range(retries + 1):
        P0, P1, PL = (k[0] for k in fourier_kernels(2 * np.pi / (N * 2 ** attempt)))
        rows.append([P0.real, P0.imag, P1.real, P1.imag, float(np.real(PL))])
    out = np.array(rows, dtype=float)
    out.flags.writeable = False
    return out


def _measured(f: np.ndarray, pts: np.ndarray) -> RawSweep:
    return RawSweep(f, pts["H_re"] + 1j * pts["H_im"], pts["settle"].astype(float), pts["converged"] != 0,
                    pts["periods"].astype(int), pts["theta"].astype(float), pts["N"].astype(int),
                    np.full(f.size, "", dtype=object), pts["lifted"] != 0)


def measure_stepped_c(fmu: FMUInstance, frequencies: Sequence[float], spec: ResponseSpec, start_values: Any = None,
                      settings: MeasureSettings = MeasureSettings(), progress: bool = False,
                      errors: str = "raise") -> RawSweep:
    """Stepped-sine points at ``frequencies`` [Hz] in the C engine; as
    :func:`~airsusp_fmu.sweeps.measure.measure_stepped` (errors, ``errors="record"``, the result)."""
    freqs = np.asarray(frequencies, dtype=float).ravel()
    values = fmu.check_start_values(start_values) if start_values is not None else CheckedStartValues(model=fmu.name)
    N = int(settings.steps_per_period if settings.steps_per_period is not None else steps_for(spec))
    outs = spec.stepped_outputs
    opts = {"derivative": spec.derivative is not None, "lift_off": spec.lift_off is not None,
            "amplitude": settings.amplitude, "tol": settings.tol, "min_periods": settings.min_periods,
            "confirm": settings.confirm, "extrapolate": settings.extrapolate,
            "relative_tolerance": settings.relative_tolerance,
            "max_periods": settings.max_periods if settings.max_periods is not None else MAX_PERIODS}
    eng, kernels = engine_for(fmu), stepped_kernels(N)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=freqs.size, desc=f"{fmu.name} stepped sine", unit="freq", leave=False)
    parts: List[RawSweep] = []
    i, per_call = 0, 1 if progress else freqs.size
    try:
        while i < freqs.size:
            chunk = freqs[i:i + per_call]
            pts, done = eng.stepped(values, [spec.input, spec.rate], outs, chunk, N, kernels, opts)
            parts.append(_measured(chunk[:done], pts[:done]))
            i += done
            if done < chunk.size:
                f = float(chunk[done])
                exc = at_frequency(eng.error(1.0 / f / int(pts["N"][done])), f)
                if errors != "record" or type(exc) not in (FMUError, FMUDiscard):  # a refused start value: usage
                    raise exc from None
                parts.append(RawSweep.failed([f], N, failure_text(exc)))
                i += 1
            if bar is not None:
                bar.update(min(i, freqs.size) - bar.n)
    finally:
        if bar is not None:
            bar.close()
    return RawSweep.concat(parts) if parts else RawSweep.failed([], N, "")
