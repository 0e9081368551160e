"""The platform attitude that points the dish at a satellite, the trackable part of a pass, pedestal rates.

Frames
------
* E: the site's East-North-Up frame (:mod:`antenna_drake.orbits.topocentric`).
* W: the mount's base (world) frame. Untilted, W = E (x east, y north, z up). A base tilted by ``D`` towards
  the azimuth ``A`` is E turned by ``D`` about the horizontal axis ``e_z x n_A`` (``n_A`` the horizontal
  unit vector at azimuth ``A``), so the base's z axis points at azimuth ``A``, elevation ``90 - D``.
* P: the platform; the dish axis (boresight) is the platform z axis.

Yaw: least rotation from home
-----------------------------
Pointing fixes two of the three rotations. The third (the twist about the dish axis) is chosen as no
twist relative to the home attitude: ``R_WP`` is the single rotation about the axis ``z_W x u_W`` by the
angle between ``z_W`` and the line of sight ``u_W`` (a "swing"), composed with the home attitude. It is
the smallest rotation that points the dish, so it keeps the legs closest to their home lengths (least leg
travel for a given pointing); the polarization angle then turns with the geometry (as an azimuth-elevation
pedestal's does), and over a pass stays continuous, with no flip at the base axis.

Trackable
---------
A pose is trackable where it lies inside the kinematic workspace (stroke, joint angles, singularity:
:func:`antenna_drake.kinematics.check_workspace`) and its roll and pitch are within
``tilt_limit_deg`` (default :data:`TILT_LIMIT_DEG`, the workspace studies' +-20 deg).

Azimuth-elevation pedestal
--------------------------
A pedestal on the same base: azimuth about z_W from y_W through x_W, elevation above the x_W-y_W plane.
From the line of sight ``u`` and its rate ``du/dt`` (exact, from SGP4's velocity):
``daz/dt = (u_y du_x/dt - u_x du_y/dt) / (u_x^2 + u_y^2)``, ``del/dt = (du_z/dt) / sqrt(1 - u_z^2)``.
At the culmination (highest elevation E, where ``del/dt = 0``) all of ``|du/dt|`` is azimuthal, so
``|daz/dt| = |du/dt| / cos E``; for a pass near the base axis this grows without bound (the keyhole).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antenna_drake import kinematics as kin

#: Roll and pitch limit of a trackable pose, deg.
TILT_LIMIT_DEG = 20.0


def base_rotation(tilt_deg: float = 0.0, tilt_azimuth_deg: float = 0.0) -> np.ndarray:
    """R_EW (3, 3): the base frame W in East-North-Up coordinates (module docstring)."""
    D, A = np.radians(tilt_deg), np.radians(tilt_azimuth_deg)
    k = np.array([-np.cos(A), np.sin(A), 0.0])
    K = kin.skew(k)
    return np.eye(3) + np.sin(D) * K + (1.0 - np.cos(D)) * (K @ K)


def swing_rotation(u_W: np.ndarray) -> np.ndarray:
    """R (N, 3, 3) turning z_W onto the unit vectors ``u_W`` (N, 3) by the least rotation (about z x u)."""
    u = np.asarray(u_W, float)
    axis = np.cross(np.array([0.0, 0.0, 1.0]), u)
    s = np.linalg.norm(axis, axis=1)
    c = u[:, 2]
    k = np.where(s[:, None] > 1e-15, axis / np.maximum(s, 1e-300)[:, None], 0.0)
    K = np.zeros((u.shape[0], 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    return np.eye(3)[None] + s[:, None, None] * K + (1.0 - c)[:, None, None] * (K @ K)


def poses_from_line_of_sight(home_pose: np.ndarray, u_W: np.ndarray) -> np.ndarray:
    """Platform poses (N, 6) (m, rad) pointing the dish axis along ``u_W`` (N, 3); centre at the home position."""
    R_home = kin.rpy_to_rotation(np.asarray(home_pose, float)[3:])
    R = swing_rotation(u_W) @ R_home
    X = np.tile(np.asarray(home_pose, float), (u_W.shape[0], 1))
    X[:, 3:] = kin.rotation_to_rpy(R)
    return X


@dataclasses.dataclass
class PassAttitude:
    """A pass seen from the mount: line of sight in W, platform poses, what is trackable, pedestal rates.

    Attributes (N samples)
    ----------
    t_s : (N,) s after the window's start.
    u_W, udot_W : (N, 3) line of sight (1) and its rate (1/s) in the base frame.
    poses : (N, 6) platform poses (m, rad).
    trackable : (N,) bool.
    pedestal_azimuth_deg, pedestal_elevation_deg : (N,) the same pass for an az-el pedestal on the base.
    pedestal_azimuth_rate_deg_s, pedestal_elevation_rate_deg_s : (N,)
    """

    t_s: np.ndarray
    u_W: np.ndarray
    udot_W: np.ndarray
    poses: np.ndarray
    trackable: np.ndarray
    pedestal_azimuth_deg: np.ndarray
    pedestal_elevation_deg: np.ndarray
    pedestal_azimuth_rate_deg_s: np.ndarray
    pedestal_elevation_rate_deg_s: np.ndarray

    def tracked_interval(self) -> tuple[int, int] | None:
        """Sample indices [i0, i1] of the longest contiguous trackable run (None: nothing trackable)."""
        m = self.trackable.astype(int)
        if not m.any():
            return None
        edges = np.flatnonzero(np.diff(np.r_[0, m, 0]))
        starts, ends = edges[::2], edges[1::2] - 1
        k = int(np.argmax(ends - starts))
        return int(starts[k]), int(ends[k])


def pass_attitude(look, geometry: kin.Geometry, R_EW: np.ndarray,
                  tilt_limit_deg: float = TILT_LIMIT_DEG) -> PassAttitude:
    """The attitude of a pass (``look``: :class:`~antenna_drake.orbits.topocentric.LookAngles`) on the base R_EW."""
    u = look.los_E @ R_EW  # rows: R_EW^T u_E
    ud = look.los_rate_E @ R_EW
    X = poses_from_line_of_sight(geometry.home_pose, u)
    lim = np.radians(tilt_limit_deg)
    tilt_ok = (np.abs(X[:, 3]) <= lim) & (np.abs(X[:, 4]) <= lim)
    ok = tilt_ok.copy()
    if ok.any():
        ok[ok] = kin.check_workspace(geometry, X[ok]).feasible
    h2 = np.maximum(u[:, 0] ** 2 + u[:, 1] ** 2, 1e-300)
    az = np.mod(np.degrees(np.arctan2(u[:, 0], u[:, 1])), 360.0)
    el = np.degrees(np.arcsin(np.clip(u[:, 2], -1.0, 1.0)))
    az_rate = np.degrees((u[:, 1] * ud[:, 0] - u[:, 0] * ud[:, 1]) / h2)
    el_rate = np.degrees(ud[:, 2] / np.sqrt(h2))
    return PassAttitude(np.asarray(look.t_s, float), u, ud, X, ok, az, el, az_rate, el_rate)


def pose_rates(t_s: np.ndarray, poses: np.ndarray):
    """(X, V, Vdot) of poses sampled at times ``t_s`` through a cubic spline of the pose coordinates."""
    from scipy.interpolate import CubicSpline

    X = np.asarray(poses, float).copy()
    X[:, 3:] = np.unwrap(X[:, 3:], axis=0)
    sp = CubicSpline(np.asarray(t_s, float), X, axis=0)
    V, Vdot = kin.pose_rates_to_twist_and_acceleration(X, sp(t_s, 1), sp(t_s, 2))
    return X, V, Vdot


def leg_speeds(geometry: kin.Geometry, t_s: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Leg length rates (N, 6) m/s of the hexapod following ``poses`` at times ``t_s``."""
    X, V, _ = pose_rates(t_s, poses)
    return kin.leg_rates(geometry, X, V).length_rates
