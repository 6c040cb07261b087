"""The public API of pfollow, declared once: each name and the module that defines it.

pfollow/__init__.py loads them on first use from this file (``lazy_loader.attach_stub``), so
that ``import pfollow`` (and the command line's start-up) loads Pinocchio and CasADi only
when they are needed; type checkers and IDEs read the names from here."""

from .constants import (
    constant as constant,
)
from .control import AdaptiveController as AdaptiveController
from .control import ComputedTorque as ComputedTorque
from .control import ControlOutput as ControlOutput
from .control import DynamicController as DynamicController
from .control import KinematicController as KinematicController
from .control import KinematicReference as KinematicReference
from .control import PathFollowingController as PathFollowingController
from .control import PoseKinematicController as PoseKinematicController
from .control import RobustController as RobustController
from .exceptions import Diverged as Diverged
from .exceptions import FrameNotFound as FrameNotFound
from .exceptions import InvalidInertia as InvalidInertia
from .exceptions import InvalidParameter as InvalidParameter
from .exceptions import MeshNotFound as MeshNotFound
from .exceptions import MissingExtra as MissingExtra
from .exceptions import ModelError as ModelError
from .exceptions import NonFiniteState as NonFiniteState
from .exceptions import ParameterNotFound as ParameterNotFound
from .exceptions import PfollowError as PfollowError
from .exceptions import PfollowWarning as PfollowWarning
from .exceptions import ProjectionError as ProjectionError
from .exceptions import RobotNotFound as RobotNotFound
from .exceptions import SimulationError as SimulationError
from .exceptions import SingularConfiguration as SingularConfiguration
from .exceptions import UnsupportedRobot as UnsupportedRobot
from .io.config import ConfigError as ConfigError
from .io.config import ExperimentConfig as ExperimentConfig
from .io.config import load_config as load_config
from .io.display import show as show
from .io.experiment import Experiment as Experiment
from .io.experiment import ExperimentResult as ExperimentResult
from .io.experiment import build_experiment as build_experiment
from .io.experiment import excitation as excitation
from .io.identify import identify_recordings as identify_recordings
from .io.mcap_export import write_mcap as write_mcap
from .io.plotting import plot_recordings as plot_recordings
from .io.recording import OutputError as OutputError
from .io.recording import Recording as Recording
from .io.recording import RecordingError as RecordingError
from .io.recording import check_output_path as check_output_path
from .io.recording import load_recording as load_recording
from .io.recording import save_recording as save_recording
from .io.recording import seal_recording as seal_recording
from .model.consistent import identify_consistent as identify_consistent
from .model.disturbances import CoulombFriction as CoulombFriction
from .model.disturbances import Disturbance as Disturbance
from .model.disturbances import DisturbanceSum as DisturbanceSum
from .model.disturbances import SinusoidalTorque as SinusoidalTorque
from .model.disturbances import ViscousFriction as ViscousFriction
from .model.parametrization import BaseParametrization as BaseParametrization
from .model.parametrization import LogCholeskyParameters as LogCholeskyParameters
from .model.parametrization import PaperRTRParameters as PaperRTRParameters
from .model.parametrization import Parametrization as Parametrization
from .model.parametrization import StandardParameters as StandardParameters
from .model.plant import (
    Plant as Plant,
)
from .model.robot import Robot as Robot
from .model.robot import ToolKinematics as ToolKinematics
from .model.urdf_inertials import urdf_with_inertials as urdf_with_inertials
from .path.curves import Circle as Circle
from .path.curves import Curve as Curve
from .path.curves import Helix as Helix
from .path.curves import Line as Line
from .path.curves import ParallelTransport as ParallelTransport
from .path.curves import PathPoint as PathPoint
from .path.curves import Placed as Placed
from .path.curves import Spline as Spline
from .path.curves import project as project
from .path.kinematics import OrthogonalKinematics as OrthogonalKinematics
from .path.kinematics import PaperKinematics as PaperKinematics
from .path.kinematics import PathCoordinates as PathCoordinates
from .path.kinematics import PathKinematics as PathKinematics
from .path.kinematics import path_coordinates as path_coordinates
from .path.timing import ConstantSpeed as ConstantSpeed
from .path.timing import Polynomial as Polynomial
from .path.timing import Quintic as Quintic
from .path.timing import TimingLaw as TimingLaw
from .path.timing import TimingSample as TimingSample
from .path.timing import Trapezoidal as Trapezoidal
from .progress import set_progress as set_progress
from .simulation import SimulationResult as SimulationResult
from .simulation import Simulator as Simulator
from .simulation.lyapunov import lyapunov_v1 as lyapunov_v1
from .simulation.lyapunov import lyapunov_v2 as lyapunov_v2
from .simulation.lyapunov import lyapunov_v3 as lyapunov_v3
from .simulation.lyapunov import lyapunov_weighted as lyapunov_weighted
from .study.spec import load_sweep_file as load_sweep_file
from .study.sweep import (
    load_sweep as load_sweep,
)
from .study.sweep import run_sweep as run_sweep

__version__: str
__all__: list[str]
