"""The README's extension examples, checked as every shipped implementation is: a curve given
only by r(s) (its frame and rates by automatic differentiation) and a timing law given only
by s_d(t), on both engines."""

import casadi as ca
import numpy as np
import pytest
from conftest import RTR_URDF
from finite_difference import derivative, frame_equation_errors

import pfollow as pf


class Stairs(pf.Curve):
    """A spiral staircase widening as it climbs: a circle's involute lifted at slope k."""

    s_min, projection_window = 0.6, 0.5

    def __init__(self, a=0.5, k=0.2):
        self.a, self.k = a, k

    def expression(self, s):
        sigma = s / np.sqrt(1 + self.k**2)  # arc length in the plane
        th = ca.sqrt(2 * sigma / self.a)  # the involute's sigma = a th^2 / 2
        x = self.a * (ca.cos(th) + th * ca.sin(th))
        y = self.a * (ca.sin(th) - th * ca.cos(th))
        return ca.vertcat(x, y, self.k * sigma)


class Easing(pf.TimingLaw):
    """s_d = s0 + v t (1 - exp(-t / tau)): a start that eases in."""

    def __init__(self, s0=0.6, v=0.05, tau=2.0):
        self.s0, self.v, self.tau = s0, v, tau

    def expression(self, t):
        return self.s0 + self.v * t * (1 - ca.exp(-t / self.tau))


def test_a_curve_given_by_r_s_has_its_frame_by_ad():
    curve = Stairs()
    for s in np.linspace(0.7, 1.5, 5):
        d = curve.derivatives(s, 1)[1]
        assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-14)  # by arc length
        frame_error, rate_error = frame_equation_errors(curve, s)
        assert frame_error <= 1e-8 and rate_error <= 1e-7
        ka = curve.frame(s).curvatures[0]
        # the involute's closed form: c = 1 / (a th (1 + k^2))
        th = np.sqrt(2 * s / np.sqrt(1 + curve.k**2) / curve.a)
        assert ka == pytest.approx(1 / (curve.a * th * (1 + curve.k**2)), rel=1e-12)


def test_a_timing_law_given_by_s_d_t_has_its_rates_by_ad():
    law = Easing()
    for t in (0.0, 0.5, 3.0):
        sample = law(t)
        assert sample.s_dot == pytest.approx(derivative(lambda x: law(x).s, t, 1e-4), abs=1e-9)
        assert sample.s_ddot == pytest.approx(derivative(lambda x: law(x).s_dot, t, 1e-4), abs=1e-8)


def test_a_subclass_needs_its_expression():
    class Empty(pf.Curve):
        pass

    class Lawless(pf.DynamicController):
        pass

    with pytest.raises(TypeError, match="expression"):
        Empty()
    with pytest.raises(TypeError, match="symbolic_model_torque"):
        Lawless(pf.Robot.from_urdf(RTR_URDF, "tool"))


def test_both_engines_run_the_new_curve_and_timing_law():
    rtr = pf.Robot.from_urdf(RTR_URDF, "tool")
    curve = Stairs()
    q0 = np.array([0.45, -0.9, 1.5])
    runs = {}
    for engine in ("pinocchio", "compiled"):
        kinematic = pf.KinematicController(rtr, curve, Easing(), Kp=1.0)
        controller = pf.PathFollowingController(kinematic, pf.ComputedTorque(rtr, Kd=50.0))
        sim = pf.Simulator(pf.Plant(rtr), controller, 1e-3, "euler", "sampled", engine=engine)
        runs[engine] = sim.run(q0, 5.0, s0=0.8)
        assert runs[engine].ok, runs[engine].message
    assert runs["compiled"].engine.name == "compiled"
    np.testing.assert_allclose(runs["compiled"].q, runs["pinocchio"].q, atol=1e-8)
    e = runs["pinocchio"].xi - runs["pinocchio"].xi_d
    assert np.abs(e[-1]).max() < 0.05 * np.abs(e[0]).max()  # it follows the path


class PDGravity(pf.DynamicController):
    """The README's new dynamic law: u = D(q) - Kd e_dot (gravity compensation, damping)."""

    def symbolic_model_torque(self, arm, q, v, ref, a_hat, e_dot):
        zero = ca.DM.zeros(self.model.nv)
        return arm.rnea(q, zero, zero, ca.DM(arm.parameters)), ca.DM.zeros(0)


def test_both_engines_run_the_new_dynamic_law():
    rtr = pf.Robot.from_urdf(RTR_URDF, "tool")
    runs = {}
    for engine in ("pinocchio", "compiled"):
        kinematic = pf.KinematicController(rtr, pf.Helix(), pf.Polynomial([0, 0.1]), Kp=0.5)
        controller = pf.PathFollowingController(kinematic, PDGravity(rtr, Kd=100.0))
        sim = pf.Simulator(pf.Plant(rtr), controller, 1e-3, "rk4", "continuous", engine=engine)
        runs[engine] = sim.run([0.0, -0.9, 1.5], 3.0)
        assert runs[engine].ok, runs[engine].message
    assert runs["compiled"].engine.name == "compiled"
    np.testing.assert_allclose(runs["compiled"].q, runs["pinocchio"].q, atol=1e-8)
    np.testing.assert_allclose(
        runs["pinocchio"].u[0], rtr.gravity_torque(np.array([0.0, -0.9, 1.5]))
        + 100.0 * runs["pinocchio"].theta_dot_ref[0], atol=1e-9,
    )  # fmt: skip


