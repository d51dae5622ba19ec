"""FMI statuses as Python: the exceptions of a failed call and the one check of a returned status.

:func:`raise_for_status` is the one place that turns an FMI status into an
exception: fmi2OK and fmi2Warning return (the warning stays in the log),
fmi2Discard raises :class:`FMUDiscard`, fmi2Error and fmi2Fatal raise
:class:`FMUError`, each carrying what the FMU logged; a fatal status that a
Ctrl-C caused inside a pythonfmu slave raises :class:`KeyboardInterrupt`.

Notes
-----
A pythonfmu FMU runs its model in the host's own interpreter, so the
``KeyboardInterrupt`` of a Ctrl-C is raised inside the slave's Python code.
pythonfmu turns any exception of a slave method into fmi2Fatal and logs its
``repr``: the interrupt reaches the host as a fatal status whose message names
``KeyboardInterrupt``. The host gives the user back the interrupt, not an FMU
failure. The driver also holds a Ctrl-C while it runs a pythonfmu FMU's calls
(:class:`DeferredInterrupt`) and raises it between two calls, so the model never
sees it; the fatal status is what remains for an interrupt that reaches the slave
anyway (another thread, another SIGINT handler).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np

from ..physics import AirsuspError, ParameterError, Violation
from .start_values import StartValueError

__all__ = ["STATUS_LABELS", "LogMessage", "FMUError", "FMUDiscard", "InitializationRefusedError",
           "RefusedStartValueError", "refused_at_initialization", "UnknownOutputError",
           "raise_for_status", "is_interrupt", "DeferredInterrupt"]

STATUS_LABELS = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}
FATAL = 4
#: how pythonfmu logs a slave's KeyboardInterrupt: the exception's repr in its fatal message
_INTERRUPT = re.compile(r"\bKeyboardInterrupt\b")


def status_label(status: int, fmi: str = "2") -> str:
    """An FMI status as its standard names it: ``fmi2Error`` (FMI 2.0), ``fmi3Error`` (``fmi="3"``)."""
    label = STATUS_LABELS.get(status)
    return f"fmi{fmi}{label[4:]}" if label is not None else str(status)


@dataclass(frozen=True)
class LogMessage:
    """One message an FMU logged: ``status`` (0 OK .. 4 fatal), ``category``, ``message``; ``fmi`` the FMI
    version of the FMU that logged it ("2" or "3"), for the status's name."""

    status: int
    category: str
    message: str
    fmi: str = "2"

    def __str__(self) -> str:
        return f"[{status_label(self.status, self.fmi)}] {self.message}"


class FMUError(AirsuspError, RuntimeError):
    """An FMU call returned fmi2Discard, fmi2Error or fmi2Fatal.

    Attributes
    ----------
    fmu : str
        Model identifier.
    function : str
        The FMI function (``fmi2DoStep``, ``fmi2ExitInitializationMode``, ...).
    status : int
        The FMI status it returned (2 discard, 3 error, 4 fatal).
    log : list of LogMessage
        What the FMU logged since the previous check, the FMU's own account of the failure.
    partial : ndarray or None
        For :meth:`FMUInstance.simulate`-style runs: the rows completed before the failure
        (same dtype as a full result); set by the layer that drove the steps.
    failed_at : float or None [s]
        Start time of the step that failed.
    step : float or None [s]
        The communication step of that run (set with ``partial`` by :func:`~airsusp_fmu.host.simulation.simulate`).
    """

    def __init__(self, fmu: str, function: str, status: int, log: Sequence[LogMessage], context: str = ""):
        self.fmu, self.function, self.status = fmu, function, status
        self.log: List[LogMessage] = list(log)
        self.context = context
        self.partial: Optional[np.ndarray] = None
        self.failed_at: Optional[float] = None
        self.step: Optional[float] = None
        self.completed = 0
        head = f"{fmu}: {function} returned {status_label(status, '3' if function.startswith('fmi3') else '2')}"
        if context:
            head += f" ({context})"
        if self.log:
            head += "\nFMU log:\n" + "\n".join(f"  {m}" for m in self.log)
        else:
            head += " (the FMU logged nothing)"
        Exception.__init__(self, head)  # not super(): a subclass may also be a StartValueError

    @property
    def log_text(self) -> str:
        """The FMU's messages, one per line."""
        return "\n".join(m.message for m in self.log)


class FMUDiscard(FMUError):
    """fmi2DoStep returned fmi2Discard: the step was refused; restore a saved state before stepping again."""


class InitializationRefusedError(FMUError):
    """fmi2ExitInitializationMode (or fmi3's) returned fmi2Error for the start values and inputs given, with a
    reason that names no one start value (``thermal = true`` in Model Exchange; a road value past the stroke,
    reported as the stroke it gives): a usage error, as a :class:`RefusedStartValueError` is. Its first line
    carries the FMU's first error message, the reason."""

    def __init__(self, fmu: str, function: str, status: int, log: Sequence[LogMessage], context: str = ""):
        super().__init__(fmu, function, status, log, context)
        reason = next((m.message for m in self.log if m.status >= 3), "")
        if reason:
            self.args = (f"{fmu} refused {context or 'what it was given'} at {function}: {reason}\n{self.args[0]}",)

    def __str__(self) -> str:
        return self.args[0]

    def __reduce__(self):
        return type(self), (self.fmu, self.function, self.status, self.log, self.context)


