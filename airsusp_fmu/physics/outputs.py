"""The outputs' declared ranges and the watch that reports an output leaving its range (standard library only).

One table (:data:`OUTPUT_RANGES`) gives the [min, max] every FMU declares for
an output in its modelDescription, and the rule both kinds of FMU apply while
running: an output that leaves its declared range is reported with
fmi2Warning and a message (:func:`excursion_text`), once per excursion: when
it leaves, not again until it has come back into its range and left again.

Which outputs can leave their range:

- the absolute pressures (``P_S``, ``P_DA``, ``P_DB``, ``P_A``, min 0 Pa): the
  linearized model (Eq. 4, 9) gives P = P0 + dP with dP linear in the stroke
  and the gas masses, so a large stroke drives a chamber's pressure below zero
  (a quarter-car's 92 mm road step in 20 ms: P_DB about -27 kPa). The nonlinear
  model's pressures stay positive (the chamber volumes do, by the stroke rule);
- the gas temperatures (``T_S``, ``T_DA``, ``T_DB``, ``T_A``, min 0 K): likewise only in the linearized
  models, whose temperatures are linear in the state (T0 (1 + (gamma-1)/gamma p/P0) on the isentrope);
- every other output is declared without a range: a stroke beyond a
  semi-stroke is refused with fmi2Error by the stroke rule of the inputs
  (:class:`~.errors.StrokeLimitError`), not reported as an output out of range.

The native FMUs' tables are generated from this module (the range, its text
and the reasons), so the two kinds report the same message.
"""
from __future__ import annotations

import math
from typing import Dict, Iterable, List, Mapping, Optional, Set, Tuple

from .errors import format_number

__all__ = ["THERMAL_OUTPUTS", "CHAMBER_OUTPUTS", "temperature_name", "chamber_output_names",
           "OUTPUT_RANGES", "EXCURSION_FORMAT", "EXCURSION_FIELDS", "REASON_LINEARIZED", "REASON_NONLINEAR",
           "declared_range", "range_text", "excursion_text", "outside", "RangeWatch"]

#: (name, unit, description) of the energy outputs of every BPR and FAV assembly (quarter-car, strut, two-mass
#: car), which its outputs() gives after its other outputs and before the per-chamber ones (in this order)
THERMAL_OUTPUTS: Tuple[Tuple[str, str, str], ...] = (
    ("Q_w", "W", "Total heat from the gas to the chamber walls, sum of h_w A_w (T - T_w) over the chambers "
                 "(0 with thermal = false)"),
    ("E_diss", "J", "Work dissipated at the resistance since the start (or the last reset): the integral of "
                    "the isentropic enthalpy drop of the flow through it (linearized: of (p_a - p_b)^2 / "
                    "(R rho0))"),
)
#: (prefix, unit, description) of the per-chamber outputs, which outputs() gives last in this order: every
#: chamber's pressure (P_S, P_DA, P_DB / P_S, P_A), then every chamber's temperature (T_S, T_DA, T_DB / T_S,
#: T_A); ``{chamber}`` is the chamber's suffix (S, DA, DB, A)
CHAMBER_OUTPUTS: Tuple[Tuple[str, str, str], ...] = (
    ("P", "Pa", "Absolute pressure of chamber {chamber}"),
    ("T", "K", "Gas temperature of chamber {chamber} (thermal = false: the isentrope's)"),
)


def temperature_name(pressure_name: str) -> str:
    """The temperature output of the chamber whose pressure output is ``pressure_name`` (P_DA -> T_DA)."""
    return "T_" + pressure_name[2:]


def chamber_output_names(pressure_names: Iterable[str]) -> List[str]:
    """The per-chamber outputs in :data:`CHAMBER_OUTPUTS` order for chambers of these pressure outputs."""
    pressures = list(pressure_names)
    return [prefix + p[1:] for prefix, _, _ in CHAMBER_OUTPUTS for p in pressures]


#: output name -> (min, max) it declares (None: unbounded); every absolute pressure and temperature is >= 0
OUTPUT_RANGES: Dict[str, Tuple[Optional[float], Optional[float]]] = {
    "P_S": (0.0, None), "P_DA": (0.0, None), "P_DB": (0.0, None), "P_A": (0.0, None),
    "T_S": (0.0, None), "T_DA": (0.0, None), "T_DB": (0.0, None), "T_A": (0.0, None),
}

#: the warning of an output that left its range; the native FMUs' printf format is made from it, so its
#: fields come in the order of EXCURSION_FIELDS
EXCURSION_FORMAT = "at t = {time} s {name} = {value} {unit} left its declared range {range}: {reason}"
EXCURSION_FIELDS = ("time", "name", "value", "unit", "range", "reason")
#: why an output of the linearized model left its range
REASON_LINEARIZED = ("the linearization no longer holds (the linearized model, Eq. 4 and 9, assumes pressure changes "
                     "small against the static pressures); results go on, linearized = false gives the nonlinear "
                     "model")
#: why an output of the nonlinear model left its range
REASON_NONLINEAR = "the model is outside the range it was made for; results go on"


def declared_range(name: str) -> Tuple[Optional[float], Optional[float]]:
    """The (min, max) output ``name`` declares; (None, None) for an output without a range."""
    return OUTPUT_RANGES.get(name, (None, None))


def range_text(name: str, unit: str) -> str:
    """The declared range as a message states it: ``[0, inf) Pa``."""
    lo, hi = declared_range(name)
    left = "(-inf" if lo is None else f"[{format_number(float(lo))}"
    right = "inf)" if hi is None else f"{format_number(float(hi))}]"
    return f"{left}, {right} {unit}"


def outside(name: str, value: float) -> bool:
    """True when ``value`` is outside the declared range of output ``name`` (NaN is not: it is refused elsewhere)."""
    return _beyond(value, *declared_range(name))


def _beyond(value: float, lo: Optional[float], hi: Optional[float]) -> bool:
    """True when ``value`` is below ``lo`` or above ``hi`` (a None bound: none on that side)."""
    return (lo is not None and value < lo) or (hi is not None and value > hi)


def excursion_text(name: str, value: float, unit: str, time: float, linearized: bool) -> str:
    """The warning for output ``name`` [unit] that left its range with ``value`` at ``time`` [s]."""
    return EXCURSION_FORMAT.format(time=format_number(float(time)), name=name, value=format_number(float(value)),
                                   unit=unit, range=range_text(name, unit),
                                   reason=REASON_LINEARIZED if linearized else REASON_NONLINEAR)


class RangeWatch:
    """Which ranged outputs are outside their range now; tells which ones just left it.

    Parameters
    ----------
    names : iterable of str
        The outputs of one FMU; those without a declared range are not watched.
    """

    def __init__(self, names: Iterable[str]):
        self.names: List[str] = [n for n in names if declared_range(n) != (None, None)]
        self.out: Set[str] = set()
        #: (name, min, max) of each watched output: the table is read once, not at every step
        self._bounds = [(n, *declared_range(n)) for n in self.names]

    def update(self, values: Mapping[str, float]) -> List[str]:
        """Record ``values`` (a name -> value mapping holding every watched name); the names that just left."""
        left = []
        for name, lo, hi in self._bounds:
            v = values[name]
            if math.isfinite(v) and _beyond(v, lo, hi):
                if name not in self.out:
                    self.out.add(name)
                    left.append(name)
            else:
                self.out.discard(name)
        return left

    def get_state(self) -> List[str]:
        return sorted(self.out)

    def set_state(self, out: Iterable[str]) -> None:
        self.out = set(out) & set(self.names)
