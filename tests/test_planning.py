"""The joint path walk and the feasibility plan (pfollow.planning.walk, .feasibility).

Checked against what they do not compute themselves: Pinocchio's forward kinematics (the tool
on the path at every point), finite differences of independent solutions (dq/ds, d2q/ds2),
Pinocchio's rnea on finite differences in time (the torque), and the runs that the plan must
explain (the four shipped examples that leave the arm's reach when run for 300 s).
"""

import numpy as np
import pytest
import yaml
from conftest import ROOT, RTR_URDF, paper_config_dict, pfollow, write_config
from finite_difference import derivative

import pfollow as pf
from pfollow.io.config import parse_config
from pfollow.io.experiment import build_configured, build_experiment
from pfollow.path.curves import rotation_matrix
from pfollow.planning import JointPathFunctions, plan_path, walk_path
from pfollow.planning.walk import RESIDUAL_TOLERANCE

OFFSETS = (0.05, -0.03)


@pytest.fixture(scope="module")
def rtr_stage(rtr):
    return pf.KinematicController(rtr, pf.Helix(), pf.Quintic(0.0, 2.0, 8.0), offsets=OFFSETS)


@pytest.fixture(scope="module")
def rtr_walk(rtr_stage):
    functions = JointPathFunctions(rtr_stage)
    return functions, walk_path(functions, [0.2, -0.8, 1.3], 0.0, 2.0, 0.02)


def _desired(curve, s, offsets):
    pt = curve.frame(s)
    return pt.position + pt.rotation[:, 1] * offsets[0] + pt.rotation[:, 2] * offsets[1]


def test_walk_puts_the_tool_on_the_offset_path(rtr, rtr_stage, rtr_walk):
    """At every point, Pinocchio's tool position is r(s) + q2d N + q3d B (to the residual)."""
    _, path = rtr_walk
    assert path.complete and path.s[0] == 0.0 and path.s[-1] == pytest.approx(2.0)
    for s, q in zip(path.s, path.q, strict=True):
        error = rtr.tool_position(q) - _desired(rtr_stage.curve, s, OFFSETS)
        assert np.linalg.norm(error) < 10 * RESIDUAL_TOLERANCE


