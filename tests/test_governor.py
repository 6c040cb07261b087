"""The governed timing law (pfollow.planning.governor): its kinematic rates along the governed
motion by finite differences, the interval problem against its definition, both engines alike
(the compiled engine differentiates the torque in s_d'', the pinocchio engine evaluates the
law at two values of it), the shipped example within its limits, and bad input."""

import casadi as ca
import numpy as np
import pytest
from conftest import ROOT, pfollow

from pfollow import Helix, KinematicController
from pfollow.engines.arm import SymbolicArm
from pfollow.engines.cascade import kinematic_outputs
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.planning import Governed

EXAMPLE = ROOT / "configs" / "examples" / "ur5_governed.yaml"
SEGMENT = ROOT / "configs" / "examples" / "ur5_governed_line.yaml"
SPLINE = ROOT / "configs" / "examples" / "rtr_spline_governed.yaml"
RTR_ON_HELIX = np.array([0.0, -0.9949874377, 1.4706289057])
LIMITS = [100.0, 800.0, 200.0]


def _example(overrides=()):
    return build_experiment(load_config(EXAMPLE, list(overrides)), EXAMPLE.parent)


@pytest.fixture(scope="module")
def governed_rtr(rtr):
    law = Governed(0.5, 3.0, torque_limits=LIMITS)
    stage = KinematicController(rtr, Helix(), law, Kp=1.5)
    law.prepare(stage, RTR_ON_HELIX, 0.0, 1e-3)
    return law, stage


def test_theta_ddot_ref_is_the_rate_along_the_governed_motion(governed_rtr, rng):
    """theta_ddot_ref with (s_d, s_d', s_d'') as the law's state and choice equals the
    derivative of theta_dot_ref along (t + h, q + h v, s_d + h s_d' + h^2 s_d''/2,
    s_d' + h s_d''), by central differences: a term of s_d' or s_d'' missing from the clock
    construction would show."""
    law, stage = governed_rtr
    arm = SymbolicArm(stage.robot)
    t, hint = ca.SX.sym("t"), ca.SX.sym("hint")
    q, v = ca.SX.sym("q", 3), ca.SX.sym("v", 3)
    outs, _ = kinematic_outputs(stage, arm, t, q, v, hint)
    z, sdd = law.state_symbols, law.acceleration_symbol
    names = ("theta_dot_ref", "theta_ddot_ref", "xi_d", "s")
    f = ca.Function("k", [t, q, v, hint, z, sdd], [outs[n] for n in names])
    h = 1e-6
    for _ in range(3):
        qn = RTR_ON_HELIX + rng.normal(scale=0.02, size=3)
        vn = rng.normal(scale=0.3, size=3)
        s_d, s_dot, s_ddot = 0.2 + 0.1 * rng.random(), 0.4 * rng.random(), rng.normal()
        values = f(0.3, qn, vn, 0.0, [s_d, s_dot], s_ddot)
        _, a_ref, xi_d, s = (np.asarray(x).ravel() for x in values)
        assert xi_d[0] == pytest.approx(s_d, abs=1e-15)

        def v_ref(sign):
            dt = sign * h
            zz = [s_d + s_dot * dt + 0.5 * s_ddot * dt * dt, s_dot + s_ddot * dt]
            return np.asarray(f(0.3 + dt, qn + dt * vn, vn, s[0], zz, s_ddot)[0]).ravel()

        fd = (v_ref(1) - v_ref(-1)) / (2 * h)
        np.testing.assert_allclose(a_ref, fd, rtol=1e-5, atol=1e-6)


def _wanted(law, s, s_dot, lo):
    """The governor's wanted acceleration (module docstring, step 3) in numpy."""
    v_top, a_top = (float(y) for y in law._ceiling_at(ca.DM(s)))
    end = float(law.profile.grid[-1])
    D = min(law.deceleration, max(-0.25 * lo, 1e-3 * law.deceleration))
    remaining, k_end = max(end - s, 0.0), 0.25 / law.dt
    root, line = np.sqrt(2 * D * remaining), k_end * remaining
    v_end, a_end = (line, -k_end * line) if line < root else (root, -D)
    v_c, a_c = (v_top, a_top) if v_top < law.speed else (law.speed, 0.0)
    terminal = v_end <= v_c
    if terminal:
        v_c, a_c = v_end, a_end
    along = min(1.0, s_dot / v_c) if v_c > 1e-9 else 1.0
    gain = k_end if terminal and line < root else law.speed_gain
    wanted = a_c * along + gain * (v_c - s_dot)
    if terminal and s_dot > v_end:
        wanted = min(wanted, -(s_dot**2) / (2 * max(end - s, 1e-9)))
    return wanted


