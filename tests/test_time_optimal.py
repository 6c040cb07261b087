"""The time-optimal timing law (pfollow.planning.time_optimal) and its table
(pfollow.path.timing.tabulated).

Checked against toppra called directly on the same joint path (its own spline of the
waypoints), against the limits sampled at the control rate along closed-loop runs on both
engines, and by finite differences of the table.
"""

import math

import numpy as np
import pytest
from conftest import ROOT, paper_config_dict, pfollow, write_config
from finite_difference import derivative

import pfollow as pf
from pfollow.io.config import ConfigError
from pfollow.io.experiment import build_configured
from pfollow.path.timing.tabulated import PiecewiseQuadratic
from pfollow.planning import JointPathFunctions, TimeOptimal, walk_path
from pfollow.planning.time_optimal import limit_ratios

RTR_EXAMPLE = ROOT / "configs/examples/rtr_time_optimal.yaml"
UR5_EXAMPLE = ROOT / "configs/examples/ur5_time_optimal.yaml"
ON_HELIX = np.array([0.0, -0.9949874377, 1.4706289057])


def test_table_is_c1_with_piecewise_constant_acceleration():
    t = np.array([0.0, 0.3, 1.0, 1.2, 2.0])
    sd = np.array([0.0, 1.0, 1.5, 0.7, 0.0])
    s = np.r_[0.0, np.cumsum(0.5 * (sd[1:] + sd[:-1]) * np.diff(t))]
    law = PiecewiseQuadratic(t, s, sd)
    mids = 0.5 * (t[1:] + t[:-1])
    for x in np.r_[mids, 0.1, 1.9, 2.5, -0.5]:
        sample = law(x)
        assert sample.s_dot == pytest.approx(derivative(lambda y: law(y).s, x, 1e-5), abs=1e-8)
        np.testing.assert_allclose(sample, [v.item() for v in law.sample(np.array(x))], atol=1e-12)
    np.testing.assert_allclose([law(x).s_ddot for x in mids], np.diff(sd) / np.diff(t), atol=1e-12)
    np.testing.assert_allclose([law(x).s for x in t], s, atol=1e-14)  # through the knots
    with pytest.raises(pf.InvalidParameter, match="constant-acceleration"):
        PiecewiseQuadratic(t, s + np.r_[0, 0, 0.1, 0, 0], sd)


@pytest.fixture(scope="module")
def rtr_law(rtr):
    law = TimeOptimal(3.0)
    stage = pf.KinematicController(rtr, pf.Helix(), law)
    law.prepare(stage, ON_HELIX, 0.0, 1e-3)
    return stage, law


def test_traversal_equals_toppra_called_directly(rtr, rtr_law):
    """The same joint path's waypoints through toppra's own SplineInterpolator, the same
    limits: the traversal times agree within 1 %."""
    import toppra
    import toppra.algorithm
    import toppra.constraint as tc

    stage, law = rtr_law
    path = walk_path(JointPathFunctions(stage), ON_HELIX, 0.0, 3.0, 3.0 / 200)
    lim = law.limits
    v = 0.95 * lim.velocity
    tau = 0.8 * lim.torque
    data = rtr.model.createData()
    import pinocchio as pin

    constraints = [
        tc.JointVelocityConstraint(np.c_[-v, v]),
        tc.JointTorqueConstraint(lambda q, dq, ddq: pin.rnea(rtr.model, data, q, dq, ddq),
                                 np.c_[-tau, tau], np.zeros(3),
                                 discretization_scheme=tc.DiscretizationType.Interpolation),
    ]  # fmt: skip
    spline = toppra.SplineInterpolator(path.s, path.q)
    algorithm = toppra.algorithm.TOPPRA(constraints, spline, gridpoints=path.s,
                                        parametrizer="ParametrizeConstAccel")  # fmt: skip
    direct = algorithm.compute_trajectory(0.0, 0.0).duration
    assert law.profile.traversal_time == pytest.approx(direct, rel=0.01)
    assert law.profile.limit_scale <= 1.0


