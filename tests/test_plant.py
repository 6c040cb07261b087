"""The plant: true dynamics, disturbances and actuator limits."""

import numpy as np
import pytest

from pfollow import CoulombFriction, InvalidParameter, Plant


def test_acceleration_is_forward_dynamics(rtr, rng):
    plant = Plant(rtr)
    q, v, u = np.array([0.1, -0.5, 1.2]), rng.normal(size=3), rng.normal(size=3) * 50
    a = plant.acceleration(0.0, q, v, u)
    np.testing.assert_allclose(rtr.inverse_dynamics(q, v, a), u, atol=1e-9)


def test_disturbance_enters_with_its_sign(rtr):
    friction = CoulombFriction([5.0, 10.0, 2.0], 3)
    q, v, u = np.array([0.1, -0.5, 1.2]), np.array([1.0, -1.0, 1.0]), np.zeros(3)
    a = Plant(rtr, friction).acceleration(0.0, q, v, u)
    np.testing.assert_allclose(rtr.inverse_dynamics(q, v, a), -friction(0.0, q, v), atol=1e-9)


def test_torque_limits_clip_the_command(rtr):
    plant = Plant(rtr, torque_limits=[10.0, 400.0, 5.0])
    u = np.array([20.0, -300.0, -8.0])
    np.testing.assert_array_equal(plant.applied_torque(u), [10.0, -300.0, -5.0])
    np.testing.assert_array_equal(plant.saturated(u), [True, False, True])
    q, v = np.array([0.1, -0.5, 1.2]), np.zeros(3)
    a = plant.acceleration(0.0, q, v, u)
    np.testing.assert_allclose(rtr.inverse_dynamics(q, v, a), [10.0, -300.0, -5.0], atol=1e-9)
    urdf = Plant(rtr, torque_limits="urdf")
    np.testing.assert_array_equal(urdf.torque_limits, [500.0, 1000.0, 500.0])  # rtr.urdf effort
    assert Plant(rtr, torque_limits="none").saturated(u) is None
    # a NaN command is not clipped into a finite one: divergence stays visible
    nan_u = np.array([np.nan, 0.0, 0.0])
    assert np.isnan(plant.acceleration(0.0, q, v, nan_u)).any()
    assert np.isnan(plant.applied_torque(nan_u)[0])


def test_bad_torque_limits(rtr):
    with pytest.raises(InvalidParameter, match=r"^torque_limits: expected 3 numbers"):
        Plant(rtr, torque_limits=[1.0, 2.0])
    with pytest.raises(InvalidParameter, match="^torque_limits: "):
        Plant(rtr, torque_limits=[1.0, -2.0, 3.0])
    with pytest.raises(InvalidParameter, match="'urdf', 'none'"):
        Plant(rtr, torque_limits="max")
