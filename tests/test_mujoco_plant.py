"""The plant stepped by MuJoCo (``plant.physics: mujoco``): the same runs as Pinocchio's plant
where the integrators are the same, and the errors of a bad configuration."""

import subprocess
import sys

import numpy as np
import pytest
from conftest import PAPER_CONFIGS, ROOT, pfollow
from fuzz_cases import run_cli

from pfollow.io.config import ConfigError, load_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import recording_from_result, save_recording

FIRST = PAPER_CONFIGS / "linear_one_param.yaml"  # the paper's first experiment (Figs. 4-5)
PAYLOAD = ROOT / "configs" / "examples" / "ur5_payload.yaml"


def _run(path, *overrides, duration=5.0):
    config = load_config(path, [f"simulation.duration={duration}", *overrides])
    exp = build_experiment(config, path.parent)
    res = exp.run(progress=None)
    assert res.status == "complete", res.message
    return exp, res


@pytest.mark.parametrize(
    ("integrator", "mujoco"), [("rk4", "RK4"), ("euler", "Euler")], ids=["rk4", "euler"]
)
def test_the_paper_s_first_experiment_is_the_same_on_both_physics(integrator, mujoco):
    """Sampled control at 1 kHz: MuJoCo's RK4 (its semi-implicit Euler) at the control period
    is the pinocchio engine's RK4 (Euler) on Pinocchio's plant, so the path errors agree to
    1e-8 m (3e-15 m measured) while they are of order 0.1 m; the estimate likewise."""
    common = ["simulation.control=sampled", f"simulation.integrator={integrator}"]
    _, ref = _run(FIRST, *common, "simulation.engine=pinocchio")
    exp, mj = _run(FIRST, *common, "plant.physics=mujoco", f"plant.mujoco.integrator={mujoco}")
    assert exp.plant.physics is not None and mj.engine.name == "pinocchio"
    assert "MuJoCo" in mj.engine.fallback
    assert np.abs(ref.e_xi).max() > 0.05
    np.testing.assert_allclose(mj.e_xi, ref.e_xi, rtol=0, atol=1e-8)
    np.testing.assert_allclose(mj.a_hat, ref.a_hat, rtol=0, atol=1e-8 * np.abs(ref.a_hat).max())


def test_the_payload_and_the_locked_joints_are_in_mujoco_s_arm():
    """The UR5 example (three joints locked, an unknown 2 kg payload in the true arm): the
    MuJoCo plant's run is the compiled engine's on Pinocchio's plant to 1e-8 in q; without
    the payload in MuJoCo's arm the run would differ by far more (the estimates learn it)."""
    _, ref = _run(PAYLOAD, "simulation.integrator=rk4", duration=2.0)
    _, mj = _run(PAYLOAD, "simulation.integrator=rk4", "plant.physics=mujoco", duration=2.0)
    _, light = _run(PAYLOAD, "simulation.integrator=rk4", "plant.physics=mujoco",
                    "plant.payload=null", duration=2.0)  # fmt: skip
    np.testing.assert_allclose(mj.q, ref.q, rtol=0, atol=1e-8)
    assert np.abs(light.q - ref.q).max() > 1e-4


def test_substeps_and_implicitfast_are_close_but_not_the_same():
    """MuJoCo's timestep a quarter of the period: RK4 within 1e-10 m of the one-step run (the
    torque is held, so only RK4's error differs: 2e-13 m measured); ``implicitfast`` (first
    order) within 1e-4 m and beyond 1e-7 m of it (1.2e-5 m measured)."""
    common = ["simulation.control=sampled", "plant.physics=mujoco", "plant.mujoco.timestep=0.00025"]
    _, one = _run(FIRST, "simulation.control=sampled", "plant.physics=mujoco", duration=2.0)
    _, rk4 = _run(FIRST, *common, duration=2.0)
    _, implicit = _run(FIRST, *common, "plant.mujoco.integrator=implicitfast", duration=2.0)
    gap = np.abs(rk4.e_xi - one.e_xi).max()
    assert 0 < gap < 1e-10
    gap = np.abs(implicit.e_xi - one.e_xi).max()
    assert 1e-7 < gap < 1e-4


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["plant.physics=mujoco"],
         "simulation.control: 'continuous': with a MuJoCo plant the torque is held"),
        (["plant.physics=mujoco", "simulation.control=sampled", "simulation.engine=compiled"],
         "simulation.engine: 'compiled' does not step a MuJoCo plant yet"),
        (["plant.physics=mujoco", "simulation.control=sampled", "plant.mujoco.timestep=0.0003"],
         r"plant.mujoco.timestep: 0.0003 does not divide the control period simulation.dt = "
         r"0.001 s; use dt / n, e.g. 0.000333333"),
        (["plant.mujoco.integrator=Euler"], "plant.mujoco: set for MuJoCo's integrator, but "
         "plant.physics is 'pinocchio'"),
    ],
    ids=["continuous", "compiled", "timestep", "without-physics"],
)  # fmt: skip
def test_a_bad_configuration_is_one_line(overrides, message):
    with pytest.raises(ConfigError, match=message):
        build_experiment(load_config(FIRST, overrides), FIRST.parent)


def test_the_command_line_says_it_in_one_line(tmp_path):
    done = pfollow("run", FIRST, "--set", "plant.physics=mujoco", "--set",
                   "plant.mujoco.integrator=Midpoint", "-o", tmp_path / "x.h5")  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "plant.mujoco.integrator" in done.stderr


def test_a_mujoco_recording_plots_views_and_exports_like_any_other(tmp_path):
    """A recording of the UR5 example on MuJoCo with a drive: plot, export-html (the
    viewer's scene) and export-mcap read it and write their files, exit status 0 (the
    command line in process)."""
    sensors = "plant.sensors={position_resolution: 131072, velocity: differentiated}"
    exp, res = _run(PAYLOAD, "plant.physics=mujoco", sensors, duration=0.3)
    rec = save_recording(recording_from_result(res, exp), tmp_path / "mj.h5")
    for command, out in (("plot", tmp_path / "figures"), ("export-html", tmp_path / "v.html"),
                         ("export-mcap", tmp_path / "r.mcap")):  # fmt: skip
        outcome = run_cli([command, str(rec), "-o", str(out)])
        assert outcome.status == 0, (command, outcome.stderr, outcome.error)
    assert (tmp_path / "figures" / "path.png").is_file()
    assert (tmp_path / "v.html").stat().st_size > 10_000 and (tmp_path / "r.mcap").stat().st_size


def test_a_diverging_mujoco_run_fails_with_its_time_and_writes_no_log(tmp_path):
    """A velocity noise of 1e300 makes MuJoCo's acceleration NaN: the run fails with a
    status and keeps what it simulated (not reset to qpos0 by MuJoCo's auto-reset), and
    MuJoCo's warning is kept, not written to MUJOCO_LOG.TXT in the working folder."""
    done = subprocess.run(
        [sys.executable, "-m", "pfollow.cli", "run", str(FIRST), "-o", "x.h5",
         "--set", "simulation.duration=0.05", "--set", "simulation.control=sampled",
         "--set", "plant.physics=mujoco", "--set", "plant.sensors={velocity_noise: 1e300}"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert done.returncode == 1 and "NaN" in done.stdout + done.stderr, done.stderr
    assert (tmp_path / "x.h5").is_file() and not (tmp_path / "MUJOCO_LOG.TXT").exists()
