"""One FMI 3.0 Model Exchange instance, integrated by fmpy's CVode as the FMI 2.0 one is.

:class:`ME3Instance` is :class:`~airsusp_fmu.host.instance3.FMU3Instance` (start values, typed values,
``fmi3Reset``, FMU states) instantiated with ``fmi3InstantiateModelExchange`` (the library loaded by fmpy's
``FMU3Model``) on the one CVode loop of :class:`~airsusp_fmu.host.exchange.CVodeLoop`, whose calls are
FMI 3.0's here: ``fmi3SetTime``, ``fmi3SetFloat64`` (the inputs), ``fmi3SetContinuousStates``,
``fmi3GetContinuousStateDerivatives``, ``fmi3GetEventIndicators``, ``fmi3GetNominalsOfContinuousStates``,
``fmi3CompletedIntegratorStep``, and at an event ``fmi3EnterEventMode``, ``fmi3UpdateDiscreteStates`` until no
discrete state needs an update, ``fmi3EnterContinuousTimeMode``. ``fmi3ExitInitializationMode`` leaves the
instance in event mode: the same iteration runs there first.
"""
from __future__ import annotations

import ctypes

from .exchange import CVodeLoop
from .instance3 import FMU3Instance
from .status import FMUError
from ..physics.errors import format_number

__all__ = ["ME3Instance"]

_vp, _sz, _d, _b, _i = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_double, ctypes.c_bool, ctypes.c_int
_PROTOTYPES = {
    "fmi3SetTime": (_vp, _d), "fmi3SetContinuousStates": (_vp, _vp, _sz),
    "fmi3GetContinuousStates": (_vp, _vp, _sz), "fmi3GetContinuousStateDerivatives": (_vp, _vp, _sz),
    "fmi3GetEventIndicators": (_vp, _vp, _sz), "fmi3GetNominalsOfContinuousStates": (_vp, _vp, _sz),
    "fmi3SetFloat64": (_vp, _vp, _sz, _vp, _sz), "fmi3CompletedIntegratorStep": (_vp, _b, _vp, _vp),
    "fmi3EnterEventMode": (_vp,), "fmi3EnterContinuousTimeMode": (_vp,),
    "fmi3UpdateDiscreteStates": (_vp, _vp, _vp, _vp, _vp, _vp, _vp),
}


class ME3Instance(CVodeLoop, FMU3Instance):
    """An FMI 3.0 Model Exchange FMU, integrated by fmpy's CVode; one instance reused (``fmi3Reset``).

    The parameters are :class:`~airsusp_fmu.host.instance.FMUInstance`'s (``fmi=3``); ``rtol`` [1] is CVode's
    relative tolerance, as for :class:`~airsusp_fmu.host.exchange.MEInstance`.
    """

    INTERFACE = "me"
    ROLES = {"set_time": "fmi3SetTime", "set_inputs": "fmi3SetFloat64", "set_states": "fmi3SetContinuousStates",
             "get_states": "fmi3GetContinuousStates", "get_derivatives": "fmi3GetContinuousStateDerivatives",
             "get_event_indicators": "fmi3GetEventIndicators", "get_nominals": "fmi3GetNominalsOfContinuousStates"}

    @staticmethod
    def _library(**kwargs):
        from fmpy.fmi3 import FMU3Model
        return FMU3Model(**kwargs)

    def _new_instance(self, name: bytes, token: bytes, resources: bytes):
        fn = getattr(self._slave.dll, "fmi3InstantiateModelExchange")
        fn.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, _b, _b, _vp, _vp]
        fn.restype = _vp
        return "fmi3InstantiateModelExchange", fn(name, token, resources, False, self.debug_logging,
                                                  self._log.env_id, ctypes.cast(self._callbacks, _vp))

    def _exit_initialization(self) -> None:
        super()._exit_initialization()
        raw = {n: ctypes.CFUNCTYPE(_i, *a)(ctypes.cast(getattr(self._slave.dll, n), _vp).value)
               for n, a in _PROTOTYPES.items()}
        set_float64 = raw["fmi3SetFloat64"]
        # the loop's input setter takes (instance, vrs, n, values): FMI 3.0's nValues is n (scalars)
        raw["fmi3SetFloat64"] = lambda comp, vrs, n, values: set_float64(comp, vrs, n, values, n)
        self._raw = raw
        self._event_iteration()                 # fmi3ExitInitializationMode leaves the instance in event mode
        self._checked("fmi3EnterContinuousTimeMode")
        self._ready_to_integrate()

    def _event_iteration(self) -> None:
        """fmi3UpdateDiscreteStates until the FMU needs no more (after initialization and at each event)."""
        need, term, nominals, values, defined, next_time = _b(True), _b(), _b(), _b(), _b(), _d()
        while need.value:
            self._checked("fmi3UpdateDiscreteStates", *(ctypes.byref(v) for v in (need, term, nominals, values,
                                                                                   defined, next_time)))
            if term.value:
                raise FMUError(self.name, "fmi3UpdateDiscreteStates", 3, self._log.take(),
                               f"the FMU asked to terminate at t = {format_number(self._time)} s")

    def _completed_integrator_step(self) -> bool:
        enter, term = _b(), _b()
        self._checked("fmi3CompletedIntegratorStep", True, ctypes.byref(enter), ctypes.byref(term))
        if term.value:
            raise FMUError(self.name, "fmi3CompletedIntegratorStep", 3, self._log.take(),
                           f"the FMU asked to terminate at t = {format_number(self._time)} s")
        return bool(enter.value)

    def _enter_event_mode(self) -> None:
        self._checked("fmi3EnterEventMode")

    def _enter_continuous_time_mode(self) -> None:
        self._checked("fmi3EnterContinuousTimeMode")
