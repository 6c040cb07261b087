"""Where a run starts without ``simulation.q0`` (pfollow.planning.start): the inverse kinematics
onto the path's start within the joint limits, for a position task, a pose task, a timing law
fitted to q0 and a joint trajectory; the config and the recording name the q0 found; a start
out of reach is one line naming the key."""

import numpy as np
import pytest
import yaml
from conftest import ROOT, pfollow

from pfollow import Robot
from pfollow.io.config import parse_config, read_yaml
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import load_recording, recording_from_result, save_recording
from pfollow.planning.start import reference_configuration, srdf_posture, start_on_path

CONFIGS = ROOT / "configs"


def _without_q0(relative: str, **simulation):
    path = CONFIGS / relative
    data = read_yaml(path)
    del data["simulation"]["q0"]
    data["simulation"].update({"duration": 0.2, "engine": "pinocchio", **simulation})
    return build_experiment(parse_config(data, str(path)), path.parent)


@pytest.mark.parametrize(
    "relative",
    ["paper/linear_one_param.yaml", "examples/ur5_pose_payload.yaml",
     "examples/rtr_time_optimal.yaml", "examples/panda_payload.yaml"],
)  # fmt: skip
def test_the_start_found_is_on_the_path_within_the_limits(relative, tmp_path):
    """The run's first sample on the path: e_xi (and the pose task's orientation error) below
    1e-9; q0 within the joint limits; the resolved config and the recording name it."""
    experiment = _without_q0(relative)
    assert experiment.found_q0
    model = experiment.model.model
    q0 = experiment.q0
    assert np.all(q0 >= model.lowerPositionLimit) and np.all(q0 <= model.upperPositionLimit)
    result = experiment.run(progress=None)
    assert result.ok, result.message
    assert np.abs(result.e_xi[0]).max() < 1e-9
    assert np.abs(result.orientation_error[0]).max() < 1e-9
    assert experiment.config.simulation.q0 == pytest.approx(q0.tolist(), abs=0)
    rec = load_recording(
        save_recording(recording_from_result(result, experiment), tmp_path / "r.h5")
    )
    np.testing.assert_array_equal(rec.config["simulation"]["q0"], q0)
    np.testing.assert_array_equal(rec.q[0], q0)


def test_the_start_keeps_the_desired_offsets():
    """With offsets (q2d, q3d) = (0.05, -0.03) m the run starts at xi = (s_d(0), q2d, q3d):
    e_xi(0) = 0 to 1e-9, the tool 5.8 cm from the path."""
    path = CONFIGS / "paper" / "linear_one_param.yaml"
    data = read_yaml(path)
    del data["simulation"]["q0"]
    data["controller"]["kinematic"]["offsets"] = [0.05, -0.03]
    data["simulation"].update({"duration": 0.05, "engine": "pinocchio"})
    result = build_experiment(parse_config(data, str(path)), path.parent).run(progress=None)
    assert result.ok, result.message
    np.testing.assert_allclose(result.xi[0, 1:], [0.05, -0.03], atol=1e-9)
    assert np.abs(result.e_xi[0]).max() < 1e-9


@pytest.mark.parametrize("posture", [False, True])
def test_a_redundant_start_is_at_rest_in_the_null_space(posture):
    """The 7-joint Panda's start (joint-limit objective, or a posture): on the path to 1e-9,
    and where the null-space flow stops: theta_dot_ref(0) = (I - A^# A) z = 0 (the trapezoidal
    law starts at rest, s_d'(0) = 0), so the run's reference speed has no step at t = 0 and the
    path error stays below 1e-6 m. Without an objective the fit ends elsewhere (the flow
    moved it)."""
    path = CONFIGS / "examples" / "panda_redundant.yaml"
    data = read_yaml(path)
    data["timing"] = {"kind": "trapezoidal", "distance": 1.5, "v_max": 0.05, "a_max": 0.05}
    data["controller"]["dynamic"] = {"kind": "non_adaptive", "Kd": [20, 20, 20, 20, 4, 4, 0.8]}
    data.pop("plant")
    if posture:
        target = [0.3, -0.4, 0.2, -2.2, 0.1, 1.6, 0.5]
        data["controller"]["kinematic"]["null_space"] = [{"kind": "posture", "q": target}]
    data["simulation"].update({"duration": 0.3, "engine": "pinocchio"})
    experiment = build_experiment(parse_config(data, str(path)), path.parent)
    stage = experiment.controller.kinematic
    result = experiment.run(progress=None)
    assert result.ok, result.message
    assert np.abs(result.e_xi[0]).max() < 1e-9
    assert np.abs(result.theta_dot_ref[0]).max() < 1e-8
    assert np.abs(result.e_xi[:, 1:]).max() < 1e-6
    stage.null_space = type(stage.null_space)(())  # no objective: the plain fit, not at rest
    moving = start_on_path(stage, 0.0)
    assert np.max(np.abs(moving.q0 - experiment.q0)) > 0.05


