"""FAVQuarterCar FMU: Quarter-car (sprung mass M, road at the base, no tyre) on the FAV pneumatic suspension: air spring S joined to a fixed auxiliary volume A through a resistance.

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.QuarterCar`` with ``airsusp_physics.FAVParams``.
"""
import airsusp_physics as physics
import airsusp_slave as base
import airsusp_variables as variables

base.keep_module_alive(globals())  # pythonfmu 0.7.0 issue #228, see airsusp_slave


class FAVQuarterCar(base.AirsuspSlave):
    model_description = "Quarter-car (sprung mass M, road at the base, no tyre) on the FAV pneumatic suspension: air spring S joined to a fixed auxiliary volume A through a resistance"
    params_cls = physics.FAVParams
    assembly = physics.QuarterCar
    inputs = variables.QUARTER_CAR_INPUTS
    outputs = variables.quarter_car_outputs(('P_S', 'P_A'), 'Mass flow through the resistance, spring S to reservoir A')


FAVQuarterCar = base.first_definition(globals(), FAVQuarterCar)  # pythonfmu re-runs this script per instance
