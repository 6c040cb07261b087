"""The joint-trajectory reference (pfollow.control.trajectory): theta_ddot_ref is the derivative
of theta_dot_ref along the motion (finite differences), the tracking error of the non-adaptive
law on the exact model decays as the closed form e(t) = e(0) exp(-Kp t) on both engines, and
configurations, recordings and commands of a trajectory run."""

import numpy as np
import pytest
import yaml
from conftest import ROOT, pfollow, write_config
from finite_difference import derivative

from pfollow.control import ComputedTorque, PathFollowingController
from pfollow.control.trajectory import JointTrajectoryController
from pfollow.exceptions import InvalidParameter
from pfollow.io.config import ConfigError, load_config, parse_config
from pfollow.io.experiment import build_experiment
from pfollow.model.fourier_trajectory import FourierTrajectory
from pfollow.model.plant import Plant
from pfollow.simulation.simulator import Simulator

PAYLOAD = ROOT / "configs" / "examples" / "ur5_payload.yaml"


def _trajectory(rng, q0, period=4.0) -> FourierTrajectory:
    n = len(q0)
    return FourierTrajectory.at_rest(period, q0, 0.2 * rng.normal(size=(n, 3)),
                                     0.2 * rng.normal(size=(n, 3)))  # fmt: skip


def test_theta_ddot_ref_is_the_derivative_along_the_motion(rtr, rng):
    traj = _trajectory(rng, [0.3, 0.2, 1.2])
    stage = JointTrajectoryController(rtr, traj, Kp=[1.0, 2.0, 3.0])
    q = np.array([0.35, 0.15, 1.3])
    for _ in range(3):
        v, t = rng.normal(scale=0.3, size=3), rng.uniform(0, 4)
        ref = stage.reference(t, q, v, 0.0)
        fd = derivative(lambda h: stage.reference(t + h, q + h * v, v, 0.0).theta_dot_ref, 0.0)
        np.testing.assert_allclose(ref.theta_ddot_ref, fd, atol=1e-8 * (1 + np.abs(fd).max()))
        q_d, v_d, _ = traj.sample(t)
        np.testing.assert_allclose(ref.theta_dot_ref, v_d[0] - [1, 2, 3] * (q - q_d[0]),
                                   atol=1e-12)  # fmt: skip
        np.testing.assert_allclose(ref.task_error, q - q_d[0], atol=1e-12)
        assert np.isnan(ref.xi).all() and np.isnan(ref.point.position).all()


@pytest.mark.parametrize("engine", ["pinocchio", "compiled"])
def test_tracking_error_decays_as_the_closed_form(rtr, rng, engine):
    """sigma = v - theta_dot_ref obeys M sigma' + (C + Kd) sigma = 0 under eq. (32) on the
    exact model, so from sigma(0) = 0 the error obeys e' = -Kp e: e(t) = e(0) exp(-Kp t)."""
    traj = _trajectory(rng, [0.3, 0.2, 1.2])
    Kp = np.array([1.0, 2.0, 4.0])
    stage = JointTrajectoryController(rtr, traj, Kp=Kp)
    controller = PathFollowingController(stage, ComputedTorque(rtr, Kd=20.0))
    q_d, v_d, _ = traj.sample(0.0)
    e0 = np.array([0.05, -0.04, 0.03])
    sim = Simulator(Plant(rtr), controller, 1e-3, "rk4", "continuous", engine=engine)
    result = sim.run(q_d[0] + e0, 2.0, v0=v_d[0] - Kp * e0, record_every=50)
    assert result.ok, result.message
    error = result.q - traj.sample(result.t)[0]
    expected = e0 * np.exp(-np.outer(result.t, Kp))
    np.testing.assert_allclose(error, expected, atol=1e-7)
    assert np.abs(error[-1]).max() < 0.2 * np.abs(e0).max()  # (and it did decay)


def test_both_engines_agree_on_a_trajectory_run(rtr, rng):
    traj = _trajectory(rng, [0.3, 0.2, 1.2])
    runs = []
    for engine in ("pinocchio", "compiled"):
        stage = JointTrajectoryController(rtr, traj, Kp=5.0)
        controller = PathFollowingController(stage, ComputedTorque(rtr, Kd=20.0))
        plant = Plant(rtr.with_payload(0.5, [0, 0, 0.1]))
        sim = Simulator(plant, controller, 1e-3, "euler", "sampled", engine=engine)
        runs.append(sim.run(traj.sample(0.0)[0][0], 1.0, record_every=10))
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-9)
    np.testing.assert_allclose(runs[0].u, runs[1].u, atol=1e-7)


