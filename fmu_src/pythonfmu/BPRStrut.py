"""BPRStrut FMU: BPR pneumatic suspension strut alone, a force element for a vehicle model that owns the masses.

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.Strut`` with ``airsusp_physics.BPRParams``.
"""
import airsusp_physics as physics
import airsusp_slave as base
import airsusp_variables as variables

base.keep_module_alive(globals())  # pythonfmu 0.7.0 issue #228, see airsusp_slave


class BPRStrut(base.AirsuspSlave):
    model_description = "BPR pneumatic suspension strut alone, a force element for a vehicle model that owns the masses"
    params_cls = physics.BPRParams
    assembly = physics.Strut
    exclude = ('M',)
    unused = {'g': 'a strut carries no mass; the host applies gravity to its bodies'}
    inputs = variables.STRUT_INPUTS
    outputs = variables.strut_outputs(('P_S', 'P_DA', 'P_DB'), 'Mass flow through the by-pass resistance, DA to DB')


BPRStrut = base.first_definition(globals(), BPRStrut)  # pythonfmu re-runs this script per instance
