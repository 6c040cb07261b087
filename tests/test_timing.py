import pytest
from finite_difference import derivative

from pfollow import InvalidParameter, Polynomial


def test_paper_laws():
    lin, sq = Polynomial([0, 0.1]), Polynomial([0, 0.1, -0.0001])
    assert lin(37.0) == pytest.approx((3.7, 0.1, 0.0))
    assert sq(50.0) == pytest.approx((5.0 - 0.25, 0.1 - 0.01, -0.0002))


def test_derivatives_against_fd():
    law = Polynomial([0.3, -0.2, 0.05, 0.01, -0.002])
    for t in (0.0, 1.3, 4.0):
        assert law(t).s_dot == pytest.approx(derivative(lambda x: law(x).s, t), abs=1e-9)
        assert law(t).s_ddot == pytest.approx(derivative(lambda x: law(x).s_dot, t), abs=1e-9)


def test_bad_coefficients():
    with pytest.raises(InvalidParameter, match="timing.coefficients"):
        Polynomial([])
    with pytest.raises(InvalidParameter):
        Polynomial([0.0, float("nan")])
