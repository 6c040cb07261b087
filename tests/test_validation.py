"""pfollow.validation: each accepted form of a gain and of a per-joint vector, and each refusal
at its boundary (a zero is not > 0, a zero eigenvalue is not positive definite), naming the
parameter."""

import numpy as np
import pytest

from pfollow.exceptions import InvalidParameter
from pfollow.validation import gain_matrix, nonnegative_vector, per_joint_vector


def test_the_accepted_forms_of_a_gain():
    np.testing.assert_array_equal(gain_matrix(2.5, 3, "Kp"), 2.5 * np.eye(3))
    np.testing.assert_array_equal(gain_matrix([1.0, 2.0, 3.0], 3, "Kp"), np.diag([1.0, 2.0, 3.0]))
    M = np.array([[2.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 1e-9]])
    out = gain_matrix(M, 3, "Kp")
    np.testing.assert_array_equal(out, M)
    M[0, 0] = 7.0  # a copy: the caller's matrix changed later changes nothing
    assert out[0, 0] == 2.0


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (0.0, "0 must be > 0"),
        (-1.0, "-1 must be > 0"),
        ([1.0, 0.0, 2.0], r"all entries of \[1.0, 0.0, 2.0\] must be > 0"),  # a zero entry
        ([1.0, -2.0, 2.0], "must be > 0"),
        ([1.0, 2.0], "expected 3 values, got 2"),
        ([[1.0, 0.2, 0], [0, 1.0, 0], [0, 0, 1.0]], "not symmetric"),
        (np.diag([1.0, 1.0, 0.0]), "not positive definite"),  # semi-definite: refused
        ([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]], "not positive definite"),
        (np.ones((2, 2)), "expected a 3x3 matrix"),
        ([1.0, np.nan, 1.0], "non-finite"),
        (np.inf, "non-finite"),
        ("fast", "is not a number"),
    ],
)
def test_a_gain_outside_its_set_is_refused_naming_it(value, message):
    with pytest.raises(InvalidParameter, match=message) as info:
        gain_matrix(value, 3, "Kd")
    assert info.value.names == ("Kd",)


def test_per_joint_and_nonnegative_vectors():
    np.testing.assert_array_equal(per_joint_vector(2.0, 3, "limits"), [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(per_joint_vector([1, 2, 3], 3, "limits"), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(nonnegative_vector(0.0, 2, "friction"), [0.0, 0.0])
    for bad in ([1.0, 2.0], [1.0, np.nan, 2.0], "x", [[1.0, 2.0, 3.0]]):
        with pytest.raises(InvalidParameter, match="expected a number or 3 of them") as info:
            per_joint_vector(bad, 3, "limits")
        assert info.value.names == ("limits",)
    with pytest.raises(InvalidParameter, match="expected a number >= 0 or 2 of them"):
        nonnegative_vector([1.0, -1e-300], 2, "friction")
