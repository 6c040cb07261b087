"""The command line's exit statuses."""

from __future__ import annotations

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_USAGE"]

EXIT_USAGE = 2
"""Exit status for bad input: a config, file or value that is invalid."""
EXIT_FAILED = 1
"""Exit status of a run whose simulation failed (its recording is still written)."""
EXIT_INTERRUPTED = 130
"""Exit status of a command ended by Ctrl-C or SIGTERM (128 + SIGINT)."""
