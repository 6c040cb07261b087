"""Where a simulation may be interrupted.

A signal that ends a run (Ctrl-C, SIGTERM) must never lose what was simulated: inside an
engine's loop (:func:`interruptible`) it becomes a KeyboardInterrupt that the loop catches,
keeping every sample; once the loop is over, the command line defers it until the recording
is saved (:func:`loop_ended`), and before the loop (start-up, a C build) it ends the command
at once, nothing having been simulated.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = [
    "defer_interrupt", "forget_deferred", "interruptible", "interrupts_now", "loop_ended",
    "reset", "running",
]  # fmt: skip

_STATE = {"depth": 0, "ended": False}


@contextmanager
def interruptible() -> Iterator[None]:
    """Mark an engine's simulation loop: a KeyboardInterrupt raised inside is the loop's to
    catch. Nested uses (a handover between engines) count as one loop."""
    if _STATE["depth"] == 0:
        _STATE["ended"] = False
    _STATE["depth"] += 1
    try:
        yield
    finally:
        _STATE["depth"] -= 1
        if _STATE["depth"] == 0:
            _STATE["ended"] = True


def running() -> bool:
    """Whether an engine's loop is running now."""
    return _STATE["depth"] > 0


def loop_ended() -> bool:
    """Whether a loop has run and ended since the last one started (the run is finished: what
    remains is to record and save it)."""
    return bool(_STATE["ended"]) and _STATE["depth"] == 0


def reset() -> None:
    """Forget a loop that ended before (a new run is about to start in this process)."""
    _STATE["ended"] = False


_DEFERRED: list[int] = []
"""Signals received while start-up deferred them (:func:`defer_interrupt`)."""


def defer_interrupt(signum, frame) -> None:
    """A SIGINT handler for start-up: the signal is remembered and acted on at
    :func:`interrupts_now`. CPython can swallow a KeyboardInterrupt raised inside an import,
    or turn it into an ImportError, so start-up (imports, loading the robot, building) is
    never interrupted mid-way."""
    _DEFERRED.append(signum)


def interrupts_now() -> None:
    """From here on Ctrl-C raises KeyboardInterrupt at once (long phases: simulating,
    serving); a Ctrl-C deferred until now raises it here."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if _DEFERRED:
        _DEFERRED.clear()
        raise KeyboardInterrupt


def forget_deferred() -> None:
    """Drop the signals deferred so far (a command has ended)."""
    _DEFERRED.clear()
