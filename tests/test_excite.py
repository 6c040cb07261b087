"""``pfollow excite`` (pfollow.io.excite): on the UR5 and the Panda of the payload examples, the
designed trajectory is far better conditioned than the example's own helix run of the same
duration, its tracking run (the config it writes, run as written) gives recordings from which
least squares recovers every base parameter with realistic noise; the whole workflow
(excite, run, identify, URDF out, run again on the identified model) makes the path error of
the non-adaptive law fall; bad input is one line and exit status 2."""

import numpy as np
import pytest
import yaml
from conftest import ROOT, pfollow

from pfollow.io.config import load_config
from pfollow.io.excite import excitation_config
from pfollow.io.experiment import build_experiment
from pfollow.io.identify import identify_recordings
from pfollow.model.identifiability import base_parameters
from pfollow.model.identification import filtered_motion, identify_base

EXAMPLES = ROOT / "configs" / "examples"
DESIGNS: dict[str, object] = {}
"""The designed excitation of each example, made once per test process: the design is most
of a test's time, and the tests that read one share it (one xdist group)."""


def _design(example: str):
    if example not in DESIGNS:
        DESIGNS[example] = excitation_config(
            str(EXAMPLES / f"{example}.yaml"), "excite", periods=2, starts=1, seed=1, compare=True
        )
    return DESIGNS[example]


def _noisy_identification(result, model, seed=3):
    """Least squares on the run with encoder, velocity and current noise (1e-5 rad,
    1e-3 rad/s, 0.05 N m)."""
    noise = np.random.default_rng(seed)
    q = result.q + noise.normal(0, 1e-5, result.q.shape)
    v = result.v + noise.normal(0, 1e-3, result.v.shape)
    u = result.u + noise.normal(0, 0.05, result.u.shape)
    return identify_base(model, [filtered_motion(result.t, q, v, u)], base_parameters(model))


@pytest.mark.xdist_group("designs")
@pytest.mark.parametrize("example", ["ur5_payload", "panda_payload"])
def test_the_designed_run_identifies_the_base_parameters(example, tmp_path):
    """Condition number at least 10x below the helix run's of the same 20 s; every base
    parameter of the payload plant within 1 % of its value, or within 3 standard deviations
    where the noise allows no better (the truth's zeros and the smallest combinations: at
    most three parameters)."""
    made = _design(example)
    assert made.design.condition_number * 10 < made.helix_condition_number
    path = tmp_path / "excite.yaml"
    path.write_text(yaml.safe_dump(made.config, sort_keys=False))
    experiment = build_experiment(load_config(path), tmp_path)
    result = experiment.run(progress=None)
    assert result.ok, result.message
    tracking = result.q - experiment.controller.kinematic.trajectory.sample(result.t)[0]
    # [rad]: it followed the design, within what the unknown payload leaves to the model's law
    assert np.abs(tracking).max() < 0.05
    model, plant = experiment.model, experiment.plant.robot
    found = _noisy_identification(result, model)
    truth = base_parameters(model).values(plant.standard_parameters)
    error = np.abs(found.estimate - truth)
    allowed = np.maximum(0.01 * np.abs(truth), 3 * found.std)
    assert (error <= allowed).all(), [
        (n, e, a) for n, e, a in zip(found.names, error, allowed, strict=True) if e > a
    ]
    assert (error > 0.01 * np.abs(truth)).sum() <= 3  # the noise's excuse is rarely needed


def test_the_workflow_makes_the_path_error_fall(tmp_path):
    """excite, run, identify --consistent --urdf-out, then the helix run of ur5_payload with
    the non-adaptive law on the identified URDF against the true arm (plant.robot: the UR5
    with the 2 kg payload): the final path error falls at least 100x against the nominal
    model's."""
    source = EXAMPLES / "ur5_payload.yaml"
    config, rec, urdf = tmp_path / "excite.yaml", tmp_path / "excite.h5", tmp_path / "id.urdf"
    steps = [
        ("excite", str(source), "-o", str(config), "--periods", "2", "--starts", "1"),
        ("run", str(config), "-o", str(rec)),
        ("identify", str(rec), "-o", str(tmp_path / "id"), "--urdf-out", str(urdf)),
    ]
    for step in steps:
        done = pfollow(*step, timeout=300)
        assert done.returncode == 0, (step, done.stderr)
    assert config.read_text().startswith("# Written by 'pfollow excite")
    errors = {}
    for name, model in (("nominal", ["robot.example=ur5"]),
                        ("identified", ["robot.example=null", f"robot.urdf={urdf}"])):  # fmt: skip
        overrides = [*model, "plant.robot.example=ur5", "simulation.duration=10.0"]
        errors[name] = _final_path_error(source, overrides)
    assert errors["identified"] * 100 < errors["nominal"], errors


