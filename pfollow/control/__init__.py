"""Controllers: the kinematic stage (eq. 27) and the dynamic stages (eqs. 32, 36-37, 49)."""

from .adaptive import AdaptiveController
from .base import ControlOutput, DynamicController
from .composite import CompositeAdaptiveController
from .computed_torque import ComputedTorque
from .kinematic import KinematicController, KinematicReference
from .path_following import PathFollowingController
from .pose import PoseKinematicController
from .robust import RobustController

__all__ = [
    "AdaptiveController",
    "CompositeAdaptiveController",
    "ComputedTorque",
    "ControlOutput",
    "DynamicController",
    "KinematicController",
    "KinematicReference",
    "PathFollowingController",
    "PoseKinematicController",
    "RobustController",
]
