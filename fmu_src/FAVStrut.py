"""FAVStrut FMU: FAV pneumatic suspension strut alone, a force element for a vehicle model that owns the masses.

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.Strut`` with ``airsusp_physics.FAVParams``.
"""
import ctypes

import airsusp_physics as physics
import airsusp_slave as base

# pythonfmu 0.7.0 (upstream issue #228): the native loader re-runs this script for every
# instance and releases a reference to its globals it never took. Take one here, once per
# run, so a second instance in the same process finds its module intact. Remove when a
# fixed pythonfmu is released (tests/test_fmus.py::test_many_instances_in_one_process guards it).
ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))


class FAVStrut(base.AirsuspSlave):
    model_description = "FAV pneumatic suspension strut alone, a force element for a vehicle model that owns the masses"
    params_cls = physics.FAVParams
    assembly = physics.Strut
    exclude = ('M', 'g')
    inputs = base.STRUT_INPUTS
    outputs = base.strut_outputs(('P_S', 'P_A'), 'Mass flow through the resistance, spring S to reservoir A')
