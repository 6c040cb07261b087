"""Robot: Pinocchio's model of urdf/rtr.urdf against the paper's closed form (eqs. 56-59)."""

import os
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import rtr_closed_form as cf
from conftest import RTR_URDF, random_rtr_state
from finite_difference import derivative

from pfollow import (
    FrameNotFound,
    InvalidInertia,
    ModelError,
    Robot,
    RobotNotFound,
)


def test_rtr_matches_closed_form(rtr, rng):
    for _ in range(20):
        q, v = random_rtr_state(rng)
        np.testing.assert_allclose(rtr.mass_matrix(q), cf.mass_matrix(q), atol=1e-9)
        np.testing.assert_allclose(rtr.coriolis_matrix(q, v), cf.coriolis_matrix(q, v), atol=1e-9)
        np.testing.assert_allclose(rtr.gravity_torque(q), cf.gravity(q), atol=1e-9)
        np.testing.assert_allclose(rtr.tool_position(q), cf.position(q), atol=1e-9)
        np.testing.assert_allclose(
            rtr.jacobian_position_world_aligned(q), cf.jacobian(q), atol=1e-9
        )


def test_paper_m23_has_a_stray_factor_l2(rtr):
    """The printed M23 = m3 l2 l3 cos(q3)/2 is not what the rods' kinetic energy gives."""
    q = np.array([0.0, 0.0, 0.3])
    printed = 0.5 * cf.M3 * cf.L2 * cf.L3 * np.cos(q[2])
    assert abs(rtr.mass_matrix(q)[1, 2] - printed) > 0.1 * printed
    assert rtr.mass_matrix(q)[1, 2] == pytest.approx(0.5 * cf.M3 * cf.L3 * np.cos(q[2]), rel=1e-12)


def test_tool_kinematics_one_pass(rtr, rng):
    q, v = random_rtr_state(rng)
    kin = rtr.tool_kinematics(q, v)
    np.testing.assert_allclose(kin.position, cf.position(q), atol=1e-12)
    np.testing.assert_allclose(kin.jacobian, cf.jacobian(q), atol=1e-12)
    dJ = derivative(lambda h: cf.jacobian(q + h * v), 0.0, 1e-4)
    np.testing.assert_allclose(kin.jacobian_dot, dJ, atol=1e-9)


def test_mdot_minus_2c_is_skew(rtr, rng):
    for _ in range(10):
        q, v = random_rtr_state(rng)
        Mdot = derivative(lambda h: rtr.mass_matrix(q + h * v), 0.0, 1e-4)
        C = rtr.coriolis_matrix(q, v)
        S = Mdot - 2 * C
        np.testing.assert_allclose(S + S.T, 0.0, atol=1e-8)
        np.testing.assert_allclose(Mdot, C + C.T, atol=1e-8)


def test_slotine_li_regressor_identity(rtr, rng):
    pi = rtr.standard_parameters
    for _ in range(20):
        q, v = random_rtr_state(rng)
        vr, ar = rng.normal(size=3), rng.normal(size=3)
        Y = rtr.regressor(q, v, vr, ar)
        assert Y.shape == (3, rtr.n_parameters)
        expected = rtr.mass_matrix(q) @ ar + rtr.coriolis_matrix(q, v) @ vr + rtr.gravity_torque(q)
        np.testing.assert_allclose(Y @ pi, expected, atol=1e-10)
        np.testing.assert_allclose(rtr.reference_torque(q, v, vr, ar), expected, atol=1e-10)


def test_regressor_symmetry_in_velocities(rtr, rng):
    """C(q, x) y = C(q, y) x: swapping v and v_ref leaves Y unchanged (Christoffel C)."""
    for _ in range(10):
        q, v = random_rtr_state(rng)
        vr, ar = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(
            rtr.regressor(q, v, vr, ar), rtr.regressor(q, vr, v, ar), atol=1e-10
        )


def test_pinocchio_regressor_with_vref_is_not_slotine_li(rtr, rng):
    """computeJointTorqueRegressor(q, v_ref, a_ref) gives C(q, v_ref) v_ref: wrong here."""
    q, v = random_rtr_state(rng)
    vr, ar = rng.normal(size=3), rng.normal(size=3)
    naive = (
        pin.computeJointTorqueRegressor(rtr.model, rtr.data, q, vr, ar) @ rtr.standard_parameters
    )
    assert np.abs(naive - rtr.reference_torque(q, v, vr, ar)).max() > 1e-3


def test_standard_parameters_of_rods(rtr):
    names = rtr.parameter_names
    pi = dict(zip(names, rtr.standard_parameters, strict=True))
    assert pi["link3.m"] == 20 and pi["link3.mc_x"] == pytest.approx(10.0)
    assert pi["link3.I_zz"] == pytest.approx(20 * 1.0**2 / 3)  # about the joint axis end
    assert pi["link2.I_zz"] == pytest.approx(20 * 0.9**2 / 3)
    assert pi["link1.m"] == 0.0


