"""The ``pfollow`` command line: the entry point, which runs a command (:mod:`.parser`, the
command families' modules) and turns every library error into one line and an exit
status."""

from __future__ import annotations

import contextlib
import gc
import os
import signal
import sys
import warnings

from ..cache import cache_limit
from ..exceptions import PfollowError, PfollowWarning
from ..interrupts import defer_interrupt, forget_deferred, interrupts_now
from ..io.exit_status import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_USAGE
from ..io.keys import PARAMETER_KEYS

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_USAGE", "entry", "main"]

COMMAND_GC_THRESHOLD = 100_000
"""The cyclic garbage collector's first threshold during a command (Python's default: 700).
A command's imports allocate some 10^5 objects that live as long as the process, and at the
default the collector walks them about 130 times before the command starts: 0.03-0.04 s of a
0.6-s ``pfollow check`` (docs/performance.md). Collections still run, a hundred times more
rarely; the previous thresholds come back when :func:`main` returns."""


def main(argv: list[str] | None = None) -> int:
    """The command line. Heavy modules load inside, so Ctrl-C or SIGTERM at any point,
    start-up included, ends with one line and exit status 130."""
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    warnings.showwarning = _show_warning
    previous = signal.signal(signal.SIGINT, defer_interrupt)
    previous_term = signal.signal(signal.SIGTERM, defer_interrupt)
    thresholds = gc.get_threshold()
    gc.set_threshold(COMMAND_GC_THRESHOLD, *thresholds[1:])
    try:
        # deferred, start-up: the parser and the commands load once Ctrl-C is deferred (an
        # interrupt inside an import would be a traceback, or an ImportError)
        from .parser import build_parser

        args = build_parser().parse_args(argv)
        cache_limit()  # a bad $PFOLLOW_CACHE_MB is refused before the command does anything
        status = args.func(args)
        interrupts_now()  # a Ctrl-C during a short command ends it as one during a long one
        return status
    except PfollowError as exc:
        if debug:
            raise
        print(f"pfollow: error: {exc.render(PARAMETER_KEYS)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        if debug:
            raise
        print("pfollow: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. piped into head: the reader left, end quietly
        from .common import silence_stdout  # deferred, start-up: loaded with the parser

        silence_stdout()
        return 0
    except OSError as exc:  # a file or folder that cannot be read or written where a command
        if debug:  # needs it (a folder in a file's place, no space, no permission)
            raise
        print(f"pfollow: error: {_os_error(exc)}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        forget_deferred()
        signal.signal(signal.SIGINT, previous)
        signal.signal(signal.SIGTERM, previous_term)
        gc.set_threshold(*thresholds)


def entry() -> int:
    """The console script's and ``python -m pfollow``'s :func:`main`, then, its output
    flushed, a Ctrl-C or SIGTERM while the interpreter shuts down ends the process at once with
    exit status 130: the command is over and what it wrote is saved, and a KeyboardInterrupt
    there is a traceback from the interpreter's own shutdown (``threading._shutdown``).
    (:func:`main` restores the caller's handler when it returns: installed first, this one
    leaves no moment between the two where a Ctrl-C would meet Python's default handler.)"""
    signal.signal(signal.SIGINT, _exit_interrupted)
    signal.signal(signal.SIGTERM, _exit_interrupted)
    status = main()
    _flush()
    return status


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, RuntimeError):  # RuntimeError: reentrant
            stream.flush()


def _exit_interrupted(signum, frame) -> None:
    _flush()
    os._exit(EXIT_INTERRUPTED)


def _os_error(exc: OSError) -> str:
    """One line for an operating system's refusal: the file (or both of a rename) and why."""
    reason = exc.strerror or type(exc).__name__
    if exc.filename is None:
        return f"{reason} ({exc})"
    names = f"{exc.filename}" + (f" -> {exc.filename2}" if exc.filename2 is not None else "")
    return f"{names}: cannot be read or written ({reason})"


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """pfollow's warnings as one line each (others as Python prints them)."""
    if issubclass(category, PfollowWarning):
        print(f"pfollow: warning: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


if __name__ == "__main__":
    sys.exit(main())