def _final_path_error(source, overrides) -> float:
    """|(e2, e3)| [m] at the end of ``source`` with ``overrides``, its law made non-adaptive."""
    from pfollow.io.config import apply_overrides, parse_config, read_yaml

    data = apply_overrides(read_yaml(source), overrides)
    dynamic = data["controller"]["dynamic"]
    data["controller"]["dynamic"] = {"kind": "non_adaptive", "Kd": dynamic["Kd"]}
    result = build_experiment(parse_config(data, str(source)), source.parent).run(progress=None)
    assert result.ok, result.message
    return float(np.linalg.norm(result.e_xi[-1, 1:]))


@pytest.mark.xdist_group("designs")
def test_identify_reads_the_excitation_run(tmp_path):
    """The recording of the written config is what identify reads: well conditioned, and its
    own torques predicted (noise-free: the fit itself)."""
    made = _design("ur5_payload")
    path = tmp_path / "excite.yaml"
    path.write_text(yaml.safe_dump(made.config, sort_keys=False))
    rec = tmp_path / "excite.h5"
    done = pfollow("run", str(path), "-o", str(rec))
    assert done.returncode == 0, done.stderr
    report = identify_recordings([str(rec)], str(rec))
    assert report.result.condition_number < 50
    assert report.validation.max() < 1e-3  # (its own motion: the fit itself)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("ur5", "-o", "x.yaml"), "--frame: give the tool frame of 'ur5'"),
        (("ur5", "--frame", "tool0", "--lock", "wrist_1_joint", "-o", "x.yaml"),
         "--lock 'wrist_1_joint': expected JOINT=VALUE"),
        ((str(EXAMPLES / "ur5_payload.yaml"), "-o", "x.txt"),
         "x.txt: the configuration is written as .yaml"),
        ((str(EXAMPLES / "ur5_payload.yaml"), "--frame", "tool0", "-o", "x.yaml"),
         "a configuration names its own"),
        ((str(EXAMPLES / "ur5_payload.yaml"), "--margin", "0.02", "--starts", "1", "-o",
          "x.yaml"), "limits: ur5: no start keeps the joints within 0.02"),
        ((str(EXAMPLES / "ur5_payload.yaml"), "--periods", "0", "-o", "x.yaml"),
         "periods: 0 must be a whole number >= 1"),
        (("no_such_robot", "--frame", "tool0", "-o", "x.yaml"), "no_such_robot"),
        ((str(EXAMPLES.parents[1] / "urdf" / "rtr.urdf"), "--frame", "tool", "--starts", "1",
          "--dt", "-1", "-o", "x.yaml"), "simulation.dt: Input should be greater than 0"),
        ((str(EXAMPLES.parents[1] / "urdf" / "rtr.urdf"), "--frame", "tool", "--starts", "1",
          "--kd", "-5", "-o", "x.yaml"), "controller.dynamic.Kd: -5 must be > 0"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_status_2(args, message, tmp_path):
    args = [str(tmp_path / a) if a.startswith("x.") else a for a in args]
    done = pfollow("excite", *args)
    assert done.returncode == 2, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], done.stderr
    assert not (tmp_path / "x.yaml").exists()  # nothing written


def test_a_robot_source_gets_the_laws_own_damping(tmp_path):
    """A URDF with --frame (no configuration): the written run has no Kd of its own (the law's
    default, in proportion to M, stable at dt for any arm) and tracks its design exactly on
    the exact model."""
    config, rec = tmp_path / "rtr.yaml", tmp_path / "rtr.h5"
    urdf = EXAMPLES.parents[1] / "urdf" / "rtr.urdf"
    done = pfollow("excite", str(urdf), "--frame", "tool", "-o", str(config), "--starts", "1",
                   "--periods", "1")  # fmt: skip
    assert done.returncode == 0, done.stderr
    written = yaml.safe_load(config.read_text())
    assert written["controller"]["dynamic"] == {"kind": "non_adaptive"}
    assert written["robot"] == {"frame": "tool", "urdf": str(urdf.resolve()), "package_dirs": []}
    run = pfollow("run", str(config), "-o", str(rec))
    assert run.returncode == 0, run.stderr
    from pfollow.io.recording import load_recording

    assert np.abs(load_recording(rec).trajectory_error).max() < 1e-9


def test_ctrl_c_during_the_design_ends_it_and_writes_nothing(tmp_path):
    """A design takes seconds: Ctrl-C during it ends the command at once (one line, exit
    130), not after the design with the file written."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "x.yaml"
    cmd = [sys.executable, "-m", "pfollow.cli", "excite", str(EXAMPLES / "ur5_payload.yaml"),
           "-o", str(out), "--starts", "3"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)
    started = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["pfollow: interrupted"]
    assert time.perf_counter() - started < 2.0 and not out.exists()
