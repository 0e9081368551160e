"""Pointing maneuvers of the reflector centre C (paper Sec. 5, Fig. 11 input X_d(t)).

A maneuver is a rest-to-rest move of the platform pose from the initial
position ``X_0`` by a fixed offset ``delta = [dx, dy, dz, droll, dpitch, dyaw]``
with the quintic (minimum-jerk) time law

    s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,   tau = t / T in [0, 1],

so that position, velocity *and acceleration* are continuous, velocity and
acceleration are zero at start and stop, and the platform holds the final
pose after ``T``. Every pose coordinate (including the roll-pitch-yaw angles)
follows ``X(t) = X_0 + delta s(t/T)``.

Peak rates: ``|sdot| <= 1.875 / T``, ``|sddot| <= 5.7735 / T^2``.

A maneuver object with an ``evaluate(t)`` method (a sampled path such as
:class:`antenna_drake.orbits.path.PathManeuver`) is evaluated by that method
instead, from its own ``start_pose``.

The ``paper`` maneuver
----------------------
The paper (Sec. 5, Fig. 12) runs a 2 s closed-loop test "completing pitch,
azimuth and yaw" but gives no profile. We assume (documented, not fitted):
a simultaneous rest-to-rest slew over T = 2 s of roll +5 deg, pitch +10 deg
and yaw (azimuth, about the vertical) +10 deg from the initial position, with
the quintic time law above: peak rates 0.16 rad/s (pitch, yaw), peak angular
accelerations 0.25 rad/s^2.

Twist and acceleration
----------------------
The outputs follow the project's conventions: ``V = [v_WC_W, w_WP_W]`` with
``w = E(rpy) d(rpy)/dt`` and ``Vdot = [a_WC_W, alpha_WP_W]`` with
``alpha = E(rpy) d2(rpy)/dt2 + Edot(rpy, d(rpy)/dt) d(rpy)/dt``.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from antenna_drake import kinematics as kin
from antenna_drake.config.maneuver import MANEUVERS, Maneuver, get_maneuver  # noqa: F401,E402


def quintic_profile(t: np.ndarray, duration_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk time law s, ds/dt (1/s), d2s/dt2 (1/s^2) at times t (s); s = 1 after T."""
    if not duration_s > 0:
        raise ValueError(f"move_duration_s = {duration_s} must be > 0 s")
    T = float(duration_s)
    tau = np.clip(np.asarray(t, float) / T, 0.0, 1.0)
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    sd = 30 * tau**2 * (1 - tau) ** 2 / T
    sdd = 60 * tau * (1 - tau) * (1 - 2 * tau) / T**2
    return s, sd, sdd


