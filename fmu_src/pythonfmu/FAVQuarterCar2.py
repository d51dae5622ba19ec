"""FAVQuarterCar2 FMU: Two-mass quarter-car (body M, wheel m_u on a point-contact tyre that can lift off the road) on the FAV pneumatic suspension: air spring S joined to a fixed auxiliary volume A through a resistance.

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.QuarterCar2`` with ``airsusp_physics.FAVParams2``.
"""
import airsusp_physics as physics
import airsusp_slave as base
import airsusp_variables as variables

base.keep_module_alive(globals())  # pythonfmu 0.7.0 issue #228, see airsusp_slave


class FAVQuarterCar2(base.AirsuspSlave):
    model_description = "Two-mass quarter-car (body M, wheel m_u on a point-contact tyre that can lift off the road) on the FAV pneumatic suspension: air spring S joined to a fixed auxiliary volume A through a resistance"
    params_cls = physics.FAVParams2
    assembly = physics.QuarterCar2
    inputs = variables.QUARTER_CAR_INPUTS
    outputs = variables.quarter_car2_outputs(('P_S', 'P_A'), 'Mass flow through the resistance, spring S to reservoir A')
    boolean_outputs = variables.TWO_MASS_BOOLEAN_OUTPUTS


FAVQuarterCar2 = base.first_definition(globals(), FAVQuarterCar2)  # pythonfmu re-runs this script per instance
