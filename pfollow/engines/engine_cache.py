"""Built compiled engines kept between processes: a warm run neither traces nor generates.

Tracing the step and generating its code take longer than simulating the paper's 100-s run
(0.2-0.3 s against 0.1 s on the RTR), and the code cache (:mod:`pfollow.engines.codegen`) is
keyed by the generated source, so it needs both. A caller that can describe every input of
the trace (the configuration, the files it names, :func:`pfollow.io.experiment.engine_key`)
passes that description as :attr:`~pfollow.engines.loop.LoopSettings.cache_key`; the engine
adds what it knows itself (pfollow's own source, the versions of the libraries that trace
and evaluate, the step, integrator and control mode, the compiler and its flags) and keeps,
under the hash of all of it, what a run needs from the trace: the state's layout, the
constants' values, the model check's mismatches, and per chunk shape the compiled library
(or, without a compiler, the serialised function for CasADi's virtual machine, kept by its
content: about 7 MB for the paper's run, one file for every configuration of the same
structure, since the numbers are inputs).

Without a key nothing is kept: a :class:`~pfollow.Simulator` built in Python from objects
has no description of them that could not go stale, and traces as before. An entry that
cannot be read (missing library, another format, a truncated file) is a miss; one that
cannot be written is skipped. Entries are written to a temporary file and renamed.
"""

from __future__ import annotations

import functools
import hashlib
import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio

from ..cache import cache_dir, keep_in_cache, mark_used

__all__ = [
    "CachedChunk",
    "CachedEngine",
    "engine_digest",
    "load_engine",
    "load_function",
    "source_fingerprint",
    "store_function",
]

FORMAT = "pfollow-engine-1"
"""The entries' format; a change makes every older entry a miss."""


@functools.cache
def source_fingerprint() -> str:
    """The hash of every Python file of the installed pfollow package (names and contents),
    computed once per process (about 5 ms): a change to any stage, law or engine changes it."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode() + b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()


def _versions() -> str:
    casadi_version = ca.__version__  # type: ignore[attr-defined]  # (not in casadi's stubs)
    return f"python {sys.version}; casadi {casadi_version}; numpy {np.__version__}; " + (
        f"pinocchio {pinocchio.__version__}"
    )


def engine_digest(cache_key: str, settings: dict, toolchain: str) -> str:
    """The hash that names an entry: the caller's ``cache_key``, the loop's own ``settings``
    (step, integrator, control mode, chunk size), the ``toolchain`` (compiler, version,
    flags, target; or the virtual machine), pfollow's source and the libraries' versions."""
    h = hashlib.sha256(FORMAT.encode())
    for part in (cache_key, json.dumps(settings, sort_keys=True), toolchain):
        h.update(b"\0" + part.encode())
    h.update(b"\0" + source_fingerprint().encode() + b"\0" + _versions().encode())
    return h.hexdigest()[:32]


@dataclass(frozen=True)
class CachedChunk:
    """One chunk function as built: a compiled library or a serialised VM function."""

    file: str
    """The ``.so`` (backend ``c``) or the ``.casadi`` file (``casadi-vm``)."""
    backend: str
    compiler: str = ""
    flags: str = ""


@dataclass(frozen=True)
class CachedEngine:
    """What a run needs from the trace of a step (:class:`~pfollow.engines.compiled.
    CompiledEngine`)."""

    digest: str
    nq: int
    nv: int
    state_size: int
    """The controller's state entries k (the estimates, then the law's internal states)."""
    estimates: int
    constants: list[float]
    """The values of the step's ``constants`` input."""
    check: dict[str, float]
    """The model check's largest relative mismatch with Pinocchio per quantity."""
    chunks: dict[str, CachedChunk] = field(default_factory=dict)
    """Per chunk shape ``"record_every,blocks"``."""

    def with_chunk(self, shape: tuple[int, int], chunk: CachedChunk) -> CachedEngine:
        chunks = {**self.chunks, _shape(shape): chunk}
        return CachedEngine(**{**asdict(self), "chunks": chunks})

    def chunk(self, shape: tuple[int, int]) -> CachedChunk | None:
        """The chunk of ``shape`` if its file is still there (marked used), else None."""
        found = self.chunks.get(_shape(shape))
        if found is None or not Path(found.file).is_file():
            return None
        mark_used(found.file)
        return found

    def save(self) -> None:
        """Write atomically; a cache that cannot be written is skipped."""
        text = json.dumps(asdict(self)).encode()
        keep_in_cache(_entry_file(self.digest), lambda f: f.write(text))


def load_engine(digest: str) -> CachedEngine | None:
    """The entry named ``digest``, or None (missing, unreadable, another format)."""
    try:
        raw = json.loads(_entry_file(digest).read_text())
        chunks = {k: CachedChunk(**c) for k, c in raw.pop("chunks").items()}
        entry = CachedEngine(**raw, chunks=chunks)
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None
    if entry.digest != digest:
        return None
    mark_used(_entry_file(digest))
    return entry


def store_function(function: ca.Function) -> str:
    """Serialise a VM function into the cache by its content (one file per distinct function,
    however many configurations share it: their numbers are inputs); its file name, empty if
    it cannot be written."""
    text = function.serialize().encode()
    target = _entry_file(hashlib.sha256(text).hexdigest()[:32]).with_suffix(".casadi")
    if target.is_file():
        mark_used(target)
        return str(target)
    if keep_in_cache(target, lambda f: f.write(text)):
        return str(target)
    return ""


def load_function(file: str) -> ca.Function:
    """A function :func:`store_function` kept (RuntimeError or OSError if it cannot)."""
    return ca.Function.deserialize(Path(file).read_text())


def _shape(shape: tuple[int, int]) -> str:
    return f"{shape[0]},{shape[1]}"


def _entry_file(digest: str) -> Path:
    return cache_dir() / "engines" / f"{digest}.json"
