"""pfollow: adaptive and robust following of 3-D paths by manipulators, on Pinocchio.

The method of "Adaptive and robust following of 3D paths by a holonomic manipulator":
the tool's position relative to a path by the orthogonal projection xi = (s, q2, q3), a
kinematic controller (eq. 27) and dynamic controllers: non-adaptive (eq. 32), adaptive
(eqs. 36-37) and robust (eq. 49).

Layers, each a subpackage: ``model`` (the arm on Pinocchio, the plant, disturbances,
parametrisations), ``path`` (curves and their frames, timing laws, path coordinates),
``control`` (the kinematic and dynamic stages), ``engines`` (how the stages' expressions
run: on Pinocchio's numbers or as one compiled loop), ``simulation`` (the simulator, its
recorded series, events and stability bound), ``io`` (configuration, recordings, figures,
the viewer, the command line) and ``study`` (sweeps and tuning of many runs on Dask). The
names below are re-exported from them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the names below, for type checkers and IDEs
    from .constants import constant
    from .control import (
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
    from .control.lyapunov import lyapunov_v1, lyapunov_v2, lyapunov_v3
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
    from .io.config import ConfigError, ExperimentConfig, load_config
    from .io.experiment import Experiment, build_experiment
    from .io.recording import (
        OutputError,
        Recording,
        RecordingError,
        check_output_path,
        load_recording,
        save_recording,
    )
    from .model.disturbances import (
        CoulombFriction,
        Disturbance,
        DisturbanceSum,
        SinusoidalTorque,
        ViscousFriction,
    )
    from .model.parametrization import (
        BaseParametrization,
        LogCholeskyParameters,
        PaperRTRParameters,
        Parametrization,
        StandardParameters,
    )
    from .model.plant import Plant
    from .model.robot import Robot, ToolKinematics
    from .path.curves import (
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
    from .path.kinematics import (
        OrthogonalKinematics,
        PaperKinematics,
        PathCoordinates,
        PathKinematics,
        path_coordinates,
    )
    from .path.timing import (
        ConstantSpeed,
        Polynomial,
        Quintic,
        TimingLaw,
        TimingSample,
        Trapezoidal,
    )
    from .simulation.excitation import excitation
    from .simulation.simulator import SimulationResult, Simulator
    from .study.sweep import load_sweep

__version__ = "0.1.0"

_EXPORTS = {
    "excitation": ".simulation.excitation",
    "constant": ".constants",
    "ConfigError": ".io.config",
    "ExperimentConfig": ".io.config",
    "load_config": ".io.config",
    "AdaptiveController": ".control",
    "ComputedTorque": ".control",
    "ControlOutput": ".control",
    "DynamicController": ".control",
    "KinematicController": ".control",
    "KinematicReference": ".control",
    "PathFollowingController": ".control",
    "PoseKinematicController": ".control",
    "RobustController": ".control",
    "Circle": ".path.curves",
    "Curve": ".path.curves",
    "Helix": ".path.curves",
    "Line": ".path.curves",
    "ParallelTransport": ".path.curves",
    "PathPoint": ".path.curves",
    "Placed": ".path.curves",
    "Spline": ".path.curves",
    "project": ".path.curves",
    "CoulombFriction": ".model.disturbances",
    "Disturbance": ".model.disturbances",
    "DisturbanceSum": ".model.disturbances",
    "SinusoidalTorque": ".model.disturbances",
    "ViscousFriction": ".model.disturbances",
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
    "Experiment": ".io.experiment",
    "build_experiment": ".io.experiment",
    "lyapunov_v1": ".control.lyapunov",
    "lyapunov_v2": ".control.lyapunov",
    "lyapunov_v3": ".control.lyapunov",
    "PaperRTRParameters": ".model.parametrization",
    "BaseParametrization": ".model.parametrization",
    "LogCholeskyParameters": ".model.parametrization",
    "Parametrization": ".model.parametrization",
    "StandardParameters": ".model.parametrization",
    "OrthogonalKinematics": ".path.kinematics",
    "PaperKinematics": ".path.kinematics",
    "PathCoordinates": ".path.kinematics",
    "PathKinematics": ".path.kinematics",
    "path_coordinates": ".path.kinematics",
    "Plant": ".model.plant",
    "OutputError": ".io.recording",
    "Recording": ".io.recording",
    "check_output_path": ".io.recording",
    "RecordingError": ".io.recording",
    "load_recording": ".io.recording",
    "save_recording": ".io.recording",
    "load_sweep": ".study.sweep",
    "Robot": ".model.robot",
    "ToolKinematics": ".model.robot",
    "SimulationResult": ".simulation",
    "Simulator": ".simulation",
    "ConstantSpeed": ".path.timing",
    "Polynomial": ".path.timing",
    "Quintic": ".path.timing",
    "TimingLaw": ".path.timing",
    "TimingSample": ".path.timing",
    "Trapezoidal": ".path.timing",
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
    "BaseParametrization",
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
    "LogCholeskyParameters",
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
    "constant",
    "excitation",
    "load_config",
    "load_recording",
    "load_sweep",
    "lyapunov_v1",
    "lyapunov_v2",
    "lyapunov_v3",
    "path_coordinates",
    "project",
    "save_recording",
]
