"""Offline identification (pfollow.model.identification, pfollow identify): the low-pass and
the acceleration schemes against closed forms, the base parameters of a simulated plant
recovered from a known multi-sine motion with noise on q, v and u (standard deviations that
hold over ten noise seeds), a noise-free run of pfollow recovered to round-off, unexcited
directions named, bad input."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT, pfollow

from pfollow.exceptions import InvalidParameter
from pfollow.model.identifiability import base_parameters
from pfollow.model.identification import filtered_motion, identify_base


def test_the_command_lines_default_cutoff_is_the_librarys():
    """pfollow.io.identify keeps its own copy (the command line's start-up imports it)."""
    from pfollow.io import identify
    from pfollow.model import identification

    assert identify.DEFAULT_CUTOFF == identification.DEFAULT_CUTOFF


def test_the_low_pass_keeps_the_motion_band():
    """v = sin(2 pi t) at 1 kHz with noise of 1e-3: the zero-phase filter keeps amplitude and
    phase at 1 Hz (a lag of one sample would cost 6e-3) and leaves the noise in its band (1.4e-4
    RMS, peaks 3.5e-3 unfiltered); the rows kept start after its memory."""
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 5.0, 1e-3)
    v = np.sin(2 * np.pi * t)[:, None]
    noisy = v + rng.normal(0.0, 1e-3, v.shape)
    m = filtered_motion(t, v, noisy, 3.0 * noisy, cutoff=10.0)
    np.testing.assert_allclose(m.kept(m.v)[:, 0], np.sin(2 * np.pi * m.times), atol=1e-3)
    np.testing.assert_allclose(m.torques()[:, 0], 3.0 * np.sin(2 * np.pi * m.times), atol=3e-3)
    assert m.edge == 300 and m.times[0] == pytest.approx(0.301)  # central: from the 2nd sample


@pytest.mark.parametrize("scheme", ["forward", "midpoint", "central"])
def test_each_acceleration_scheme_against_its_closed_form(scheme):
    """v = sin(w t): ``forward`` gives the mean acceleration of the step after each sample
    (the semi-implicit Euler step's), at that sample; ``midpoint`` the same at the step's
    midpoint, where it is w cos(w t) to O(h^2); ``central`` w cos(w t_k) to O(h^2). A scheme
    evaluated half a sample off fails by w^2 h / 2 = 2e-2."""
    h, w = 1e-3, 2 * np.pi
    t = np.arange(0.0, 2.0, h)
    v = np.sin(w * t)[:, None]
    m = filtered_motion(t, v, v, v, acceleration=scheme)
    if scheme == "forward":
        np.testing.assert_allclose(m.t, t[:-1])
        expected = (np.sin(w * (m.t + h)) - np.sin(w * m.t)) / h
        np.testing.assert_allclose(m.a[:, 0], expected, atol=1e-9)
    else:
        np.testing.assert_allclose(m.t, t[:-1] + h / 2 if scheme == "midpoint" else t[1:-1])
        np.testing.assert_allclose(m.a[:, 0], w * np.cos(w * m.t), atol=w**3 * h**2 / 6)
        np.testing.assert_allclose(m.v[:, 0], np.sin(w * m.t), atol=w**2 * h**2 / 8)


