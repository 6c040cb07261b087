"""The drive between controller and arm (sensors, delay, actuator) and the armature: each
effect against its definition, step by step on recorded runs, on both plants."""

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_CONFIGS, ROOT, RTR_URDF

from pfollow import Robot
from pfollow.engines.arm import SymbolicArm, check_against_pinocchio
from pfollow.exceptions import InvalidParameter
from pfollow.io.config import ConfigError, load_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import load_recording, recording_from_result, save_recording
from pfollow.model.drive import Drive, Sensors

FIRST = PAPER_CONFIGS / "linear_one_param.yaml"
PAYLOAD = ROOT / "configs" / "examples" / "ur5_payload.yaml"
STEPPED = ["simulation.control=sampled", "output.record_every=1"]


def _run(path, *overrides, duration=0.5):
    config = load_config(path, [f"simulation.duration={duration}", *STEPPED, *overrides])
    exp = build_experiment(config, path.parent)
    res = exp.run(progress=None)
    assert res.status == "complete", res.message
    return exp, res


def _euler_increments(exp, res, torque):
    """v[k+1] - v[k] - dt aba(q[k], v[k], torque[k]) on a semi-implicit Euler run of
    Pinocchio's plant (no disturbance): zero where ``torque`` is what acted."""
    robot = exp.plant.robot
    model, data = robot.model, robot.model.createData()
    dt = exp.config.simulation.dt
    acc = np.array(
        [pin.aba(model, data, q, v, u) for q, v, u in zip(res.q, res.v, torque, strict=True)]
    )
    return np.diff(res.v, axis=0) - dt * acc[:-1]


def test_the_encoder_is_a_staircase(rtr):
    """Without noise, q_m = Delta round(q / Delta), Delta = 2 pi / counts for the revolute
    joints and 1 / counts [m] for the prismatic one: within Delta / 2, on the grid, monotone."""
    state = Drive(Sensors(position_resolution=4096)).start(rtr, 1e-3, rtr.neutral(), np.zeros(3))
    delta = np.array([2 * np.pi, 1.0, 2 * np.pi]) / 4096
    qs = np.linspace(-1.0, 1.0, 2001)
    measured = np.array([state.measure(np.full(3, q), np.zeros(3))[0] for q in qs])
    np.testing.assert_allclose(measured, delta * np.round(qs[:, None] / delta), rtol=0, atol=0)
    assert np.all(np.abs(measured - qs[:, None]) <= delta / 2 + 1e-15)
    assert np.all(np.diff(measured, axis=0) >= 0) and np.all(np.diff(measured, axis=0).max(0) > 0)
    steps = np.diff(measured, axis=0) / delta  # whole quanta: one at most where Delta > dq
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    assert steps[:, [0, 2]].max() < 1.5


def test_the_noise_has_its_deviation_and_its_seed(rtr):
    sensors = Sensors(position_noise=[1e-3, 2e-3, 0.0], velocity_noise=0.05, seed=4)
    runs = []
    for _ in range(2):
        state = Drive(sensors).start(rtr, 1e-3, rtr.neutral(), np.zeros(3))
        q, v = np.full(3, 0.3), np.full(3, -0.2)
        runs.append(np.array([np.concatenate(state.measure(q, v)) for _ in range(20000)]))
    np.testing.assert_array_equal(runs[0], runs[1])
    std = runs[0].std(axis=0)
    np.testing.assert_allclose(std, [1e-3, 2e-3, 0.0, 0.05, 0.05, 0.05], rtol=0.03, atol=1e-12)


