"""FAVQuarterCar FMU: Quarter-car (sprung mass M, road at the base, no tyre) on the FAV pneumatic suspension: air spring S joined to a fixed auxiliary volume A through a resistance.

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.QuarterCar`` with ``airsusp_physics.FAVParams``.
"""
import ctypes

import airsusp_physics as physics
import airsusp_slave as base

# pythonfmu 0.7.0 (upstream issue #228): the native loader re-runs this script for every
# instance and releases a reference to its globals it never took. Take one here, once per
# run, so a second instance in the same process finds its module intact. Remove when a
# fixed pythonfmu is released (tests/test_fmus.py::test_many_instances_in_one_process guards it).
ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))


class FAVQuarterCar(base.AirsuspSlave):
    model_description = "Quarter-car (sprung mass M, road at the base, no tyre) on the FAV pneumatic suspension: air spring S joined to a fixed auxiliary volume A through a resistance"
    params_cls = physics.FAVParams
    assembly = physics.QuarterCar
    exclude = ()
    inputs = base.QUARTER_CAR_INPUTS
    outputs = base.quarter_car_outputs(('P_S', 'P_A'), 'Mass flow through the resistance, spring S to reservoir A')
