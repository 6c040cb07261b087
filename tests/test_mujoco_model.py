"""The robot as a MuJoCo model (pfollow.model.mujoco_model): MuJoCo's own inverse dynamics
against Pinocchio's rnea on random states of every shipped robot, locked joints and a payload
included; the mass and inertia bounds the RTR needs, below what the comparison sees."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import RTR_URDF

from pfollow import Robot
from pfollow.exceptions import UnsupportedRobot
from pfollow.model.mujoco_model import mujoco_configuration, mujoco_model

PANDA_LOCKED = {  # as configs/examples/panda_payload.yaml
    "panda_joint3": 0.0, "panda_joint5": 0.0, "panda_joint6": 1.8, "panda_joint7": 0.785,
    "panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02,
}  # fmt: skip
ROBOTS = {
    "rtr": lambda: Robot.from_urdf(RTR_URDF, "tool"),
    "ur5": lambda: Robot.from_example(
        "ur5", "tool0", {"wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708, "wrist_3_joint": 0.0}
    ),
    "ur5_6": lambda: Robot.from_example("ur5", "tool0"),
    "panda": lambda: Robot.from_example("panda", "panda_hand_tcp", PANDA_LOCKED),
    "ur5_payload": lambda: Robot.from_example("ur5", "tool0").with_payload(2.0, [0.0, 0.0, 0.05]),
}


@pytest.mark.parametrize("name", list(ROBOTS))
def test_inverse_dynamics_agrees_with_pinocchio(name):
    """mj_inverse = rnea (M a + C v + g, plus the joints' damping where the URDF has some) to
    1e-9 of the largest torque, on ten random states; gravity and joint order as Pinocchio's."""
    robot = ROBOTS[name]()
    m = mujoco_model(robot)
    assert (m.nv, m.njnt) == (robot.nv, robot.model.njoints - 1)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(7)
    model, data = robot.model, robot.model.createData()
    for _ in range(10):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
        d.qpos[:], d.qvel[:], d.qacc[:] = mujoco_configuration(robot, q), v, a
        mujoco.mj_inverse(m, d)
        expected = pin.rnea(model, data, q, v, a) + model.damping * v
        scale = max(1.0, np.abs(expected).max())
        np.testing.assert_allclose(d.qfrc_inverse, expected, rtol=0, atol=1e-9 * scale)


def test_the_bounds_are_what_the_rtr_needs_and_no_more():
    """The RTR's column is massless and its rods have I_xx = 0: MuJoCo refuses them unbounded;
    bounded, their masses are MASS_BOUND, far below the 1e-9 agreement above."""
    robot = ROBOTS["rtr"]()
    m = mujoco_model(robot)
    masses = np.asarray(m.body_mass[1:])
    assert masses.min() == pytest.approx(1e-9) and masses.max() > 1.0
    np.testing.assert_allclose(
        masses[masses > 1e-6], [i.mass for i in robot.model.inertias[1:] if i.mass > 1e-6]
    )


def test_a_joint_mujoco_cannot_take_is_refused():
    """A free-flyer or spherical joint has no hinge or slide: one error that names it."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.addFrame(pin.Frame("tool", 1, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    with pytest.raises(UnsupportedRobot, match="'ball' is a JointModelSpherical"):
        from pfollow.model import mujoco_model as mm

        mm._joint_kind(model, 1)