def test_the_differentiated_velocity_is_the_filtered_difference(rtr):
    """For q = c t from rest, the measured velocity is c (1 - (1 - alpha)^k) at sample k
    >= 1, alpha = 1 - exp(-2 pi f_c dt): the exact first-order response to a step."""
    dt, fc, c = 1e-3, 20.0, np.array([0.5, -0.1, 0.2])
    sensors = Sensors(velocity="differentiated", velocity_cutoff=fc)
    state = Drive(sensors).start(rtr, dt, np.zeros(3), np.zeros(3))
    alpha = 1 - math.exp(-2 * math.pi * fc * dt)
    got = np.array([state.measure(c * k * dt, c)[1] for k in range(200)])
    k = np.arange(200)[:, None]
    expected = c * (1 - (1 - alpha) ** k)
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("delay", [1, 3])
def test_the_delay_applies_the_command_of_n_periods_before(delay):
    """Semi-implicit Euler on Pinocchio's plant: v[k+1] = v[k] + dt aba(q[k], v[k],
    u[k - N]) with u = 0 before the first command arrives, to round-off; with the command of
    the same period (no delay assumed) the increments are off by far more."""
    exp, res = _run(FIRST, "simulation.integrator=euler", f"plant.delay_samples={delay}",
                    "simulation.engine=pinocchio")  # fmt: skip
    held = np.vstack([np.zeros((delay, 3)), res.u[:-delay]])
    right = _euler_increments(exp, res, held)
    wrong = _euler_increments(exp, res, res.u)
    assert np.abs(right).max() < 1e-12 * np.abs(np.diff(res.v, axis=0)).max() + 1e-13
    assert np.abs(wrong).max() > 1e-4


def test_the_actuator_is_a_first_order_response_whose_period_mean_acts():
    """With a 30 Hz actuator (and one period of delay) the torque on the arm in period k is
    w + (tau_k - w)(1 - e)/(a dt), tau_{k+1} = w + (tau_k - w) e, w the delayed command:
    recomputed here from the recorded u, it explains every velocity increment."""
    exp, res = _run(FIRST, "simulation.integrator=euler", "plant.delay_samples=1",
                    "plant.actuator.bandwidth=30", "simulation.engine=pinocchio")  # fmt: skip
    dt = exp.config.simulation.dt
    a_dt = 2 * math.pi * 30 * dt
    e = math.exp(-a_dt)
    tau, acting = np.zeros(3), []
    for w in np.vstack([np.zeros((1, 3)), res.u[:-1]]):
        acting.append(w + (tau - w) * (1 - e) / a_dt)
        tau = w + (tau - w) * e
    assert np.abs(_euler_increments(exp, res, np.array(acting))).max() < 1e-12
    assert (
        np.abs(_euler_increments(exp, res, np.vstack([np.zeros((1, 3)), res.u[:-1]]))).max() > 1e-4
    )


def test_the_recording_keeps_the_true_and_the_measured_state(tmp_path):
    """With sensors: q, v true and q_measured, v_measured what the controller saw (the
    staircase of 2^17 counts per turn); written and read back; absent without sensors."""
    overrides = ["plant.sensors={position_resolution: 131072, velocity: differentiated}"]
    exp, res = _run(FIRST, *overrides, duration=0.2)
    delta = np.array([2 * np.pi, 1.0, 2 * np.pi]) / 131072
    np.testing.assert_array_equal(res.q_measured, delta * np.round(res.q / delta))
    assert np.abs(res.v_measured - res.v).max() > 0
    path = save_recording(recording_from_result(res, exp), tmp_path / "r.h5")
    rec = load_recording(path)
    np.testing.assert_array_equal(rec.q_measured, res.q_measured)
    np.testing.assert_array_equal(rec.v_measured, res.v_measured)
    exp, res = _run(FIRST, duration=0.2)
    rec = load_recording(save_recording(recording_from_result(res, exp), tmp_path / "s.h5"))
    assert res.q_measured is None and rec.q_measured is None


