"""The ``pfollow`` command line, the top of the house: the entry point (:mod:`.command_line`),
its parser (:mod:`.parser`) and every command, a module per family, each command's parser
beside its handler (:mod:`.run`, :mod:`.recordings`, :mod:`.identification`, :mod:`.study`,
:mod:`.export`, :mod:`.robot`).

This package's own module is light on purpose: :func:`entry` defers Ctrl-C and SIGTERM
before anything else of pfollow loads, so that a signal in the first tenth of a second (the
command line's own imports) ends the command with one line, not a traceback."""

from __future__ import annotations

import signal

__all__ = ["entry", "main"]


def entry() -> int:
    """The console script's and ``python -m pfollow``'s entry point
    (:func:`.command_line.entry`), signals deferred from its first line
    (:func:`pfollow.interrupts.defer_interrupt`)."""
    # deferred, start-up: nothing of pfollow loads before the signals are deferred
    from ..interrupts import defer_interrupt

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, defer_interrupt)
    from .command_line import entry as command_line_entry  # deferred, start-up: as above

    return command_line_entry()


def main(argv: list[str] | None = None) -> int:
    """The command line in this process (:func:`.command_line.main`): the exit status."""
    from .command_line import main as command_line_main  # deferred, start-up: as above

    return command_line_main(argv)
