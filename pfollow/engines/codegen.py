"""C code generation for CasADi functions, compiled once and cached by content.

The generated source is hashed with the compiler and its flags; the shared library lives in
the user's cache directory under that hash, so a change to pfollow, to the model or to the
configuration (all of which change the source) builds anew, and an unchanged run loads the
library it built before. Two runs building at once each write a private temporary file and
rename it into place (atomic on POSIX), so neither sees a half-written library.

Without a C compiler the function runs on CasADi's virtual machine: same results, slower.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ..cache import cache_dir, keep_in_cache, mark_used, prune_now
from ..exceptions import EngineError
from ..files import write_atomically
from ..progress import progress_bar

CFLAGS = ("-O2", "-fno-math-errno", "-fPIC", "-shared", "-Wl,-Bsymbolic")
"""Flags for the generated code on every target. ``-Wl,-Bsymbolic`` binds the library's own
symbols first (a generated name must never resolve to a libc export, see ../shared/FACTS.md);
``-fno-math-errno`` lets ``sqrt`` compile to one instruction (the results are the same: no
generated code reads ``errno``)."""

NATIVE_FLAGS = ("-march=native",)
"""Added where the compiler accepts them: code for this machine's processor (fused
multiply-add, wider vector registers), 25-30 % faster on the UR5 6-D step. Fused
multiply-adds round differently from separate ones, so results differ from the portable build
in the last bits (1e-16 relative a step). The library is cached under the processor that
``-march=native`` resolves to, so a cache directory shared by different machines never hands
one a library built for another; ``PFOLLOW_NATIVE=0`` builds portable code."""


@dataclass(frozen=True)
class Build:
    """How a function came to run."""

    function: ca.Function
    backend: str
    """``c`` (generated and compiled) or ``casadi-vm`` (CasADi's virtual machine)."""
    compiler: str = ""
    """The compiler's path and first line of ``--version``, or empty."""
    flags: str = ""
    build_time: float = 0.0
    """Seconds spent generating, compiling and loading the code; on a cache hit only
    generating (to hash it) and loading."""
    cached: bool = False
    library: str = ""


def find_compiler() -> str | None:
    """``$CC`` if set, else the first of cc, gcc, clang on the PATH; ``PFOLLOW_CC=none``
    forces the virtual machine."""
    if os.environ.get("PFOLLOW_CC", "").lower() == "none":
        return None
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and (path := shutil.which(name)):
            return path
    return None


@functools.lru_cache(maxsize=8)
def _compiler_version(cc: str) -> str:
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return cc
    first = out.stdout.splitlines()[0] if out.stdout else ""
    return f"{cc} ({first})" if first else cc


@functools.lru_cache(maxsize=8)
def _native_probe(cc: str) -> tuple[str, str]:
    """(processor name, every target option) that ``cc -march=native`` resolves to, asked of
    the compiler once per compiler binary and processor (15 ms a call; kept in the cache
    directory's ``toolchains.json``, keyed by the binary's path, size and time stamp and by
    this processor's model and features)."""
    key = _probe_key(cc)
    known = _read_probes()
    if key and isinstance(found := known.get(key), list) and len(found) == 2:
        return str(found[0]), str(found[1])
    probed = _ask_native(cc)
    if key and probed[0]:
        _write_probes({**known, key: list(probed)})
    return probed


def _probe_key(cc: str) -> str:
    """The compiler binary and this processor, or empty where either is unknown."""
    try:
        real = os.path.realpath(cc)
        st = os.stat(real)
        with open("/proc/cpuinfo", "rb") as f:
            lines = [ln for ln in f.read().splitlines() if ln.startswith((b"model name", b"flags"))]
    except OSError:
        return ""
    cpu = hashlib.sha256(b"\n".join(sorted(set(lines)))).hexdigest()[:16]
    return f"{real}:{st.st_size}:{st.st_mtime_ns}:{cpu}"


def _read_probes() -> dict:
    try:
        data = json.loads((cache_dir() / "toolchains.json").read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _write_probes(data: dict) -> None:
    keep_in_cache(cache_dir() / "toolchains.json", lambda f: f.write(json.dumps(data).encode()))


def _ask_native(cc: str) -> tuple[str, str]:
    try:
        out = subprocess.run(
            [cc, *NATIVE_FLAGS, "-E", "-v", "-x", "c", os.devnull],
            capture_output=True, text=True, timeout=30,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "", ""
    if out.returncode != 0:
        return "", ""
    # gcc passes the resolved -march=NAME and one -m[no-]FEATURE per feature to cc1; clang
    # passes -target-cpu NAME and -target-feature +/-FEATURE
    found = re.search(r"-march=(?!native)(\S+)|-target-cpu (\S+)", out.stderr)
    name = (found.group(1) or found.group(2)) if found else "native"
    options = re.findall(r"(?:^|\s)(-m\S+|-target-\S+ \S+)", out.stderr)
    return name, " ".join(options)


def native_target(cc: str) -> str:
    """The processor ``cc -march=native`` compiles for (for example ``rocketlake``), or empty
    when the compiler does not accept the flag or ``PFOLLOW_NATIVE=0``."""
    if os.environ.get("PFOLLOW_NATIVE", "1") == "0":
        return ""
    return _native_probe(cc)[0]


def compiler_flags(cc: str) -> tuple[str, ...]:
    """The flags ``cc`` compiles generated code with: :data:`CFLAGS`, and
    :data:`NATIVE_FLAGS` where :func:`native_target` finds the processor."""
    return (*NATIVE_FLAGS, *CFLAGS) if native_target(cc) else CFLAGS


def _compiler(use_compiler: bool | None) -> str | None:
    """The compiler :func:`build` uses (None: the virtual machine); :class:`EngineError` when
    ``use_compiler`` is True and none is found."""
    cc = find_compiler() if use_compiler is not False else None
    if cc is None and use_compiler:
        raise EngineError("no C compiler found (cc, gcc or clang; or set $CC)")
    return cc


def _compiler_toolchain(cc: str) -> str:
    """The compiler's version, target and flags, as one string."""
    target = _native_probe(cc)[1] if native_target(cc) else ""
    return "\0".join((_compiler_version(cc), target, *compiler_flags(cc)))


def toolchain(use_compiler: bool | None = None) -> str:
    """What :func:`build` would build with: the compiler, its version, flags and target, or
    ``casadi-vm`` (a key of :mod:`pfollow.engines.engine_cache`)."""
    cc = _compiler(use_compiler)
    return "casadi-vm" if cc is None else _compiler_toolchain(cc)


def build(function: ca.Function, use_compiler: bool | None = None) -> Build:
    """``function`` as generated C when a compiler is found (or ``use_compiler`` is True,
    which raises :class:`EngineError` without one), else on the virtual machine."""
    cc = _compiler(use_compiler)
    if cc is None:
        return Build(function, "casadi-vm")
    t0 = time.perf_counter()
    name = function.name()
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    with progress_bar(None, f"generating {name}", "s", delay=1.0):  # shown if it takes long
        gen.add(function)
        source = gen.dump()
    version = _compiler_version(cc)
    flags = compiler_flags(cc)
    key = "\0".join((source, _compiler_toolchain(cc)))  # the library is named by both
    digest = hashlib.sha256(key.encode()).hexdigest()[:20]
    folder = cache_dir()
    library = folder / f"{name}-{digest}.so"
    cached = library.is_file()
    if not cached:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder, prefix=".pfollow-build-") as tmp:
            src = Path(tmp) / f"{name}.c"
            src.write_text(source)
            out = Path(tmp) / "lib.so"
            with progress_bar(None, f"compiling {name} ({len(source) // 1000} kB of C)", "s"):
                proc = subprocess.run(
                    [cc, *flags, str(src), "-o", str(out), "-lm"], capture_output=True, text=True
                )
            if proc.returncode != 0:
                tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or [""]
                raise EngineError(f"compiling the generated code with {cc} failed: {tail[0]}")
            write_atomically(library, lambda f: f.write(out.read_bytes()))
        prune_now(keep=(library,))
    else:
        mark_used(library)
    loaded = ca.external(name, str(library))
    return Build(
        loaded,
        "c",
        compiler=version,
        flags=" ".join(flags) + (f" ({native_target(cc)})" if native_target(cc) else ""),
        build_time=time.perf_counter() - t0,
        cached=cached,
        library=str(library),
    )
