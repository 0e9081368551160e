"""Pointing measured at the beam: boresight and polarization errors, and the beamwidth requirement.

The dish axis (boresight) is a fixed unit vector ``a_P`` in the platform frame P (default the platform z
axis). With the commanded orientation ``R_WD`` and the actual ``R_WP`` (paper Eq. 22, ``Rz Ry Rx``):

- **boresight error** = the angle between the commanded axis ``R_WD a_P`` and the actual axis ``R_WP a_P``,
  ``atan2(|a_d x a|, a_d . a)`` (well conditioned at small angles, unlike ``acos``);
- **polarization error** = the rotation about the boresight that is left once the axes are aligned: the
  relative rotation ``R_DP = R_WD^T R_WP`` is split into a swing (moving the axis) and a twist about
  ``a_P``; the twist angle is ``2 atan2(q_v . a_P, q_w)`` of the quaternion of ``R_DP``.

Yaw about a vertical boresight moves no beam, so it enters only the polarization error, while roll and pitch
combine into the boresight error.

Half-power beamwidth of a uniformly illuminated circular aperture with the usual edge taper:
``theta_3dB = k lambda / D`` with ``k = 70 deg`` (``lambda = c / f``). The pointing requirement is a fraction
of it (default 0.1). Without a frequency the paper's bound stays the requirement.
"""

from __future__ import annotations

import numpy as np

from antenna_drake.rotations import angular_velocity_matrix, rpy_to_rotation

#: Speed of light (m/s).
SPEED_OF_LIGHT_M_S = 299_792_458.0
#: Beamwidth constant k of theta_3dB = k lambda / D (deg).
BEAMWIDTH_CONSTANT_DEG = 70.0
#: The paper's tracking bound (deg), the requirement where no frequency is given.
PAPER_POINTING_REQUIREMENT_DEG = 0.05


def unit_axis(axis_P) -> np.ndarray:
    """The boresight direction in the platform frame as a unit vector; ValueError names a zero or bad axis."""
    try:
        a = np.asarray(axis_P, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"boresight_axis: three finite numbers are needed, got {axis_P!r}") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"boresight_axis: three finite numbers are needed, got {axis_P!r}")
    n = float(np.linalg.norm(a))
    if n < 1e-9:
        raise ValueError(f"boresight_axis: must not be the zero vector, got {axis_P!r}")
    return a / n


