"""A pointing path sampled in time (a satellite pass) as a maneuver the closed loop can fly.

The closed loop (:mod:`antenna_drake.control.trajectory`) evaluates a maneuver through
``evaluate_maneuver``; an object with an ``evaluate(t)`` method, a ``start_pose`` and a
``move_duration_s`` is evaluated by that method instead of the quintic rest-to-rest law, and the run
starts at rest at ``start_pose``. The path is a cubic spline through the samples (position, and the
unwrapped roll, pitch, yaw angles), so the desired twist and acceleration are continuous; beyond its end
the last pose is held (zero rates).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antenna_drake import kinematics as kin


@dataclasses.dataclass(frozen=True, eq=False)
class PathManeuver:
    """Poses ``poses`` (N, 6) (m, rad) at times ``times_s`` (N,) from 0 (s), flown as a maneuver."""

    name: str
    description: str
    times_s: np.ndarray
    poses: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.times_s, float)
        if t.ndim != 1 or t.size < 2 or t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError("a path needs at least two increasing sample times starting at 0 s")
        X = np.asarray(self.poses, float).copy()
        X[:, 3:] = np.unwrap(X[:, 3:], axis=0)
        object.__setattr__(self, "times_s", t)
        object.__setattr__(self, "poses", X)
        from scipy.interpolate import CubicSpline

        object.__setattr__(self, "_spline", CubicSpline(t, X, axis=0))

    @property
    def move_duration_s(self) -> float:
        return float(self.times_s[-1])

    @property
    def start_pose(self) -> np.ndarray:
        return self.poses[0].copy()

    @property
    def delta(self) -> np.ndarray:
        """End pose minus start pose (m, rad), as a rest-to-rest maneuver's offset."""
        return self.poses[-1] - self.poses[0]

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired pose, twist ``[v_WC_W, w_WP_W]`` and acceleration at times ``t`` (s): (N, 6) each, (6,) for scalar t."""
        t_arr = np.asarray(t, float)
        tt = np.clip(np.atleast_1d(t_arr), 0.0, self.move_duration_s)
        inside = (np.atleast_1d(t_arr) >= 0.0) & (np.atleast_1d(t_arr) <= self.move_duration_s)
        sp = self._spline  # type: ignore[attr-defined]
        X = sp(tt)
        Xd = sp(tt, 1) * inside[:, None]
        Xdd = sp(tt, 2) * inside[:, None]
        V, Vdot = kin.pose_rates_to_twist_and_acceleration(X, Xd, Xdd)
        if t_arr.ndim == 0:
            return X[0], V[0], Vdot[0]
        return X, V, Vdot
