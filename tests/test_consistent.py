"""Physically consistent identification (pfollow.model.consistent) against known truth: the
UR5 payload plant with noise and friction, a plant no physical robot can be (the fit gives
way, the bodies stay physical), the freedom the data leave kept at the URDF's, and the
command line's --consistent and --urdf-out (the written URDF loaded back by Pinocchio
reproduces the identified torques)."""

import json

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT, pfollow
from test_identification import _multisine
from test_study_extra import _without

from pfollow.model.consistent import IDENTIFY_PACKAGES, identify_consistent
from pfollow.model.disturbances import CoulombFriction, ViscousFriction
from pfollow.model.identifiability import base_parameters
from pfollow.model.identification import filtered_motion, identify_base, motion_regressor
from pfollow.model.pseudo_inertia import pseudo_inertia
from pfollow.model.urdf_inertials import body_parts

PAYLOAD = ROOT / "configs" / "examples" / "ur5_payload.yaml"


@pytest.fixture(scope="module")
def ur5_plant():
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_plant, load_robot

    config = load_config(PAYLOAD)
    model = load_robot(config, PAYLOAD.parent)
    known = np.array([p.known for p in body_parts(model)])
    return model, build_plant(config, model).robot, known


def _torques(model_of_truth, q, v, a):
    data = model_of_truth.createData()
    return np.array([pin.rnea(model_of_truth, data, *x) for x in zip(q, v, a, strict=True)])


def test_the_payload_plant_with_noise_and_friction(ur5_plant):
    """Noise on q, v, u as in test_identification and the plant's friction (viscous 2, 1.5,
    1 N m s/rad; Coulomb 1, 0.8, 0.5 N m): the consistent estimate's base parameters as near
    the truth as least squares' (within 1 % of the largest), its residual at least the least
    squares' and at most the truth's (which is physical; 1.00035 and 1.0021 of it), every
    body's part strictly physical, the friction within 2 %."""
    model, plant, known = ur5_plant
    t, q, v, a = _multisine(model)
    viscous, coulomb = np.array([2.0, 1.5, 1.0]), np.array([1.0, 0.8, 0.5])
    laws = (ViscousFriction(viscous, 3), CoulombFriction(coulomb, 3, smoothing=0.05))
    u = _torques(plant.model, q, v, a) + np.array(
        [sum(law(0.0, x, y) for law in laws) for x, y in zip(q, v, strict=True)]
    )
    rng = np.random.default_rng(7)
    q = q + rng.normal(0, 1e-5, q.shape)
    v = v + rng.normal(0, 1e-3, v.shape)
    u = u + rng.normal(0, 0.05, u.shape)
    motion = filtered_motion(t, q, v, u)
    kinds = ("viscous", "coulomb")
    found = identify_consistent(model, [motion], friction=kinds, smoothing=0.05, known=known)
    base = base_parameters(model)
    truth = base.values(plant.standard_parameters)
    plain = identify_base(model, [motion], base, friction=kinds, smoothing=0.05)
    scale = np.abs(truth).max()
    assert np.abs(base.values(found.standard) - truth).max() < 0.01 * scale
    assert np.abs(base.values(found.standard) - plain.estimate[: base.rank]).max() < 0.01 * scale
    A = motion_regressor(model, motion, 5, kinds, 0.05)
    u_rows = motion.torques(5).reshape(-1)
    true_x = np.r_[plant.standard_parameters, viscous, coulomb]
    best = (
        u_rows - A @ np.r_[np.linalg.lstsq(A, u_rows, rcond=None)[0]]
    )  # the standard stack's least squares: the same residual as the base one's
    truth_ratio = np.linalg.norm(u_rows - A @ true_x) / np.linalg.norm(best)
    assert 1.0 <= found.fit_ratio <= truth_ratio
    assert np.all(found.margins > 1e-5)
    parts = found.standard.reshape(-1, 10) - known
    assert np.all(np.linalg.eigvalsh(pseudo_inertia(parts))[:, 0] > 1e-5)
    np.testing.assert_allclose(found.friction, np.r_[viscous, coulomb], rtol=0.02)


def test_friction_stays_nonnegative_on_a_frictionless_arm(ur5_plant):
    """The payload plant without friction, with noise: least squares puts some friction
    coefficients below zero (noise has no sign); the consistent estimate keeps every one
    >= 0 (its constraint), to the solver's tolerance."""
    model, plant, known = ur5_plant
    t, q, v, a = _multisine(model)
    u = _torques(plant.model, q, v, a)
    rng = np.random.default_rng(7)
    q = q + rng.normal(0, 1e-5, q.shape)
    v = v + rng.normal(0, 1e-3, v.shape)
    u = u + rng.normal(0, 0.05, u.shape)
    motion = filtered_motion(t, q, v, u)
    kinds = ("viscous", "coulomb")
    base = base_parameters(model)
    plain = identify_base(model, [motion], base, friction=kinds, smoothing=0.05)
    assert plain.estimate[base.rank :].min() < -1e-4  # the constraint has work to do
    found = identify_consistent(model, [motion], friction=kinds, smoothing=0.05, known=known)
    assert found.friction.min() >= -1e-9, found.friction


