"""PassiveQuarterCar FMU: Quarter-car on the passive reference suspension (linear metal spring and oil damper, Eq. 34).

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.PassiveQuarterCar`` with ``airsusp_physics.PassiveParams``.
"""
import airsusp_physics as physics
import airsusp_slave as base
import airsusp_variables as variables

base.keep_module_alive(globals())  # pythonfmu 0.7.0 issue #228, see airsusp_slave


class PassiveQuarterCar(base.AirsuspSlave):
    model_description = "Quarter-car on the passive reference suspension (linear metal spring and oil damper, Eq. 34)"
    params_cls = physics.PassiveParams
    assembly = physics.PassiveQuarterCar
    unused = {n: 'the passive reference (metal spring, oil damper) has no gas' for n in ('gamma', 'R_g', 'P_atm')}
    inputs = variables.QUARTER_CAR_INPUTS
    outputs = variables.quarter_car_outputs()


PassiveQuarterCar = base.first_definition(globals(), PassiveQuarterCar)  # pythonfmu re-runs this script per instance
