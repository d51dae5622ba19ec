"""SprungBody FMU: the sprung mass of one corner over a cosine bump road, the body a strut FMU pushes.

A thin adapter: the interface is declared here, the physics is
``airsusp_physics.SprungBody`` with ``airsusp_physics.SprungBodyParams``.
Coupled to a strut FMU (``x``, ``dx`` -> strut, strut ``F`` -> ``F``) it makes
the quarter-car of that strut's architecture.
"""
import airsusp_physics as physics
import airsusp_slave as base

base.keep_module_alive(globals())  # pythonfmu 0.7.0 issue #228, see airsusp_slave


class SprungBody(base.AirsuspSlave):
    model_description = ("Sprung body of one corner (mass M under gravity g, a cosine bump road under its wheel) "
                         "for a strut force element: input the total strut force, outputs the strut extension "
                         "and its rate")
    params_cls = physics.SprungBodyParams
    assembly = physics.SprungBody
    unused = {n: "a rigid body holds no gas" for n in ("gamma", "R_g", "P_atm")}
    inputs = (("F", "N", "Total strut force on the body, up (static F0 = M g plus dynamic)"),
              ("dF", "N/s", "Rate of the strut force; over a step the force is F + dF (t - t_k) "
                            "(leave 0 for a force held over the step)"))
    outputs = (("x", "m", "Strut extension from its static length, x = z - u (x > 0 extends the strut)"),
               ("dx", "m/s", "Strut extension rate, dx = v - du"),
               ("z", "m", "Body displacement from static equilibrium (z > 0 up)"),
               ("v", "m/s", "Body velocity"),
               ("a", "m/s2", "Body acceleration, (F - M g) / M"),
               ("u", "m", "Road displacement under the wheel (the cosine bump)"),
               ("du", "m/s", "Road velocity"))

    def _assemble(self, latch):
        # the road is a function of time: the body's clock starts at the experiment's start time
        model = super()._assemble(latch)
        if model is not None:
            model.set_time(self._time)
        return model

    def do_step(self, current_time, step_size):
        # the road follows the master's clock, not a sum of step sizes (rounding would shift the bump)
        if self._initialized and self._failed is None:
            self._model.set_time(current_time)
        return super().do_step(current_time, step_size)


SprungBody = base.first_definition(globals(), SprungBody)  # pythonfmu re-runs this script per instance
