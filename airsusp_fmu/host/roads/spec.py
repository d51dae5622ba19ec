"""Roads from a command-line spec (``KIND:key=value,...``): the road table :data:`ROAD_KINDS`, with each
key's parameter, converter and unit, and :func:`parse_road`."""
from __future__ import annotations

import dataclasses
import inspect
from typing import Any, Dict, List, Optional, Sequence, Tuple

from ...physics import ParameterError, Violation
from ...physics.errors import numbers_and
from ..settings import parse_number
from .base import Road, RoadSpecError
from .csv_road import CSVRoad
from .iso8608 import ISO8608Road
from .periodic import Chirp, Multisine, Sine, SteppedSine
from .transients import CosineBump, Pothole, SmoothedStep


# --------------------------------------------------------------------------- spec parsing
class _EmptyItem(ValueError):
    """A list value of a spec with an empty item (``0.5//2``): a typo, never left out unsaid."""


def _float_list(text: str) -> List[float]:
    items = [x.strip() for x in text.replace(";", "/").split("/")]
    empty = [i for i, x in enumerate(items, 1) if not x]
    if empty:
        raise _EmptyItem(f"item{'s' if len(empty) > 1 else ''} {numbers_and(empty)} of {len(items)} "
                         f"{'are' if len(empty) > 1 else 'is'} empty")
    return [parse_number(x) for x in items]


def _convert(conv, text: str) -> Any:
    """``text`` converted by a key's converter; a number read as every number typed is
    (:func:`~airsusp_fmu.host.settings.parse_number`: ``1_0`` is refused, not read as 10)."""
    return parse_number(text, conv) if conv in (float, int) else conv(text)


# kind -> (factory, {key: (parameter name, converter, help)})
ROAD_KINDS: Dict[str, Tuple[Any, Dict[str, Tuple[str, Any, str]]]] = {
    "sine": (Sine, {"amplitude": ("amplitude", float, "m"), "frequency": ("frequency", float, "Hz"),
                    "phase": ("phase", float, "rad")}),
    "stepped": (SteppedSine, {"amplitude": ("amplitude", float, "m"),
                              "frequencies": ("frequencies", _float_list, "Hz, slash-separated (0.5/1/2)"),
                              "cycles": ("cycles", int, "per frequency")}),
    "chirp": (Chirp, {"amplitude": ("amplitude", float, "m"), "f0": ("f0", float, "Hz"), "f1": ("f1", float, "Hz"),
                      "duration": ("duration", float, "s"), "method": ("method", str, "linear or log")}),
    "multisine": (Multisine, {"frequencies": ("frequencies", _float_list, "Hz, slash-separated"),
                              "amplitude": ("amplitudes", float, "m per line")}),
    "step": (SmoothedStep, {"height": ("height", float, "m"), "t0": ("t0", float, "s"), "rise": ("rise", float, "s")}),
    "bump": (CosineBump, {"height": ("height", float, "m"), "length": ("length", float, "m"),
                          "speed": ("speed", float, "m/s"), "t0": ("t0", float, "s")}),
    "pothole": (Pothole, {"depth": ("depth", float, "m"), "length": ("length", float, "m"),
                          "speed": ("speed", float, "m/s"), "t0": ("t0", float, "s")}),
    "iso8608": (ISO8608Road, {"class": ("road_class", str, "A to H"), "speed": ("speed", float, "m/s"),
                              "length": ("length", float, "m"), "seed": ("seed", int, "integer"),
                              "n_min": ("n_min", float, "cycles/m"), "n_max": ("n_max", float, "cycles/m"),
                              "waves": ("waves", int, "number of cosines")}),
    "csv": (CSVRoad, {"path": ("path", str, "file with time,u[,du] or time,x[,dx] columns")}),
}
#: another name for a road kind -> (the kind, the keys it presets)
ROAD_ALIASES = {"logchirp": ("chirp", {"method": "log"}), "iso": ("iso8608", {})}