def _quaternion_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) [w, x, y, z] of rotation matrices (..., 3, 3), w >= 0 (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    d = np.stack([tr, R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]], axis=-1)
    k = np.argmax(d, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    s = np.empty(R.shape[:-2])
    # case w largest
    m = k == 0
    s[m] = 2.0 * np.sqrt(1.0 + tr[m])
    q[m] = np.stack([0.25 * s[m], (R[m, 2, 1] - R[m, 1, 2]) / s[m], (R[m, 0, 2] - R[m, 2, 0]) / s[m],
                     (R[m, 1, 0] - R[m, 0, 1]) / s[m]], axis=-1)
    for i, (a, b, c) in ((1, (0, 1, 2)), (2, (1, 2, 0)), (3, (2, 0, 1))):
        m = k == i
        s[m] = 2.0 * np.sqrt(np.maximum(1.0 + R[m, a, a] - R[m, b, b] - R[m, c, c], 0.0))
        qi = np.empty((int(m.sum()), 4))
        qi[:, 0] = (R[m, c, b] - R[m, b, c]) / s[m]
        qi[:, 1 + a] = 0.25 * s[m]
        qi[:, 1 + b] = (R[m, b, a] + R[m, a, b]) / s[m]
        qi[:, 1 + c] = (R[m, c, a] + R[m, a, c]) / s[m]
        q[m] = qi
    q *= np.where(q[..., :1] < 0.0, -1.0, 1.0)
    return q


def boresight_errors_rad(R_WD: np.ndarray, R_WP: np.ndarray, axis_P=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Boresight and polarization errors (rad) of commanded ``R_WD`` against actual ``R_WP``, (..., 3, 3) each.

    Returns ``(boresight, polarization)``, each of shape ``(...)``; boresight >= 0, polarization signed
    (right-handed about the boresight), in (-pi, pi].
    """
    a_P = unit_axis(axis_P)
    R_WD = np.asarray(R_WD, dtype=float)
    R_WP = np.asarray(R_WP, dtype=float)
    a_d = R_WD @ a_P
    a = R_WP @ a_P
    boresight = np.arctan2(np.linalg.norm(np.cross(a_d, a), axis=-1), np.einsum("...i,...i->...", a_d, a))
    R_DP = np.swapaxes(R_WD, -1, -2) @ R_WP
    q = _quaternion_wxyz(R_DP.reshape(-1, 3, 3)).reshape(R_DP.shape[:-2] + (4,))
    twist = 2.0 * np.arctan2(q[..., 1:] @ a_P, q[..., 0])
    twist = np.where(twist > np.pi, twist - 2.0 * np.pi, twist)
    return boresight, twist


def half_power_beamwidth_deg(frequency_hz: float, diameter_m: float) -> float:
    """Half-power beamwidth ``70 deg * lambda / D`` of a dish of diameter ``diameter_m`` at ``frequency_hz``."""
    if not (np.isfinite(frequency_hz) and frequency_hz > 0):
        raise ValueError(f"frequency: must be a positive number of Hz, got {frequency_hz!r}")
    if not (np.isfinite(diameter_m) and diameter_m > 0):
        raise ValueError(f"dish diameter: must be a positive number of metres, got {diameter_m!r}")
    return BEAMWIDTH_CONSTANT_DEG * (SPEED_OF_LIGHT_M_S / frequency_hz) / diameter_m


def boresight_summary(time_s: np.ndarray, R_WD: np.ndarray, R_WP: np.ndarray, axis_P=(0.0, 0.0, 1.0),
                      final_window_s: float = 0.2) -> dict:
    """Pointing figures of a run (deg): max, RMS and final (mean and RMS over the last ``final_window_s``).

    Keys: ``max_boresight_error_deg``, ``rms_boresight_error_deg``, ``max_polarization_error_deg``,
    ``final_boresight_error_deg``, ``final_boresight_error_rms_deg``, ``final_window_s``.
    """
    b, p = boresight_errors_rad(R_WD, R_WP, axis_P)
    return pointing_stats(time_s, b, p, final_window_s)


def pointing_stats(time_s: np.ndarray, boresight_rad: np.ndarray, polarization_rad: np.ndarray,
                   final_window_s: float = 0.2) -> dict:
    """The keys of :func:`boresight_summary` from boresight and polarization error signals (rad), (N,) each."""
    t = np.asarray(time_s, dtype=float)
    if not (np.isfinite(final_window_s) and final_window_s >= 0):
        raise ValueError(f"final_window_s: must be a non-negative number of seconds, got {final_window_s!r}")
    b, p = np.degrees(np.asarray(boresight_rad, float)), np.degrees(np.asarray(polarization_rad, float))
    if t.size == 0:
        nan = float("nan")
        return {"max_boresight_error_deg": nan, "rms_boresight_error_deg": nan, "max_polarization_error_deg": nan,
                "final_boresight_error_deg": nan, "final_boresight_error_rms_deg": nan,
                "final_window_s": float(final_window_s)}
    last = t >= t[-1] - final_window_s
    return {
        "max_boresight_error_deg": float(np.max(b)),
        "rms_boresight_error_deg": float(np.sqrt(np.mean(b ** 2))),
        "max_polarization_error_deg": float(np.max(np.abs(p))),
        "final_boresight_error_deg": float(np.mean(b[last])),
        "final_boresight_error_rms_deg": float(np.sqrt(np.mean(b[last] ** 2))),
        "final_window_s": float(final_window_s),
    }


def pose_pointing_errors_rad(X_d: np.ndarray, X: np.ndarray, axis_P=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Boresight and polarization errors (rad) of commanded poses ``X_d`` against actual poses ``X``, (..., 6) each.

    Poses ``[x, y, z, roll, pitch, yaw]`` (m, rad; ``R = Rz Ry Rx``); returns ``(boresight, polarization)``
    shaped ``(...)`` as :func:`boresight_errors_rad`.
    """
    X_d, X = np.asarray(X_d, float), np.asarray(X, float)
    return boresight_errors_rad(rpy_to_rotation(X_d[..., 3:]), rpy_to_rotation(X[..., 3:]), axis_P)


def pose_boresight_summary(time_s: np.ndarray, X_d: np.ndarray, X: np.ndarray, axis_P=(0.0, 0.0, 1.0),
                           final_window_s: float = 0.2) -> dict:
    """:func:`boresight_summary` of commanded and actual poses (N, 6) at times ``time_s`` (N,)."""
    X_d, X = np.asarray(X_d, float), np.asarray(X, float)
    return boresight_summary(time_s, rpy_to_rotation(X_d[..., 3:]), rpy_to_rotation(X[..., 3:]), axis_P,
                             final_window_s)


def boresight_error_vectors(X_d: np.ndarray, rpy_error_rad: np.ndarray, axis_P=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Small-angle boresight error vectors (rad, world) from roll/pitch/yaw errors at the commanded poses, (N, 3).

    With the rotation error ``e_R = E(rpy_d) e_rpy`` (world; ``e_rpy`` the project's roll/pitch/yaw error,
    :func:`antenna_drake.rotations.rpy_equivalent_error`) and the commanded axis ``a_d = R_WD a_P``, the
    vector ``e_R x a_d`` has the length of the boresight error to first order (its component along the axis,
    the polarization, drops out). It is linear in ``e_rpy`` at a given commanded pose, so differences of runs
    along the same commanded path add up (an error budget's lines) and a linear model's roll/pitch/yaw
    response maps onto it.
    """
    X_d = np.asarray(X_d, float)
    e = np.asarray(rpy_error_rad, float)
    a_P = unit_axis(axis_P)
    e_R = (angular_velocity_matrix(X_d[..., 3:]) @ e[..., :, None])[..., 0]
    a_d = rpy_to_rotation(X_d[..., 3:]) @ a_P
    return np.cross(e_R, a_d)
