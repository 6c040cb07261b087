"""ArmState: one Pinocchio pass serves the kinematic and the dynamic stage."""

import numpy as np
import pinocchio as pin
import pytest

from pfollow import Robot
from pfollow.state import ArmState

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def kinova() -> Robot:
    """Continuous joints: nq = 9, nv = 6."""
    return Robot.from_example("kinova", "j2s6s200_end_effector")


def _separately(robot, q, v):
    """p, J, dJ/dt and C from the calls made for each on a fresh Pinocchio data."""
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    p = pin.updateFramePlacement(model, data, fid).translation.copy()
    J = pin.getFrameJacobian(model, data, fid, LWA)[:3]
    Jdot = pin.getFrameJacobianTimeVariation(model, data, fid, LWA)[:3]
    C = pin.computeCoriolisMatrix(model, model.createData(), q, v)
    return p, J, Jdot, C


@pytest.mark.parametrize("name", ["rtr", "ur5", "kinova"])
def test_the_coriolis_pass_gives_the_tool_kinematics(name, request, rng):
    """computeCoriolisMatrix leaves oMi, J and dJ as computeJointJacobiansTimeVariation does,
    even on a data last used at another state (nothing stale is read)."""
    robot = request.getfixturevalue(name)
    for _ in range(5):
        q, v = pin.randomConfiguration(robot.model), rng.normal(size=robot.nv)
        # dirty the shared data at another state first
        pin.computeJointJacobiansTimeVariation(
            robot.model, robot.data, pin.randomConfiguration(robot.model), rng.normal(size=robot.nv)
        )
        pin.crba(robot.model, robot.data, pin.randomConfiguration(robot.model))
        state = ArmState(robot, q, v)
        p, J, Jdot = state.tool_kinematics_rows()
        p0, J0, Jdot0, C0 = _separately(robot, q, v)
        np.testing.assert_array_equal(p, p0)
        np.testing.assert_array_equal(J, J0)
        np.testing.assert_array_equal(Jdot, Jdot0)
        np.testing.assert_array_equal(state.coriolis_rows(), C0)
        assert np.abs(Jdot0).max() > 1e-3  # the check is not vacuous


def test_reference_torque_is_m_a_plus_c_vref_plus_g(ur5, rng):
    q, v = pin.randomConfiguration(ur5.model), rng.normal(size=6)
    v_ref, a_ref = rng.normal(size=6), rng.normal(size=6)
    model, data = ur5.model, ur5.model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    expected = (
        M @ a_ref
        + pin.computeCoriolisMatrix(model, data, q, v) @ v_ref
        + pin.computeGeneralizedGravity(model, data, q)
    )
    state = ArmState(ur5, q, v)
    tau = state.reference_torque_list(v_ref.tolist(), a_ref)
    np.testing.assert_allclose(tau, expected, atol=1e-10)
    # C(q, v) v_ref, not C(q, v_ref) v_ref: the two differ here
    naive = pin.rnea(model, data, q, v_ref, a_ref)
    assert np.abs(naive - expected).max() > 1e-2


def test_the_pass_runs_once_and_lazily(rtr, rng):
    state = ArmState(rtr, np.array([0.3, 0.1, 1.0]), rng.normal(size=3))
    assert state._C is None  # nothing computed until asked
    J = state.tool_kinematics_rows()[1]
    C = state.coriolis_rows()
    assert state.tool_kinematics_rows()[1] is J and state.coriolis_rows() is C
