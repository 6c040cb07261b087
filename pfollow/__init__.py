"""pfollow: adaptive and robust following of 3-D paths by manipulators, on Pinocchio.

The method of "Adaptive and robust following of 3D paths by a holonomic manipulator":
the tool's position relative to a path by the orthogonal projection xi = (s, q2, q3), a
kinematic controller (eq. 27) and dynamic controllers: non-adaptive (eq. 32), adaptive
(eqs. 36-37) and robust (eq. 49).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the names below, for type checkers and IDEs
    from .config import ConfigError, ExperimentConfig, load_config
    from .controllers import (
        AdaptiveController,
        ComputedTorque,
        ControlOutput,
        DynamicController,
        KinematicController,
        KinematicReference,
        PathFollowingController,
        PoseKinematicController,
        RobustController,
    )
    from .curves import (
        Circle,
        Curve,
        Helix,
        Line,
        ParallelTransport,
        PathPoint,
        Placed,
        Spline,
        project,
    )
    from .disturbances import (
        CoulombFriction,
        Disturbance,
        DisturbanceSum,
        SinusoidalTorque,
        ViscousFriction,
    )
    from .exceptions import (
        Diverged,
        FrameNotFound,
        InvalidInertia,
        InvalidParameter,
        MeshNotFound,
        ModelError,
        NonFiniteState,
        ParameterNotFound,
        PfollowError,
        PfollowWarning,
        ProjectionError,
        RobotNotFound,
        SimulationError,
        SingularConfiguration,
        UnsupportedRobot,
    )
    from .experiment import Experiment, build_experiment
    from .lyapunov import lyapunov_v1, lyapunov_v2, lyapunov_v3
    from .parametrization import PaperRTRParameters, Parametrization, StandardParameters
    from .path_kinematics import (
        OrthogonalKinematics,
        PaperKinematics,
        PathCoordinates,
        PathKinematics,
        path_coordinates,
    )
    from .plant import Plant
    from .recording import (
        OutputError,
        Recording,
        RecordingError,
        check_output_path,
        load_recording,
        save_recording,
    )
    from .robot import Robot, ToolKinematics
    from .simulation import SimulationResult, Simulator
    from .timing import ConstantSpeed, Polynomial, Quintic, TimingLaw, TimingSample, Trapezoidal

__version__ = "0.1.0"

_EXPORTS = {
    "ConfigError": ".config",
    "ExperimentConfig": ".config",
    "load_config": ".config",
    "AdaptiveController": ".controllers",
    "ComputedTorque": ".controllers",
    "ControlOutput": ".controllers",
    "DynamicController": ".controllers",
    "KinematicController": ".controllers",
    "KinematicReference": ".controllers",
    "PathFollowingController": ".controllers",
    "PoseKinematicController": ".controllers",
    "RobustController": ".controllers",
    "Circle": ".curves",
    "Curve": ".curves",
    "Helix": ".curves",
    "Line": ".curves",
    "ParallelTransport": ".curves",
    "PathPoint": ".curves",
    "Placed": ".curves",
    "Spline": ".curves",
    "project": ".curves",
    "CoulombFriction": ".disturbances",
    "Disturbance": ".disturbances",
    "DisturbanceSum": ".disturbances",
    "SinusoidalTorque": ".disturbances",
    "ViscousFriction": ".disturbances",
    "FrameNotFound": ".exceptions",
    "InvalidInertia": ".exceptions",
    "InvalidParameter": ".exceptions",
    "MeshNotFound": ".exceptions",
    "ModelError": ".exceptions",
    "PfollowWarning": ".exceptions",
    "Diverged": ".exceptions",
    "NonFiniteState": ".exceptions",
    "ParameterNotFound": ".exceptions",
    "PfollowError": ".exceptions",
    "ProjectionError": ".exceptions",
    "RobotNotFound": ".exceptions",
    "SimulationError": ".exceptions",
    "SingularConfiguration": ".exceptions",
    "UnsupportedRobot": ".exceptions",
    "Experiment": ".experiment",
    "build_experiment": ".experiment",
    "lyapunov_v1": ".lyapunov",
    "lyapunov_v2": ".lyapunov",
    "lyapunov_v3": ".lyapunov",
    "PaperRTRParameters": ".parametrization",
    "Parametrization": ".parametrization",
    "StandardParameters": ".parametrization",
    "OrthogonalKinematics": ".path_kinematics",
    "PaperKinematics": ".path_kinematics",
    "PathCoordinates": ".path_kinematics",
    "PathKinematics": ".path_kinematics",
    "path_coordinates": ".path_kinematics",
    "Plant": ".plant",
    "OutputError": ".recording",
    "Recording": ".recording",
    "check_output_path": ".recording",
    "RecordingError": ".recording",
    "load_recording": ".recording",
    "save_recording": ".recording",
    "Robot": ".robot",
    "ToolKinematics": ".robot",
    "SimulationResult": ".simulation",
    "Simulator": ".simulation",
    "ConstantSpeed": ".timing",
    "Polynomial": ".timing",
    "Quintic": ".timing",
    "TimingLaw": ".timing",
    "TimingSample": ".timing",
    "Trapezoidal": ".timing",
}
"""Each public name and the module that defines it. They are imported on first use, so that
``import pfollow`` (and the command line's start-up, which Ctrl-C may interrupt) loads
Pinocchio and CasADi only when they are needed."""


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'pfollow' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "AdaptiveController",
    "Circle",
    "ComputedTorque",
    "ConfigError",
    "ConstantSpeed",
    "ControlOutput",
    "CoulombFriction",
    "Curve",
    "Disturbance",
    "DisturbanceSum",
    "Diverged",
    "DynamicController",
    "Experiment",
    "ExperimentConfig",
    "FrameNotFound",
    "Helix",
    "InvalidInertia",
    "InvalidParameter",
    "KinematicController",
    "KinematicReference",
    "Line",
    "MeshNotFound",
    "ModelError",
    "NonFiniteState",
    "OrthogonalKinematics",
    "OutputError",
    "PaperKinematics",
    "PaperRTRParameters",
    "ParallelTransport",
    "ParameterNotFound",
    "Parametrization",
    "PathCoordinates",
    "PathFollowingController",
    "PathKinematics",
    "PathPoint",
    "PfollowError",
    "PfollowWarning",
    "Placed",
    "Plant",
    "Polynomial",
    "PoseKinematicController",
    "ProjectionError",
    "Quintic",
    "Recording",
    "RecordingError",
    "Robot",
    "RobotNotFound",
    "RobustController",
    "SimulationError",
    "SimulationResult",
    "Simulator",
    "SingularConfiguration",
    "SinusoidalTorque",
    "Spline",
    "StandardParameters",
    "TimingLaw",
    "TimingSample",
    "ToolKinematics",
    "Trapezoidal",
    "UnsupportedRobot",
    "ViscousFriction",
    "__version__",
    "build_experiment",
    "check_output_path",
    "load_config",
    "load_recording",
    "lyapunov_v1",
    "lyapunov_v2",
    "lyapunov_v3",
    "path_coordinates",
    "project",
    "save_recording",
]
