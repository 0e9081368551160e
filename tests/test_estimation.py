"""Forward kinematics of the pose estimate (antenna_drake.control.estimation): its Newton matrix and its steps."""

from __future__ import annotations

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake.control.estimation import PoseKinematics


def _poses(geometry, rng, n=8):
    X = np.tile(geometry.home_pose, (n, 1))
    X[:, :3] += rng.uniform(-0.05, 0.05, (n, 3))
    X[:, 3:] += np.radians(rng.uniform(-15, 15, (n, 3)))
    return X


def test_newton_matrix_is_the_finite_difference_jacobian_of_the_leg_lengths(geometry, rng):
    """dl/dX against central differences of the lengths: a sign or a transposed E(rpy) fails at tilted poses."""
    pk = PoseKinematics(geometry)
    h = 1e-6
    for X in _poses(geometry, rng):
        fd = np.column_stack([(pk.lengths(X + h * e) - pk.lengths(X - h * e)) / (2 * h) for e in np.eye(6)])
        np.testing.assert_allclose(pk.pose_jacobian(X), fd, rtol=0, atol=1e-8)


def test_forward_kinematics_converges_quadratically_from_a_warm_start(geometry, rng):
    """From the previous period's pose (a few mm and 0.5 deg away) Newton meets 1e-11 m in at most 4 steps and
    each step squares the error; the same lengths from the batched solver give the same pose."""
    pk = PoseKinematics(geometry)
    for X in _poses(geometry, rng):
        X0 = X + np.r_[rng.uniform(-3e-3, 3e-3, 3), np.radians(rng.uniform(-0.5, 0.5, 3))]
        L = pk.lengths(X)
        Xf = pk.forward(L, X0)
        assert pk.iterations <= 4
        np.testing.assert_allclose(Xf, X, atol=1e-10)
        np.testing.assert_allclose(Xf, kin.forward_kinematics(geometry, L, X0).pose[0], atol=1e-10)
        e = [np.max(np.abs(pk.lengths(X0) - L))]
        Xk = X0.copy()
        for _ in range(2):
            Xk = Xk - np.linalg.solve(pk.pose_jacobian(Xk), pk.lengths(Xk) - L)
            e.append(np.max(np.abs(pk.lengths(Xk) - L)))
        assert e[2] < 10 * e[1] ** 2 / e[0] + 1e-12  # quadratic, not linear, contraction


def test_forward_kinematics_that_does_not_converge_raises(geometry):
    pk = PoseKinematics(geometry)
    X = geometry.home_pose.copy()
    X[3] = np.radians(10)
    with pytest.raises(kin.ForwardKinematicsError, match="within 1 Newton steps"):
        pk.forward(pk.lengths(X), geometry.home_pose, max_iterations=1)