def test_payload_adds_to_last_body(rtr):
    heavy = rtr.with_payload(5.0)
    pi0, pi1 = rtr.standard_parameters, heavy.standard_parameters
    names = rtr.parameter_names
    assert pi1[names.index("link3.m")] == pytest.approx(25.0)
    assert pi1[names.index("link3.mc_x")] == pytest.approx(10.0 + 5.0 * 1.0)
    assert np.allclose(pi0[:20], pi1[:20])
    q = np.array([0.2, 0.1, 0.4])
    assert heavy.gravity_torque(q)[2] == pytest.approx((10.0 + 5.0) * 9.81 * np.cos(0.4))


def test_with_parameters_roundtrip(rtr):
    again = rtr.with_parameters(rtr.standard_parameters)
    q = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(again.mass_matrix(q), rtr.mass_matrix(q), atol=1e-12)
    np.testing.assert_allclose(again.standard_parameters, rtr.standard_parameters, atol=1e-12)


def _urdf_with(tmp_path, **repl):
    text = RTR_URDF.read_text()
    for old, new in repl.items():
        text = text.replace(old.replace("_", " "), new)
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    return path


def test_unknown_frame_lists_frames():
    with pytest.raises(FrameNotFound) as err:
        Robot.from_urdf(RTR_URDF, "gripper")
    assert "'tool'" in str(err.value) and "'link3'" in str(err.value)


def test_an_absurd_mass_is_named_not_called_singular(tmp_path):
    text = RTR_URDF.read_text().replace('<mass value="20"/>', '<mass value="1e300"/>', 1)
    (tmp_path / "heavy.urdf").write_text(text)
    with pytest.raises(InvalidInertia, match="mass 1e[+]300 kg .* beyond what pfollow simulates"):
        Robot.from_urdf(tmp_path / "heavy.urdf", "tool")


def test_negative_mass_is_rejected(tmp_path):
    text = RTR_URDF.read_text().replace('<mass value="20"/>', '<mass value="-20"/>', 1)
    (tmp_path / "neg.urdf").write_text(text)
    with pytest.raises(InvalidInertia, match="negative"):
        Robot.from_urdf(tmp_path / "neg.urdf", "tool")


def test_triangle_inequality_is_checked(tmp_path):
    text = RTR_URDF.read_text().replace(
        'ixx="0" ixy="0" ixz="0" iyy="1.35" iyz="0" izz="1.35"',
        'ixx="5" ixy="0" ixz="0" iyy="1.35" iyz="0" izz="1.35"',
    )
    (tmp_path / "tri.urdf").write_text(text)
    with pytest.raises(InvalidInertia, match="triangle"):
        Robot.from_urdf(tmp_path / "tri.urdf", "tool")


def test_non_psd_inertia_is_rejected(tmp_path):
    text = RTR_URDF.read_text().replace(
        'iyy="1.35" iyz="0" izz="1.35"', 'iyy="-1.35" iyz="0" izz="1.35"'
    )
    (tmp_path / "psd.urdf").write_text(text)
    with pytest.raises(InvalidInertia, match="positive semi-definite"):
        Robot.from_urdf(tmp_path / "psd.urdf", "tool")


def test_nan_inertia_is_rejected(tmp_path):
    text = RTR_URDF.read_text().replace('<mass value="20"/>', '<mass value="nan"/>', 1)
    (tmp_path / "nan.urdf").write_text(text)
    with pytest.raises(ModelError):
        Robot.from_urdf(tmp_path / "nan.urdf", "tool")


def test_malformed_and_missing_urdf(tmp_path):
    (tmp_path / "broken.urdf").write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="broken.urdf"):
        Robot.from_urdf(tmp_path / "broken.urdf", "tool")
    with pytest.raises(RobotNotFound):
        Robot.from_urdf(tmp_path / "nowhere.urdf", "tool")


def test_a_redundant_arm_loads():
    """9 joints (7 arm joints and 2 fingers): how many a task needs, the stage says."""
    assert Robot.from_example("panda", "panda_hand_tcp").nv == 9


def test_unknown_example_lists_robots():
    with pytest.raises(RobotNotFound, match="ur5"):
        Robot.from_example("no_such_arm", "tool")


