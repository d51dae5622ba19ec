"""BPRQuarterCar2 FMU: Two-mass quarter-car (body M, wheel m_u on a point-contact tyre that can lift off the road) on the BPR pneumatic suspension: air spring S plus a double-acting damper whose chambers DA, DB are joined by a by-pass resistance.

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.QuarterCar2`` with ``airsusp_physics.BPRParams2``.
"""
import airsusp_physics as physics
import airsusp_slave as base
import airsusp_variables as variables

base.keep_module_alive(globals())  # pythonfmu 0.7.0 issue #228, see airsusp_slave


class BPRQuarterCar2(base.AirsuspSlave):
    model_description = "Two-mass quarter-car (body M, wheel m_u on a point-contact tyre that can lift off the road) on the BPR pneumatic suspension: air spring S plus a double-acting damper whose chambers DA, DB are joined by a by-pass resistance"
    params_cls = physics.BPRParams2
    assembly = physics.QuarterCar2
    inputs = variables.QUARTER_CAR_INPUTS
    outputs = variables.quarter_car2_outputs(('P_S', 'P_DA', 'P_DB'), 'Mass flow through the by-pass resistance, DA to DB')
    boolean_outputs = variables.TWO_MASS_BOOLEAN_OUTPUTS


BPRQuarterCar2 = base.first_definition(globals(), BPRQuarterCar2)  # pythonfmu re-runs this script per instance
