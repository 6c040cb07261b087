"""pfollow: adaptive and robust following of 3-D paths by manipulators, on Pinocchio.

The method of "Adaptive and robust following of 3D paths by a holonomic manipulator":
the tool's position relative to a path by the orthogonal projection xi = (s, q2, q3), a
kinematic controller (eq. 27) and dynamic controllers: non-adaptive (eq. 32), adaptive
(eqs. 36-37) and robust (eq. 49).
"""

from .config import ConfigError, ExperimentConfig, load_config
from .controllers import (
    AdaptiveController,
    ComputedTorque,
    ControlOutput,
    DynamicController,
    KinematicController,
    KinematicReference,
    PathFollowingController,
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
    FrameNotFound,
    InvalidInertia,
    InvalidParameter,
    ModelError,
    NonFiniteState,
    ParameterNotFound,
    PfollowError,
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
from .recording import Recording, RecordingError, load_recording, save_recording
from .robot import Robot, ToolKinematics
from .simulation import SimulationResult, Simulator
from .state import ArmState
from .timing import ConstantSpeed, Polynomial, Quintic, TimingLaw, TimingSample, Trapezoidal

__version__ = "0.1.0"

__all__ = [
    "AdaptiveController",
    "ArmState",
    "Circle",
    "ComputedTorque",
    "ConfigError",
    "ConstantSpeed",
    "ControlOutput",
    "CoulombFriction",
    "Curve",
    "Disturbance",
    "DisturbanceSum",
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
    "ModelError",
    "NonFiniteState",
    "OrthogonalKinematics",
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
    "Placed",
    "Plant",
    "Polynomial",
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
    "load_config",
    "load_recording",
    "lyapunov_v1",
    "lyapunov_v2",
    "lyapunov_v3",
    "path_coordinates",
    "project",
    "save_recording",
]