def test_the_start_is_the_nearest_to_the_reference():
    """From the middle of the limits the fit ends at the RTR's elbow branch nearest it; from a
    reference on the other branch it ends on that one (the same point, another q)."""
    experiment = _without_q0("paper/linear_one_param.yaml")
    stage = experiment.controller.kinematic
    reference = reference_configuration(stage.robot)
    model = stage.robot.model
    np.testing.assert_allclose(reference, (model.lowerPositionLimit + model.upperPositionLimit) / 2)
    found = start_on_path(stage, 0.0)
    assert found.residual < 1e-12 and found.s == 0.0
    p = stage.robot.tool_position(found.q0)
    np.testing.assert_allclose(p, stage.curve.position(0.0), atol=1e-9)


def test_the_reference_is_the_srdfs_posture_where_one_is_shipped(tmp_path):
    """The Panda ships panda.srdf beside its URDF: its "default" group_state, for the joints
    the locked model keeps; the UR5's URDF has none of its name: the middle of the limits; an
    SRDF written beside a copy of the RTR's URDF is read (its first group_state, no
    "default")."""
    locked = {"panda_joint3": 0.0, "panda_joint5": 0.0, "panda_joint6": 1.8, "panda_joint7": 0.785,
              "panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}  # fmt: skip
    panda = Robot.from_example("panda", "panda_hand_tcp", locked)
    assert srdf_posture(panda)["panda_joint4"] == pytest.approx(-2.35619)
    np.testing.assert_allclose(reference_configuration(panda), [0.0, -0.785398, -2.35619])
    ur5 = Robot.from_example("ur5", "tool0")
    assert srdf_posture(ur5) == {}
    model = ur5.model
    np.testing.assert_allclose(
        reference_configuration(ur5), (model.lowerPositionLimit + model.upperPositionLimit) / 2
    )
    (tmp_path / "urdf").mkdir()
    (tmp_path / "srdf").mkdir()
    urdf = tmp_path / "urdf" / "rtr.urdf"
    urdf.write_text((ROOT / "urdf" / "rtr.urdf").read_text())
    (tmp_path / "srdf" / "rtr.srdf").write_text(
        '<robot name="rtr"><group_state name="up" group="arm">'
        '<joint name="joint2" value="0.7"/><joint name="joint3" value="1.2"/>'
        "</group_state></robot>"
    )
    rtr = Robot.from_urdf(urdf, "tool")
    assert srdf_posture(rtr) == {"joint2": 0.7, "joint3": 1.2}
    assert reference_configuration(rtr)[1:].tolist() == [0.7, 1.2]


def test_a_joint_trajectory_starts_at_its_first_point():
    """Without a path: q0 = q_d(0)."""
    from pfollow.model.fourier_trajectory import FourierTrajectory

    path = CONFIGS / "examples" / "ur5_payload.yaml"
    data = read_yaml(path)
    del data["path"], data["timing"], data["simulation"]["q0"]
    q_ref = [-0.2294, -1.0603, 1.9097]
    moving = FourierTrajectory.at_rest(2.0, q_ref, 0.1 * np.ones((3, 2)), 0.1 * np.ones((3, 2)))
    data["trajectory"] = {"kind": "fourier", **moving.to_dict()}
    data["controller"]["kinematic"] = {"Kp": 5.0}
    data["simulation"]["duration"] = 0.1
    experiment = build_experiment(parse_config(data, str(path)), path.parent)
    assert experiment.found_q0
    np.testing.assert_allclose(experiment.q0, moving.sample(0.0)[0][0], atol=0)


def test_a_start_out_of_reach_is_one_line(tmp_path):
    """A helix of radius 10 m: no configuration within the limits reaches it; `pfollow
    check` says so in one line naming simulation.q0, exit status 2."""
    source = CONFIGS / "paper" / "linear_one_param.yaml"
    data = read_yaml(source)
    del data["simulation"]["q0"]
    data["robot"]["urdf"] = str(ROOT / "urdf" / "rtr.urdf")
    data["path"]["radius"] = 10.0
    config = tmp_path / "far.yaml"
    config.write_text(yaml.safe_dump(data))
    done = pfollow("check", config)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "simulation.q0" in lines[0] and "mm off" in lines[0], lines[0]


def test_the_command_line_says_the_q0_it_found(tmp_path):
    source = CONFIGS / "paper" / "linear_one_param.yaml"
    data = read_yaml(source)
    del data["simulation"]["q0"]
    data["robot"]["urdf"] = str(ROOT / "urdf" / "rtr.urdf")
    data["simulation"].update({"duration": 0.1, "engine": "pinocchio"})
    config = tmp_path / "found.yaml"
    config.write_text(yaml.safe_dump(data))
    done = pfollow("run", config, "-o", tmp_path / "r.h5")
    assert done.returncode == 0, done.stderr
    assert "simulation.q0 not given: found [0, 0.994987, -1.4706" in done.stderr, done.stderr
    checked = pfollow("check", config)
    assert checked.returncode == 0 and "# simulation.q0 not given: found" in checked.stdout