def _multisine(robot, duration=20.0, dt=1e-3, seed=0):
    """q(t) = q0 + sum of sines per joint (periods 2-7 s), with exact v and a."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, dt)
    q0 = np.array([0.0, -1.2, 1.6])[: robot.nv]
    omega = 2 * np.pi / rng.uniform(2.0, 7.0, (3, robot.nv))
    amp = rng.uniform(0.15, 0.35, (3, robot.nv))
    phase = rng.uniform(0, 2 * np.pi, (3, robot.nv))
    arg = omega[None] * t[:, None, None] + phase[None]
    q = q0 + np.sum(amp * np.sin(arg), axis=1)
    v = np.sum(amp * omega * np.cos(arg), axis=1)
    a = -np.sum(amp * omega**2 * np.sin(arg), axis=1)
    return t, q, v, a


@pytest.fixture(scope="module")
def ur5_plant():
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_plant, load_robot

    path = ROOT / "configs" / "examples" / "ur5_payload.yaml"
    config = load_config(path)
    model = load_robot(config, path.parent)
    return model, build_plant(config, model).robot


@pytest.mark.parametrize("noise", [False, True])
def test_the_base_parameters_of_a_payload_plant_are_recovered(ur5_plant, noise):
    """A well-excited motion of the UR5 (wrist locked) whose plant carries a 2 kg payload:
    the torques from Pinocchio's rnea on the plant, noise of 1e-5 rad on q, 1e-3 rad/s on v
    and 0.05 N m on u (an encoder, its differentiated speed, a current sensor). Every base
    parameter within 4 standard deviations, or 1 % of the largest, of the truth; without noise
    within 1e-6 of the largest (5.1e-7 measured: the central difference's O(h^2)); the URDF's
    values, which lack the payload, are not."""
    model, plant = ur5_plant
    t, q, v, a = _multisine(model)
    u = _torques(plant, q, v, a)
    if noise:
        rng = np.random.default_rng(7)
        q = q + rng.normal(0, 1e-5, q.shape)
        v = v + rng.normal(0, 1e-3, v.shape)
        u = u + rng.normal(0, 0.05, u.shape)
    base = base_parameters(model)
    result = identify_base(model, [filtered_motion(t, q, v, u, cutoff=10.0)], base)
    truth = base.values(plant.standard_parameters)
    error = np.abs(result.estimate - truth)
    scale = np.abs(truth).max()
    tolerance = np.maximum(4 * result.std, 0.01 * scale) if noise else 1e-6 * scale
    assert np.all(error <= tolerance), (result.names, error, tolerance)
    assert np.abs(result.model_values - truth).max() > 10 * tolerance.max()  # not the URDF's
    assert result.condition_number < 1e3


def _torques(plant, q, v, a):
    data = plant.model.createData()
    return np.array([pin.rnea(plant.model, data, *x) for x in zip(q, v, a, strict=True)])


def test_the_standard_deviations_hold_over_ten_noise_seeds(ur5_plant):
    """The multi-sine with ten draws of the noise (1e-5 rad on q, 1e-3 rad/s on v, 0.05 N m
    on u): the errors divided by their reported deviations are standard normal as far as 150
    draws tell (RMS 0.92 measured, 0.7 to 1.3 allowed; 96 % within 2, 90 % asked), and each
    parameter's spread over the seeds is the reported deviation (ratio 0.54 to 1.36 measured,
    0.3 to 2 allowed). The white-noise deviations of ordinary least squares, which ignore the
    filter's correlation, give an RMS of 1.6 and a worst |z| per seed of 2.1 to 4.3 here."""
    model, plant = ur5_plant
    t, q, v, a = _multisine(model)
    u = _torques(plant, q, v, a)
    base = base_parameters(model)
    truth = base.values(plant.standard_parameters)
    estimates, deviations = [], []
    for seed in range(10):
        rng = np.random.default_rng(100 + seed)
        noisy = (q + rng.normal(0, 1e-5, q.shape), v + rng.normal(0, 1e-3, v.shape),
                 u + rng.normal(0, 0.05, u.shape))  # fmt: skip
        result = identify_base(model, [filtered_motion(t, *noisy)], base)
        estimates.append(result.estimate)
        deviations.append(result.std)
    z = (np.array(estimates) - truth) / np.array(deviations)
    assert 0.7 < np.sqrt(np.mean(z**2)) < 1.3, z
    assert np.mean(np.abs(z) < 2.0) > 0.9, z
    spread = np.std(estimates, axis=0, ddof=1) / np.mean(deviations, axis=0)
    assert np.all((spread > 0.3) & (spread < 2.0)), spread


def test_an_unexcited_direction_is_named(ur5_plant):
    """The base joint held still: the parameters only its motion shows are unexcited."""
    model, plant = ur5_plant
    t, q, v, a = _multisine(model, duration=6.0)
    q[:, 0], v[:, 0], a[:, 0] = 0.3, 0.0, 0.0
    u = _torques(plant, q, v, a)
    with pytest.raises(InvalidParameter, match=r"unexcited.*excite them \(pfollow excite") as info:
        identify_base(model, [filtered_motion(t, q, v, u)], base_parameters(model))
    assert info.value.names == ("recordings",)


@pytest.mark.parametrize(
    "change, name",
    [
        (lambda t: np.r_[t[:10], t[10:] + 1e-4], "t"),
        (lambda t: t[:20], "samples"),
    ],
)
def test_bad_samples(change, name):
    t = np.arange(0.0, 2.0, 1e-3)
    t2 = change(t)
    x = np.zeros((len(t2), 3))
    with pytest.raises(InvalidParameter) as info:
        filtered_motion(t2, x, x, x)
    assert info.value.names == (name,)
    with pytest.raises(InvalidParameter, match="cutoff"):
        filtered_motion(t, np.zeros((len(t), 3)), np.zeros((len(t), 3)), np.zeros((len(t), 3)),
                        cutoff=600.0)  # fmt: skip


@pytest.fixture(scope="module")
def payload_runs(tmp_path_factory):
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment
    from pfollow.io.recording import recording_from_result, save_recording

    folder = tmp_path_factory.mktemp("ident")
    path = ROOT / "configs" / "examples" / "ur5_payload.yaml"
    out = []
    for k, speed in enumerate((0.3, 0.2)):
        overrides = ["output.record_every=1", "simulation.duration=8.0", f"timing.speed={speed}"]
        exp = build_experiment(load_config(path, overrides), path.parent)
        out.append(save_recording(recording_from_result(exp.run(), exp), folder / f"r{k}.h5"))
    return out