def refused_at_initialization(exc: FMUError, found: Sequence[Violation], valid: Sequence[str] = ()) -> FMUError:
    """What a failure while start values were set or at initialization is: a :class:`RefusedStartValueError`
    where the FMU's log names start values (``found``, read from it), an :class:`InitializationRefusedError` where
    fmi2ExitInitializationMode returned fmi2Error for a reason that names none; else ``exc`` itself."""
    if found:
        return RefusedStartValueError(found, exc.fmu, exc.function, exc.status, exc.log, valid)
    if exc.function.endswith("ExitInitializationMode") and exc.status == 3:   # fmi2Error: what it was given
        return InitializationRefusedError(exc.fmu, exc.function, exc.status, exc.log,
                                          "the start values and inputs given")
    return exc


class RefusedStartValueError(FMUError, StartValueError):
    """The FMU itself refused start values (at fmi2SetReal/... or fmi2ExitInitializationMode): a usage error.

    Both an :class:`FMUError` (``function``, ``status``, ``log``) and a
    :class:`~airsusp_fmu.host.start_values.StartValueError` (``violations``, read from the FMU's log).
    """

    def __init__(self, violations: Sequence[Violation], fmu: str, function: str, status: int,
                 log: Sequence[LogMessage], valid: Sequence[str] = ()):
        FMUError.__init__(self, fmu, function, status, log, "the FMU refused start values")
        self.violations = list(violations)
        self.valid = list(valid)
        self.args = (f"start values of {fmu} refused by the FMU: " + "; ".join(str(v) for v in self.violations)
                     + "\n" + self.args[0],)

    def __str__(self) -> str:
        return self.args[0]


class UnknownOutputError(ParameterError):
    """Names asked for as outputs that the FMU does not have as outputs; the message lists its outputs."""

    def __init__(self, names: Sequence[str], fmu: str, outputs: Sequence[str]):
        super().__init__([Violation(n, n, "", f"an output of {fmu}") for n in names], f"outputs of {fmu}")
        self.names, self.outputs = list(names), list(outputs)
        what = ", ".join(map(str, self.names))
        self.args = (f"{what} {'is' if len(self.names) == 1 else 'are'} not an output of {fmu}; "
                     f"its outputs are {', '.join(self.outputs)}",)

    def __str__(self) -> str:
        return self.args[0]


def checked_output_names(names, outputs: Sequence[str], fmu: str) -> List[str]:
    """``names`` (one output's name, or a list of them) as a list when each is one of ``outputs`` [of the FMU
    ``fmu``], named once.

    Raises :class:`UnknownOutputError` listing the outputs for a name that is not one; a ParameterError for a
    name given twice, or for ``names`` that are no name or list of names.
    """
    if isinstance(names, str):
        names = [names]
    try:
        names = list(names)
    except TypeError:
        raise ParameterError([Violation("outputs", names, "", "an output's name or a list of them")],
                             f"outputs of {fmu}") from None
    bad = [n for n in names if n not in outputs]
    if bad:
        raise UnknownOutputError(bad, fmu, outputs)
    twice = list(dict.fromkeys(n for i, n in enumerate(names) if n in names[:i]))
    if twice:
        raise ParameterError([Violation("outputs", n, "", f"each output named once (here {names.count(n)} times)")
                              for n in twice], f"outputs of {fmu}")
    return names


def is_interrupt(status: int, log: Sequence[LogMessage]) -> bool:
    """True when a fatal ``status`` came from a Ctrl-C: the FMU logged a fatal message naming KeyboardInterrupt."""
    return status == FATAL and any(m.status == FATAL and _INTERRUPT.search(m.message) for m in log)


def raise_for_status(fmu: str, status: int, function: str, log: Sequence[LogMessage], context: str = "") -> None:
    """Return for fmi2OK and fmi2Warning; otherwise raise, with ``log`` (what the FMU logged since the last check).

    Raises
    ------
    FMUDiscard
        ``status`` is fmi2Discard.
    FMUError
        ``status`` is fmi2Error, fmi2Fatal or fmi2Pending.
    KeyboardInterrupt
        ``status`` is the fmi2Fatal of a Ctrl-C inside a pythonfmu slave (see the notes of this module).
    """
    if status in (0, 1):
        return
    error = (FMUDiscard if status == 2 else FMUError)(fmu, function, status, log, context)
    if is_interrupt(status, log):
        raise KeyboardInterrupt(f"{fmu}: interrupted in {function}") from error
    raise error


class DeferredInterrupt:
    """Hold a Ctrl-C that arrives during a run of FMU calls, and raise it between two calls.

    A pythonfmu FMU runs its model in this interpreter: the KeyboardInterrupt of a Ctrl-C would be
    raised inside the slave's Python code, where pythonfmu turns it into fmi2Fatal, or, inside its
    own glue code, may lose it (seen: a sweep that ran on after the Ctrl-C and crashed at exit).
    While this context is active (in the main thread, when Python's default SIGINT handler is the
    one installed), a SIGINT only sets :attr:`pending`; :meth:`check` raises the KeyboardInterrupt
    once the FMU call in progress has returned, and leaving the context raises it too.

    Parameters
    ----------
    active : bool
        False for an FMU whose model does not run in this interpreter (a native one): nothing is held.
    flag : ctypes.c_int, optional
        Set to 1 when a Ctrl-C is held, for a C loop that runs the FMU calls (the C stepping engine) to
        stop at.
    """

    def __init__(self, active: bool = True, flag=None):
        self.active = active
        self.flag = flag
        self.pending = False
        self._previous = None

    def __enter__(self) -> "DeferredInterrupt":
        import signal
        import threading
        if (self.active and threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._previous = signal.signal(signal.SIGINT, self._hold)
        return self

    def _hold(self, signum, frame) -> None:
        self.pending = True
        if self.flag is not None:
            self.flag.value = 1

    def check(self) -> None:
        """Raise the KeyboardInterrupt of a Ctrl-C held so far."""
        if self.pending:
            self.pending = False
            raise KeyboardInterrupt

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            import signal
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None
        if exc[0] is None:
            self.check()
