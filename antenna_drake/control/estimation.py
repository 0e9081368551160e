"""Pose estimation from the sensors, and single-pose kinematics for per-step controller code.

The controllers never see the plant state. They estimate the platform pose
from the motor encoders: the leg length is the motor-side length plus the
spring's extension, which the load cell gives (``-F / k``), and forward
kinematics turns the six lengths into a pose (Newton, warm-started from the
previous estimate)::

    l_est = l_enc - F_lc / k,     X_est = FK(l_est)

:class:`PoseKinematics` does inverse kinematics, the Jacobian and forward
kinematics for ONE pose with small dense arrays (about 10x less overhead per
call than the batched :mod:`antenna_drake.kinematics`, same formulas; a test
holds them equal to 1e-12).
"""

from __future__ import annotations

import math

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.rotations import angular_velocity_matrix, rpy_to_rotation_one


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (n, 3) arrays (``np.cross`` has ~10x the overhead for small n)."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    return np.column_stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _skew_T(w) -> np.ndarray:
    """[w x]^T, so that ``r @ _skew_T(w)`` is w x r_i for the rows r_i of r."""
    w0, w1, w2 = float(w[0]), float(w[1]), float(w[2])
    return np.array([[0.0, w2, -w1], [-w2, 0.0, w0], [w1, -w0, 0.0]])


class PoseKinematics:
    """Inverse and forward kinematics of one pose (see the module docstring)."""

    def __init__(self, geometry: kin.Geometry):
        self.geometry = geometry
        #: Newton steps of the last :meth:`forward` call.
        self.iterations = 0
        self._p_WA = np.asarray(geometry.p_WA, float).copy()
        self._joints = tuple(zip(map(tuple, np.asarray(geometry.p_PB, float).tolist()), map(tuple, self._p_WA.tolist())))
        self._p_PB_T = np.ascontiguousarray(np.asarray(geometry.p_PB, float).T)

    def rotation(self, X) -> np.ndarray:
        return np.array(rpy_to_rotation_one(float(X[3]), float(X[4]), float(X[5]))).reshape(3, 3)

    def legs(self, X):
        """(lengths (6,), unit vectors (6, 3), p_CB_W (6, 3)) at pose X."""
        R = self.rotation(X)
        r = (R @ self._p_PB_T).T
        d = np.asarray(X[:3], float) + r - self._p_WA
        lengths = np.sqrt(np.einsum("ij,ij->i", d, d))
        return lengths, d / lengths[:, None], r

    def lengths(self, X) -> np.ndarray:
        """Leg lengths (6,) at pose X, in float arithmetic (the controllers' per-step path)."""
        x, y, z, ro, pi, ya = X.tolist() if isinstance(X, np.ndarray) else map(float, X)
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rpy_to_rotation_one(ro, pi, ya)
        out = []
        for (bx, by, bz), (ax, ay, az) in self._joints:
            dx = x + r00 * bx + r01 * by + r02 * bz - ax
            dy = y + r10 * bx + r11 * by + r12 * bz - ay
            dz = z + r20 * bx + r21 * by + r22 * bz - az
            out.append(math.sqrt(dx * dx + dy * dy + dz * dz))
        return np.array(out)

    def jacobian(self, X) -> np.ndarray:
        """J (6, 6) with ldot = J V, V = [v_WC_W, w_WP_W]."""
        _, s, r = self.legs(X)
        return np.hstack([s, cross_rows(r, s)])

    def pose_jacobian(self, X) -> np.ndarray:
        """A (6, 6) = dl/dX at pose X: ``J diag(I, E(rpy))``, E mapping rpy rates to the angular velocity w_WP_W.

        The Newton matrix of :meth:`forward` (for R = Rz(yaw) Ry(pitch) Rx(roll)).
        """
        _, s, r = self.legs(X)
        return self._pose_jacobian(X, s, r)

    @staticmethod
    def _pose_jacobian(X, s, r) -> np.ndarray:
        b, g = float(X[4]), float(X[5])
        cb, sb, cg, sg = math.cos(b), math.sin(b), math.cos(g), math.sin(g)
        E = np.array([[cb * cg, -sg, 0.0], [cb * sg, cg, 0.0], [-sb, 0.0, 1.0]])
        return np.hstack([s, cross_rows(r, s) @ E])

    def forward(self, lengths, X0, tolerance_m: float = 1e-11, max_iterations: int = 20) -> np.ndarray:
        """The pose whose leg lengths are ``lengths``, by Newton from ``X0`` (warm start).

        The number of Newton steps taken is left in ``self.iterations`` (quadratic convergence: 2-4 from a
        warm start within a period's motion). Raises :class:`kinematics.ForwardKinematicsError` when the
        lengths are not met to ``tolerance_m`` within ``max_iterations`` steps.
        """
        X = np.array(X0, float)
        L = np.asarray(lengths, float)
        polished = False
        for it in range(max_iterations + 1):
            l, s, r = self.legs(X)
            err = l - L
            if float(np.max(np.abs(err))) < tolerance_m:
                if polished:
                    self.iterations = it
                    return X
                polished = True  # one more (quadratic) step: converged to rounding, smooth in the lengths
            if it == max_iterations:
                break
            X = X - np.linalg.solve(self._pose_jacobian(X, s, r), err)
        self.iterations = max_iterations
        if polished and np.all(np.isfinite(X)):
            return X  # met the tolerance; the polishing step did not get below it again (rounding)
        raise kin.ForwardKinematicsError(
            f"forward kinematics from {np.round(np.asarray(X0, float), 6).tolist()} did not reach "
            f"{tolerance_m:g} m within {max_iterations} Newton steps (last pose {np.round(X, 6).tolist()})")


