"""What the engines ask of what they run (pfollow.engines.protocols): every registered timing law
and dynamic law, each kind of kinematic stage, the cascade, the plant, MuJoCo's physics and a
drive are instances of their protocol, and an object short of one member is not (so the check
can fail). mypy checks the engines' use of the protocols statically (LoopSettings is typed by
them); this checks the implementations at run time, where a kind is built from a config."""

import numpy as np
import pytest
from conftest import ROOT
from test_contracts import EXAMPLES, _build

from pfollow import Helix, KinematicController, Polynomial
from pfollow.control.trajectory import JointTrajectoryController
from pfollow.engines.protocols import (
    ControllerProtocol,
    DriveProtocol,
    DynamicLawProtocol,
    GovernedTimingProtocol,
    KinematicStageProtocol,
    PhysicsProtocol,
    PlantProtocol,
    TimingLawProtocol,
)
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.model.fourier_trajectory import FourierTrajectory


@pytest.mark.parametrize("name", sorted(EXAMPLES["timing"]))
def test_every_timing_law(name):
    law = _build("timing", name)
    assert isinstance(law, TimingLawProtocol)
    assert isinstance(law, GovernedTimingProtocol) == (name == "governed")


@pytest.mark.parametrize("name", sorted(EXAMPLES["controller.dynamic"]))
def test_every_dynamic_law(name, rtr):
    assert isinstance(_build("controller.dynamic", name, rtr), DynamicLawProtocol)


def test_every_kind_of_kinematic_stage(rtr):
    trajectory = FourierTrajectory.at_rest(4.0, [0.3, 0.2, 1.2], np.zeros((3, 3)), np.zeros((3, 3)))
    stages = [
        KinematicController(rtr, Helix(), Polynomial([0, 0.1]), Kp=1.0),
        JointTrajectoryController(rtr, trajectory),
    ]
    path = ROOT / "configs" / "examples" / "ur5_pose_payload.yaml"
    stages.append(build_experiment(load_config(path), path.parent).controller.kinematic)
    assert [type(s).__name__ for s in stages] == [
        "KinematicController", "JointTrajectoryController", "PoseKinematicController"
    ]  # fmt: skip
    for stage in stages:
        assert isinstance(stage, KinematicStageProtocol), type(stage)


def test_the_cascade_the_plant_its_physics_and_drive():
    path = ROOT / "configs" / "examples" / "ur5_payload_real_drive.yaml"
    experiment = build_experiment(load_config(path), path.parent)
    plant = experiment.plant
    assert isinstance(experiment.controller, ControllerProtocol)
    assert isinstance(plant, PlantProtocol)
    assert isinstance(plant.physics, PhysicsProtocol) and isinstance(plant.drive, DriveProtocol)


def test_an_object_short_of_a_member_is_not_an_instance(rtr):
    class NoStepper:
        pass

    law = _build("controller.dynamic", "non_adaptive", rtr)

    class NoSymbolic:  # a dynamic law's attributes without its symbolic()
        model, estimate_names, n_states = law.model, law.estimate_names, law.n_states

    assert not isinstance(NoStepper(), PhysicsProtocol)
    assert not isinstance(NoSymbolic(), DynamicLawProtocol)
    assert not isinstance(_build("timing", "trapezoidal"), GovernedTimingProtocol)