def test_a_plant_no_physical_robot_is_gives_way_and_stays_physical(ur5_plant):
    """Torques of a forearm whose rotational inertia is reversed (no mass distribution has
    it): least squares fits them exactly, the consistent estimate cannot, and its bodies are
    still physical, at the boundary the data push them to."""
    model, plant, known = ur5_plant
    pi = plant.standard_parameters.copy()
    pi[24:30] = known[2, 4:] - (pi[24:30] - known[2, 4:])  # the part's I: negated
    assert np.linalg.eigvalsh(pseudo_inertia(pi[20:30] - known[2]))[0] < -0.01
    t, q, v, a = _multisine(model, duration=10.0)
    u = np.array([model.regressor(x, y, y, z) @ pi for x, y, z in zip(q, v, a, strict=True)])
    motion = filtered_motion(t, q, v, u)
    found = identify_consistent(model, [motion], known=known)
    assert found.fit_ratio > 10.0
    assert np.all(found.margins >= -1e-7)
    assert found.status == "optimal" and found.slack <= 1e-2  # the residual's allowance said


def test_what_the_data_leave_free_stays_at_the_urdfs(ur5_plant):
    """The shoulder body turns about its own z axis only: its mass, first moment and all of
    its inertia but I_zz never act. They stay the URDF's (to 1e-3 of its mass, and its
    inertias to 1e-3 kg m^2), although the data move the identified combinations."""
    model, plant, known = ur5_plant
    t, q, v, a = _multisine(model, duration=10.0)
    motion = filtered_motion(t, q, v, _torques(plant.model, q, v, a))
    found = identify_consistent(model, [motion], known=known)
    urdf = model.standard_parameters
    assert found.standard[0] == pytest.approx(urdf[0], rel=1e-3)  # shoulder_link.m
    np.testing.assert_allclose(found.standard[1:4], urdf[1:4], atol=1e-3 * urdf[0])
    np.testing.assert_allclose(found.standard[[4, 5, 6, 7, 8]], urdf[[4, 5, 6, 7, 8]], atol=1e-3)
    assert abs(found.standard[20] - urdf[20]) > 1.5  # the forearm's body: its 2 kg payload


def test_the_command_writes_a_urdf_that_reproduces_the_identified_torques(tmp_path):
    """pfollow identify --urdf-out on a recorded run: the JSON holds the consistent bodies;
    the URDF, loaded by Pinocchio with the same locked joints, has exactly those standard
    parameters, so its rnea is the regressor times the identified parameters."""
    from pfollow import Robot
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment
    from pfollow.io.recording import load_recording, recording_from_result, save_recording

    overrides = ["output.record_every=1", "simulation.duration=6.0"]
    exp = build_experiment(load_config(PAYLOAD, overrides), PAYLOAD.parent)
    rec = save_recording(recording_from_result(exp.run(), exp), tmp_path / "run.h5")
    urdf = tmp_path / "ur5_identified.urdf"
    proc = pfollow("identify", str(rec), "--urdf-out", str(urdf), "-o", str(tmp_path / "id"))
    assert proc.returncode == 0, proc.stderr
    assert "consistent: every body physical" in proc.stdout
    report = json.loads((tmp_path / "id" / "identification.json").read_text())
    bodies = report["consistent"]["standard_parameters"]
    identified = np.concatenate([b["parameters"] for b in bodies])
    assert [b["body"] for b in bodies] == ["shoulder_link", "upper_arm_link", "forearm_link"]
    assert all(b["lambda_min"] > 0 for b in bodies)
    model = exp.controller.kinematic.robot
    new = Robot.from_urdf(urdf, model.frame, model.package_dirs,
                          locked_joints=model.locked_joints)  # fmt: skip
    np.testing.assert_allclose(new.standard_parameters, identified, rtol=1e-9, atol=1e-10)
    recorded = load_recording(rec)
    data = new.model.createData()
    for k in range(0, len(recorded.t), 997):
        q, v = recorded.q[k], recorded.v[k]
        a = np.sin(np.arange(model.nv) + k)  # any acceleration: the identity is in pi
        np.testing.assert_allclose(pin.rnea(new.model, data, q, v, a),
                                   model.regressor(q, v, v, a) @ identified,
                                   rtol=1e-9, atol=1e-9)  # fmt: skip


def test_without_the_identify_extra_it_is_one_line(tmp_path):
    proc = _without(IDENTIFY_PACKAGES, "identify", tmp_path / "none.h5", "--consistent",
                    "-o", tmp_path / "id")  # fmt: skip
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "pfollow[identify]" in lines[0], proc.stderr