def test_bad_stage_arguments(rtr, rng):
    with pytest.raises(InvalidParameter, match="4 joints") as info:
        JointTrajectoryController(rtr, _trajectory(rng, [0.0, 0.1, 1.0, 0.0]))
    assert info.value.names == ("trajectory",)
    with pytest.raises(InvalidParameter, match="Kp"):
        JointTrajectoryController(rtr, _trajectory(rng, [0.0, 0.1, 1.0]), Kp=-1.0)


def _trajectory_config(rng, duration=2.0) -> dict:
    data = yaml.safe_load(PAYLOAD.read_text())
    del data["path"], data["timing"]
    traj = _trajectory(rng, data["simulation"]["q0"], 2.0)
    data["trajectory"] = {"kind": "fourier", **traj.to_dict()}
    data["simulation"]["q0"] = traj.sample(0.0)[0][0].tolist()  # on the trajectory, at rest
    data["controller"]["kinematic"] = {"Kp": 5.0}
    data["simulation"]["duration"] = duration
    return data


def test_config_takes_a_trajectory_or_a_path_not_both(rng):
    data = _trajectory_config(rng)
    both = {**data, "path": {"kind": "helix"}, "timing": {"kind": "constant_speed", "speed": 0.1}}
    with pytest.raises(ConfigError, match="either 'path' and 'timing'"):
        parse_config(both, "x.yaml")
    neither = {k: v for k, v in data.items() if k != "trajectory"}
    with pytest.raises(ConfigError, match="missing 'path' and 'timing'"):
        parse_config(neither, "x.yaml")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["controller"]["kinematic"].update(form="paper"), "controller.kinematic.form"),
        (lambda d: d["trajectory"].update(centre=[0.0, 0.1]), "trajectory.a: shape"),
        (lambda d: d["trajectory"]["b"].pop(), "trajectory.b: shape"),
        (lambda d: d["trajectory"].update(period=-1.0), "trajectory.period"),
    ],
)
def test_bad_trajectory_configs_name_the_key(rng, change, message, tmp_path):
    data = _trajectory_config(rng)
    change(data)
    with pytest.raises(ConfigError, match=message):
        build_experiment(parse_config(data, "x.yaml"), PAYLOAD.parent)


def test_a_trajectory_run_records_summarises_and_plots(rng, tmp_path):
    data = _trajectory_config(rng)
    data["robot"]["example"] = "ur5"
    config = write_config(tmp_path, data, "traj.yaml")
    out = tmp_path / "traj.h5"
    run = pfollow("run", str(config), "-o", str(out))
    assert run.returncode == 0, run.stderr
    assert "final tracking error q - q_d" in run.stdout
    from pfollow.io.recording import load_recording

    rec = load_recording(out)
    assert np.isnan(rec.xi).all() and np.isnan(rec.r).all()
    traj = rec.joint_trajectory
    np.testing.assert_allclose(rec.trajectory_error, rec.q - traj.sample(rec.t)[0])
    assert np.abs(rec.trajectory_error).max() < 0.05
    figures = pfollow("plot", str(out), "-o", str(tmp_path / "fig"))
    assert figures.returncode == 0, figures.stderr
    assert (tmp_path / "fig" / "errors.png").stat().st_size > 1000
    plan = pfollow("plan", str(config))
    assert plan.returncode == 2
    assert plan.stderr.strip().endswith("trajectory: a joint trajectory has no path to plan")
    check = pfollow("check", str(config))
    assert check.returncode == 0 and "# plan: no path (a joint trajectory)" in check.stdout
    export = pfollow("export-c", str(config), "-o", str(tmp_path / "c"), "--check", str(out))
    assert export.returncode == 0 and "agree to 1e-09" in export.stdout, export.stderr


def test_plant_robot_is_the_true_arm(tmp_path):
    """plant.robot the model's own URDF: the same run as without it; an arm with other joints:
    one error naming plant.robot."""
    base = load_config(PAYLOAD, ["simulation.duration=0.5"])
    same = load_config(PAYLOAD, ["simulation.duration=0.5", "plant.robot.example=ur5"])
    runs = [build_experiment(c, PAYLOAD.parent).run(progress=None) for c in (base, same)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    other = load_config(PAYLOAD, ["plant.robot.urdf=" + str(ROOT / "urdf" / "rtr.urdf")])
    with pytest.raises(ConfigError, match=r"plant\.robot"):
        build_experiment(other, PAYLOAD.parent)
