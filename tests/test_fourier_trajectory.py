"""The Fourier joint trajectory (pfollow.model.fourier_trajectory): its rates by finite
differences, at rest at both ends, its CasADi form equal to its numbers, bad coefficients
refused naming the parameter."""

import casadi as ca
import numpy as np
import pytest
from finite_difference import derivative

from pfollow.exceptions import InvalidParameter
from pfollow.model.fourier_trajectory import FourierTrajectory


def test_the_series_rates_are_its_derivatives_and_it_starts_at_rest(rng):
    traj = FourierTrajectory.at_rest(4.0, [0.1, -0.2, 0.3], rng.normal(size=(3, 3)),
                                     rng.normal(size=(3, 3)))  # fmt: skip
    t = rng.uniform(0, 4, 20)
    _, v, a = traj.sample(t)
    np.testing.assert_allclose(derivative(lambda h: traj.sample(t + h)[0], 0.0), v, atol=1e-8)
    np.testing.assert_allclose(derivative(lambda h: traj.sample(t + h)[1], 0.0), a, atol=1e-7)
    q0, v0, a0 = traj.sample([0.0, 4.0])
    np.testing.assert_allclose(v0, 0.0, atol=1e-12)
    np.testing.assert_allclose(a0, 0.0, atol=1e-12)
    np.testing.assert_allclose(q0[0], q0[1], atol=1e-12)  # periodic


def test_the_casadi_form_is_the_series(rng):
    traj = FourierTrajectory(3.0, [0.1, -0.2], rng.normal(size=(2, 4)), rng.normal(size=(2, 4)))
    t = ca.SX.sym("t")
    f = ca.Function("f", [t], list(traj.symbolic(t)))
    for x in rng.uniform(-2, 5, 5):
        for symbolic, numeric in zip(f(x), traj.sample(x), strict=True):
            np.testing.assert_allclose(np.array(symbolic).ravel(), numeric[0], atol=1e-13)


def test_bad_coefficients_are_refused():
    with pytest.raises(InvalidParameter, match="period") as info:
        FourierTrajectory(0.0, [0.0], [[1.0]], [[1.0]])
    assert info.value.names == ("period",)
    with pytest.raises(InvalidParameter, match="expected 2 rows") as info:
        FourierTrajectory(1.0, [0.0, 1.0], [[1.0, 2.0]], [[1.0, 2.0]])
    assert info.value.names[0] == "a"
    with pytest.raises(InvalidParameter, match="finite"):
        FourierTrajectory(1.0, [0.0], [[np.nan]], [[1.0]])
