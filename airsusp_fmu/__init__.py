"""airsusp-fmu: the BPR and FAV pneumatic suspensions of Quaglia, Scopesi and Franco as FMI 2.0 FMUs.

The package is laid out in layers, each importing only the ones below it:

- :mod:`~airsusp_fmu.physics` (standard library only, shipped inside every pythonfmu FMU),
  :mod:`~airsusp_fmu.closed_forms` (Eq. 27-34 and the two-mass forms), :mod:`~airsusp_fmu.catalog`
  (the FMUs' names), :mod:`~airsusp_fmu.design` (the Section 5 design tool);
- :mod:`~airsusp_fmu.export`: building the FMUs, both kinds;
- :mod:`~airsusp_fmu.host`: driving one FMU (locate, instance, start values, roads, simulation);
- :mod:`~airsusp_fmu.sweeps` (measuring transmissibility, the batch executor, results, plots) and
  :mod:`~airsusp_fmu.compliance` (checking any FMU);
- :mod:`~airsusp_fmu.ride`: ride comfort and road holding on ISO 8608 roads;
- :mod:`~airsusp_fmu.paper` (the paper's figures), :mod:`~airsusp_fmu.demo`;
- :mod:`~airsusp_fmu.cli`: the ``airsusp-fmu`` command.

Importing the package is cheap: the names below load their module (and numpy, fmpy,
matplotlib) only when first used, e.g. ``from airsusp_fmu import FMU, sweep``.
"""
from importlib import import_module

from .physics import __version__

#: the public API by name: where each lives
_API = {
    "FMU": "host.fmu", "FMUError": "host.fmu", "FMUDiscard": "host.fmu", "simulate": "host.simulation",
    "Sine": "host.roads", "SteppedSine": "host.roads", "Chirp": "host.roads", "Multisine": "host.roads",
    "SmoothedStep": "host.roads", "CosineBump": "host.roads", "Pothole": "host.roads", "ISO8608Road": "host.roads",
    "CSVRoad": "host.roads", "parse_road": "host.roads",
    "sweep": "sweeps.sweep", "log_frequencies": "sweeps.sweep", "sweep_batch": "sweeps.batch",
    "run_sweeps": "sweeps.batch", "SweepTask": "sweeps.batch", "SweepResult": "sweeps.result",
    "plot_sweep": "sweeps.plots", "plot_simulation": "sweeps.plots",
    "build_all": "export.build", "BuildError": "export.build",
    "run_checks": "compliance.check", "cross_check": "compliance.crosscheck",
    "ride_metrics": "ride.metrics", "RideMetrics": "ride.metrics", "compare": "ride.compare",
    "run_ride": "ride.run", "RoadSpec": "ride.compare",
    "design": "design", "reproduce": "paper",
}
#: modules of the flat layout, importable by their old names (``from airsusp_fmu import analytic``)
_MODULES = {
    "analytic": "closed_forms.one_mass", "analytic2": "closed_forms.two_mass", "build": "export.build",
    "build_native": "export.native", "build_common": "export.common", "fmu_docs": "export.fmu_docs",
    "schematic": "export.schematic", "locate": "host.locate", "instance": "host.instance", "fmu": "host.fmu",
    "start_values": "host.start_values", "simulation": "host.simulation", "settings": "host.settings",
    "files": "host.files", "tables": "host.tables", "roads": "host.roads", "measure": "sweeps.measure",
    "batch": "sweeps.batch", "result": "sweeps.result", "plots": "sweeps.plots", "iso2631": "ride.iso2631",
    "ride_plots": "ride.plots", "check": "compliance.check", "crosscheck": "compliance.crosscheck",
    "cli_check": "cli.check", "cli_design": "cli.design", "cli_ride": "cli.ride",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    if name in _API:
        value = getattr(import_module(f".{_API[name]}", __name__), name)
    elif name in _MODULES:
        value = import_module(f".{_MODULES[name]}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_API))
