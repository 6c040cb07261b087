"""The closed loop in time: the simulator and its result (:mod:`.simulator`), and the
excitation of a run's unknowns (:mod:`.excitation`). The engines that compute a run, and the
declarations they read (the recorded series, the joint events, the damping's stability bound:
:mod:`pfollow.engines.series`, :mod:`~pfollow.engines.events`,
:mod:`~pfollow.engines.stability`, also importable from here by their old names), are
:mod:`pfollow.engines`, below.

The package's names load on first use (``lazy_loader``, as the top-level package's): start-up
of the command line does not import the simulator."""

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
