"""Kinematics: Eq. 22 rotation, inverse/forward kinematics, Jacobian, workspace."""

import numpy as np
import pytest

from antenna_drake import kinematics as kin


def test_rotation_matches_eq22_composition(rng):
    rpy = rng.uniform(-1, 1, (20, 3))
    R = kin.rpy_to_rotation(rpy)

    def Rx(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def Ry(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def Rz(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    for k in range(20):
        np.testing.assert_allclose(R[k], Rz(rpy[k, 2]) @ Ry(rpy[k, 1]) @ Rx(rpy[k, 0]), atol=1e-14)
    np.testing.assert_allclose(kin.rotation_to_rpy(R), rpy, atol=1e-12)


def test_rotation_matches_drake(rng):
    from pydrake.math import RollPitchYaw

    rpy = rng.uniform(-1, 1, 3)
    np.testing.assert_allclose(kin.rpy_to_rotation(rpy), RollPitchYaw(rpy).ToRotationMatrix().matrix(), atol=1e-14)


def test_angular_velocity_matrix_by_finite_differences(rng):
    rpy = rng.uniform(-1, 1, 3)
    rate = rng.normal(size=3)
    h = 1e-6
    Rdot = (kin.rpy_to_rotation(rpy + h * rate) - kin.rpy_to_rotation(rpy - h * rate)) / (2 * h)
    W = Rdot @ kin.rpy_to_rotation(rpy).T
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(kin.angular_velocity_matrix(rpy) @ rate, w, rtol=1e-7, atol=1e-9)


def test_layout_has_threefold_symmetry(geometry, rng):
    l0 = kin.leg_lengths(geometry, geometry.home_pose)
    np.testing.assert_allclose(l0, l0[0], rtol=1e-14)
    # Conjugating a pose by a 120 deg turn about z (base and platform relabelled) permutes the legs by two.
    X = kin.sample_workspace_poses(geometry, 5, rng)
    Rz = kin.rpy_to_rotation(np.array([0.0, 0.0, 2 * np.pi / 3]))
    Y = X.copy()
    Y[:, :3] = X[:, :3] @ Rz.T
    Y[:, 3:] = kin.rotation_to_rpy(Rz @ kin.rpy_to_rotation(X[:, 3:]) @ Rz.T)
    np.testing.assert_allclose(kin.leg_lengths(geometry, Y), np.roll(kin.leg_lengths(geometry, X), 2, axis=1),
                               rtol=1e-12)


def test_jacobian_equals_finite_differences(geometry, rng):
    X = kin.sample_workspace_poses(geometry, 60, rng)
    V = rng.normal(size=(60, 6))
    J = kin.jacobian(geometry, X)
    # Move along the twist: X(h) = [p + h v, rpy(R(h))], with R(h) = exp(h [w]) R.
    h = 1e-6
    from scipy.spatial.transform import Rotation

    def moved(t):
        out = X.copy()
        out[:, :3] += t * V[:, :3]
        R = Rotation.from_rotvec(t * V[:, 3:]).as_matrix() @ kin.rpy_to_rotation(X[:, 3:])
        out[:, 3:] = kin.rotation_to_rpy(R)
        return out

    fd = (kin.leg_lengths(geometry, moved(h)) - kin.leg_lengths(geometry, moved(-h))) / (2 * h)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", J, V), fd, rtol=1e-6, atol=1e-8)


def test_forward_kinematics_inverts_inverse_kinematics(geometry, rng):
    X = kin.sample_workspace_poses(geometry, 200, rng)
    L = kin.leg_lengths(geometry, X)
    res = kin.forward_kinematics(geometry, L)
    assert res.converged.all()
    assert res.residual_m.max() < 1e-10
    np.testing.assert_allclose(res.pose, X, atol=1e-9)
    assert res.iterations <= 10


def test_forward_kinematics_reports_unreachable_lengths(geometry):
    L = np.full(6, 10.0)
    L[0] = 0.1  # no platform pose has these leg lengths
    with pytest.raises(kin.ForwardKinematicsError, match="did not converge"):
        kin.forward_kinematics(geometry, L)
    res = kin.forward_kinematics(geometry, L, raise_on_failure=False)
    assert not res.converged[0]


def test_workspace_covers_paper_range(geometry):
    """The assumed geometry must reach +-20 deg roll and pitch (paper Sec. 3.1)."""
    a = np.radians(np.linspace(-20, 20, 21))
    R, P = np.meshgrid(a, a)
    X = np.tile(geometry.home_pose, (R.size, 1))
    X[:, 3], X[:, 4] = R.ravel(), P.ravel()
    rep = kin.check_workspace(geometry, X)
    assert rep.within_stroke[(np.abs(R.ravel()) < 1e-12) | (np.abs(P.ravel()) < 1e-12)].all()
    for axis in (0, 1):
        lo, hi = kin.reachable_angle_range_deg(geometry, axis)
        assert lo <= -20 and hi >= 20


def test_workspace_error_names_leg_and_range(geometry):
    X = geometry.home_pose.copy()
    X[2] += 0.5  # lift far beyond the stroke
    with pytest.raises(kin.WorkspaceError, match=r"leg \d length .* outside the stroke \[1, 1.6\] m"):
        kin.require_in_workspace(geometry, X)


def test_condition_number_grows_towards_singularity(geometry):
    """Lowering the platform joints into the base plane makes the legs horizontal: singular."""
    low = geometry.home_pose.copy()
    low[2] = -geometry.p_PB[0, 2] + 0.02
    assert kin.jacobian_condition(geometry, low) > 10 * kin.jacobian_condition(geometry, geometry.home_pose)
    flat = geometry.home_pose.copy()
    flat[2] = -geometry.p_PB[0, 2]  # joints B_i exactly in the base plane
    assert kin.jacobian_condition(geometry, flat) > 1e8


def test_leg_rates_match_finite_differences(geometry, rng):
    X = kin.sample_workspace_poses(geometry, 10, rng)
    V = rng.normal(size=(10, 6)) * 0.1
    rates = kin.leg_rates(geometry, X, V)
    from scipy.spatial.transform import Rotation

    h = 1e-6

    def moved(t):
        out = X.copy()
        out[:, :3] += t * V[:, :3]
        out[:, 3:] = kin.rotation_to_rpy(Rotation.from_rotvec(t * V[:, 3:]).as_matrix() @ kin.rpy_to_rotation(X[:, 3:]))
        return out

    def angles(Y):
        return kin.universal_joint_angles(geometry, kin.inverse_kinematics(geometry, Y).unit)

    fd = (angles(moved(h)) - angles(moved(-h))) / (2 * h)
    np.testing.assert_allclose(rates.universal_rates, fd, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(rates.length_rates, np.einsum("nij,nj->ni", kin.jacobian(geometry, X), V), atol=1e-14)
