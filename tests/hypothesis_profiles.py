"""The suite's hypothesis profiles: the same cases on every run, unless fresh ones are asked for.

Importing this module registers two profiles and loads one (``tests/conftest.py`` imports it for the run,
``tests/fmi_fuzzers.py`` for the fuzzers' child processes, which load no conftest):

- ``gate`` (``AIRSUSP_HYPOTHESIS`` unset): derandomized, as hypothesis' own ``ci`` profile is: every run
  draws the same cases (until hypothesis, Python or the test changes), so a run's result and its time do not
  depend on the draw (drawn afresh, one run's cases made the fuzzers of the pythonfmu BPRQuarterCar cost
  35 s of one core, against 1.4 to 2.1 s in three other runs).
- ``discovery`` (``AIRSUSP_HYPOTHESIS=random``): fresh cases on every run; a failure is reported with its
  falsifying example, as hypothesis reports it.

A test's own ``settings(...)`` (its number of cases, its deadline) applies on top of either profile.
"""
from __future__ import annotations

import os

from hypothesis import settings

VARIABLE = "AIRSUSP_HYPOTHESIS"

settings.register_profile("gate", derandomize=True)
settings.register_profile("discovery", derandomize=False)


def profile_name() -> str:
    """``discovery`` when ``AIRSUSP_HYPOTHESIS`` is ``random``, else ``gate``; any other value is refused."""
    value = os.environ.get(VARIABLE, "")
    if value not in ("", "random"):
        raise ValueError(f"{VARIABLE} = {value!r}: unset (the same cases on every run) or 'random' (fresh cases)")
    return "discovery" if value == "random" else "gate"


settings.load_profile(profile_name())
