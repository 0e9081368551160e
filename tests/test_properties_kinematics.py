"""Property-based tests over random geometries (not only the default): kinematics."""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from strategies import poses_near_home, scenarios

from antenna_drake import kinematics as kin

PROPERTY_SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.slow
@PROPERTY_SETTINGS
@given(data=st.data())
def test_forward_inverts_inverse_on_random_geometries(data):
    s = data.draw(scenarios())
    g = s.geometry()
    X = data.draw(poses_near_home(g))
    assume(kin.jacobian_condition(g, X) < 200)
    L = kin.leg_lengths(g, X)
    res = kin.forward_kinematics(g, L)
    assert res.residual_m[0] < 1e-10
    np.testing.assert_allclose(res.pose[0], X, atol=1e-8)


@pytest.mark.slow
@PROPERTY_SETTINGS
@given(data=st.data())
def test_jacobian_matches_finite_differences_on_random_geometries(data):
    s = data.draw(scenarios())
    g = s.geometry()
    X = data.draw(poses_near_home(g, max_angle_deg=20.0))
    rate = np.array([data.draw(st.floats(-1, 1)) for _ in range(6)])
    assume(np.linalg.norm(rate) > 1e-3)
    # d l / dt along X(t) = X + t * rate (pose-coordinate rates), twist from rpy rates.
    h = 1e-6
    fd = (kin.leg_lengths(g, X + h * rate) - kin.leg_lengths(g, X - h * rate)) / (2 * h)
    V = kin.rpy_rates_to_twist(X, rate)
    ldot = kin.jacobian(g, X) @ V
    np.testing.assert_allclose(ldot, fd, rtol=1e-6, atol=1e-7 * max(1.0, np.abs(fd).max()))