def test_profile_keeps_the_limits_between_grid_points(rtr, rtr_law):
    """Sampled every 0.1 ms (ten times the control rate) along the whole profile, the joint
    speeds and the model's torques keep within the margin-scaled limits."""
    stage, law = rtr_law
    functions = JointPathFunctions(stage)
    times = np.arange(0.0, law.profile.traversal_time, 1e-4)
    s, sd, sdd = law.profile.timing.sample(times)
    path = walk_path(functions, ON_HELIX, 0.0, 3.0, 0.002)
    worst_v, worst_tau = 0.0, 0.0
    for k in range(0, len(times), 37):  # a spread of samples, each solved exactly
        q, _ = functions.solve(path.q[np.searchsorted(path.s, s[k]) - 1], s[k])
        d1, d2, _ = functions.rates(q, s[k])
        v, a = d1 * sd[k], d1 * sdd[k] + d2 * sd[k] ** 2
        worst_v = max(worst_v, np.max(np.abs(v) / (0.95 * law.limits.velocity)))
        tau = rtr.inverse_dynamics(q, v, a)
        worst_tau = max(worst_tau, np.max(np.abs(tau) / (0.8 * law.limits.torque)))
    assert worst_v <= 1 + 1e-5 and worst_tau <= 1 + 1e-5  # the check's interpolant: 1e-6
    assert max(worst_v, worst_tau) > 0.99  # time-optimal: some limit is active
    assert law.profile.worst["torque"] <= 1 + 1e-6


def test_the_control_rate_check_on_a_curved_joint_path():
    """The profile's check (its largest ratios to the margin-scaled limits, sampled at the
    control rate) against the same ratios computed here on exact projections: v = q' s_d',
    a = q' s_d'' + q'' s_d'^2, tau = rnea(q, v, a). On the UR5 example's own profile (whose
    largest torque is at rest, against gravity), and at a constant 0.5 m/s along the same
    bending joint path on the arm without gravity, where the torque is the motion's and the
    q'' s_d'^2 term moves its ratio well beyond the tolerance."""
    from pfollow.planning.time_optimal import MAX_CHECK_SAMPLES, _control_rate_check, _HermitePath

    exp = build_configured(UR5_EXAMPLE, [])
    law, stage, robot = exp.timing, exp.controller.kinematic, exp.model
    functions = JointPathFunctions(stage)
    profile = law.profile.timing
    path = walk_path(functions, exp.q0, float(profile.s[0]), float(profile.s[-1]), 0.01)
    dt = exp.config.simulation.dt
    lo, hi = float(profile.s[0]), float(profile.s[-1])
    steady = PiecewiseQuadratic(np.array([0.0, (hi - lo) / 0.5]), np.array([lo, hi]),
                                np.array([0.5, 0.5]))  # fmt: skip

    def ratios(timing, power: int) -> tuple[float, float]:
        period = max(dt, timing.duration / MAX_CHECK_SAMPLES)
        times = np.r_[np.arange(0.0, timing.duration, period), timing.duration]
        s, sd, sdd = timing.sample(times)
        s = np.clip(s, lo, hi)
        speed, torque = 0.0, 0.0
        for k in range(len(times)):
            q, _ = functions.solve(path.q[max(np.searchsorted(path.s, s[k]) - 1, 0)], s[k])
            d1, d2, _ = functions.rates(q, s[k])
            v = d1 * sd[k]
            tau = robot.inverse_dynamics(q, v, d1 * sdd[k] + d2 * sd[k] ** power)
            speed = max(speed, np.max(np.abs(v) / (law.margins[0] * law.limits.velocity)))
            torque = max(torque, np.max(np.abs(tau) / (law.margins[2] * law.limits.torque)))
        return speed, torque

    worst = law.profile.worst
    assert (worst["velocity"], worst["torque"]) == pytest.approx(ratios(profile, 2), rel=1e-5)
    weightless = robot.model.copy()
    weightless.gravity.linear[:] = 0.0
    robot = pf.Robot(weightless, robot.frame)
    check = _control_rate_check(steady, _HermitePath(path), robot, law.limits, dt, law.margins)
    exact, wrong = ratios(steady, 2), ratios(steady, 1)
    # (the interpolant's second derivative between the walk's points: 5e-5 of the torque)
    assert (check["velocity"], check["torque"]) == pytest.approx(exact, rel=1e-3)
    assert abs(wrong[1] - exact[1]) > 5e-3 * exact[1]  # the term is seen, five times over