def test_walk_derivatives_by_finite_differences(rtr_walk):
    """dq/ds and d2q/ds2 (eq. 27 at zero error, and its rate) against central differences of
    q(s) solved independently by Newton's method at s +- h."""
    functions, path = rtr_walk
    for k in (3, len(path) // 2, len(path) - 4):
        s, q = path.s[k], path.q[k]

        def solve(x, q=q):
            return functions.solve(q, x)[0]

        np.testing.assert_allclose(path.dq_ds[k], derivative(solve, s, 1e-3), atol=1e-8)
        d2 = derivative(lambda x, q=q: functions.rates(solve(x, q), x)[0], s, 1e-3)
        np.testing.assert_allclose(path.d2q_ds2[k], d2, atol=1e-7)


def test_walk_of_the_pose_task_holds_the_orientation(ur5):
    """The 6-D task: the tool on the path and its rotation Q(s) R_c, dq/ds by differences."""
    stage = pf.PoseKinematicController(
        ur5, pf.Helix(radius=0.3, pitch=0.2), pf.ConstantSpeed(0.05), rotation=(np.pi, 0, 0)
    )
    functions = JointPathFunctions(stage)
    q0 = np.array([-0.24, -1.0, 1.97, -2.5, -1.57, 0.0])
    path = walk_path(functions, q0, 0.0, 0.4, 0.02)
    assert path.complete
    R_c = rotation_matrix((np.pi, 0, 0))
    for s, q in zip(path.s, path.q, strict=True):
        p, R, _ = ur5.tool_pose(q)
        pt = stage.curve.frame(s)
        assert np.linalg.norm(p - pt.position) < 1e-8
        np.testing.assert_allclose(R, pt.rotation @ R_c, atol=1e-8)
    k = len(path) // 2
    dq = derivative(lambda x: functions.solve(path.q[k], x)[0], path.s[k], 1e-3)
    np.testing.assert_allclose(path.dq_ds[k], dq, atol=1e-7)


def _check_plan_torque(robot, stage, q0, duration: float, h: float = 1e-3) -> float:
    """tau = rnea(q, q' s_d', q' s_d'' + q'' s_d'^2) along the plan of ``stage`` from ``q0``,
    against rnea on q(t) = q(s_d(t)) differentiated in time by finite differences (step h
    [s]: the projection's round-off over h^2 must stay below the tolerance); returns the
    largest part of the torque that q'' s_d'^2 makes (what a wrong power would change)."""
    plan = plan_path(stage, q0, duration, 1e-3, step=0.01)
    functions = JointPathFunctions(stage)
    law = stage.timing
    checked, curved = 0, 0.0
    for k in range(5, len(plan.path) - 5, len(plan.path) // 7):
        t, q = plan.t[k], plan.path.q[k]
        if not np.isfinite(t) or not 0.5 < t < duration - 0.5:
            continue

        def q_of_t(x, q=q):
            return functions.solve(q, law(x).s)[0]

        v = derivative(q_of_t, t, h)
        a = derivative(lambda x, q_of_t=q_of_t: derivative(q_of_t, x, h), t, h)
        np.testing.assert_allclose(plan.velocity[k], v, atol=1e-7)
        np.testing.assert_allclose(plan.torque[k], robot.inverse_dynamics(q, v, a), atol=1e-4)
        centripetal = plan.path.d2q_ds2[k] * plan.s_dot[k] ** 2
        zero = np.zeros(robot.nv)
        curved = max(curved, float(np.abs(
            robot.inverse_dynamics(q, zero, centripetal) - robot.inverse_dynamics(q, zero, zero)
        ).max()))  # fmt: skip
        checked += 1
    assert checked >= 4
    return curved


def test_plan_torque_is_the_inverse_dynamics_of_the_motion(rtr, rtr_stage):
    """On the RTR's helix about its own axis (the quintic law accelerates and brakes)."""
    _check_plan_torque(rtr, rtr_stage, [0.2, -0.8, 1.3], 8.0)


def test_plan_torque_on_a_curved_joint_path():
    """On the UR5's helix (three joints) at 0.5 m/s, whose joint path bends (q'' is not small,
    unlike the RTR's about its axis), so that the q'' s_d'^2 term is checked, not just carried
    (and s_d' is not 1, where s_d' and s_d'^2 agree)."""
    sets = ["simulation.duration=8", "timing.speed=0.5"]
    exp = build_configured(ROOT / "configs/examples/ur5_payload.yaml", sets)
    curved = _check_plan_torque(exp.model, exp.controller.kinematic, exp.q0, 8.0, h=1e-2)
    assert curved > 1e-3  # [N m]: what the term gives, well above the tolerance of 1e-4


def test_plan_of_the_paper_run_is_feasible():
    experiment = build_configured(str(ROOT / "configs/paper/linear_one_param.yaml"), [])
    plan = experiment.plan()
    assert plan.feasible and plan.path.complete
    assert plan.s_range == pytest.approx((0.0, 10.0))
    assert plan.smallest_margins()["jacobian"][0] > 0.9
    assert 0.3 < plan.worst_ratios()["torque"].max() < 0.5  # joint 2 holds 40 kg against 1000 N


def test_plan_finds_the_ur5_pose_joint_limit_and_the_end_of_the_reach():
    """The UR5 pose example run for 300 s: shoulder_pan_joint passes 2 pi near t = 59 s (the
    run reports it from 58.9 s), and the path leaves the reach near t = 186.7 s."""
    experiment = build_configured(
        str(ROOT / "configs/examples/ur5_pose_payload.yaml"), ["simulation.duration=300"]
    )
    plan = experiment.plan()
    limit = plan.first("joint_limit")
    assert limit.joint == "shoulder_pan_joint" and limit.limit == pytest.approx(2 * np.pi)
    assert limit.t == pytest.approx(59.0, abs=0.5)
    reach = plan.first("reach")
    assert not reach.at_start and reach.t == pytest.approx(186.7, abs=0.5)
    assert plan.smallest_margins()["jacobian"][0] < 0.01
    data = plan.to_dict()
    assert data["feasible"] is False and {e["kind"] for e in data["events"]} >= {"reach"}


@pytest.mark.parametrize(
    ("name", "reach_time"),
    [("ur5_payload", 254.4), ("ur5_pose_payload", 186.7), ("panda_payload", 186.0),
     ("ur5_payload_consistent", 254.4)],
)  # fmt: skip
def test_long_runs_are_named_for_the_end_of_the_reach(name, reach_time):
    """Run for 300 s, the shipped helix examples climb out of the arm's reach: the failure
    names that, where s_d gets there, and does not blame the gains."""
    experiment = build_configured(
        str(ROOT / f"configs/examples/{name}.yaml"), ["simulation.duration=300"]
    )
    result = experiment.run()
    assert result.status == "failed"
    message = str(result.error)
    assert "the path leaves the arm's reach after s = " in message, message
    import re

    when = re.search(r"reach after s = [0-9.]+ m \(s_d reaches it at t = ([0-9.]+) s\)", message)
    assert float(when.group(1)) == pytest.approx(reach_time, abs=0.5), message
    assert "Gamma" not in message and "likely cause" not in message, message
    assert result.error.time >= reach_time - 1.0


def test_check_refuses_a_path_out_of_reach_from_the_start(tmp_path):
    data = paper_config_dict()
    data["path"]["radius"] = 3.0
    path = write_config(tmp_path, data)
    done = pfollow("check", path)
    assert done.returncode == 2
    line = done.stderr.strip().splitlines()[-1]
    assert "out of the arm's reach from the start" in line and "path" in line
    done = pfollow("plan", path, "-o", tmp_path / "plan")
    assert done.returncode == 2 and "out of the arm's reach" in done.stderr
    assert (tmp_path / "plan" / "plan.json").is_file()  # what it found, written


def test_check_warns_and_strict_refuses(tmp_path):
    args = ["configs/examples/ur5_payload.yaml", "--set", "simulation.duration=300"]
    done = pfollow("check", *[ROOT / args[0], *args[1:]])
    assert done.returncode == 0
    assert "leaves the arm's reach" in done.stderr and "warning" in done.stderr
    assert "# plan:" in done.stdout
    done = pfollow("check", *[ROOT / args[0], *args[1:]], "--strict")
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1


def test_plan_command_writes_json_and_figures(tmp_path):
    import json

    config = ROOT / "configs/examples/ur5_payload.yaml"
    out = tmp_path / "plan"
    done = pfollow("plan", config, "--set", "simulation.duration=300", "-o", out, "--json")
    assert done.returncode == 1  # not feasible
    data = json.loads(done.stdout)
    assert data == json.loads((out / "plan.json").read_text())
    assert {p.name for p in out.iterdir()} == {"plan.json", "margins.png", "positions.png",
                                               "limits.png"}  # fmt: skip
    assert len(data["samples"]["s"]) == len(data["samples"]["q"]) > 1000
    bad = pfollow("plan", config, "-o", out / "plan.json")  # a file, not a folder
    assert bad.returncode == 2 and "not a folder" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1


def test_plan_rejects_bad_options(rtr_stage):
    with pytest.raises(pf.InvalidParameter, match="step"):
        plan_path(rtr_stage, [0.2, -0.8, 1.3], 8.0, 1e-3, step=0.0)
    with pytest.raises(pf.InvalidParameter, match="singularity_threshold"):
        plan_path(rtr_stage, [0.2, -0.8, 1.3], 8.0, 1e-3, singularity_threshold=1.5)


def test_plan_without_urdf_limits_checks_what_there_is(tmp_path):
    """A URDF without effort or velocity limits: the plan checks positions and margins only."""
    text = RTR_URDF.read_text()
    import re

    stripped = re.sub(r'\s(effort|velocity)="[^"]*"', r' \1="0"', text)
    urdf = tmp_path / "rtr_nolimits.urdf"
    urdf.write_text(stripped)
    robot = pf.Robot.from_urdf(urdf, "tool")
    stage = pf.KinematicController(robot, pf.Helix(), pf.Polynomial([0, 0.1]))
    plan = plan_path(stage, [0.0, -0.9, 1.5], 10.0, 1e-3)
    assert plan.limits.torque is None and plan.limits.velocity is None
    assert plan.feasible and plan.worst_ratios() == {}


@pytest.mark.parametrize(
    ("args", "key"),
    [(["--step", "-1"], "--step"), (["--threshold", "2"], "--threshold"),
     (["--range", "1", "nan"], "--range"), (["--range", "5", "1"], "--range")],
)  # fmt: skip
def test_plan_options_are_checked(tmp_path, args, key):
    done = pfollow("plan", ROOT / "configs/paper/linear_one_param.yaml", *args, "-o", tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"pfollow: error: {key}: ")


def test_plan_of_a_range(tmp_path):
    experiment = build_configured(str(ROOT / "configs/paper/linear_one_param.yaml"), [])
    plan = experiment.plan(s_range=(2.0, 4.0))
    assert plan.path.s[0] == pytest.approx(2.0) and plan.path.s[-1] == pytest.approx(4.0)
    assert plan.feasible and np.all(np.diff(plan.path.s) > 0)


def test_each_point_of_the_path_is_timed_up_to_the_last_sample():
    """The first time s_d reaches each s, linear between samples: the run's very last sample
    reaches its own s (a limit crossed in the final period is timed and reported), beyond it
    NaN, behind s_d(0) by the running minimum, and a pause (s_d constant) keeps the first."""
    from pfollow.planning.feasibility import _first_times

    times = np.array([0.0, 1.0, 2.0, 3.0])
    s_d = np.array([0.0, 1.0, 1.0, 2.0])  # still between t = 1 and 2
    s = np.array([-0.5, 0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    t = _first_times(s, times, s_d)
    np.testing.assert_array_equal(t[1:6], [0.0, 0.5, 1.0, 2.5, 3.0])
    assert np.isnan(t[0]) and np.isnan(t[6])  # never reached


def test_a_redundant_plan_walks_the_run_s_joint_path():
    """The 7-joint Panda (joint-limit objective, a trapezoidal law from rest): the plan walks
    in time the run's own null-space flow, so the walked q and the run's q at the same times
    (and so the same s) agree to 1e-5 rad, the order of the run's path error; the walk along
    s (the null-space motion per metre) misses by more than 0.01 rad."""
    path = ROOT / "configs" / "examples" / "panda_redundant.yaml"
    data = yaml.safe_load(path.read_text())
    data["timing"] = {"kind": "trapezoidal", "distance": 1.5, "v_max": 0.05, "a_max": 0.05}
    data["controller"]["dynamic"] = {"kind": "non_adaptive", "Kd": [20, 20, 20, 20, 4, 4, 0.8]}
    data.pop("plant")
    data["simulation"].update({"duration": 6.0, "engine": "pinocchio", "integrator": "rk4",
                               "control": "continuous"})  # fmt: skip
    data["output"] = {"record_every": 1}
    experiment = build_experiment(parse_config(data, str(path)), path.parent)
    plan = experiment.plan()
    assert plan.path.t is not None and plan.path.t[-1] == pytest.approx(6.0)
    run = experiment.run(progress=None)
    assert np.abs(run.e_xi[:, 1:]).max() < 1e-7
    q_run = np.array([np.interp(plan.path.t, run.t, run.q[:, j]) for j in range(7)]).T
    assert np.abs(q_run - plan.path.q).max() < 1e-5
    np.testing.assert_allclose(plan.velocity, plan.path.velocity)
    functions = JointPathFunctions(experiment.controller.kinematic)
    along_s = walk_path(functions, experiment.q0, 0.0, float(plan.path.s[-1]), 0.01)
    q_s = np.array([np.interp(plan.path.s, along_s.s, along_s.q[:, j]) for j in range(7)]).T
    assert np.abs(q_s - plan.path.q).max() > 0.01
