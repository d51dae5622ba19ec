"""What an FMU logs, captured per instance, and the raw stepping calls of one FMI library.

fmpy formats the FMU's variadic log messages in a small native proxy that keeps
a single process-wide Python logger. This module registers one dispatcher that
routes each message to its instance's :class:`LogCapture` by the
``componentEnvironment`` pointer (a number given to each capture); callers
register it again (:func:`register_logger`) before each run in case other fmpy
code replaced it in between. A message from an FMU that no capture owns (e.g.
``fmpy.simulate_fmu`` in the same process) is printed to stderr.
"""
from __future__ import annotations

import ctypes
import itertools
import sys
import weakref
from collections import deque
from typing import Any, Dict, List

from .status import LogMessage, status_label

__all__ = ["LogCapture", "register_logger", "fast_calls", "fmi3_logger"]

_CAPTURES: "weakref.WeakValueDictionary[int, LogCapture]" = weakref.WeakValueDictionary()
_IDS = itertools.count(1)
_LOGGER_CFUNC = None
_PROXY_PROBE = None


def _fmi2():
    from fmpy import fmi2
    return fmi2


class LogCapture:
    """The messages one FMU instance logged (the latest ``maxlen``), and the FMI callbacks that collect them.

    Attributes
    ----------
    env_id : int
        The ``componentEnvironment`` the callbacks carry: how the dispatcher finds this capture.
    """

    def __init__(self, maxlen: int = 2000):
        self._messages: deque = deque(maxlen=maxlen)
        self.env_id = next(_IDS)
        _CAPTURES[self.env_id] = self

    def append(self, message: LogMessage) -> None:
        self._messages.append(message)

    def messages(self) -> List[LogMessage]:
        """The messages captured since the last :meth:`take` or :meth:`clear`, oldest first."""
        return list(self._messages)

    def take(self) -> List[LogMessage]:
        """The messages captured so far; the capture is empty afterwards."""
        out = list(self._messages)
        self._messages.clear()
        return out

    def clear(self) -> None:
        self._messages.clear()

    def callbacks(self):
        """New ``fmi2CallbackFunctions`` for ``fmi2Instantiate`` that log into this capture (keep them alive)."""
        fmi2 = _fmi2()
        from fmpy import calloc, free
        from fmpy.logging import addLoggerProxy
        cb = fmi2.fmi2CallbackFunctions()
        cb.logger = _logger_cfunc()
        cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(free)
        cb.componentEnvironment = ctypes.c_void_p(self.env_id)
        addLoggerProxy(ctypes.byref(cb))
        return cb


def _dispatch(env, instance, status, category, message, fmi: str = "2"):
    key = int(env) if env else 0
    text = message.decode("utf-8", "replace") if message else ""
    cat = category.decode("utf-8", "replace") if category else ""
    capture = _CAPTURES.get(key)
    if capture is None:  # a message from an FMU no capture owns (e.g. fmpy.simulate_fmu): print it
        inst = instance.decode("utf-8", "replace") if instance else "?"
        print(f"[{status_label(status, fmi)}] {inst}: {text}", file=sys.stderr)
        return
    capture.append(LogMessage(int(status), cat, text, fmi))


def _logger_cfunc():
    global _LOGGER_CFUNC
    if _LOGGER_CFUNC is None:
        _LOGGER_CFUNC = _fmi2().fmi2CallbackLoggerTYPE(_dispatch)
    return _LOGGER_CFUNC


_FMI3_LOGGER = None


def _dispatch3(env, status, category, message):
    _dispatch(env, b"", status, category, message, "3")


def fmi3_logger():
    """The ``fmi3LogMessageCallback`` that routes an FMI 3.0 message to its capture (its instanceEnvironment).

    FMI 3.0 passes the message formatted (no variadic arguments), so no proxy is needed.
    """
    global _FMI3_LOGGER
    if _FMI3_LOGGER is None:
        _FMI3_LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p,
                                        ctypes.c_char_p)(_dispatch3)
    return _FMI3_LOGGER


def register_logger() -> None:
    """Make the dispatcher fmpy's process-wide logger again (fmpy's native proxy keeps only one)."""
    global _PROXY_PROBE
    from fmpy.logging import addLoggerProxy
    probe = _fmi2().fmi2CallbackFunctions()
    probe.logger = _logger_cfunc()
    addLoggerProxy(ctypes.byref(probe))
    _PROXY_PROBE = probe


def fast_calls(dll) -> Dict[str, Any]:
    """Own prototypes of the stepping calls, taking raw addresses (no per-step ctypes objects)."""
    vp, sz, i, d = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_double

    def fn(name, *argtypes):
        addr = ctypes.cast(getattr(dll, name), ctypes.c_void_p).value
        return ctypes.CFUNCTYPE(ctypes.c_int, *argtypes)(addr)
    return {"set": fn("fmi2SetReal", vp, vp, sz, vp), "get": fn("fmi2GetReal", vp, vp, sz, vp),
            "get_bool": fn("fmi2GetBoolean", vp, vp, sz, vp), "step": fn("fmi2DoStep", vp, d, d, i)}
