import math

import numpy as np
import pytest

from pfollow import CoulombFriction, DisturbanceSum, SinusoidalTorque, ViscousFriction


def test_values_and_bounds(rng):
    vf, cf = ViscousFriction([1.0, 2.0, 3.0], 3), CoulombFriction([3.0, 4.0, 0.0], 3)
    st = SinusoidalTorque([1.0, 0.0, 2.0], 3, frequency=0.5)
    q, v = np.zeros(3), np.array([0.5, -1.0, 2.0])
    np.testing.assert_allclose(vf(0, q, v), [0.5, -2.0, 6.0])
    np.testing.assert_allclose(cf(0, q, v), [3.0, -4.0, 0.0])
    np.testing.assert_allclose(st(0.5, q, v), [1.0, 0.0, 2.0], atol=1e-15)
    assert vf.bound == math.inf
    assert ViscousFriction(2.0, 3, v_max=1.0).bound == pytest.approx(2 * math.sqrt(3))
    assert cf.bound == pytest.approx(5.0)
    total = DisturbanceSum([cf, st])
    assert total.bound == pytest.approx(5.0 + math.sqrt(5))
    for _ in range(100):
        t, vv = rng.uniform(0, 10), rng.normal(size=3) * 10
        assert np.linalg.norm(total(t, q, vv)) <= total.bound + 1e-12
