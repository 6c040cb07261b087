"""Where a simulation may be interrupted.

A signal that ends a run (Ctrl-C, SIGTERM) must never lose what was simulated: inside an
engine's loop (:func:`interruptible`) it becomes a KeyboardInterrupt that the loop catches,
keeping every sample; once the loop is over, the command line defers it until the recording
is saved (:func:`loop_ended`); before the loop it ends the command, nothing having been
simulated: at the end of start-up (:func:`defer_interrupt`), and while the run traces and
builds its functions, when the loop is about to start (:func:`hold_until_loop`).
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = [
    "defer_interrupt", "forget_deferred", "hold_until_loop", "interruptible", "interrupts_now",
    "loop_ended", "raise_held", "reset", "running",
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
    """A SIGINT (and SIGTERM) handler for start-up: the signal is remembered and acted on at
    :func:`interrupts_now`. CPython can swallow a KeyboardInterrupt raised inside an import,
    or turn it into an ImportError, so start-up (imports, loading the robot, building) is
    never interrupted mid-way."""
    _DEFERRED.append(signum)


def interrupts_now() -> None:
    """From here on Ctrl-C (and SIGTERM, where start-up deferred it too) raises
    KeyboardInterrupt at once (long phases: simulating, serving); a signal deferred until now
    raises it here."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if signal.getsignal(signal.SIGTERM) is defer_interrupt:
        signal.signal(signal.SIGTERM, _terminate)
    if _DEFERRED:
        _DEFERRED.clear()
        raise KeyboardInterrupt


def _terminate(signum, frame) -> None:
    """SIGTERM as Ctrl-C: a KeyboardInterrupt (exit status 130, docs/faults.md)."""
    raise KeyboardInterrupt


_HELD: list[int] = []
"""Signals received between start-up and the loop (:func:`hold_until_loop`)."""


def hold_until_loop(signum: int) -> None:
    """Remember a signal that arrived while a run traces and builds its functions, to raise it
    just before the loop (:func:`raise_held`): a KeyboardInterrupt raised inside CasADi's
    conversion of an argument (a Python callback it calls) is swallowed there, and the
    command would go on as if nothing had been asked."""
    _HELD.append(signum)


def raise_held() -> None:
    """Raise KeyboardInterrupt if a signal was held (:func:`hold_until_loop`): each engine
    calls it once its functions are built, before its loop starts."""
    if _HELD:
        _HELD.clear()
        raise KeyboardInterrupt


def forget_deferred() -> None:
    """Drop the signals deferred or held so far (a command has ended)."""
    _DEFERRED.clear()
    _HELD.clear()
