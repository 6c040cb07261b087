"""The cache folder: where pfollow keeps what it built (compiled libraries, traced engines,
time-optimal profiles, the compiler probe), how it writes there, and the bound on its size.

Every file is written atomically (:func:`keep_in_cache`) and marked when it is used again
(:func:`mark_used`), so the folder can be pruned least recently used first
(:func:`prune_cache`) once it outgrows ``$PFOLLOW_CACHE_MB`` megabytes (default
:data:`DEFAULT_CACHE_MB`); pruning also removes the temporary files and build folders that a
killed writer left behind. A reader treats a missing file as a miss and builds again, so
pruning never loses more than time.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import time
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from .exceptions import InvalidParameter, PfollowWarning
from .files import write_atomically

__all__ = [
    "CACHE_SIZE_VARIABLE",
    "DEFAULT_CACHE_MB",
    "OWN_FILES",
    "PRUNE_INTERVAL_S",
    "PRUNE_STAMP",
    "STALE_TEMPORARY_S",
    "Pruned",
    "cache_dir",
    "cache_limit",
    "keep_in_cache",
    "mark_used",
    "prune_cache",
    "prune_now",
]

CACHE_SIZE_VARIABLE = "PFOLLOW_CACHE_MB"
"""The environment variable that bounds the cache folder [MB]."""
DEFAULT_CACHE_MB = 2048.0
"""The bound when the variable is not set [MB]: a few hundred configurations' engines."""
PRUNE_INTERVAL_S = 600.0
"""A write prunes the folder if it was last pruned longer ago than this [s] (a stamp file in
it says when): a pruning stats every file (20 ms for 2000), a write only the stamp. Between
two prunings the folder may outgrow its bound by what ten minutes wrote."""
PRUNE_STAMP = "pruned-at"
"""The stamp file whose modification time is the folder's last pruning."""
STALE_TEMPORARY_S = 3600.0
"""A temporary file or build folder (:data:`TEMPORARY`) older than this [s] belongs to a
writer that was killed: a build takes seconds to minutes."""


