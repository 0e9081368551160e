"""Property-based test over random geometries: natural frequencies scale with sqrt(leg stiffness)."""

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from strategies import poses_near_home, scenarios

from antenna_drake import kinematics as kin
from antenna_drake.analysis.modal import ModalAnalyser


@pytest.mark.slow
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data(), ratio=st.floats(1.1, 4.0))
def test_frequencies_scale_with_sqrt_leg_stiffness(data, ratio):
    """Without gravity (no preload) the legs are the only compliance of the rigid loop: f(c k) = sqrt(c) f(k).

    (The bushing plant's ratio is checked on the shipped scenarios in test_modal.py; its series
    bushing compliance makes the ratio inexact by about (c - 1) k / (2 k_bushing).)
    """
    s = data.draw(scenarios(payload=True))
    s = dataclasses.replace(s, gravity_m_s2=[0.0, 0.0, 0.0])
    g = s.geometry()
    X = data.draw(poses_near_home(g))
    assume(kin.jacobian_condition(g, X) < 100)
    an = ModalAnalyser(s)
    k = s.legs.stiffness_n_per_m
    f1 = an.analyse(X, leg_stiffness=k, method="rigid_loop").frequencies_hz
    f2 = an.analyse(X, leg_stiffness=ratio * k, method="rigid_loop").frequencies_hz
    np.testing.assert_allclose(f2 / f1, np.sqrt(ratio), rtol=1e-6)