def leg_acceleration(pk: PoseKinematics, X, V, Vdot, legs=None) -> tuple[np.ndarray, np.ndarray]:
    """(ldot, lddot) (6,) of the legs for the platform motion (X, V, Vdot); ``legs``: ``pk.legs(X)`` if known."""
    l, s, r = pk.legs(X) if legs is None else legs
    W = _skew_T(V[3:])
    wxr = r @ W
    v_B = V[:3] + wxr
    a_B = Vdot[:3] + r @ _skew_T(Vdot[3:]) + wxr @ W
    ldot = (s * v_B).sum(axis=1)
    lddot = (s * a_B).sum(axis=1) + ((v_B * v_B).sum(axis=1) - ldot * ldot) / l
    return ldot, lddot


def leg_reference_batch(geometry: kin.Geometry, X, V, Vdot):
    """Batched leg quantities of a desired motion: (l, J, ldot, lddot, A) for N samples.

    ``l`` (N, 6) m, ``J`` (N, 6, 6) with ldot = J V, ``ldot`` (N, 6) m/s,
    ``lddot`` (N, 6) m/s^2, and ``A`` (N, 6, 6) = dl/dX (the Jacobian in pose
    coordinates, ``J diag(I, E(rpy))``). The same formulas as
    :meth:`PoseKinematics.legs`, :meth:`PoseKinematics.jacobian` and
    :func:`leg_acceleration` (a test holds them equal).
    """
    X, V, Vdot = (np.atleast_2d(np.asarray(a, float)) for a in (X, V, Vdot))
    ik = kin.inverse_kinematics(geometry, X)
    s, r, l = ik.unit, ik.p_PoB_W, ik.lengths
    J = np.concatenate([s, np.cross(r, s)], axis=-1)
    w, al = V[:, None, 3:], Vdot[:, None, 3:]
    wxr = np.cross(w, r)
    v_B = V[:, None, :3] + wxr
    a_B = Vdot[:, None, :3] + np.cross(al, r) + np.cross(w, wxr)
    ldot = np.einsum("nij,nij->ni", s, v_B)
    lddot = np.einsum("nij,nij->ni", s, a_B) + (np.einsum("nij,nij->ni", v_B, v_B) - ldot**2) / l
    A = J.copy()
    A[:, :, 3:] = J[:, :, 3:] @ angular_velocity_matrix(X[:, 3:])
    return l, J, ldot, lddot, A


def estimate_leg_lengths(encoder_lengths_m, load_cell_forces_n, leg_stiffness_n_per_m: float) -> np.ndarray:
    """Leg lengths from the motor-side lengths and the spring forces: ``l_enc - F / k`` (m)."""
    return np.asarray(encoder_lengths_m, float) - np.asarray(load_cell_forces_n, float) / float(leg_stiffness_n_per_m)
