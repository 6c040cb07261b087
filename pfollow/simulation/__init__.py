"""The closed loop in time: the simulator and its result (:mod:`.simulator`), the recorded
series (:mod:`.series`), the per-joint events (:mod:`.events`) and the damping's stability
bound (:mod:`.stability`). The engines that compute a run are :mod:`pfollow.engines`."""

from .simulator import (
    CONTROL_MODES,
    ENGINES,
    INTEGRATORS,
    MAX_STEPS,
    RunPlan,
    SimulationResult,
    Simulator,
    memory_budget,
)

__all__ = [
    "CONTROL_MODES",
    "ENGINES",
    "INTEGRATORS",
    "MAX_STEPS",
    "RunPlan",
    "SimulationResult",
    "Simulator",
    "memory_budget",
]