NEW_OUTPUT = """    Output("tool_speed", (), "m/s", "the tool's speed |J v|", True, float("nan")),
    Output("margin_reach", (), "-", "a test's margin, singular from t = 0.4 s", False, 1.0),
"""
NEW_EXPRESSION = (
    "            tool_speed=ca.norm_2(J @ v),\n"
    "            margin_reach=ca.if_else(t < 0.4, 1.0, 0.0),\n"
)
RUN_WITH_THE_NEW_OUTPUT = f"""
import sys, numpy as np, pfollow, yaml
from pfollow.io.config import parse_config
from pfollow.io.experiment import build_configured, build_experiment
from pfollow.io.recording import load_recording, save_recording
from pfollow.model.fourier_trajectory import FourierTrajectory
ROOT = {str(RTR_URDF.parents[1])!r}
older = load_recording(sys.argv[1])  # written before the output existed: NaN
assert older.tool_speed.shape == (len(older.t),) and np.isnan(older.tool_speed).all()
trajectory = yaml.safe_load(open(ROOT + "/configs/examples/ur5_payload.yaml"))
del trajectory["path"], trajectory["timing"]
q0 = trajectory["simulation"]["q0"]
moving = FourierTrajectory.at_rest(2.0, q0, 0.1 * np.ones((3, 2)), 0.1 * np.ones((3, 2)))
trajectory["trajectory"] = {{"kind": "fourier", **moving.to_dict()}}
trajectory["simulation"]["q0"] = moving.sample(0.0)[0][0].tolist()
trajectory["controller"]["kinematic"] = {{"Kp": 5.0}}
stages = {{
    "path": lambda sets: build_configured(ROOT + "/configs/paper/linear_one_param.yaml", sets),
    "pose": lambda sets: build_configured(ROOT + "/configs/examples/ur5_pose_payload.yaml", sets),
    "trajectory": lambda sets: build_experiment(parse_config(
        __import__("pfollow.io.config", fromlist=["x"]).apply_overrides(trajectory, sets))),
}}
for kind, build in stages.items():
    for engine in ("pinocchio", "compiled"):
        e = build(["simulation.duration=0.5", f"simulation.engine={{engine}}"])
        result = e.run(progress=None)
        assert result.engine.name == engine, (kind, engine)
        if kind == "path":  # the new margin, from the table: refused at t = 0.4 s, named
            assert result.status == "failed" and "'reach'" in result.message, result.message
            assert type(result.error).__name__ == "SingularConfiguration", result.error
            assert abs(result.error.time - 0.4) < 2e-3, (engine, result.error.time)
        else:  # the table's default margin is healthy
            assert result.ok, (kind, engine, result.message)
        if kind == "path":  # the stage that computes it: |J v| on Pinocchio
            speed = [np.linalg.norm(e.model.jacobian_position_world_aligned(q) @ v)
                     for q, v in zip(result.q, result.v)]
            assert np.abs(result.tool_speed - speed).max() < 1e-12, engine
        else:  # the others: the table's default
            assert np.isnan(result.tool_speed).all(), (kind, engine)
        rec = load_recording(save_recording(result.recording(), f"run_{{kind}}_{{engine}}.h5"))
        np.testing.assert_array_equal(rec.tool_speed, result.tool_speed)
print("ok", pfollow.__file__)
"""


def test_a_new_kinematic_output_is_one_line_and_its_expression(tmp_path):
    """docs/extending.md's recipe, on a copy of the package: one line in
    interface.KINEMATIC_OUTPUTS (with a default) and its expression in the position task's
    ``symbolic`` alone, for an output and for a singularity margin. Every registered stage
    kind (path, pose, joint trajectory) then runs on both engines: the position task's
    records, buffers, rows, result and recording file carry the value (checked against |J v|
    on Pinocchio), the others the table's default (NaN), and a recording written before the
    line existed reads it as NaN; the new margin is enforced where it falls below the
    tolerance (the run fails there on both engines, the error naming it) and its healthy
    default lets the other stages run. Without a
    default and without the expression, the stage's record refuses to be built."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    package = Path(pf.__file__).parent
    copy = tmp_path / "src" / "pfollow"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    env = {"PYTHONPATH": str(copy.parent), "PATH": "/usr/bin:/bin"}

    from pfollow.io.recording import recording_from_result, save_recording

    older = tmp_path / "older.h5"  # a recording of the package before the new line
    paper = RTR_URDF.parents[1] / "configs" / "paper" / "linear_one_param.yaml"
    exp = pf.build_experiment(pf.load_config(paper, ["simulation.duration=0.2"]))
    save_recording(recording_from_result(exp.run(progress=None), exp), older)

    def run(script=RUN_WITH_THE_NEW_OUTPUT):
        return subprocess.run([sys.executable, "-c", script, str(older)], cwd=tmp_path,
                              env=env, capture_output=True, text=True, timeout=300)  # fmt: skip

    interface = copy / "interface.py"
    anchor = '    Output("margin_jacobian",'
    text = interface.read_text()
    assert text.count(anchor) == 1
    required = NEW_OUTPUT.replace(', float("nan")),', "),")  # the line without a default
    interface.write_text(text.replace(anchor, required + anchor))
    half = run()  # then every stage must give the expression
    assert half.returncode != 0 and "missing outputs ['tool_speed']" in half.stderr
    interface.write_text(text.replace(anchor, NEW_OUTPUT + anchor))
    stage = copy / "control" / "kinematic.py"
    anchor = "            margin_jacobian=margin,"
    text = stage.read_text()
    assert text.count(anchor) == 1
    stage.write_text(text.replace(anchor, NEW_EXPRESSION + anchor))
    done = run()
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.startswith("ok") and str(copy) in done.stdout