def parse_road(spec: str, inputs: Optional[Sequence[str]] = None) -> Road:
    """A road from a spec ``KIND:key=value,key=value`` (``KIND`` alone for the defaults).

    Kinds and keys (SI units): ``sine`` (amplitude, frequency, phase),
    ``stepped`` (amplitude, frequencies=0.5/1/2, cycles), ``chirp`` (amplitude,
    f0, f1, duration, method=linear|log), ``logchirp``, ``multisine``
    (frequencies, amplitude), ``step`` (height, t0, rise), ``bump`` (height,
    length, speed, t0), ``pothole`` (depth, length, speed, t0), ``iso8608``
    (class, speed, length, seed, n_min, n_max, waves) and ``csv`` (path). A
    bare path ending in ``.csv`` is a CSV road.

    ``inputs`` is the input pair of the FMU the road will drive (``FMU.input_pair``:
    ``("u", "du")`` or ``("x", "dx")``); a CSV road then reads those columns
    (:class:`CSVRoad`). Analytic roads fit either.

    Raises
    ------
    RoadSpecError
        Unknown kind or key (the message lists the valid ones), a value that
        does not convert, a key given twice, an empty item (``a=1,,b=2``, a
        list ``0.5//2``): every such problem in one message; :class:`~airsusp_fmu.physics.ParameterError` for a
        value that breaks a rule; :class:`RoadCSVError` for a CSV that cannot be used.
    """
    if not isinstance(spec, str):
        raise RoadSpecError(f"road spec = {spec!r}: a text KIND:key=value,... (e.g. sine:amplitude=0.01,frequency=1.5)")
    text = spec.strip()
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind not in ROAD_KINDS and kind not in ROAD_ALIASES and text.lower().endswith(".csv"):
        return CSVRoad(text, columns=inputs)
    preset: Dict[str, Any] = {}
    if kind in ROAD_ALIASES:
        kind, preset = ROAD_ALIASES[kind][0], dict(ROAD_ALIASES[kind][1])
    if kind not in ROAD_KINDS:
        raise RoadSpecError(f"road kind {kind!r} unknown: choose from {', '.join(list(ROAD_KINDS) + list(ROAD_ALIASES))}")
    factory, keys = ROAD_KINDS[kind]
    kwargs = dict(preset)
    if kind == "csv":
        path = rest.strip()
        if path.startswith("path="):
            path = path[5:]
        if not path:
            raise RoadSpecError("road csv needs a file: csv:path=road.csv")
        return CSVRoad(path, columns=inputs)
    problems: List[str] = []
    items = [s.strip() for s in rest.split(",")] if rest.strip() else []
    given: Dict[str, List[Tuple[int, str]]] = {}
    for n, item in enumerate(items, 1):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not item:
            problems.append(f"item {n} of {len(items)} is empty (KEY=VALUE items separated by single commas)")
            continue
        if not eq or key not in keys:
            problems.append(f"{item!r} is not KEY=VALUE with KEY one of "
                            + ", ".join(f"{k} [{v[2]}]" for k, v in keys.items()))
            continue
        given.setdefault(key, []).append((n, item))
        pname, conv, unit = keys[key]
        try:
            kwargs[pname] = _convert(conv, value.strip())
        except _EmptyItem as exc:
            problems.append(f"{key} = {value.strip()!r} [{unit}]: {exc}")
        except ValueError:
            problems.append(f"{key} = {value.strip()!r} is not a valid value ({unit})")
    problems += [f"{key} is given {len(at)} times ({', '.join(repr(i) for _, i in at)}: items "
                 f"{numbers_and([n for n, _ in at])}): each key at most once"
                 for key, at in given.items() if len(at) > 1]
    if problems:
        raise RoadSpecError(f"road {kind}: " + "; ".join(problems))
    missing = [key for key, (pname, _, unit) in keys.items() if pname not in kwargs and pname in _required(factory)]
    if missing:
        raise RoadSpecError(f"road {kind} needs " + ", ".join(f"{k} [{keys[k][2]}]" for k in missing)
                            + f": e.g. {kind}:" + ",".join(f"{k}={_EXAMPLES.get(k, '...')}" for k in missing))
    try:
        return factory(**kwargs)
    except ParameterError as exc:       # named as the spec names it: its kind (as every spec refusal), its keys
        spelled = {pname: key for key, (pname, _, _) in keys.items() if pname != key}
        raise ParameterError([_as_key(v, spelled) for v in exc.violations], f"road {kind}") from None


def _base_name(name: str) -> str:
    """A violation's parameter name without its index (``amplitudes[2]`` -> ``amplitudes``)."""
    return name.partition("[")[0]


def _as_key(v: Violation, spelled: Dict[str, str]) -> Violation:
    """``v`` naming the spec key the user wrote instead of the road parameter it sets (a multisine's
    ``amplitude`` is :class:`Multisine`'s ``amplitudes``)."""
    base = _base_name(v.name)
    return dataclasses.replace(v, name=spelled[base] + v.name[len(base):]) if base in spelled else v


#: example values of the keys a road kind cannot do without
_EXAMPLES = {"frequencies": "0.5/1/2", "amplitude": "0.01"}


def _required(factory) -> List[str]:
    """The parameters of a road class that have no default."""
    return [n for n, p in inspect.signature(factory).parameters.items()
            if p.default is inspect.Parameter.empty and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
