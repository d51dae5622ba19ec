"""PassiveQuarterCar2 FMU: Two-mass quarter-car (body M, wheel m_u on a point-contact tyre that can lift off the road) on the passive reference suspension (linear metal spring k = M omega_n^2 and oil damper c = 2 zeta omega_n M, Eq. 34).

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.QuarterCar2`` with ``airsusp_physics.PassiveParams2``.
"""
import airsusp_physics as physics
import airsusp_slave as base
import airsusp_variables as variables

base.keep_module_alive(globals())  # pythonfmu 0.7.0 issue #228, see airsusp_slave


class PassiveQuarterCar2(base.AirsuspSlave):
    model_description = "Two-mass quarter-car (body M, wheel m_u on a point-contact tyre that can lift off the road) on the passive reference suspension (linear metal spring k = M omega_n^2 and oil damper c = 2 zeta omega_n M, Eq. 34)"
    params_cls = physics.PassiveParams2
    assembly = physics.QuarterCar2
    unused = {n: 'the passive reference (metal spring, oil damper) has no gas' for n in ('gamma', 'R_g', 'P_atm')}
    inputs = variables.QUARTER_CAR_INPUTS
    outputs = variables.quarter_car2_outputs()
    boolean_outputs = variables.TWO_MASS_BOOLEAN_OUTPUTS


PassiveQuarterCar2 = base.first_definition(globals(), PassiveQuarterCar2)  # pythonfmu re-runs this script per instance
