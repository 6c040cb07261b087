"""Excitation by design (pfollow.model.excitation_design): a designed trajectory of the UR5
(wrist locked) that keeps its limits, is far better conditioned than the helix run of the same
length, and from whose torques (the payload plant's, with noise) least squares recovers every
base parameter within 1 %."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT

from pfollow.exceptions import InvalidParameter
from pfollow.model.excitation_design import design_excitation
from pfollow.model.identifiability import base_parameters
from pfollow.model.identification import filtered_motion, identify_base

pytestmark = pytest.mark.xdist_group("ur5-design")
"""The tests share one design (a module fixture): on one worker, not twice."""

PAYLOAD = ROOT / "configs" / "examples" / "ur5_payload.yaml"


@pytest.fixture(scope="module")
def ur5_plant():
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_plant, load_robot

    config = load_config(PAYLOAD)
    model = load_robot(config, PAYLOAD.parent)
    return model, build_plant(config, model).robot


@pytest.fixture(scope="module")
def design(ur5_plant):
    model, _ = ur5_plant
    return design_excitation(model, period=10.0, harmonics=5, samples=100, starts=1, seed=1)


def test_the_design_keeps_the_limits_and_beats_the_helix(design, ur5_plant):
    """Within 90 % of the URDF's position (or +-pi), velocity and effort limits at every
    sample, and a condition number below a tenth of the shipped helix run's over the same
    10 s (the helix's regressor stacked as identify stacks it)."""
    model, _ = ur5_plant
    assert max(design.peaks.values()) <= 0.9 + 1e-6
    assert design.condition_number < design.start_condition_number
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment

    overrides = ["simulation.duration=10.0", "output.record_every=1"]
    exp = build_experiment(load_config(PAYLOAD, overrides), PAYLOAD.parent)
    res = exp.run()
    helix = identify_base(model, [filtered_motion(res.t, res.q, res.v, res.u)],
                          base_parameters(model))  # fmt: skip
    assert design.condition_number < 0.1 * helix.condition_number, (
        design.condition_number, helix.condition_number)  # fmt: skip


def test_identification_on_the_design_recovers_the_base_parameters(design, ur5_plant):
    """Two periods of the design, the payload plant's torques by rnea (the motion as a
    perfect tracker would give it; tests/test_excite.py identifies on the tracking run), noise of
    1e-5 rad on q, 1e-3 rad/s on v and 0.05 N m on u: every base parameter within 1 % of the
    largest."""
    model, plant = ur5_plant
    t = np.arange(0.0, 20.0, 1e-3)
    q, v, a = design.trajectory.sample(t)
    data = plant.model.createData()
    u = np.array([pin.rnea(plant.model, data, *x) for x in zip(q, v, a, strict=True)])
    noise = np.random.default_rng(3)
    q = q + noise.normal(0, 1e-5, q.shape)
    v = v + noise.normal(0, 1e-3, v.shape)
    u = u + noise.normal(0, 0.05, u.shape)
    base = base_parameters(model)
    result = identify_base(model, [filtered_motion(t, q, v, u)], base)
    truth = base.values(plant.standard_parameters)
    error = np.abs(result.estimate - truth)
    assert error.max() < 0.01 * np.abs(truth).max(), (result.names, error)


def test_bad_arguments_are_refused(ur5_plant):
    model, _ = ur5_plant
    with pytest.raises(InvalidParameter, match="period"):
        design_excitation(model, period=0.0)
    with pytest.raises(InvalidParameter, match="margin"):
        design_excitation(model, margin=1.5)
    with pytest.raises(InvalidParameter, match="harmonics"):
        design_excitation(model, harmonics=1)
