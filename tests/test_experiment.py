"""Experiments built from configs: general paths and timing laws in closed loop."""

import numpy as np
import pytest
from conftest import RTR_URDF, paper_config_dict

from pfollow.io.config import ConfigError, load_config, parse_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import recording_from_result
from pfollow.path.curves import ParallelTransport, Placed

ROOT = RTR_URDF.parents[1]


def test_spline_is_followed_to_its_end():
    config = load_config(
        ROOT / "configs" / "examples" / "rtr_spline.yaml",
        ["simulation.integrator=euler", "simulation.control=sampled", "simulation.dt=0.002"],
    )
    exp = build_experiment(config, ROOT / "configs" / "examples")
    assert isinstance(exp.curve, ParallelTransport)
    rec = recording_from_result(exp.run(), exp)
    assert rec.status == "complete"
    L = exp.curve.s_max
    assert rec.s_d[-1] == pytest.approx(L, abs=1e-12)  # held at the end
    assert rec.path_end_time == pytest.approx(L / 0.2, abs=0.01)
    assert abs(rec.s[-1] - L) < 5e-3
    assert np.abs(rec.e_xi[-1, 1:]).max() < 2e-3
    assert np.abs(rec.e_xi[0]).max() > 0.02


def _rtr_config(path: dict, timing: dict, duration=4.0, q0=(0.0, -0.8174, 1.2451)):
    data = paper_config_dict()
    data["path"] = path
    data["timing"] = timing
    data["controller"] = {"kinematic": {"Kp": 1.0}, "dynamic": {"kind": "non_adaptive", "Kd": 50.0}}
    data["simulation"].update(
        duration=duration, dt=0.002, integrator="euler", control="sampled", q0=list(q0)
    )
    return parse_config(data)


def test_straight_line_with_the_parallel_frame():
    config = _rtr_config(
        {"kind": "line", "start": [1.21, 0.0, 0.13], "end": [1.0, 0.6, 0.4], "frame": "parallel"},
        {"kind": "trapezoidal", "distance": 0.6, "v_max": 0.2, "a_max": 0.4},
    )
    exp = build_experiment(config)
    res = exp.run()
    assert res.ok, res.message
    assert np.abs(res.e_xi[-1]).max() < 0.2 * np.abs(res.e_xi[0]).max()


def test_line_with_frenet_is_an_error_naming_parallel():
    config = _rtr_config(
        {"kind": "line", "start": [1.2, 0, 0.1], "end": [1.0, 0.6, 0.4]},
        {"kind": "constant_speed", "speed": 0.1},
    )
    with pytest.raises(ConfigError, match="path.frame: parallel"):
        build_experiment(config)


def test_placed_helix_and_quintic_timing():
    config = _rtr_config(
        {
            "kind": "helix",
            "radius": 1.0,
            "pitch": 0.5,
            "origin": [0, 0, -0.3],
            "rotation": [0.0, 0.0, 0.5],
        },
        {"kind": "quintic", "s0": 0.0, "s1": 0.5, "duration": 3.0},
        q0=(0.5, -0.9, 1.4),
    )
    exp = build_experiment(config)
    assert isinstance(exp.curve, Placed)
    res = exp.run()
    assert res.ok, res.message
    assert res.s_d[-1] == pytest.approx(0.5)
    assert np.abs(res.e_xi[-1]).max() < 0.1 * np.abs(res.e_xi[0]).max()


