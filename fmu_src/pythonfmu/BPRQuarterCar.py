"""BPRQuarterCar FMU: Quarter-car (sprung mass M, road at the base, no tyre) on the BPR pneumatic suspension: air spring S plus a double-acting damper whose chambers DA, DB are joined by a by-pass resistance.

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.QuarterCar`` with ``airsusp_physics.BPRParams``.
"""
import airsusp_physics as physics
import airsusp_slave as base
import airsusp_variables as variables

base.keep_module_alive(globals())  # pythonfmu 0.7.0 issue #228, see airsusp_slave


class BPRQuarterCar(base.AirsuspSlave):
    model_description = "Quarter-car (sprung mass M, road at the base, no tyre) on the BPR pneumatic suspension: air spring S plus a double-acting damper whose chambers DA, DB are joined by a by-pass resistance"
    params_cls = physics.BPRParams
    assembly = physics.QuarterCar
    inputs = variables.QUARTER_CAR_INPUTS
    outputs = variables.quarter_car_outputs(('P_S', 'P_DA', 'P_DB'), 'Mass flow through the by-pass resistance, DA to DB')


BPRQuarterCar = base.first_definition(globals(), BPRQuarterCar)  # pythonfmu re-runs this script per instance