@pytest.mark.parametrize("config", [RTR_EXAMPLE, UR5_EXAMPLE], ids=["rtr", "ur5"])
def test_closed_loop_within_limits_on_both_engines(config):
    """The shipped examples, plant = model, every control sample recorded: the torque and the
    joint speeds stay within the limits, the engines agree, the path ends where it should."""
    runs = {}
    for engine in ("compiled", "pinocchio"):
        experiment = build_configured(str(config), [f"simulation.engine={engine}"])
        result = experiment.run()
        assert result.ok, result.message
        ratios = limit_ratios(experiment.timing.limits, result.v, result.u)
        assert ratios["torque"].max() < 1.0 and ratios["velocity"].max() < 1.0
        assert ratios["torque"].max() > 0.75  # the profile used the 80 % it was given
        runs[engine] = result
    np.testing.assert_allclose(runs["compiled"].q, runs["pinocchio"].q, atol=1e-8)
    law, run = experiment.timing, runs["compiled"]
    after = run.t > law.profile.traversal_time
    assert np.all(run.xi_d[after, 0] == pytest.approx(law.profile.timing.s[-1]))
    assert np.abs(run.e_xi[:, 1:]).max() < 1e-3  # on the path throughout: within 1 mm
    assert np.abs(run.e_xi[-1]).max() < 1e-5  # and at rest at its end


def test_solution_is_cached(rtr):
    law = TimeOptimal(2.0)
    stage = pf.KinematicController(rtr, pf.Helix(), law)
    law.prepare(stage, ON_HELIX)
    first = law.profile
    again = TimeOptimal(2.0)
    again.prepare(pf.KinematicController(rtr, pf.Helix(), again, Kp=7.0), ON_HELIX)
    assert again.profile.cached and again.profile.solve_time == 0.0
    np.testing.assert_array_equal(again.profile.timing.s_dot, first.timing.s_dot)


def test_export_replays_a_time_optimal_run(tmp_path):
    """The law is a table that the generated C interpolates: export-c --check replays the
    recording through the exported controller."""
    rec = tmp_path / "rtr.h5"
    assert pfollow("run", RTR_EXAMPLE, "-o", rec, "--quiet").returncode == 0
    done = pfollow("export-c", RTR_EXAMPLE, "-o", tmp_path / "export", "--check", rec,
                   timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "agree" in done.stdout or "max" in done.stdout


def test_a_distance_beyond_the_reach_names_the_key():
    done = pfollow("check", UR5_EXAMPLE, "--set", "timing.distance=20")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "timing.distance" in lines[0] and "at most 12.7" in lines[0]


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["timing.start_speed=50"], "timing.start_speed"),
        (["timing.torque_margin=0"], "timing.torque_margin"),
        (["timing.torque_limits=[1, 2]"], "timing.torque_limits"),
        (["timing.torque_limits=none", "timing.velocity_limits=none"], "limits"),
        (["timing.grid=1"], "timing.grid"),
    ],
)
def test_bad_input_is_one_line_naming_the_key(tmp_path, overrides, key):
    data = paper_config_dict("linear_one_param")
    data["timing"] = {"kind": "time_optimal", "distance": 3.0}
    data["simulation"]["q0"] = ON_HELIX.tolist()
    path = write_config(tmp_path, data)
    args = [a for o in overrides for a in ("--set", o)]
    done = pfollow("check", path, *args)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0], lines


def test_library_error_before_prepare(rtr):
    law = TimeOptimal(1.0)
    with pytest.raises(pf.InvalidParameter, match="prepare"):
        law(0.5)
    with pytest.raises(pf.InvalidParameter, match="torque_margin"):
        TimeOptimal(1.0, torque_margin=1.5)
    with pytest.raises(ConfigError, match="velocity_limits"):
        build_configured(str(RTR_EXAMPLE), ["timing.velocity_limits=[0, 1, 1]"])