def test_the_interval_problem(governed_rtr, rng):
    """The chosen s_d'' against its definition, on random torques u = u0 + b s_d'' and
    states along the whole path, its end and past it: within every joint's limit when an
    s_d'' can be (and then the wanted acceleration clipped to the feasible interval: nothing
    is lost where the limits allow it), and always within the bounds by construction, |s_d''|
    <= A and s_d' + dt s_d'' in [0, v_nom]."""
    law, _ = governed_rtr
    u0, b, zs = ca.SX.sym("u0", 3), ca.SX.sym("b", 3), ca.SX.sym("z", 2)
    f = ca.Function("g", [u0, b, zs], [law.symbolic_acceleration(u0, b, zs[0], zs[1])])
    lim = law.online_margin * np.asarray(LIMITS)
    end = float(law.profile.grid[-1])
    feasible = terminal = 0
    for _ in range(600):
        u0n = rng.normal(scale=80.0, size=3)
        bn = rng.normal(scale=20.0, size=3) * (rng.random(3) > 0.2)  # some joints indifferent
        s, s_dot = end * rng.uniform(-0.05, 1.05), law.speed * rng.random()
        x = float(f(u0n, bn, [s, s_dot]))
        assert abs(x) <= law.bound * (1 + 1e-12)
        assert -1e-12 <= s_dot + law.dt * x <= law.speed + 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            ends = np.sort(np.c_[(-lim - u0n) / bn, (lim - u0n) / bn], axis=1)
        active = np.abs(bn) > 1e-12
        lo = ends[active, 0].max(initial=-1e12)
        hi = ends[active, 1].min(initial=1e12)
        stuck = np.any(~active & (np.abs(u0n) > lim))
        lowest = max(-law.bound, -s_dot / law.dt)
        highest = min(law.bound, (law.speed - s_dot) / law.dt)
        if lo <= hi and lowest <= lo and hi <= highest and not stuck:
            feasible += 1
            terminal += s > end - 0.5
            assert lo - 1e-9 <= x <= hi + 1e-9
            u = u0n + bn * x
            assert np.all(np.abs(u) <= lim * (1 + 1e-9))
            wanted = _wanted(law, s, s_dot, lo)
            assert x == pytest.approx(min(max(wanted, lo), hi), rel=1e-9, abs=1e-9)
    assert feasible > 50 and terminal > 10


def test_the_terminal_deceleration_is_the_largest_the_nominal_arm_keeps(governed_rtr):
    """D against its definition, by rnea on the walked joint path: braking at -D from rest
    and from min(v_nom, v_topp, v_end) takes at most a quarter of the torque the nominal arm
    has left beside its weight and speed terms (torque_margin x the limits, less |tau(v, 0)|)
    at every grid point where v_end binds (and the one before); at 1.01 D some point takes
    more."""
    import pinocchio as pin

    law, stage = governed_rtr
    model, data = stage.robot.model, stage.robot.model.createData()
    path = law.path
    limit = law.margins[2] * law.limits.torque
    remaining = path.s[-1] - path.s
    ceiling = np.minimum(law.speed, law.profile.timing.s_dot)

    def worst(D):
        v_end = np.sqrt(2 * D * remaining)
        binds = v_end <= ceiling
        binds[:-1] |= binds[1:]
        top = np.minimum(v_end, ceiling)
        ratio = 0.0
        for k in np.flatnonzero(binds):
            q, d1, d2 = path.q[k], path.dq_ds[k], path.d2q_ds2[k]
            for v in (0.0, top[k]):
                moving = pin.rnea(model, data, q, d1 * v, d2 * v * v)
                braking = pin.rnea(model, data, q, d1 * v, -d1 * D + d2 * v * v) - moving
                room = 0.25 * (limit - np.abs(moving))
                ratio = max(ratio, float(np.max(np.abs(braking) / room)))
        return ratio

    assert law.deceleration > 0.1
    assert worst(law.deceleration) <= 1.0 + 1e-9
    assert worst(1.01 * law.deceleration) > 1.0


