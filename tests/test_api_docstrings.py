"""The public entry points document every parameter they take (numpydoc ``Parameters`` sections).

A parameter missing from its docstring is one a user has to guess (its unit, its default); each entry
below was found undocumented once. The check reads the section as numpydoc lays it out: a line
``name : type`` (or ``a, b : type``) at the section's indent.
"""
from __future__ import annotations

import dataclasses
import inspect
import re

import pytest

from airsusp_fmu.host.roads import Pothole
from airsusp_fmu.ride.run import run_ride
from airsusp_fmu.sweeps.batch import SweepTask, sweep_batch
from airsusp_fmu.sweeps.plots import plot_sweep
from airsusp_fmu.sweeps.sweep import sweep

pytestmark = pytest.mark.closed_form


def documented(doc: str) -> dict:
    """``{parameter: its type text}`` of the ``Parameters`` section of a numpydoc docstring."""
    lines = inspect.cleandoc(doc).splitlines() + [""]
    start = next(i for i, ln in enumerate(lines[:-1]) if ln == "Parameters" and lines[i + 1].startswith("---"))
    out = {}
    for ln, below in zip(lines[start + 2:], lines[start + 3:]):
        if below.startswith("---"):          # the next section's title
            break
        m = re.match(r"^([A-Za-z_][\w, ]*?)(?: : (.*))?$", ln)
        if m:
            out.update((name.strip(), m.group(2) or "") for name in m.group(1).split(","))
    return out


def parameters(obj) -> list:
    if dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj)]
    target = obj.__init__ if inspect.isclass(obj) else obj
    return [n for n in inspect.signature(target).parameters if n != "self"]


@pytest.mark.parametrize("obj", [sweep_batch, SweepTask, sweep, run_ride, Pothole, plot_sweep],
                         ids=lambda o: o.__name__)
def test_every_parameter_is_documented(obj):
    doc = documented(obj.__doc__)
    missing = [p for p in parameters(obj) if p not in doc]
    assert not missing, f"{obj.__name__}: undocumented parameters {missing}"
    assert not set(doc) - set(parameters(obj)), f"{obj.__name__}: documents what it does not take"


@pytest.mark.parametrize("obj, units", [
    (sweep_batch, {"frequencies": "[Hz]", "fmin": "[Hz]", "fmax": "[Hz]", "amplitudes": "[m]", "tol": "[1]"}),
    (SweepTask, {"frequencies": "[Hz]", "amplitude": "[m]", "tol": "[1]", "relative_tolerance": "[1]"}),
    (run_ride, {"duration": "[s]", "step": "[s]", "relative_tolerance": "[1]"}),
    (Pothole, {"depth": "[m]", "length": "[m]", "speed": "[m/s]", "t0": "[s]"}),
], ids=lambda o: getattr(o, "__name__", ""))
def test_physical_parameters_state_their_units(obj, units):
    doc = documented(obj.__doc__)
    assert {p: u for p, u in units.items() if u not in doc[p]} == {}


def test_sweep_batch_states_the_settings_table():
    """Its ranges come from SETTINGS (``state_ranges``), as sweep's do: the check and the docstring agree."""
    from airsusp_fmu.host.settings import SETTINGS
    for name in ("fmin", "n", "amplitude", "steps_per_period", "tol", "jobs"):
        assert SETTINGS[name][0].text in sweep_batch.__doc__, name
    assert "<<" not in sweep_batch.__doc__
