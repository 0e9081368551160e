"""Boresight and polarization errors against closed forms, and the beamwidth formula."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from antenna_drake import pointing
from antenna_drake.rotations import rpy_to_rotation


def test_quaternions_match_scipy_for_random_rotations():
    R = Rotation.random(500, random_state=3)
    q_ref = R.as_quat()[:, [3, 0, 1, 2]]
    q_ref *= np.where(q_ref[:, :1] < 0, -1.0, 1.0)
    np.testing.assert_allclose(pointing._quaternion_wxyz(R.as_matrix()), q_ref, atol=1e-12)


def test_yaw_about_a_vertical_boresight_moves_no_beam():
    R_d = rpy_to_rotation(np.zeros((1, 3)))
    R = rpy_to_rotation(np.array([[0.0, 0.0, 0.01]]))
    b, p = pointing.boresight_errors_rad(R_d, R)
    assert b[0] == pytest.approx(0.0, abs=1e-15)
    assert p[0] == pytest.approx(0.01, rel=1e-12)


def test_roll_and_pitch_combine_into_the_boresight_error():
    # small roll a and pitch b about a level pose: axis tilt sqrt(a^2 + b^2) to second order
    a, b = 3e-3, 4e-3
    bo, _ = pointing.boresight_errors_rad(np.eye(3)[None], rpy_to_rotation(np.array([[a, b, 0.0]])))
    # exact: the axis R e_z = (cos a sin b, -sin a, cos a cos b); angle to e_z is acos(cos a cos b)
    assert bo[0] == pytest.approx(np.arccos(np.cos(a) * np.cos(b)), rel=1e-9)
    assert bo[0] > max(a, b)  # larger than the largest component


def test_errors_are_independent_of_a_common_rotation_and_of_axis_scale():
    rng = np.random.default_rng(7)
    R_d = Rotation.random(50, random_state=4).as_matrix()
    dR = Rotation.from_rotvec(rng.normal(scale=1e-3, size=(50, 3))).as_matrix()
    R = R_d @ dR
    axis = np.array([0.2, -0.3, 0.9])
    b1, p1 = pointing.boresight_errors_rad(R_d, R, axis)
    G = Rotation.random(random_state=5).as_matrix()
    b2, p2 = pointing.boresight_errors_rad(G @ R_d, G @ R, 5 * axis)
    np.testing.assert_allclose(b1, b2, atol=1e-13)
    np.testing.assert_allclose(p1, p2, atol=1e-13)
    # swing-twist: the twist is the rotation vector's component along the axis to first order
    a = axis / np.linalg.norm(axis)
    np.testing.assert_allclose(p1, Rotation.from_matrix(dR).as_rotvec() @ a, atol=2e-6)


def test_beamwidth_is_70_lambda_over_d():
    # 12 GHz on 1.8 m: lambda = 0.02498 m, 70 * lambda / D = 0.9715 deg
    assert pointing.half_power_beamwidth_deg(12e9, 1.8) == pytest.approx(70 * 299792458 / 12e9 / 1.8, rel=1e-12)
    with pytest.raises(ValueError, match="frequency"):
        pointing.half_power_beamwidth_deg(0.0, 1.8)
    with pytest.raises(ValueError, match="diameter"):
        pointing.half_power_beamwidth_deg(12e9, -1)


def test_summary_final_window_is_a_mean_not_one_sample():
    t = np.linspace(0, 1, 1001)
    ang = np.where(t < 0.5, 1e-3, 1e-5) * (1 + 0.5 * np.sin(2 * np.pi * 50 * t))
    R_d = np.broadcast_to(np.eye(3), (t.size, 3, 3))
    R = rpy_to_rotation(np.stack([ang, 0 * t, 0 * t], axis=1))
    s = pointing.boresight_summary(t, R_d, R, final_window_s=0.2)
    last = t >= 0.8
    assert s["final_boresight_error_deg"] == pytest.approx(np.degrees(ang[last]).mean(), rel=1e-9)
    assert s["max_boresight_error_deg"] == pytest.approx(np.degrees(ang).max(), rel=1e-9)
    with pytest.raises(ValueError, match="final_window_s"):
        pointing.boresight_summary(t, R_d, R, final_window_s=-1)
    with pytest.raises(ValueError, match="boresight_axis"):
        pointing.boresight_summary(t, R_d, R, axis_P=(0, 0, 0))


def test_quaternions_of_half_turns_are_accurate_on_every_branch():
    """Near 180 deg the trace is about -1 and the largest diagonal entry picks the branch (Shepperd)."""
    rng = np.random.default_rng(11)
    axes = rng.normal(size=(300, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    axes[:3] = np.eye(3)  # exactly about x, y and z: each non-w branch
    R = Rotation.from_rotvec(axes * (np.pi - 1e-9)).as_matrix()
    q = pointing._quaternion_wxyz(R)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix(), R, atol=1e-9)
    assert np.all(q[:, 0] >= 0)


@pytest.mark.parametrize("axis", [(0, 0), (1, 0, 0, 0), (np.nan, 0, 1), "z"])
def test_a_bad_boresight_axis_is_refused_by_name(axis):
    with pytest.raises(ValueError, match="boresight_axis"):
        pointing.unit_axis(axis)
