"""Rotation conventions of the project (paper Eq. 22) and pose errors, plain numpy.

* ``R_WP = Rz(yaw) Ry(pitch) Rx(roll)`` (:func:`rpy_to_rotation`, and the
  float single-sample form :func:`rpy_to_rotation_one` for 1 kHz paths);
* ``w_WP_W = E(rpy) d(rpy)/dt`` (:func:`angular_velocity_matrix`);
* the rotation vector (axis times angle) of a rotation matrix
  (:func:`rotation_vector`) and the pose error
  ``[p_d - p, log(R_d R^T)]`` (:func:`pose_error`), whose rotation part is
  reported per axis as :func:`rpy_equivalent_error`.

Examples
--------
>>> import numpy as np
>>> R = rpy_to_rotation(np.array([0.1, -0.2, 0.3]))
>>> np.allclose(rotation_to_rpy(R), [0.1, -0.2, 0.3])
True
>>> np.allclose(rotation_vector(rpy_to_rotation(np.array([0.0, 0.0, 0.5]))), [0, 0, 0.5])
True
"""

from __future__ import annotations

import math

import numpy as np


def rpy_to_rotation(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrices ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (paper Eq. 22).

    Parameters
    ----------
    rpy : array (..., 3), rad

    Returns
    -------
    R : array (..., 3, 3)
    """
    rpy = np.asarray(rpy, dtype=float)
    a, b, g = rpy[..., 0], rpy[..., 1], rpy[..., 2]
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    R = np.empty(rpy.shape[:-1] + (3, 3))
    R[..., 0, 0] = cb * cg
    R[..., 0, 1] = sa * sb * cg - ca * sg
    R[..., 0, 2] = ca * sb * cg + sa * sg
    R[..., 1, 0] = cb * sg
    R[..., 1, 1] = sa * sb * sg + ca * cg
    R[..., 1, 2] = ca * sb * sg - sa * cg
    R[..., 2, 0] = -sb
    R[..., 2, 1] = sa * cb
    R[..., 2, 2] = ca * cb
    return R


def rotation_to_rpy(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rpy_to_rotation` for |pitch| < 90 deg. (..., 3, 3) -> (..., 3) rad."""
    R = np.asarray(R, dtype=float)
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    pitch = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def angular_velocity_matrix(rpy: np.ndarray) -> np.ndarray:
    """E(rpy) with ``w_WP_W = E(rpy) d(rpy)/dt``, shape (..., 3, 3)."""
    rpy = np.asarray(rpy, dtype=float)
    b, g = rpy[..., 1], rpy[..., 2]
    cb, sb, cg, sg = np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    E = np.zeros(rpy.shape[:-1] + (3, 3))
    E[..., 0, 0] = cb * cg
    E[..., 1, 0] = cb * sg
    E[..., 2, 0] = -sb
    E[..., 0, 1] = -sg
    E[..., 1, 1] = cg
    E[..., 2, 2] = 1.0
    return E


def rpy_rates_to_twist(X: np.ndarray, Xdot: np.ndarray) -> np.ndarray:
    """Twist ``[v, w]`` from the pose-coordinate rates ``dX/dt``. Shapes (..., 6)."""
    X = np.asarray(X, float)
    Xdot = np.asarray(Xdot, float)
    w = np.einsum("...ij,...j->...i", angular_velocity_matrix(X[..., 3:]), Xdot[..., 3:])
    return np.concatenate([Xdot[..., :3], w], axis=-1)


def angular_velocity_matrix_rate(rpy: np.ndarray, rpy_rate: np.ndarray) -> np.ndarray:
    """Time derivative of :func:`angular_velocity_matrix`, (..., 3, 3)."""
    rpy = np.asarray(rpy, float)
    rd = np.asarray(rpy_rate, float)
    b, g = rpy[..., 1], rpy[..., 2]
    bd, gd = rd[..., 1], rd[..., 2]
    cb, sb, cg, sg = np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    Ed = np.zeros(rpy.shape[:-1] + (3, 3))
    Ed[..., 0, 0] = -sb * cg * bd - cb * sg * gd
    Ed[..., 1, 0] = -sb * sg * bd + cb * cg * gd
    Ed[..., 2, 0] = -cb * bd
    Ed[..., 0, 1] = -cg * gd
    Ed[..., 1, 1] = -sg * gd
    return Ed


def pose_rates_to_twist_and_acceleration(
    X: np.ndarray, Xdot: np.ndarray, Xddot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Twist V and its derivative Vdot from pose-coordinate rates. All shapes (..., 6).

    ``V = [xyz_dot, E rpy_dot]``, ``Vdot = [xyz_ddot, E rpy_ddot + Edot rpy_dot]``.
    """
    X, Xdot, Xddot = (np.asarray(a, float) for a in (X, Xdot, Xddot))
    E = angular_velocity_matrix(X[..., 3:])
    Ed = angular_velocity_matrix_rate(X[..., 3:], Xdot[..., 3:])
    V = rpy_rates_to_twist(X, Xdot)
    alpha = np.einsum("...ij,...j->...i", E, Xddot[..., 3:]) + np.einsum("...ij,...j->...i", Ed, Xdot[..., 3:])
    return V, np.concatenate([Xddot[..., :3], alpha], axis=-1)


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v x]``, (..., 3) -> (..., 3, 3)."""
    v = np.asarray(v, float)
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def rpy_to_rotation_one(roll: float, pitch: float, yaw: float) -> tuple:
    """:func:`rpy_to_rotation` for one sample as 9 Python floats (row-major), for per-step paths."""
    ca, sa, cb, sb = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cg, sg = math.cos(yaw), math.sin(yaw)
    return (cb * cg, sa * sb * cg - ca * sg, ca * sb * cg + sa * sg,
            cb * sg, sa * sb * sg + ca * cg, ca * sb * sg - sa * cg,
            -sb, sa * cb, ca * cb)


def _rotation_vector_one(R: np.ndarray) -> np.ndarray:
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    angle = math.atan2(s, max(-1.0, min(1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0))))
    return v * (angle / s if s > 1e-12 else 1.0 + s * s / 6.0)


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, rad) of rotation matrices (..., 3, 3); angle in [0, pi)."""
    R = np.asarray(R, float)
    if R.shape == (3, 3):
        return _rotation_vector_one(R)
    v = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    s = np.linalg.norm(v, axis=-1)
    c = np.clip(0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0), -1.0, 1.0)
    angle = np.arctan2(s, c)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 1.0 + s**2 / 6.0)
    return v * scale[..., None]


def pose_error_one(X_d, X) -> np.ndarray:
    """:func:`pose_error` for one sample in float arithmetic (the controllers' per-step path), (6,)."""
    xd, yd, zd, rd, pd, wd = X_d.tolist() if isinstance(X_d, np.ndarray) else map(float, X_d)
    x, y, z, r, p, w = X.tolist() if isinstance(X, np.ndarray) else map(float, X)
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = rpy_to_rotation_one(rd, pd, wd)
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = rpy_to_rotation_one(r, p, w)
    # E = R_d R^T: E_ij = sum_k R_d[i][k] R[j][k] (written out: the same sums, in the same order)
    e00 = a0 * b0 + a1 * b1 + a2 * b2
    e11 = a3 * b3 + a4 * b4 + a5 * b5
    e22 = a6 * b6 + a7 * b7 + a8 * b8
    e01 = a0 * b3 + a1 * b4 + a2 * b5
    e02 = a0 * b6 + a1 * b7 + a2 * b8
    e10 = a3 * b0 + a4 * b1 + a5 * b2
    e12 = a3 * b6 + a4 * b7 + a5 * b8
    e20 = a6 * b0 + a7 * b1 + a8 * b2
    e21 = a6 * b3 + a7 * b4 + a8 * b5
    v0, v1, v2 = 0.5 * (e21 - e12), 0.5 * (e02 - e20), 0.5 * (e10 - e01)
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    angle = math.atan2(s, max(-1.0, min(1.0, 0.5 * (e00 + e11 + e22 - 1.0))))
    k = angle / s if s > 1e-12 else 1.0 + s * s / 6.0
    return np.array([xd - x, yd - y, zd - z, v0 * k, v1 * k, v2 * k])


def pose_error(X_d: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Tracking error ``[p_d - p, log(R_d R^T)]`` (m, rad; world), shapes (..., 6)."""
    X_d, X = np.asarray(X_d, float), np.asarray(X, float)
    if X_d.shape == X.shape == (6,):
        return pose_error_one(X_d, X)
    R_d = rpy_to_rotation(X_d[..., 3:])
    R = rpy_to_rotation(X[..., 3:])
    return np.concatenate([X_d[..., :3] - X[..., :3], rotation_vector(R_d @ np.swapaxes(R, -1, -2))], -1)


def rpy_equivalent_error(X_d: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Rotation error vector (world) expressed as roll, pitch, yaw increments (rad), (..., 3).

    ``E(rpy_d)^-1 log(R_d R^T)``: the angle increments that, at the desired
    attitude, produce the proper rotation error (to first order equal to
    ``rpy_d - rpy``). This is the per-rotation error the project reports.
    """
    E = angular_velocity_matrix(np.asarray(X_d, float)[..., 3:])
    return np.linalg.solve(E, np.asarray(e, float)[..., 3:, None])[..., 0]
