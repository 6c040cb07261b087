"""The closed loop in time: the simulator and its result (:mod:`.simulator`), the recorded
series (:mod:`.series`), the per-joint events (:mod:`.events`) and the damping's stability
bound (:mod:`.stability`). The engines that compute a run are :mod:`pfollow.engines`.

The package's names load on first use (``lazy_loader``, as the top-level package's): the
engines read the declarations of :mod:`.series` and :mod:`.events`, and the simulator imports
the engines, so importing a declaration must not import the simulator."""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "simulator": [
            "CONTROL_MODES", "ENGINES", "INTEGRATORS", "MAX_STEPS", "RunPlan",
            "SimulationResult", "Simulator", "memory_budget",
        ],
    },
)  # fmt: skip