def test_path_and_timing_validation():
    data = paper_config_dict()
    data["path"] = {"kind": "spiral"}
    with pytest.raises(ConfigError, match="path"):
        parse_config(data)
    data["path"] = {"kind": "helix", "frame": "bishop"}
    with pytest.raises(ConfigError, match="path.frame"):
        parse_config(data)
    data["path"] = {"kind": "helix", "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}
    with pytest.raises(ConfigError, match="path.rotation"):
        build_experiment(parse_config(data))
    data["path"] = {"kind": "helix"}
    data["timing"] = {"kind": "trapezoidal", "distance": 1.0, "v_max": -1.0, "a_max": 1.0}
    with pytest.raises(ConfigError, match="timing.v_max"):
        parse_config(data)


def test_spline_points_from_csv(tmp_path):
    phi = np.linspace(0, 1.2, 8)
    pts = np.c_[1.2 * np.cos(phi), 1.2 * np.sin(phi), 0.1 + 0.1 * np.sin(3 * phi)]
    (tmp_path / "path.csv").write_text("x,y,z\n" + "\n".join(",".join(map(str, p)) for p in pts))
    config = _rtr_config(
        {"kind": "spline", "points": "path.csv", "frame": "parallel"},
        {"kind": "constant_speed", "speed": 0.2},
    )
    exp = build_experiment(config, tmp_path)
    assert exp.curve.s_max == pytest.approx(1.4647, abs=1e-3)
    assert config.path.points == str((tmp_path / "path.csv").resolve())
    bad = _rtr_config(
        {"kind": "spline", "points": "missing.csv", "frame": "parallel"},
        {"kind": "constant_speed", "speed": 0.2},
    )
    with pytest.raises(ConfigError, match="missing.csv"):
        build_experiment(bad, tmp_path)


def test_saturation_is_recorded_and_reported(tmp_path):
    import subprocess
    import sys

    from pfollow.io.recording import load_recording

    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "pfollow.cli",
            "run",
            str(ROOT / "configs" / "paper" / "linear_one_param.yaml"),
            "--set",
            "simulation.duration=3",
            "--set",
            "plant.torque_limits=[100, 420, 15]",
            "-o",
            str(tmp_path / "s.h5"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "torque saturated: joint3" in out.stdout
    rec = load_recording(tmp_path / "s.h5")
    assert rec.saturated.shape == rec.u.shape and rec.saturated[:, 2].any()
    assert not rec.saturated[:, 0].any()
    assert rec.saturation_time[2] > 0 and np.isnan(rec.saturation_start[0])
    assert np.all(np.abs(rec.u[rec.saturated[:, 2], 2]) > 15)


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_continuous_joints_integrate_on_the_manifold(integrator):
    """Kinova: joint 1 is continuous (nq = 2, nv = 1); q0 may be given as joint angles."""
    data = paper_config_dict()
    data["robot"] = {
        "example": "kinova",
        "frame": "j2s6s200_end_effector",
        "locked_joints": {
            "j2s6s200_joint_4": 0.0,
            "j2s6s200_joint_5": 1.0,
            "j2s6s200_joint_6": 0.0,
        },
    }
    data["path"] = {"kind": "helix", "radius": 0.35, "pitch": 0.2, "origin": [0, 0, 0.4]}
    data["timing"] = {"kind": "constant_speed", "speed": 0.05}
    data["controller"] = {"kinematic": {"Kp": 1.0}, "dynamic": {"kind": "non_adaptive", "Kd": 20}}
    data["simulation"].update(
        duration=3.0, dt=0.002, q0=[-1.5443, 3.6355, 0.2538], integrator=integrator
    )
    exp = build_experiment(parse_config(data))
    assert exp.model.nq == 4 and exp.model.nv == 3
    assert exp.q0[:2] == pytest.approx([np.cos(-1.5443), np.sin(-1.5443)])
    res = exp.run()
    assert res.ok, res.message
    assert res.q.shape[1] == 4
    np.testing.assert_allclose(res.q[:, 0] ** 2 + res.q[:, 1] ** 2, 1.0, atol=1e-12)
    assert np.abs(res.e_xi[-1]).max() < 0.1 * np.abs(res.e_xi[0]).max()
    assert res.engine.name == "compiled"
    data["simulation"]["engine"] = "pinocchio"  # the two engines agree on continuous joints
    ref = build_experiment(parse_config(data)).run()
    np.testing.assert_allclose(res.q, ref.q, atol=1e-8)
    np.testing.assert_allclose(res.v, ref.v, atol=1e-8)
    data["simulation"]["q0"] = [0.0, 1.0]
    with pytest.raises(ConfigError, match="simulation.q0: expected 3 joint values .or the 4"):
        build_experiment(parse_config(data))


EXAMPLES = sorted((ROOT / "configs" / "examples").glob("*.yaml"))
PAYLOAD_TRANSIENT = {"panda_redundant": 6e-3, "panda_pose_payload": 6e-3}
"""The largest path error [m] of an example whose unknown payload the estimates start without
(1 mm where not named): the 7-joint Panda carries the 1 kg on its lightest link (link 7), where
the wrist's gains are low (dt lambda_max(M^-1 Kd) < 2), so its transient peaks at 5.6 mm (5.2
mm with the hand's orientation held)."""


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_robots(path):
    """Every example loads, its model obeys Y pi = M a + C v_r + g, and a short run reduces
    the path error (or, for an example that starts on the path, keeps it below 0.1 mm, 1 mm
    with an unknown payload the estimates start without: the governed example)."""
    config = load_config(
        path,
        [
            "simulation.duration=2.0",
            "simulation.integrator=euler",
            "simulation.control=sampled",
            "output.record_every=1",
        ],
    )
    exp = build_experiment(config, path.parent)
    model = exp.model
    rng = np.random.default_rng(3)
    q = exp.q0 if model.nq == model.nv else model.integrate(exp.q0, rng.normal(size=model.nv) * 0.1)
    v, vr, ar = (rng.normal(size=model.nv) for _ in range(3))
    expected = (
        model.mass_matrix(q) @ ar + model.coriolis_matrix(q, v) @ vr + model.gravity_torque(q)
    )
    np.testing.assert_allclose(
        model.regressor(q, v, vr, ar) @ model.standard_parameters,
        expected,
        atol=1e-9 * max(1.0, np.abs(expected).max()),
    )
    res = exp.run()
    assert res.ok, res.message
    start = np.linalg.norm(res.e_xi[0, 1:])
    if start < 1e-6:  # on the path from the start (the time-optimal and governed examples)
        bound = 1e-4 if config.plant.payload is None else PAYLOAD_TRANSIENT.get(path.stem, 1e-3)
        assert np.abs(res.e_xi[:, 1:]).max() < bound
    else:
        assert np.linalg.norm(res.e_xi[-1, 1:]) < 0.5 * start