def cache_dir() -> Path:
    """``$PFOLLOW_CACHE_DIR``, else ``$XDG_CACHE_HOME/pfollow``, else ``~/.cache/pfollow``."""
    env = os.environ.get("PFOLLOW_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "pfollow"


def cache_limit() -> int:
    """The bound on the cache folder's size [bytes], from ``$PFOLLOW_CACHE_MB``
    (:class:`~pfollow.exceptions.InvalidParameter` naming it if it is not a number > 0)."""
    text = os.environ.get(CACHE_SIZE_VARIABLE, "").strip()
    if not text:
        return int(DEFAULT_CACHE_MB * 1e6)
    try:
        megabytes = float(text)
    except ValueError:
        megabytes = float("nan")
    size = megabytes * 1e6  # infinite for 1e308 MB: refused as such
    if not (megabytes > 0 and math.isfinite(size)):
        raise InvalidParameter(
            f"{text!r} is not a size in megabytes > 0 (unset: {DEFAULT_CACHE_MB:g})",
            name=CACHE_SIZE_VARIABLE,
        )
    return int(size)


def keep_in_cache(target: Path, write: Callable[[IO[bytes]], object]) -> bool:
    """Write a cache file atomically (:func:`pfollow.files.write_atomically`: a reader never
    sees half a file, and two writers leave one); then prune the folder (:func:`prune_now`,
    ``target`` kept). A cache that cannot be written (read-only, full) is skipped, its
    temporary file removed; whether ``target`` was written."""
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(target, write)
    except OSError:
        return False
    prune_now(keep=(target,))
    return True


def prune_now(keep: Iterable[Path] = ()) -> Pruned | None:
    """:func:`prune_cache` after a write (``keep``: what was just written), if the folder was
    last pruned more than :data:`PRUNE_INTERVAL_S` ago; None if not pruned. An invalid
    ``$PFOLLOW_CACHE_MB`` is a warning here, not an error: what was written stays, only the
    pruning is skipped (the command line refuses the variable at its start)."""
    stamp = cache_dir() / PRUNE_STAMP
    try:
        if time.time() - stamp.stat().st_mtime < PRUNE_INTERVAL_S:
            return None
    except OSError:  # never pruned (or the stamp unreadable): prune
        pass
    try:
        limit = cache_limit()
    except InvalidParameter as exc:
        warnings.warn(f"{exc}; the cache is not pruned", PfollowWarning, stacklevel=2)
        return None
    with contextlib.suppress(OSError):
        stamp.touch()
    return prune_cache(limit, keep=(*keep, stamp))


def mark_used(path: str | Path) -> None:
    """Mark a cache file as just used (its modification time), so that pruning removes it
    after those used longer ago; a file that cannot be marked is left as it is."""
    with contextlib.suppress(OSError):
        os.utime(path)


@dataclass(frozen=True)
class Pruned:
    """What :func:`prune_cache` did."""

    removed: int
    """Files removed: the least recently used, and stale temporaries."""
    freed: int
    """Their size [bytes]."""
    kept: int
    """The size of what is left [bytes]."""


def prune_cache(
    limit: int | None = None, keep: Iterable[Path] = (), now: float | None = None
) -> Pruned:
    """Bring pfollow's files in the cache folder under ``limit`` bytes (default
    :func:`cache_limit`): remove its temporary files and build folders older than
    :data:`STALE_TEMPORARY_S`, then its files least recently used first (:func:`mark_used`)
    until the rest fits, never those in ``keep``. Only names that pfollow writes
    (:data:`OWN_FILES`) are counted or removed, so a folder shared with other files loses
    none of them. Files that vanish meanwhile (another process pruning) are skipped."""
    limit = cache_limit() if limit is None else limit
    now = time.time() if now is None else now
    kept_paths = {Path(p).resolve() for p in keep}
    removed = freed = 0
    files: list[tuple[float, int, Path]] = []
    for entry, stat, temporary in _own_entries(cache_dir()):
        if temporary:
            if now - stat.st_mtime > STALE_TEMPORARY_S:
                size = _size(entry)
                if _remove(entry):
                    removed, freed = removed + 1, freed + size
        elif entry.is_file(follow_symlinks=False):
            files.append((stat.st_mtime, stat.st_size, Path(entry.path)))
    total = sum(size for _, size, _ in files)
    for _, size, path in sorted(files):
        if total <= limit:
            break
        if path.resolve() in kept_paths:
            continue
        if _remove(path):
            removed, freed, total = removed + 1, freed + size, total - size
    return Pruned(removed, freed, total)


OWN_FILES = {
    "": re.compile(r"[A-Za-z_]\w*-[0-9a-f]{20}\.so|toolchains\.json|pruned-at"),
    "engines": re.compile(r"[0-9a-f]{32}(-\d+-\d+)?\.(json|casadi)"),
    "time_optimal": re.compile(r"[0-9a-f]{32}\.npz"),
}
"""The names pfollow writes, per folder of the cache ("" the folder itself): compiled
libraries by the hash of their source, the compiler probe and the pruning stamp; traced
engines and their VM functions; time-optimal profiles."""
TEMPORARY = re.compile(r"\.pfollow-.*|\.build-.*|\.[a-z0-9_]{8}\.(json|casadi|npz|so)")
"""Build folders (:func:`pfollow.engines.codegen.build`) and the temporary files of earlier
versions' writers."""
PART = re.compile(r"\.(?P<target>.+)\.[a-z0-9_]{8}\.part")
"""A temporary file of :func:`pfollow.files.write_atomically`: ``.<target>.<random>.part``,
pfollow's own where ``target`` is (:data:`OWN_FILES`)."""


def _own_entries(root: Path):
    """(entry, its stat, whether a temporary) for pfollow's own files and temporaries in the
    cache folder and its own subfolders."""
    for folder, names in OWN_FILES.items():
        try:
            scan = list(os.scandir(root / folder if folder else root))
        except OSError:
            continue
        for entry in scan:
            part = PART.fullmatch(entry.name)
            temporary = TEMPORARY.fullmatch(entry.name) is not None or (
                part is not None and names.fullmatch(part["target"]) is not None
            )
            if not (temporary or names.fullmatch(entry.name)):
                continue
            try:
                stat = entry.stat(follow_symlinks=False)
            except OSError:
                continue
            yield entry, stat, temporary


def _size(entry: os.DirEntry) -> int:
    try:
        if not entry.is_dir(follow_symlinks=False):
            return entry.stat(follow_symlinks=False).st_size
        return sum(p.stat().st_size for p in Path(entry.path).rglob("*") if p.is_file())
    except OSError:
        return 0


def _remove(path: os.DirEntry | Path) -> bool:
    try:
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path)
        else:
            os.unlink(path)
    except OSError:
        return False
    return True
