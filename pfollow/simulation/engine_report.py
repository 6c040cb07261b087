"""How a run was computed: the engine's report, one typed record that the result carries and
the recording saves whole (every field an HDF5 attribute, docs/recording.md)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["EngineReport"]


@dataclass(frozen=True)
class EngineReport:
    """The engine that ran a simulation and what building it cost."""

    name: str = "pinocchio"
    """``pinocchio`` (step by step) or ``compiled`` (the whole loop as generated code)."""
    backend: str = ""
    """How the stage functions, or the compiled loop, ran: ``c`` or ``casadi-vm``."""
    compiler: str = ""
    """The C compiler used (empty on CasADi's VM)."""
    flags: str = ""
    """Its flags."""
    build_time: float = 0.0
    """Seconds spent generating and compiling (or loading from the cache) [s]."""
    cached: bool = False
    """Whether every build came from the cache."""
    symbolic_time: float = 0.0
    """Seconds tracing the symbolic step and checking its model (compiled engine; 0 when
    not traced) [s]."""
    traced: bool = True
    """Whether the run traced its step (compiled engine): False when the trace's results and
    the built code came from the engine cache (:mod:`pfollow.engines.engine_cache`)."""
    model_mismatch: float = 0.0
    """The largest relative difference of the symbolic model from Pinocchio in the check
    before the run (compiled engine)."""
    handovers: int = 0
    """Steps the native code handed to the Pinocchio engine (a projection it could not
    converge; compiled engine)."""
    fallback: str = ""
    """Why ``engine: auto`` chose the pinocchio engine (empty when it did not fall back)."""