def test_the_command(payload_runs, tmp_path):
    """One noise-free 8-s recording of the payload run (semi-implicit Euler, torques held,
    every step recorded), another to validate: every base parameter to 1e-6 of the largest
    (the recording's own scheme, ``forward``, makes u_k = Y_k beta exact; the filter, the same
    on both sides, keeps it), the validation's torque error below 1e-6; the central scheme,
    half a sample off, misses by more than 1e-3 of the largest."""
    import json

    a, b = payload_runs

    def errors(*options):
        out = tmp_path / f"id{len(options)}"
        proc = pfollow("identify", str(a), "--validate", str(b), "-o", str(out), *options)
        assert proc.returncode == 0, proc.stderr
        report = json.loads((out / "identification.json").read_text())
        rows = report["base_parameters"]
        largest = max(abs(row["true"]) for row in rows)
        return max(abs(row["estimate"] - row["true"]) for row in rows) / largest, report, proc

    error, report, proc = errors()
    assert error < 1e-6
    assert max(report["validation_relative_rms"].values()) < 1e-6
    assert "condition number" in proc.stdout and (tmp_path / "id0" / "identification.md").exists()
    assert errors("--acceleration", "central")[0] > 1e-3


def test_the_command_refuses_other_robots_and_damaged_files(payload_runs, tmp_path):
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment
    from pfollow.io.recording import recording_from_result, save_recording

    path = ROOT / "configs" / "paper" / "linear_one_param.yaml"
    exp = build_experiment(load_config(path, ["simulation.duration=3.0"]), path.parent)
    rtr = save_recording(recording_from_result(exp.run(), exp), tmp_path / "rtr.h5")
    proc = pfollow("identify", str(payload_runs[0]), str(rtr), "-o", str(tmp_path / "x"))
    assert proc.returncode == 2 and "another robot" in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    cut = tmp_path / "cut.h5"
    cut.write_bytes(payload_runs[0].read_bytes()[:3000])
    proc = pfollow("identify", str(cut), "-o", str(tmp_path / "y"))
    assert proc.returncode == 2 and "cut.h5" in proc.stderr


def test_friction_is_identified_with_the_base_parameters(ur5_plant):
    """The plant's joints carry viscous (2, 1.5, 1 N m s/rad) and smoothed Coulomb (1, 0.8,
    0.5 N m) friction: with the friction columns the six coefficients and the base parameters
    come back; without them the rigid-body estimates absorb the friction and miss."""
    from pfollow.model.disturbances import CoulombFriction, ViscousFriction

    model, plant = ur5_plant
    t, q, v, a = _multisine(model)
    data = plant.model.createData()
    rigid = np.array([pin.rnea(plant.model, data, *x) for x in zip(q, v, a, strict=True)])
    viscous, coulomb = np.array([2.0, 1.5, 1.0]), np.array([1.0, 0.8, 0.5])
    laws = (ViscousFriction(viscous, 3), CoulombFriction(coulomb, 3, smoothing=0.05))
    friction = np.array([sum(law(0.0, x, y) for law in laws) for x, y in zip(q, v, strict=True)])
    u = rigid + friction  # the command that overcomes the friction (the plant subtracts it)
    base = base_parameters(model)
    motion = filtered_motion(t, q, v, u, cutoff=10.0)
    result = identify_base(model, [motion], base, friction=("viscous", "coulomb"), smoothing=0.05)
    k = base.rank
    assert result.names[k:] == tuple(f"{j}.{kind}" for kind in ("viscous", "coulomb")
                                     for j in model.velocity_names)  # fmt: skip
    np.testing.assert_allclose(result.estimate[k : k + 3], viscous, rtol=0.02)
    np.testing.assert_allclose(result.estimate[k + 3 :], coulomb, rtol=0.02)
    truth = base.values(plant.standard_parameters)
    scale = np.abs(truth).max()
    assert np.abs(result.estimate[:k] - truth).max() < 1e-3 * scale
    plain = identify_base(model, [motion], base)
    assert np.abs(plain.estimate - truth).max() > 10 * np.abs(result.estimate[:k] - truth).max()


def test_the_command_identifies_the_plants_friction(tmp_path):
    """A run of the payload arm whose plant has viscous and Coulomb friction: --friction
    reports each coefficient beside its true value, read from the recorded plant."""
    import json

    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment
    from pfollow.io.recording import recording_from_result, save_recording

    path = ROOT / "configs" / "examples" / "ur5_payload.yaml"
    overrides = ["output.record_every=1", "simulation.duration=8.0",
                 "plant.friction={viscous: 1.0, coulomb: 0.5, smoothing: 0.05}"]  # fmt: skip
    exp = build_experiment(load_config(path, overrides), path.parent)
    rec = save_recording(recording_from_result(exp.run(), exp), tmp_path / "f.h5")
    proc = pfollow("identify", str(rec), "--friction", "viscous", "coulomb",
                   "-o", str(tmp_path / "id"))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((tmp_path / "id" / "identification.json").read_text())["base_parameters"]
    friction = {r["name"]: r for r in rows if r["name"].endswith(("viscous", "coulomb"))}
    assert len(friction) == 6
    for row in friction.values():
        assert row["true"] in (1.0, 0.5) and row["urdf"] == 0.0
    lift = friction["shoulder_lift_joint.coulomb"]  # a joint the helix turns steadily
    assert lift["estimate"] == pytest.approx(0.5, rel=0.05)