def test_start_and_end_speeds(rtr):
    """A profile that starts and ends moving: s_d' equals the speeds at the ends, and after
    the end s_d goes on at the end speed."""
    law = TimeOptimal(2.0, start_speed=0.3, end_speed=0.2)
    stage = pf.KinematicController(rtr, pf.Helix(), law)
    law.prepare(stage, ON_HELIX)
    T = law.profile.traversal_time
    assert law(0.0).s_dot == pytest.approx(0.3, abs=1e-9)
    assert law(T).s_dot == pytest.approx(0.2, abs=1e-9)
    after = law(T + 1.0)
    assert after.s_dot == pytest.approx(0.2) and after.s_ddot == 0.0
    assert after.s == pytest.approx(law(T).s + 0.2)
    rest = TimeOptimal(2.0)
    rest.prepare(pf.KinematicController(rtr, pf.Helix(), rest), ON_HELIX)
    assert rest.profile.traversal_time > T  # a moving start saves time


def test_a_tiny_control_period_costs_a_bounded_check(rtr):
    """dt = 1e-12 is a profile of 1e12 control periods: the control-rate check samples it at
    most MAX_CHECK_SAMPLES times (it allocated 11 TiB), and the profile is the one that a
    check at the grid's own resolution gives; a period that is not > 0 is refused."""
    from pfollow.planning.time_optimal import MAX_CHECK_SAMPLES

    law = TimeOptimal(2.0)
    law.prepare(pf.KinematicController(rtr, pf.Helix(), law), ON_HELIX, 0.0, 1e-12)
    coarse = TimeOptimal(2.0)
    period = law.profile.timing.duration / MAX_CHECK_SAMPLES
    coarse.prepare(pf.KinematicController(rtr, pf.Helix(), coarse), ON_HELIX, 0.0, period)
    np.testing.assert_allclose(law.profile.timing.s_dot, coarse.profile.timing.s_dot, atol=1e-12)
    for dt in (0.0, -1e-3, math.nan):
        bad = TimeOptimal(2.0)
        with pytest.raises(pf.InvalidParameter, match="dt"):
            bad.prepare(pf.KinematicController(rtr, pf.Helix(), bad), ON_HELIX, 0.0, dt)


SEGMENT = ROOT / "configs" / "examples" / "ur5_governed_line.yaml"
SEGMENT_TIMING = ["timing={kind: time_optimal, distance: 0.6, torque_margin: 0.8, "
                  "torque_limits: [342.151, 104.078, 25.958]}"]  # fmt: skip


def test_a_finite_path_to_its_end():
    """The whole 0.6-m line (s0 + distance at the segment's end to round-off: the foot point
    of q0 is 8.8e-11 m): the walk's dq/ds and d2q/ds2 at the last point are the path's (their
    finite differences over the last grid step, not the zeros of a hold at the end, which bent
    toppra's last interval until the control-rate check's rescaling left no profile); the
    profile comes to rest at the end within the limits at the control rate, its limits scaled
    by 0.99998 at most."""
    experiment = build_configured(str(SEGMENT), SEGMENT_TIMING)
    law = experiment.timing
    path = law.path
    h = path.s[-1] - path.s[-2]
    assert path.s[-1] == pytest.approx(0.6, abs=1e-12)
    slope = (path.q[-1] - path.q[-2]) / h
    np.testing.assert_allclose(path.dq_ds[-1], slope + 0.5 * h * path.d2q_ds2[-1], atol=1e-3)
    curvature = (path.dq_ds[-1] - path.dq_ds[-2]) / h
    np.testing.assert_allclose(path.d2q_ds2[-1], curvature, rtol=0.05, atol=1e-3)
    assert np.abs(path.dq_ds[-1]).max() > 0.5
    assert law.profile.timing.s_dot[-1] == 0.0 and law.profile.limit_scale > 0.999
    assert max(law.profile.worst.values()) <= 1 + 1e-6


def test_a_distance_past_a_finite_path_says_by_how_much():
    """0.7 m on the 0.6-m segment: refused in one line saying by how much, in words."""
    with pytest.raises(ConfigError, match=r"past the path's end .* by 100 mm; at most 0\.6 m"):
        build_configured(str(SEGMENT), ["timing.distance=0.7"])