def test_the_ceiling_is_the_offline_profile(governed_rtr, rng):
    """The ceiling (v_topp, a_topp) against numpy: v_topp^2 the linear interpolation of the
    profile's s_dot^2 in s (np.interp), a_topp half its slope on the interval, at random
    points, at the grid's points and outside the profile (the end speeds, no acceleration);
    and the same numbers through an SX graph (the call the engines compile)."""
    law, _ = governed_rtr
    grid, speed = law.profile.timing.s, law.profile.timing.s_dot
    squared = speed**2
    x = ca.SX.sym("x")
    traced = ca.Function("ceiling", [x], list(law._ceiling_at(x)))
    inner = grid[0] + (grid[-1] - grid[0]) * rng.random(200)
    points = np.r_[inner, grid[1:-1], grid[0] - 0.5, grid[-1] + 0.5]
    for s in points:
        v_top, a_top = (float(y) for y in law._ceiling_at(ca.DM(s)))
        v_sx, a_sx = (float(y) for y in traced(s))
        assert (v_sx, a_sx) == (v_top, a_top)
        assert v_top**2 == pytest.approx(np.interp(s, grid, squared), rel=1e-9, abs=1e-12)
        if grid[0] <= s < grid[-1]:
            j = min(np.searchsorted(grid, s, side="right") - 1, len(grid) - 2)
            slopes = np.diff(squared) / np.diff(grid)
            at_kink = np.isclose(s, grid[j], rtol=0, atol=1e-12) and j > 0  # either side's
            allowed = [slopes[j], slopes[j - 1]] if at_kink else [slopes[j]]
            assert any(a_top == pytest.approx(0.5 * a, rel=1e-9, abs=1e-12) for a in allowed)
        else:
            assert a_top == 0.0
    assert law._ceiling_at(ca.DM(grid[0] - 0.5))[0] == pytest.approx(speed[0], abs=1e-12)
    assert float(law._ceiling_at(ca.DM(grid[-1] + 0.5))[0]) == pytest.approx(speed[-1], abs=1e-12)


@pytest.mark.parametrize(
    "source, duration, offset", [(EXAMPLE, 2.0, 2e-3), (SEGMENT, 1.0, 2e-3), (SPLINE, 3.3, 0.04)],
    ids=["helix", "segment", "spline"],
)  # fmt: skip
def test_both_engines_brake_in_time_within_the_limits(source, duration, offset):
    """The shipped example (2 m of helix), the finite segment (the whole 0.6 m line, the same
    payload and limits) and the RTR's spline to its end (the URDF's efforts; its run starts
    3.6 cm off the path), to the end and past it, on both engines: the same run to 1e-9
    (the compiled engine's slope of u in s_d'' by automatic differentiation, the pinocchio
    engine's by two evaluations of the law); no saturated sample and u within the online
    limits at every step; s_d never backwards, s_d' under the nominal speed, at rest at the
    end and past it by far less than 1 mm (1.4e-6, 2.2e-6 and 0 m measured); the tool within
    ``offset`` of the path."""
    runs = {}
    for engine in ("compiled", "pinocchio"):
        overrides = [f"simulation.engine={engine}", f"simulation.duration={duration}"]
        exp = build_experiment(load_config(source, overrides), source.parent)
        runs[engine] = exp.run()
        assert runs[engine].status == "complete", runs[engine].message
    a, b = runs["compiled"], runs["pinocchio"]
    for key in ("q", "v", "xi_d", "a_hat"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=0, atol=1e-9)
    law = exp.timing
    limit = law.online_margin * law.limits.torque
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-11 * limit.max())
    assert np.all(np.abs(a.u) <= limit * (1 + 1e-9))
    assert not a.saturated.any()
    assert np.any(np.isclose(np.abs(a.u), limit, rtol=1e-6))  # the governor did bind
    s_d, end = a.xi_d[:, 0], float(law.profile.grid[-1])
    assert np.all(np.diff(s_d) >= -1e-12)
    speed = np.diff(s_d) / np.diff(a.t)
    assert speed.max() <= law.speed + 1e-9 and speed.max() > 0.9 * law.speed
    assert -1e-6 < s_d[-1] - end < 1e-4  # at the end, past it by far less than 1 mm
    assert speed[-20:].max() < 1e-6  # at rest
    assert np.linalg.norm(a.xi[:, 1:] - a.xi_d[:, 1:], axis=1).max() < offset


