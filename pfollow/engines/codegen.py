"""C code generation for CasADi functions, compiled once and cached by content.

The generated source is hashed with the compiler and its flags; the shared library lives in
the user's cache directory under that hash, so a change to pfollow, to the model or to the
configuration (all of which change the source) builds anew, and an unchanged run loads the
library it built before. Two runs building at once each write a private temporary file and
rename it into place (atomic on POSIX), so neither sees a half-written library.

Without a C compiler the function runs on CasADi's virtual machine: same results, slower.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ..exceptions import EngineError

CFLAGS = ("-O2", "-fPIC", "-shared", "-Wl,-Bsymbolic")
"""Flags for the generated code. ``-Wl,-Bsymbolic`` binds the library's own symbols first
(a generated name must never resolve to a libc export, see ../shared/FACTS.md)."""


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


def cache_dir() -> Path:
    """``$PFOLLOW_CACHE_DIR``, else ``$XDG_CACHE_HOME/pfollow``, else ``~/.cache/pfollow``."""
    env = os.environ.get("PFOLLOW_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "pfollow"


def find_compiler() -> str | None:
    """``$CC`` if set, else the first of cc, gcc, clang on the PATH; ``PFOLLOW_CC=none``
    forces the virtual machine."""
    if os.environ.get("PFOLLOW_CC", "").lower() == "none":
        return None
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and (path := shutil.which(name)):
            return path
    return None


def _compiler_version(cc: str) -> str:
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return cc
    first = out.stdout.splitlines()[0] if out.stdout else ""
    return f"{cc} ({first})" if first else cc


def build(function: ca.Function, use_compiler: bool | None = None) -> Build:
    """``function`` as generated C when a compiler is found (or ``use_compiler`` is True,
    which raises :class:`EngineError` without one), else on the virtual machine."""
    cc = find_compiler() if use_compiler is not False else None
    if cc is None:
        if use_compiler:
            raise EngineError("no C compiler found (cc, gcc or clang; or set $CC)")
        return Build(function, "casadi-vm")
    t0 = time.perf_counter()
    name = function.name()
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    gen.add(function)
    source = gen.dump()
    version = _compiler_version(cc)
    digest = hashlib.sha256("\0".join((source, version, *CFLAGS)).encode()).hexdigest()[:20]
    folder = cache_dir()
    library = folder / f"{name}-{digest}.so"
    cached = library.is_file()
    if not cached:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
            src = Path(tmp) / f"{name}.c"
            src.write_text(source)
            out = Path(tmp) / "lib.so"
            proc = subprocess.run(
                [cc, *CFLAGS, str(src), "-o", str(out), "-lm"], capture_output=True, text=True
            )
            if proc.returncode != 0:
                tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or [""]
                raise EngineError(f"compiling the generated code with {cc} failed: {tail[0]}")
            os.replace(out, library)
    loaded = ca.external(name, str(library))
    return Build(
        loaded,
        "c",
        compiler=version,
        flags=" ".join(CFLAGS),
        build_time=time.perf_counter() - t0,
        cached=cached,
        library=str(library),
    )