def evaluate_maneuver(
    maneuver: Maneuver, home_pose: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Desired pose, twist and acceleration at times t.

    Parameters
    ----------
    maneuver : Maneuver
    home_pose : (6,) start pose X_0 (m, rad)
    t : (N,) or scalar times, s

    Returns
    -------
    X_d : (N, 6) pose [x, y, z, roll, pitch, yaw] (m, rad)
    V_d : (N, 6) twist [v_WC_W, w_WP_W] (m/s, rad/s)
    Vdot_d : (N, 6) [a_WC_W, alpha_WP_W] (m/s^2, rad/s^2)
    (shape (6,) each for scalar t)
    """
    if hasattr(maneuver, "evaluate"):  # a sampled path (e.g. a satellite pass): its own law, from its start pose
        return maneuver.evaluate(t)
    t_arr = np.asarray(t, float)
    if t_arr.ndim == 0:
        return evaluate_maneuver_one(maneuver, home_pose, float(t_arr))
    s, sd, sdd = quintic_profile(np.atleast_1d(t_arr), maneuver.move_duration_s)
    d = maneuver.delta
    X = np.asarray(home_pose, float)[None] + s[:, None] * d
    V, Vdot = kin.pose_rates_to_twist_and_acceleration(X, sd[:, None] * d, sdd[:, None] * d)
    if t_arr.ndim == 0:
        return X[0], V[0], Vdot[0]
    return X, V, Vdot


def evaluate_maneuver_one(maneuver: Maneuver, home_pose, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`evaluate_maneuver` for one time in float arithmetic (the per-control-step path), (6,) each."""
    if hasattr(maneuver, "evaluate"):
        return maneuver.evaluate(float(t))
    T = float(maneuver.move_duration_s)
    if not T > 0:
        raise ValueError(f"move_duration_s = {T} must be > 0 s")
    tau = min(max(t / T, 0.0), 1.0)
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    sd = 30 * tau**2 * (1 - tau) ** 2 / T
    sdd = 60 * tau * (1 - tau) * (1 - 2 * tau) / T**2
    d = maneuver.delta
    X = np.asarray(home_pose, float) + s * d
    rd, pd_, yd = sd * d[3], sd * d[4], sd * d[5]
    rdd, pdd, ydd = sdd * d[3], sdd * d[4], sdd * d[5]
    b, g = X[4], X[5]
    cb, sb, cg, sg = math.cos(b), math.sin(b), math.cos(g), math.sin(g)
    # w = E rpy_rate; alpha = E rpy_acc + Edot rpy_rate (kinematics.angular_velocity_matrix and its rate)
    w = (cb * cg * rd - sg * pd_, cb * sg * rd + cg * pd_, -sb * rd + yd)
    al = (cb * cg * rdd - sg * pdd + (-sb * cg * pd_ - cb * sg * yd) * rd - cg * yd * pd_,
          cb * sg * rdd + cg * pdd + (-sb * sg * pd_ + cb * cg * yd) * rd - sg * yd * pd_,
          -sb * rdd + ydd - cb * pd_ * rd)
    V = np.array([sd * d[0], sd * d[1], sd * d[2], *w])
    Vdot = np.array([sdd * d[0], sdd * d[1], sdd * d[2], *al])
    return X, V, Vdot


def check_maneuver_in_workspace(geometry: kin.Geometry, maneuver: Maneuver, samples: int = 201) -> None:
    """Raise :class:`kinematics.WorkspaceError` if any pose of the move leaves the workspace."""
    t = np.linspace(0.0, maneuver.move_duration_s, samples)
    X, _, _ = evaluate_maneuver(maneuver, geometry.home_pose, t)
    kin.require_in_workspace(geometry, X, what=f"maneuver '{maneuver.name}' pose")


def make_trajectory_source(maneuver: Maneuver, home_pose: np.ndarray):
    """A Drake ``LeafSystem`` with the desired motion as outputs (see :class:`PointingTrajectorySource`)."""
    return PointingTrajectorySource(maneuver, home_pose)


#: Longest move (in samples of the control grid) tabulated for :class:`TabulatedTrajectory`.
MAX_TABLE_SAMPLES = 200_000
TRAJECTORY_PORTS = ("desired_pose", "desired_twist", "desired_acceleration")


class TabulatedTrajectory:
    """The desired motion sampled on the control grid, as Drake C++ systems added to a builder.

    A ``TrajectorySource`` holds the 18 values ``[X_d, V_d, Vdot_d]`` of
    :func:`evaluate_maneuver` at ``t_k = k T`` as a zero-order hold centred on
    each sample (breaks at ``(k - 1/2) T``; a B-spline of order 1, i.e. piecewise
    constant, whose control points are the samples: the values of
    ``PiecewisePolynomial.ZeroOrderHold`` on the same breaks, built about 4 times
    faster), and a ``Demultiplexer`` splits it
    into the ports ``desired_pose``, ``desired_twist``, ``desired_acceleration``.
    At the control instants (and the loggers' samples, at the same rate) the
    outputs equal :class:`PointingTrajectorySource`'s bit for bit; between them
    they hold the nearest sample. After the move the final pose is held (the
    trajectory's value beyond its end). No Python runs during the simulation.
    """

    def __init__(self, builder, maneuver: Maneuver, home_pose: np.ndarray, sample_period_s: float):
        from pydrake.math import BsplineBasis
        from pydrake.systems.primitives import Demultiplexer, TrajectorySource
        from pydrake.trajectories import BsplineTrajectory

        self.maneuver = maneuver
        T = float(sample_period_s)
        n = int(math.ceil(maneuver.move_duration_s / T)) + 2
        t = np.arange(n) * T
        values = np.hstack(evaluate_maneuver(maneuver, home_pose, t)).T  # (18, n)
        breaks = np.r_[t - 0.5 * T, t[-1] + 0.5 * T]
        # Order 1: the value on [breaks[k], breaks[k + 1]) is sample k; outside the breaks the end samples hold.
        held = BsplineTrajectory(BsplineBasis(1, breaks.tolist()), [values[:, k:k + 1] for k in range(n)])
        self.source = builder.AddSystem(TrajectorySource(held))
        self.source.set_name(f"trajectory_{maneuver.name}")
        self.demux = builder.AddSystem(Demultiplexer([6, 6, 6]))
        self.demux.set_name(f"trajectory_{maneuver.name}_ports")
        builder.Connect(self.source.get_output_port(), self.demux.get_input_port())
        self._ports = {name: self.demux.get_output_port(i) for i, name in enumerate(TRAJECTORY_PORTS)}

    def GetOutputPort(self, name: str):  # noqa: N802 - the Drake System method name
        return self._ports[name]

    def value(self, name: str, root_context) -> np.ndarray:
        """Output ``name`` in the diagram's root context."""
        return np.asarray(self._ports[name].Eval(self.demux.GetMyContextFromRoot(root_context)), float)


def add_trajectory_source(builder, maneuver: Maneuver, home_pose: np.ndarray, sample_period_s: float | None):
    """The desired-motion source of a closed loop: tabulated on the control grid when the move fits
    :data:`MAX_TABLE_SAMPLES` samples of ``sample_period_s`` (no Python per step), else
    :class:`PointingTrajectorySource`. Both have ``GetOutputPort(name)`` and ``value(name, root_context)``."""
    if sample_period_s is not None and maneuver.move_duration_s / sample_period_s < MAX_TABLE_SAMPLES:
        return TabulatedTrajectory(builder, maneuver, home_pose, sample_period_s)
    return builder.AddSystem(PointingTrajectorySource(maneuver, home_pose))


class PointingTrajectorySource(LeafSystem):
    """Desired motion of the platform centre for a :class:`Maneuver` (no inputs).

    Output ports
    ------------
    desired_pose : 6, [x, y, z, roll, pitch, yaw] (m, rad)
    desired_twist : 6, [v_WC_W, w_WP_W] (m/s, rad/s)
    desired_acceleration : 6, [a_WC_W, alpha_WP_W] (m/s^2, rad/s^2)
    """

    def __init__(self, maneuver: Maneuver, home_pose: np.ndarray):
        super().__init__()
        self.set_name(f"trajectory_{maneuver.name}")
        self._maneuver = maneuver
        self._home = np.asarray(home_pose, float).reshape(6).copy()
        # The three outputs are one pure function of time, evaluated together and
        # memoised for the last time asked (not state: it only avoids recomputation).
        self._memo_time: float | None = None
        self._memo_value: tuple = ()
        time_only = {self.time_ticket()}
        for i, name in enumerate(("desired_pose", "desired_twist", "desired_acceleration")):
            self.DeclareVectorOutputPort(name, 6, lambda ctx, out, i=i: self._calc(ctx, out, i),
                                         prerequisites_of_calc=time_only)

    @property
    def maneuver(self) -> Maneuver:
        return self._maneuver

    def value(self, name: str, root_context) -> np.ndarray:
        """Output ``name`` in the diagram's root context."""
        return np.asarray(self.GetOutputPort(name).Eval(self.GetMyContextFromRoot(root_context)), float)

    def _calc(self, context, output: BasicVector, which: int) -> None:
        t = context.get_time()
        if t != self._memo_time:
            self._memo_value = evaluate_maneuver(self._maneuver, self._home, t)
            self._memo_time = t
        output.SetFromVector(self._memo_value[which])
