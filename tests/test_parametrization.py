"""Partial parametrisations: tau_known + Y1 a reproduces the model (eq. 3)."""

import numpy as np
import pytest
import rtr_closed_form as cf
from conftest import random_rtr_state

from pfollow import PaperRTRParameters, ParameterNotFound, StandardParameters


def _full(rtr, q, v, vr, ar):
    return rtr.mass_matrix(q) @ ar + rtr.coriolis_matrix(q, v) @ vr + rtr.gravity_torque(q)


@pytest.mark.parametrize(
    "make",
    [
        lambda r: PaperRTRParameters(r, ["a5"]),
        lambda r: PaperRTRParameters(r, ["a4", "a5"]),
        lambda r: StandardParameters(r, "all"),
        lambda r: StandardParameters(r, "link3"),
        lambda r: StandardParameters(r, ["link3.mc_x"], scales=[9.81]),
        lambda r: StandardParameters(r, []),
    ],
)
def test_split_is_exact(rtr, rng, make):
    par = make(rtr)
    a = par.values(rtr)
    for _ in range(10):
        q, v = random_rtr_state(rng)
        vr, ar = rng.normal(size=3), rng.normal(size=3)
        tau0, Y1 = par.evaluate(q, v, vr, ar)
        assert Y1.shape == (3, par.size)
        np.testing.assert_allclose(tau0 + Y1 @ a, _full(rtr, q, v, vr, ar), atol=1e-10)
        np.testing.assert_allclose(Y1, par.regressor(q, v, vr, ar), atol=1e-12)


def test_paper_one_parameter_eq62_64(rtr, rng):
    par = PaperRTRParameters(rtr, ["a5"])
    assert par.values(rtr) == pytest.approx([0.5 * 9.81 * 20 * 1.0])
    q, v = random_rtr_state(rng)
    vr, ar = rng.normal(size=3), rng.normal(size=3)
    tau0, Y1 = par.evaluate(q, v, vr, ar)
    np.testing.assert_allclose(Y1[:, 0], [0, 0, np.cos(q[2])], atol=1e-15)  # eq. 64
    D0 = np.array([0.0, (cf.M2 + cf.M3) * cf.G, 0.0])
    expected = cf.mass_matrix(q) @ ar + cf.coriolis_matrix(q, v) @ vr + D0
    np.testing.assert_allclose(tau0, expected, atol=1e-9)


def test_paper_two_parameters_eq67_70(rtr, rng):
    par = PaperRTRParameters(rtr, ["a4", "a5"])
    assert par.values(rtr) == pytest.approx([40.0, 98.1])
    q, v = random_rtr_state(rng)
    vr, ar = rng.normal(size=3), rng.normal(size=3)
    tau0, Y1 = par.evaluate(q, v, vr, ar)
    np.testing.assert_allclose(Y1, [[0, 0], [ar[1] + 9.81, 0], [0, np.cos(q[2])]], atol=1e-15)
    M0 = cf.mass_matrix(q) - np.diag([0.0, cf.M2 + cf.M3, 0.0])  # D0 = 0 (eq. 68)
    np.testing.assert_allclose(tau0, M0 @ ar + cf.coriolis_matrix(q, v) @ vr, atol=1e-9)


def test_full_parametrisation_has_no_known_part(rtr, rng):
    par = StandardParameters(rtr, "all")
    q, v = random_rtr_state(rng)
    tau0, _ = par.evaluate(q, v, rng.normal(size=3), rng.normal(size=3))
    np.testing.assert_allclose(tau0, 0.0, atol=1e-12)
    assert par.size == 30


def test_scaled_standard_parameter_is_paper_a5_value(rtr):
    par = StandardParameters(rtr, ["link3.mc_x"], scales=[9.81])
    assert par.values(rtr) == pytest.approx([98.1])


def test_unknown_names_list_choices(rtr):
    with pytest.raises(ParameterNotFound, match="link3.mc_x"):
        StandardParameters(rtr, ["link9.m"])
    with pytest.raises(ParameterNotFound, match="'a4'"):
        PaperRTRParameters(rtr, ["a6"])
