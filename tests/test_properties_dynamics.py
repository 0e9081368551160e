"""Property-based tests over random geometries: closed-form against Drake actuator forces."""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from strategies import poses_near_home, scenarios

from antenna_drake import kinematics as kin
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.drake_dynamics import DrakeInverseDynamics


@pytest.mark.slow
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_closed_form_equals_drake_on_random_geometries(data):
    s = data.draw(scenarios(payload=True))
    g = s.geometry()
    X = data.draw(poses_near_home(g))
    assume(kin.jacobian_condition(g, X) < 100)
    vec = lambda scale: np.array([data.draw(st.floats(-scale, scale)) for _ in range(6)])  # noqa: E731
    V, Vdot, W = vec(0.5), vec(3.0), vec(2000.0)
    tau_cf = ClosedFormModel(s).actuator_forces(X, V, Vdot, W)
    tau_dk = DrakeInverseDynamics(s).actuator_forces(X, V, Vdot, W)
    scale = max(np.abs(tau_dk).max(), 1.0)
    np.testing.assert_allclose(tau_cf, tau_dk, rtol=1e-6, atol=1e-6 * scale)
