"""The 6-D task: path coordinates plus the tool orientation, for a 6-joint arm (the UR5)."""

import numpy as np
import pinocchio as pin
import pytest
from finite_difference import derivative

from pfollow import (
    ComputedTorque,
    Helix,
    InvalidParameter,
    KinematicController,
    PathFollowingController,
    Plant,
    Robot,
    Simulator,
    project,
)
from pfollow.control.pose import PoseKinematicController
from pfollow.path.timing import ConstantSpeed

Q0 = np.array([-0.2294, -1.0603, 1.9097, -1.5708, -1.5708, 0.0])
HELIX = Helix(0.45, 0.2)
KD = [20.0, 20.0, 10.0, 1.0, 1.0, 0.2]


def _controller(ur5, mode, Kp=1.0):
    return PoseKinematicController(
        ur5, HELIX, ConstantSpeed(0.05), Kp=Kp, orientation=mode, rotation=[2.35, -0.05, 2.9]
    )


def _chi(ur5, ctl, q, s_hint):
    """The task coordinates, computed directly: (s, q2, q3, log3(R_d^T R))."""
    p, R, _ = ur5.tool_pose(q)
    s = project(HELIX, p, s_hint)
    pt = HELIX.frame(s)
    rho = pt.rotation.T @ (p - pt.position)
    R_d = ctl.R_c if ctl.orientation == "constant" else pt.rotation @ ctl.R_c
    return np.r_[s, rho[1], rho[2], pin.log3(R_d.T @ R)]


@pytest.mark.parametrize("mode", ["path_frame", "constant"])
def test_task_jacobian_is_the_rate_of_the_task_coordinates(ur5, rng, mode):
    ctl = _controller(ur5, mode)
    for _ in range(5):
        q = Q0 + rng.normal(scale=0.05, size=6)
        v = rng.normal(size=6)
        ref = ctl.reference(0.3, q, v, 0.07)
        fd = derivative(lambda h: _chi(ur5, ctl, ur5.integrate(q, h * v), 0.07), 0.0, 1e-5)
        np.testing.assert_allclose(ref.task_jacobian @ v, fd, atol=1e-9)
        np.testing.assert_allclose(ref.orientation_error, _chi(ur5, ctl, q, 0.07)[3:], atol=1e-12)


def test_task_error_decays_exponentially(ur5):
    """From e_dot = 0 with the exact model, e_chi(t) = exp(-Kp t) e_chi(0), orientation included."""
    Kp = np.array([0.5, 1.0, 1.5, 0.8, 1.2, 2.0])
    ctl = _controller(ur5, "path_frame", Kp)
    v0 = ctl.reference(0.0, Q0, np.zeros(6), 0.0).theta_dot_ref
    sim = Simulator(Plant(ur5), PathFollowingController(ctl, ComputedTorque(ur5, Kd=KD)), 2e-3)
    res = sim.run(Q0, 2.0, v0=v0, record_every=5)
    assert res.ok, res.message
    e = np.hstack((res.e_xi, res.orientation_error))
    assert np.abs(e[0, 3:]).max() > 0.02  # a genuine initial orientation error
    np.testing.assert_allclose(e, e[0] * np.exp(-np.outer(res.t, Kp)), atol=2e-6)


def test_theta_ddot_ref_along_a_simulated_trajectory(ur5):
    ctl = _controller(ur5, "path_frame")
    dt = 2e-4  # the wrist's transient is fast (M/Kd ~ 0.09 s): difference the run finely
    sim = Simulator(Plant(ur5), PathFollowingController(ctl, ComputedTorque(ur5, Kd=KD)), dt)
    res = sim.run(Q0, 0.1, v0=[0.05, -0.02, 0.03, 0.1, -0.1, 0.05])
    refs = [
        ctl.reference(t, q, v, s) for t, q, v, s in zip(res.t, res.q, res.v, res.s, strict=True)
    ]
    tdr = np.array([r.theta_dot_ref for r in refs])
    tddr = np.array([r.theta_ddot_ref for r in refs])
    fd = (tdr[2:] - tdr[:-2]) / (2 * dt)
    np.testing.assert_allclose(fd, tddr[1:-1], atol=1e-3 * np.abs(tddr).max() + 1e-5)


def test_the_joint_count_against_the_task(ur5):
    """6 joints on a position path are redundant (the default null space); 3 joints are too
    few for the 6-D task, and the error names the orientation key."""

    assert KinematicController(ur5, HELIX, ConstantSpeed(0.05)).null_space is not None
    lock = {"wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708, "wrist_3_joint": 0.0}
    reduced = Robot.from_example("ur5", "tool0", locked_joints=lock)
    assert KinematicController(reduced, HELIX, ConstantSpeed(0.05)).null_space is None
    with pytest.raises(InvalidParameter, match="it needs at least 6") as e:
        PoseKinematicController(reduced, HELIX, ConstantSpeed(0.05))
    assert e.value.names == ("orientation",)  # the config names controller.kinematic.orientation
    with pytest.raises(InvalidParameter, match="^orientation: "):
        PoseKinematicController(ur5, HELIX, ConstantSpeed(0.05), orientation="free")