def test_another_three_joint_urdf_arm():
    """example-robot-data's finger_edu (3 revolute joints) loads and obeys the identities."""
    robot = Robot.from_example("finger_edu", "finger_tip_link")
    rng = np.random.default_rng(1)
    q, v = rng.uniform(-1, 1, 3), rng.normal(size=3)
    vr, ar = rng.normal(size=3), rng.normal(size=3)
    expected = (
        robot.mass_matrix(q) @ ar + robot.coriolis_matrix(q, v) @ vr + robot.gravity_torque(q)
    )
    np.testing.assert_allclose(
        robot.regressor(q, v, vr, ar) @ robot.standard_parameters, expected, atol=1e-10
    )
    Jfd = derivative(lambda h: robot.tool_position(q + h * v), 0.0, 1e-4)
    np.testing.assert_allclose(robot.jacobian_position_world_aligned(q) @ v, Jfd, atol=1e-9)


def test_locked_joints_reduce_the_model():
    lock = {"wrist_1_joint": -1.5708, "wrist_2_joint": -1.5708, "wrist_3_joint": 0.0}
    ur5 = Robot.from_example("ur5", "tool0", locked_joints=lock)
    assert ur5.nv == 3 and ur5.locked_joints == lock
    full = pin.buildModelFromUrdf(ur5.urdf_path)
    q_full = pin.neutral(full)
    q_full[:3] = [0.3, -1.0, 1.5]
    q_full[3:6] = [-1.5708, -1.5708, 0.0]
    data = full.createData()
    pin.framesForwardKinematics(full, data, q_full)
    expected = data.oMf[full.getFrameId("tool0")].translation
    np.testing.assert_allclose(ur5.tool_position(np.array([0.3, -1.0, 1.5])), expected, atol=1e-12)
    geom = ur5.visual_model()
    assert geom.ngeoms == 7 and all(o.parentJoint <= 3 for o in geom.geometryObjects)


def test_a_locked_joint_named_as_a_link():
    """The SO-100's jaw joint and its fixed-jaw link are both ``gripper``: locked, the joint
    is renamed ``gripper_joint`` (Pinocchio's reduction could not tell their frames apart);
    the link keeps its name as the tool frame, at Pinocchio's place for the full arm, and the
    visual and collision geometry reduce alike."""
    from pfollow.model.collision import CollisionModel

    so100 = Robot.from_example("so100", "gripper", locked_joints={"gripper": 0.0})
    assert so100.nv == 5 and "gripper_joint" in [f.name for f in so100.model.frames]
    full = pin.buildModelFromUrdf(so100.urdf_path)
    q = np.array([0.3, 1.2, -0.8, 0.2, 0.5])
    data = full.createData()
    pin.framesForwardKinematics(full, data, np.append(q, 0.0))
    body = next(i for i, f in enumerate(full.frames)
                if f.name == "gripper" and f.type == pin.FrameType.BODY)  # fmt: skip
    np.testing.assert_allclose(so100.tool_position(q), data.oMf[body].translation, atol=1e-12)
    assert all(o.parentJoint <= 5 for o in so100.visual_model().geometryObjects)
    assert CollisionModel(so100).pairs


def test_unknown_locked_joint_lists_joints():
    """The library names its own parameter; the configuration layer's key comes from the
    error's mentions, not from its text."""
    from pfollow.io.keys import PARAMETER_KEYS

    with pytest.raises(ModelError, match="^locked_joints: no joint 'wrist_9'.*'elbow_joint'") as e:
        Robot.from_example("ur5", "tool0", locked_joints={"wrist_9": 0.0})
    assert e.value.render(PARAMETER_KEYS).startswith("robot.locked_joints: no joint 'wrist_9'")


def test_a_missing_mesh_warns_once_at_load(tmp_path):
    import warnings

    from pfollow.exceptions import MeshNotFound
    from pfollow.model.urdf_files import example_urdf

    urdf, _ = example_urdf("ur5")
    lonely = tmp_path / "ur5.urdf"  # its meshes stay behind
    lonely.write_text(urdf.read_text())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = Robot.from_urdf(lonely, "tool0")
    found = [w for w in caught if issubclass(w.category, MeshNotFound)]
    assert len(found) == 1 and "mesh file(s) not found" in str(found[0].message)
    assert robot.nv == 6  # the simulation does not need them
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Robot.from_example("ur5", "tool0")  # resolved: no warning


@pytest.mark.parametrize("name", ["ur5", "panda", "kinova", "finger_edu", "z1", "double_pendulum"])
def test_example_urdf_is_the_file_example_robot_datas_loader_builds_from(name):
    """The path found from the loader's class (without building the robot and its meshes)
    is the one its constructor loads."""
    from example_robot_data.robots_loader import ROBOTS

    from pfollow.model.urdf_files import example_urdf

    loader = ROBOTS[name]()
    path, package_dirs = example_urdf(name)
    assert path == Path(loader.df_path).resolve() and path.is_file()
    assert package_dirs == [os.path.normpath(os.path.join(loader.model_path, "..", ".."))]
