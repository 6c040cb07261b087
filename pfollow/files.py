"""Files written whole or not at all (:func:`write_atomically`): every file pfollow writes
(recordings, MCAP files, URDFs and configurations it writes, sweep tables, cache entries,
compiled libraries) goes through it, under one policy; what a failure means is the caller's
(a command's output: one line and exit status 2; a cache entry: skipped)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

__all__ = ["write_atomically"]


def write_atomically(path: Path, write: Callable[[IO[bytes]], object]) -> Path:
    """``write(f)`` into a temporary file of this writer's own beside ``path``
    (``.<name>.<random>.part``, so two writers of one path never share it), with the mode
    ``open`` would give it, flushed, synced and renamed onto ``path``: a file that exists is
    never half-written, and of two writers of one path the last to finish wins. Any failure
    (an ``OSError`` of a full or read-only file system, or an exception of ``write``) removes
    the temporary file and is raised as it is."""
    tmp = None
    try:
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
        tmp = Path(name)
        os.chmod(tmp, 0o666 & ~_umask())  # as open() would create it, not mkstemp's 0600
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if tmp is not None:
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