def test_without_the_governor_the_same_arm_saturates():
    """The comparison the example makes: the same arm, law and limits at constant speed
    saturates (so the test above is not passing for want of a challenge)."""
    exp = _example(["timing={kind: constant_speed, speed: 1.2}", "simulation.duration=0.3"])
    result = exp.run()
    assert result.saturated.any()


@pytest.mark.parametrize(
    "override, key",
    [
        ("timing.torque_limits=none", "timing.torque_limits"),
        ("timing.speed=0", "timing.speed"),
        ("timing.speed=-1", "timing.speed"),
        ("timing.start_speed=50", "timing.start_speed"),
        ("timing.online_margin=1.5", "timing.online_margin"),
    ],
)
def test_bad_input_is_one_line(override, key, tmp_path):
    proc = pfollow("check", str(EXAMPLE), "--set", override)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0], proc.stderr


def test_an_offline_profile_that_cannot_be_solved_is_one_line():
    """Torque limits below what holding the arm against gravity takes: toppra finds no
    profile, and the message names the timing key."""
    proc = pfollow("check", str(EXAMPLE), "--set", "timing.torque_limits=[1.0, 1.0, 1.0]")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "timing." in lines[0], proc.stderr


def test_a_pose_task_on_both_engines():
    """The governor on the UR5's 6-D task (all six joints, the tool's orientation held to the
    path frame), under torque limits: both engines alike to 1e-9, no saturated sample, u
    within the online limits, s_d' never above the nominal speed."""
    path = ROOT / "configs" / "examples" / "ur5_pose_payload.yaml"
    limits = "[60, 60, 30, 10, 10, 10]"
    overrides = [
        f"timing={{kind: governed, speed: 0.2, distance: 1.0, torque_limits: {limits}}}",
        f"plant.torque_limits={limits}", "simulation.duration=2.0", "output.record_every=1",
    ]  # fmt: skip
    runs = {}
    for engine in ("compiled", "pinocchio"):
        config = load_config(path, [*overrides, f"simulation.engine={engine}"])
        runs[engine] = build_experiment(config, path.parent).run()
        assert runs[engine].ok, runs[engine].message
    a, b = runs["compiled"], runs["pinocchio"]
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9)
    assert not a.saturated.any()
    assert np.all(np.abs(a.u) <= 0.98 * np.array([60, 60, 30, 10, 10, 10]) * (1 + 1e-9))
    speed = np.diff(a.xi_d[:, 0]) / np.diff(a.t)
    assert speed.max() <= 0.2 + 1e-9 and speed.max() > 0.19


def _v3(overrides):
    """V3 (eq. 44) along the shipped example with backstepping, on the true arm (the payload
    plant), and the run."""
    from pfollow import lyapunov_v3

    overrides = ["controller.dynamic.backstepping=true", "simulation.integrator=rk4", *overrides]
    exp = _example(overrides)
    result = exp.run(progress=None)
    assert result.status == "complete" and not result.saturated.any()
    a_true = exp.controller.dynamic.parametrization.values(exp.plant.robot)
    Gamma = float(exp.config.controller.dynamic.Gamma) * np.eye(len(a_true))
    return lyapunov_v3(result, exp.plant.robot, a_true, Gamma)


def test_v3_does_not_increase_under_continuous_control():
    """The proposition of docs/theory.md ("The governed path speed"): with backstepping, no
    clipped command and continuous control, V3' = -e_xi^T Kp e_xi - e_dot^T Kd e_dot whatever
    s_d'' the governor chooses (the error equations keep their form): V3 never increases along
    the governed run, where the governor binds from the start, to round-off."""
    V = _v3(["simulation.control=continuous", "simulation.duration=0.1"])
    assert np.diff(V).max() <= 1e-9 * V[0]
    assert V[-1] < 0.9 * V[0]


def test_the_sampled_data_effect_on_v3():
    """Under sampled control (the torque and s_d'' held over each period) V3 rises while the
    governor switches at the start: by 5.2, 0.48 and 0.055 times V3(0) at 500 Hz, 1 kHz and
    2 kHz (a trapezoid's at 1 kHz: 0.04). The rise shrinks faster than dt^2 as dt falls: it
    is the zero-order hold's, not the law's."""
    rises = []
    for dt in (0.002, 0.001, 0.0005):
        V = _v3(["simulation.control=sampled", f"simulation.dt={dt}", "simulation.duration=0.1"])
        rises.append(V.max() / V[0] - 1.0)
    assert rises[0] > 4 * rises[1] > 16 * rises[2] > 0
    assert 0.3 < rises[1] < 0.7
