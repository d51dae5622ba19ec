"""PassiveQuarterCar FMU: Quarter-car on the passive reference suspension (linear metal spring and oil damper, Eq. 34).

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.PassiveQuarterCar`` with ``airsusp_physics.PassiveParams``.
"""
import ctypes

import airsusp_physics as physics
import airsusp_slave as base

# pythonfmu 0.7.0 (upstream issue #228): the native loader re-runs this script for every
# instance and releases a reference to its globals it never took. Take one here, once per
# run, so a second instance in the same process finds its module intact. Remove when a
# fixed pythonfmu is released (tests/test_fmus.py::test_many_instances_in_one_process guards it).
ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))


class PassiveQuarterCar(base.AirsuspSlave):
    model_description = "Quarter-car on the passive reference suspension (linear metal spring and oil damper, Eq. 34)"
    params_cls = physics.PassiveParams
    assembly = physics.PassiveQuarterCar
    exclude = ()
    inputs = base.QUARTER_CAR_INPUTS
    outputs = base.quarter_car_outputs()
