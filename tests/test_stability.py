"""The damping gain's stability bound, divergence named as such, and defaults safe on light and
heavy arms alike."""

import numpy as np
import pytest
from conftest import ROOT, paper_config_dict, pfollow

from pfollow import Diverged, Robot
from pfollow.control import ComputedTorque
from pfollow.engines.stability import RK4_REAL_AXIS, damping_bound
from pfollow.io.config import load_config, parse_config
from pfollow.io.experiment import build_experiment

EXAMPLES = sorted((ROOT / "configs" / "examples").glob("*.yaml"))

FINGER = {
    "robot": {"example": "finger_edu", "frame": "finger_tip_link"},
    "path": {"kind": "circle", "radius": 0.05, "origin": [0.0, -0.087, 0.03]},
    "timing": {"kind": "constant_speed", "speed": 0.02},
    "controller": {"kinematic": {"Kp": 1.0}, "dynamic": {"kind": "non_adaptive"}},
    "simulation": {"duration": 0.5, "dt": 0.001, "integrator": "euler", "control": "sampled",
                   "q0": [0.1, 0.5, -1.0]},
}  # fmt: skip
"""example-robot-data's finger_edu (0.34 kg, min eig M = 1.3e-4 kg m^2) following a circle."""


def test_rk4_stability_interval():
    def growth(z):
        return abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)

    assert growth(-RK4_REAL_AXIS) == pytest.approx(1.0, abs=1e-12)
    assert growth(-0.999 * RK4_REAL_AXIS) < 1.0 < growth(-1.001 * RK4_REAL_AXIS)


def test_bound_is_the_generalised_eigenvalue(rtr, rng):
    """dt lambda_max(M^-1 Kd): for Kd = c M(q) at one of the sampled q it is at least dt c,
    and for a scalar Kd it is dt Kd / min eig M."""
    q = np.array([0.3, -0.5, 1.2])
    bound = damping_bound(rtr, 7.0 * rtr.mass_matrix(q), 1e-3, extra=(q,))
    assert bound.value >= 7e-3 * (1 - 1e-12)
    scalar = damping_bound(rtr, 50.0 * np.eye(3), 2e-3, samples=50)
    assert scalar.value == pytest.approx(2e-3 * 50.0 / scalar.min_inertia, rel=1e-10)
    assert scalar.limit == 2.0
    assert damping_bound(rtr, np.eye(3), 1e-3, "rk4", "continuous").limit == RK4_REAL_AXIS
    assert damping_bound(rtr, np.eye(3), 1e-3, "rk4", "sampled").limit == 2.0  # held torque


@pytest.mark.parametrize("engine", ["pinocchio", "compiled"])
def test_a_light_arm_with_a_heavy_arms_kd_diverges_and_says_so(engine):
    data = {**FINGER, "controller": {"dynamic": {"kind": "non_adaptive", "Kd": 100.0}}}
    data["simulation"] = {**FINGER["simulation"], "engine": engine}
    exp = build_experiment(parse_config(data))
    result = exp.run()
    assert result.status == "failed" and isinstance(result.error, Diverged)
    assert result.error.time == pytest.approx(0.002)
    message = str(result.error)
    assert "grows without bound" in message and "likely cause: the damping gain Kd" in message
    assert "divide Kd by more than" in message
    assert exp.simulator.damping_bound().value > 100  # dt Kd / min eig M, about 770


def test_the_default_kd_follows_the_arm():
    exp = build_experiment(parse_config(FINGER))
    bound = exp.simulator.damping_bound()
    assert bound.stable and bound.margin > 3
    exp.config.simulation.duration = 5.0
    result = exp.run()
    errors = abs(result.xi - result.xi_d).max(axis=1)
    assert result.ok and errors[-1] < 2e-3 and errors[-1] < 0.02 * errors.max()


@pytest.mark.parametrize(
    "name, frame",
    [("finger_edu", "finger_tip_link"), ("ur3", "tool0"), ("ur5", "tool0"),
     ("ur10", "tool0"), ("so100", "jaw"), ("kinova", "j2s6s200_end_effector")],
)  # fmt: skip
def test_the_default_kd_is_stable_on_example_arms(name, frame):
    robot = Robot.from_example(name, frame)
    bound = damping_bound(robot, ComputedTorque(robot).Kd, 1e-3)
    assert bound.stable, bound.describe()


@pytest.mark.parametrize("path", [*EXAMPLES, ROOT / "configs/paper/robust_friction.yaml"],
                         ids=lambda p: p.stem)  # fmt: skip
def test_shipped_configs_are_within_the_bound(path):
    exp = build_experiment(load_config(path), path.parent)
    assert exp.simulator.damping_bound().stable


def test_check_warns_and_strict_refuses(tmp_path):
    import yaml

    data = {**FINGER, "controller": {"dynamic": {"kind": "non_adaptive", "Kd": 100.0}}}
    path = tmp_path / "finger.yaml"
    path.write_text(yaml.safe_dump(data))
    out = pfollow("check", path)
    assert out.returncode == 0
    assert "pfollow: warning: controller.dynamic.Kd: dt lambda_max(M^-1 Kd) reaches" in out.stderr
    strict = pfollow("check", path, "--strict")
    assert strict.returncode == 2 and "e_dot loop is unstable" in strict.stderr
    paper = paper_config_dict()
    path.write_text(yaml.safe_dump(paper))
    out = pfollow("check", path, "--strict")
    assert out.returncode == 0 and "Kd may grow" in out.stdout