def test_a_drive_runs_the_same_on_both_physics():
    """Sensors with noise, a delay and an actuator on the UR5 example: MuJoCo's RK4 and the
    pinocchio engine's RK4 on Pinocchio's plant give the same run to 1e-9 (the noise is
    seeded, the drive the same code)."""
    drive = ["plant.sensors={position_resolution: 131072, position_noise: 1e-5, "
             "velocity: differentiated, velocity_noise: 1e-3, seed: 3}",
             "plant.delay_samples=1", "plant.actuator.bandwidth=100", "plant.armature=0.05",
             "simulation.integrator=rk4"]  # fmt: skip
    _, ref = _run(PAYLOAD, *drive, "simulation.engine=pinocchio")
    _, mj = _run(PAYLOAD, *drive, "plant.physics=mujoco")
    np.testing.assert_allclose(mj.q, ref.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(mj.u, ref.u, rtol=0, atol=1e-9 * np.abs(ref.u).max())


def test_armature_is_the_model_s_on_every_engine(rtr):
    """Robot.with_armature adds to M's diagonal (Pinocchio's crba, the symbolic arm) and
    the energy; the compiled engine runs a plant with armature as the pinocchio engine does
    (to 1e-9), and the armature changes the run."""
    arm = rtr.with_armature([0.5, 0.2, 0.1])
    q = np.array([0.1, 0.2, 1.0])
    M = pin.crba(arm.model, arm.model.createData(), q)
    M0 = pin.crba(rtr.model, rtr.model.createData(), q)
    np.testing.assert_allclose(np.diag(M - M0), [0.5, 0.2, 0.1], atol=1e-12)
    assert check_against_pinocchio(SymbolicArm(arm)).worst[1] < 1e-9
    runs = [_run(FIRST, "plant.armature=[0.5, 0.2, 0.1]", f"simulation.engine={e}")[1]
            for e in ("pinocchio", "compiled")]  # fmt: skip
    assert runs[1].engine.name == "compiled"
    np.testing.assert_allclose(runs[1].q, runs[0].q, rtol=0, atol=1e-9)
    plain = _run(FIRST, "simulation.engine=compiled")[1]
    assert np.abs(plain.q - runs[1].q).max() > 1e-6


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["plant.sensors={position_noise: -1}"],
         "plant.sensors.position_noise: expected a number >= 0 or 3 of them, got -1"),
        (["plant.sensors={position_resolution: 0}"], "plant.sensors.position_resolution: 0"),
        (["plant.sensors={velocity: guessed}"], "plant.sensors.velocity"),
        (["plant.delay_samples=1.5"], "plant.delay_samples"),
        (["plant.delay_samples=-1"], "plant.delay_samples"),
        (["plant.delay_samples=1000000000"], "plant.delay_samples"),
        (["plant.sensors={seed: -5}"], "plant.sensors.seed"),
        (["plant.actuator.bandwidth=0"], "plant.actuator.bandwidth"),
        (["plant.armature=[1, 2]"], r"plant.armature: \[1.0, 2.0\]|plant.armature"),
        (["plant.armature=-1"], "plant.armature"),
        (["plant.delay_samples=1", "simulation.control=continuous"],
         "simulation.control: 'continuous': with a drive"),
        (["plant.delay_samples=1", "simulation.engine=compiled"],
         "simulation.engine: 'compiled' does not step a drive"),
    ],
    ids=["noise", "resolution", "velocity", "delay-fraction", "delay-negative", "delay-huge",
         "seed", "bandwidth",
         "armature-size", "armature-negative", "continuous", "compiled"],
)  # fmt: skip
def test_bad_drive_keys_are_one_line(overrides, message):
    extra = [] if any("control" in o for o in overrides) else ["simulation.control=sampled"]
    with pytest.raises(ConfigError, match=message):
        build_experiment(load_config(FIRST, [*extra, *overrides]), FIRST.parent)


def test_the_config_s_delay_bound_is_the_drive_s():
    from pfollow.io.config import MAX_DELAY_SAMPLES
    from pfollow.model.drive import MAX_DELAY

    assert MAX_DELAY_SAMPLES == MAX_DELAY


def test_the_drive_refuses_bad_values_in_python():
    with pytest.raises(InvalidParameter, match="delay_samples: 2.0 must be a whole number"):
        Drive(delay_samples=2.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter, match="sensors.velocity_cutoff: 0.0 must be"):
        Sensors(velocity_cutoff=0.0)
    robot = Robot.from_urdf(RTR_URDF, "tool")
    with pytest.raises(InvalidParameter, match="position_noise: expected a number >= 0 or 3"):
        Drive(Sensors(position_noise=[1.0, 2.0])).start(robot, 1e-3, robot.neutral(), np.zeros(3))
