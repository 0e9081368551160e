"""Simulation health: limits, the in-simulation monitor, and how a run is stopped.

A closed-loop run is checked while it is simulated, by :class:`HealthMonitor`,
a Drake system in the diagram whose periodic publish event (every
``check_period_s``, default 5 ms) reads the plant state and the force command
(no Python call at integrator steps in between). The first violated condition
stops the run (the event returns ``EventStatus.ReachedTermination``); the logs
up to that time are kept and the run is reported incomplete
(:class:`SimulationHealthError` carries the partial result). The conditions, by
name:

``non_finite_state``
    a plant position or velocity is NaN or infinite. Drake
    itself refuses a NaN actuation or applied force during the step; that
    error is reported under the same name.
``bushing_deflection``
    a bushing deflection ``|d_i|`` (the loop-closure error at a platform joint
    B_i, :func:`antenna_drake.control.diagram.bushing_deflections_from_state`)
    exceeds ``max_bushing_deflection_m``.
``spring_deflection``
    (series-elastic legs) a leg spring deflects more than ``max_spring_deflection_m``
    (default: 1.5 x force limit / leg stiffness, i.e. a spring force beyond what
    the drive can hold).
``actuator_speed``
    (series-elastic legs) a nut moves faster than ``max_actuator_speed_factor``
    times ``actuator.speed_limit_m_s`` (with the ``torque_speed`` drive envelope: times
    the no-load speed, beyond which the drive gives no force, i.e. a runaway).
``forward_kinematics``
    Newton forward kinematics from the simulated leg lengths (warm-started at
    the previous solution, like an encoder-based pose estimator) does not
    converge, or its pose differs from the plant's platform pose by more than
    the tolerances (checked every ``fk_check_period_s``).
``actuator_saturation``
    at least one leg's force command has exceeded the force limit (the drive
    clips it) at every check for longer than ``max_saturation_time_s`` (the
    saturated time is measured to one ``check_period_s``).
``simulator_error``
    the simulator raised (for example an integrator that cannot converge).
``interrupted``
    SIGINT or SIGTERM arrived during the simulation (see :func:`stop_on_signals`);
    the run stops at the next check.

The periodic checks cannot be outrun: after the simulation every logged sample is
checked once more, vectorised (:meth:`HealthMonitor.check_logs`: every logged
signal finite, the bushing and spring deflections and the nut speeds within their
limits), and the state at the end is checked like a periodic check
(:meth:`HealthMonitor.check_final`). A run shorter than ``check_period_s``, or one
that blows up between two checks, is therefore never reported complete; the first
offending logged sample names the time.

Default bushing limit
---------------------
The bushing closes a kinematic loop that is rigid in the real mechanism; its
force ``k |d|`` is the joint's constraint force. At a platform joint that force
is essentially the leg force, which the controller clips at
``legs.force_limit_n`` (the legs' own weight and inertia add a few per cent).
A deflection at which the bushing would carry ``BUSHING_FORCE_FACTOR`` (2)
times the largest force an actuator can apply therefore means the model no
longer represents a closed joint (an integrator blow-up or an unmodelled
impact). With ``max_bushing_deflection_m = None`` the limit is
``2 force_limit_n / k_bushing``: 1.2e-4 m for the paper scenarios' 60 kN limit
and the simulated 1e9 N/m bushing (the nominal paper maneuver reaches about
1.3e-7 m).
"""

from __future__ import annotations

import dataclasses
import math
import signal
import threading
from contextlib import contextmanager
from typing import Any

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from antenna_drake import kinematics as kin
from antenna_drake.config.health import BUSHING_FORCE_FACTOR, HealthLimits  # noqa: F401
from antenna_drake.control.estimation import PoseKinematics
from antenna_drake.drive_envelope import corner_and_no_load_speed_m_s
from antenna_drake.rotations import rpy_to_rotation_one

#: Every condition that can stop a run (see the module docstring).
CONDITIONS = ("non_finite_state", "bushing_deflection", "spring_deflection", "actuator_speed", "forward_kinematics",
              "actuator_saturation", "simulator_error", "interrupted")


@dataclasses.dataclass
class HealthFailure:
    """Why and when a run stopped (JSON-ready through :meth:`as_dict`)."""

    condition: str  # one of CONDITIONS
    time_s: float  # simulated time at which it was detected, s
    value: float | None  # the offending value (unit as in ``limit_description``), if any
    limit: float | None  # the limit it crossed, if any
    message: str  # one line naming the condition, the time and the limit

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


class SimulationHealthError(RuntimeError):
    """A health condition stopped the run; ``result`` holds the logs up to ``failure.time_s``."""

    def __init__(self, failure: HealthFailure, result=None):
        super().__init__(failure.message)
        self.failure = failure
        self.result = result


class SimulationInterrupted(KeyboardInterrupt):
    """SIGINT/SIGTERM stopped the run; ``result`` holds the logs up to ``failure.time_s``."""

    def __init__(self, failure: HealthFailure, result=None, signum: int | None = None):
        super().__init__(failure.message)
        self.failure = failure
        self.result = result
        self.signum = signum


class StopRequest:
    """A stop flag the monitor polls at every step; set by :func:`stop_on_signals`'s handler.

    ``armed`` is True while :func:`antenna_drake.control.simulate.simulate_closed_loop`
    is simulating; only then does a signal just set the flag (the run ends at
    the next step and keeps its partial log).
    """

    def __init__(self):
        self.signum: int | None = None
        self.armed = False

    def request(self, signum: int) -> None:
        self.signum = int(signum)

    @property
    def requested(self) -> bool:
        return self.signum is not None


@contextmanager
def stop_on_signals(stop: StopRequest, signums=(signal.SIGINT, signal.SIGTERM)):
    """While active, SIGINT/SIGTERM stop a simulation cleanly or abort everything else.

    During a simulation (``stop.armed``) the first signal sets ``stop``; the
    run then ends at the next step as ``interrupted``. Otherwise (before or
    after the simulation, or a second signal) the handler records the signal
    in ``stop`` and raises ``KeyboardInterrupt`` at once, so ``finally``
    blocks and :func:`antenna_drake.outputs.folders.staged_output_dir` clean up. Outside
    the main thread (where Python cannot install handlers) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum, frame):
        if stop.armed and not stop.requested:
            stop.request(signum)
            return
        if not stop.requested:
            stop.request(signum)
        raise KeyboardInterrupt(f"{signal.Signals(signum).name} received")

    previous = {s: signal.signal(s, handler) for s in signums}
    try:
        yield stop
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


class HealthMonitor(LeafSystem):
    """The health checks of a closed-loop run as a Drake system (see the module docstring).

    Input ports: ``plant_state`` (nq + nv), ``actuator_force_command`` (6, N).
    A periodic publish event every ``limits.check_period_s`` (and one at t = 0)
    runs every check; the first failure is kept in :attr:`failure` and ends
    the simulation.

    Attributes set by the caller before the run: ``stop`` (a
    :class:`StopRequest` or None), ``progress`` (``progress(t_s, duration_s)``
    called every ``progress_period_s`` of simulated time), ``duration_s``.
    """

    def __init__(self, ap, limits: HealthLimits, *, progress_period_s: float = 0.1):
        super().__init__()
        limits.validate()
        self.set_name("health_monitor")
        self._ap = ap
        s = ap.scenario
        self._limits = limits
        self.stop: StopRequest | None = None
        self.progress = None
        self.duration_s = float("nan")
        self.force_limit_n = float(s.legs.force_limit_n)
        self.max_bushing_deflection_m = limits.bushing_limit_m(self.force_limit_n, s.bushing.force_stiffness_n_per_m)
        self.max_spring_deflection_m = limits.spring_limit_m(self.force_limit_n, s.legs.stiffness_n_per_m)
        # The torque-speed envelope limits the speed itself (no force beyond no-load): a nut faster than that
        # is a runaway, the only case this check is for there.

        v_0 = corner_and_no_load_speed_m_s(s.actuator)[1]
        base = v_0 if s.actuator.drive_envelope == "torque_speed" else s.actuator.speed_limit_m_s
        self.max_actuator_speed_m_s = limits.max_actuator_speed_factor * base
        self._R_WF = kin.universal_joint_frames(ap.geometry)
        self._iu0, self._iu1 = ap.universal_q_index[:, 0].copy(), ap.universal_q_index[:, 1].copy()
        self._p_PB_T = np.ascontiguousarray(ap.geometry.p_PB.T)
        self._nq = ap.plant.num_positions()
        self._i_platform = np.asarray(ap.platform_q_index).copy()
        self._i_spring = np.asarray(ap.leg_q_index).copy() if ap.series_elastic else None
        self._i_speed = self._nq + np.asarray(ap.actuator_v_index) if ap.series_elastic else None
        self._p_WA = np.asarray(ap.geometry.p_WA)
        # The per-check path in Python floats (see _largest_bushing_deflection): indices and constants as lists.
        self._legs_py: list[tuple[Any, ...]] = [
            (int(i0), int(i1), int(il), int(ia) if ap.series_elastic else None, float(h), *map(float, R.ravel()),
             *map(float, a), *map(float, b))
            for i0, i1, il, ia, h, R, a, b in zip(
                self._iu0, self._iu1, ap.leg_q_index, ap.actuator_q_index if ap.series_elastic else ap.leg_q_index,
                ap.home_lengths_m, self._R_WF, self._p_WA, np.asarray(ap.geometry.p_PB, float))]
        self._i_platform_py = [int(i) for i in self._i_platform]
        self._i_spring_py = [] if self._i_spring is None else [int(i) for i in self._i_spring]
        self._i_speed_py = [] if self._i_speed is None else [int(i) for i in self._i_speed]

        self._pk = PoseKinematics(ap.geometry)
        self._state = self.DeclareVectorInputPort("plant_state", self._nq + ap.plant.num_velocities())
        self._command = self.DeclareVectorInputPort("actuator_force_command", kin.NUM_LEGS)
        self.DeclarePeriodicPublishEvent(float(limits.check_period_s), 0.0, self._publish)
        self._progress_period_s = float(progress_period_s)
        self.reset()

    def reset(self) -> None:
        """Forget the previous run (failure, saturation and warm-start memory)."""
        self._sat_since: float | None = None
        self._next_fk_s = 0.0
        self._X_fk: np.ndarray | None = None
        self._next_progress_s = 0.0
        self.failure: HealthFailure | None = None

    def resolved_limits(self) -> dict:
        """The limits as applied (defaults resolved), JSON-ready."""
        return {**dataclasses.asdict(self._limits), "max_bushing_deflection_m": self.max_bushing_deflection_m,
                "max_spring_deflection_m": self.max_spring_deflection_m if self._ap.series_elastic else None,
                "max_actuator_speed_m_s": self.max_actuator_speed_m_s if self._ap.series_elastic else None,
                "force_limit_n": self.force_limit_n}

    # --------------------------------------------------------------
    def _fail(self, condition, t, value, limit, message):
        self.failure = HealthFailure(condition, float(t), None if value is None else float(value),
                                     None if limit is None else float(limit), message)
        return EventStatus.ReachedTermination(self, message)

    def bushing_deflections(self, q: np.ndarray, with_axes: bool = False):
        """Bushing deflections (6, 3) m, world, for one position vector ``q`` (nq,) (and the leg axes).

        The single-sample form of
        :func:`antenna_drake.control.diagram.bushing_deflections_from_state`
        (same formula, about 3x faster for one sample).
        """
        q0, q1 = q[self._iu0], q[self._iu1]
        c1 = np.cos(q1)
        s_F = np.empty((6, 3))
        s_F[:, 0] = np.sin(q1)
        s_F[:, 1] = -np.sin(q0) * c1
        s_F[:, 2] = np.cos(q0) * c1
        s_W = np.matmul(self._R_WF, s_F[:, :, None])[:, :, 0]
        p_upper = self._p_WA + self._ap.leg_lengths_from_q(q)[:, None] * s_W
        X = q[self._i_platform]
        R_WP = np.array(rpy_to_rotation_one(float(X[3]), float(X[4]), float(X[5]))).reshape(3, 3)
        d = p_upper - (X[:3] + (R_WP @ self._p_PB_T).T)
        return (d, s_W) if with_axes else d

    def _largest_bushing_deflection(self, q: list) -> float:
        """max_i |d_i| for the positions ``q`` as a list of floats: :meth:`bushing_deflections` per leg in float
        arithmetic (several times faster for one sample; a test holds them equal to rounding)."""
        x, y, z, ro, pi, ya = (q[i] for i in self._i_platform_py)
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rpy_to_rotation_one(ro, pi, ya)
        worst = 0.0
        for i0, i1, il, ia, h, f00, f01, f02, f10, f11, f12, f20, f21, f22, ax, ay, az, bx, by, bz in self._legs_py:
            a, b = q[i0], q[i1]
            c1 = math.cos(b)
            sx, sy, sz = math.sin(b), -math.sin(a) * c1, math.cos(a) * c1
            L = h + (q[il] + q[ia] if ia is not None else q[il])
            dx = ax + L * (f00 * sx + f01 * sy + f02 * sz) - (x + r00 * bx + r01 * by + r02 * bz)
            dy = ay + L * (f10 * sx + f11 * sy + f12 * sz) - (y + r10 * bx + r11 * by + r12 * bz)
            dz = az + L * (f20 * sx + f21 * sy + f22 * sz) - (z + r20 * bx + r21 * by + r22 * bz)
            d2 = dx * dx + dy * dy + dz * dz
            if d2 > worst:
                worst = d2
            elif d2 != d2:  # NaN: let the array path decide
                return math.nan
        return math.sqrt(worst)

    def _publish(self, context):
        if self.failure is not None:
            return EventStatus.ReachedTermination(self, self.failure.message)
        t = context.get_time()
        if self.progress is not None and t >= self._next_progress_s:
            self._next_progress_s = t + self._progress_period_s
            self.progress(t, self.duration_s)
        if self.stop is not None and self.stop.signum is not None:
            name = signal.Signals(self.stop.signum).name
            return self._fail("interrupted", t, None, None,
                              f"interrupted: {name} received, simulation stopped at t = {t:.6g} s")
        status = self.check(t, self._state.Eval(context), self._command.Eval(context))
        return EventStatus.Succeeded() if status is None else status

    def check_final(self, root_context) -> HealthFailure | None:
        """Every check once more on the state at the end of a run (``root_context``: the diagram's context)."""
        if self.failure is None:
            ctx = self.GetMyContextFromRoot(root_context)
            self.check(root_context.get_time(), np.asarray(self._state.Eval(ctx), float),
                       np.asarray(self._command.Eval(ctx), float))
        return self.failure

    def check_logs(self, logs: dict) -> HealthFailure | None:
        """The first logged sample that breaks a limit (vectorised over the whole log), or None.

        Checks: every logged signal finite; ``|d_i|`` of ``bushing_deflection_m``, ``|spring_deflection_m|`` and
        ``|actuator_speed_m_s|`` within the limits of the periodic checks. Sets :attr:`failure` when one fails.
        """
        if self.failure is not None:
            return self.failure
        t = np.asarray(logs["time_s"], float)
        if t.size == 0:
            return None
        first: list[tuple[int, str, float | None, float | None, str]] = []
        bad = np.zeros(t.size, bool)
        names = []
        for key, value in logs.items():
            a = np.asarray(value)
            if a.dtype.kind in "fc" and a.ndim >= 1 and a.shape[0] == t.size:
                nf = ~np.isfinite(a.reshape(t.size, -1)).all(axis=1)
                if nf.any():
                    names.append(key)
                    bad |= nf
        if bad.any():
            k = int(np.argmax(bad))
            first.append((k, "non_finite_state", None, None,
                          f"non_finite_state: logged signals are not finite at t = {t[k]:.6g} s "
                          f"({', '.join(sorted(names))}; limit: every logged value finite)"))
        checks = [("bushing_deflection", "bushing", np.linalg.norm(np.asarray(logs["bushing_deflection_m"]), axis=-1)
                   if "bushing_deflection_m" in logs else None, self.max_bushing_deflection_m,
                   "deflected", "m", "max_bushing_deflection_m")]
        if self._ap.series_elastic:
            checks += [("spring_deflection", "spring of leg", np.abs(np.asarray(logs.get("spring_deflection_m")))
                        if "spring_deflection_m" in logs else None, self.max_spring_deflection_m,
                        "deflected", "m", "max_spring_deflection_m"),
                       ("actuator_speed", "nut of leg", np.abs(np.asarray(logs.get("actuator_speed_m_s")))
                        if "actuator_speed_m_s" in logs else None, self.max_actuator_speed_m_s,
                        "moved at", "m/s", "max_actuator_speed_factor x actuator.speed_limit_m_s")]
        for condition, what, values, limit, verb, unit, name in checks:
            if values is None:
                continue
            over = np.asarray(values, float) > limit
            if over.any():
                k, leg = np.unravel_index(int(np.argmax(over)), over.shape)
                value = float(values[k, leg])
                first.append((int(k), condition, value, float(limit),
                              f"{condition}: {what} {leg + 1} {verb} {value:.4g} {unit} at t = {t[k]:.6g} s (a "
                              f"logged sample), above the limit {name} = {limit:.4g} {unit}"))
        if not first:
            return None
        k0, condition0, value0, limit0, message0 = min(first, key=lambda f: f[0])
        self.failure = HealthFailure(condition0, float(t[k0]), value0, limit0, message0)
        return self.failure

    def check(self, t: float, x: np.ndarray, command: np.ndarray):
        """Every check at time t for plant state x and force command; None or the terminating status."""
        status = self._check_saturation(t, command)
        if status is not None:
            return status
        # A finite sum means every entry is finite (an infinite or NaN entry makes the sum non-finite);
        # only a non-finite sum (or an overflow) needs the entrywise test.
        if not math.isfinite(sum(x.tolist())) and not np.all(np.isfinite(x)):
            bad = np.flatnonzero(~np.isfinite(x))
            return self._fail("non_finite_state", t, None, None,
                              f"non_finite_state: plant state is not finite at t = {t:.6g} s ({bad.size} of "
                              f"{x.size} entries, first index {bad[0]}; limit: every entry finite)")
        q = x[: self._nq]
        status = self._check_deflections(t, x, q)
        if status is None and self._limits.check_forward_kinematics and t >= self._next_fk_s:
            self._next_fk_s = t + self._limits.fk_check_period_s
            status = self._check_fk(t, q)
        return status

    def _check_saturation(self, t, command):
        tmax = self._limits.max_saturation_time_s
        if tmax is None:
            return None
        c = command.tolist()
        if max(map(abs, c)) <= self.force_limit_n and math.isfinite(sum(c)):  # = np.max(np.abs(command)) <= limit
            self._sat_since = None
            return None
        if self._sat_since is None:
            self._sat_since = t
        dur = t - self._sat_since
        if dur > tmax:
            return self._fail("actuator_saturation", t, dur, tmax,
                              f"actuator_saturation: leg force commands beyond the force limit "
                              f"{self.force_limit_n:.6g} N for {dur:.6g} s without interruption (since t = "
                              f"{self._sat_since:.6g} s) at t = {t:.6g} s, above the limit max_saturation_time_s = "
                              f"{tmax:.6g} s")
        return None

    def _check_deflections(self, t, x, q):
        # Fast path: the largest values in float arithmetic; the arrays below only when a limit may be crossed
        # (they give the failure's leg and value as always).
        xl = x.tolist()  # q is x[:nq]
        if self._largest_bushing_deflection(xl) <= self.max_bushing_deflection_m and (
                not self._i_spring_py or (
                    max([abs(xl[i]) for i in self._i_spring_py]) <= self.max_spring_deflection_m
                    and max([abs(xl[i]) for i in self._i_speed_py]) <= self.max_actuator_speed_m_s)):
            return None
        dv = self.bushing_deflections(q)
        d = np.sqrt(np.einsum("ij,ij->i", dv, dv))
        k = int(np.argmax(d))
        if d[k] > self.max_bushing_deflection_m:
            return self._fail("bushing_deflection", t, d[k], self.max_bushing_deflection_m,
                              f"bushing_deflection: bushing {k + 1} deflected {d[k]:.4g} m at t = {t:.6g} s, "
                              f"above the limit max_bushing_deflection_m = {self.max_bushing_deflection_m:.4g} m")
        if self._i_spring is None:
            return None
        sd = np.abs(q[self._i_spring])
        k = int(np.argmax(sd))
        if sd[k] > self.max_spring_deflection_m:
            return self._fail("spring_deflection", t, sd[k], self.max_spring_deflection_m,
                              f"spring_deflection: leg {k + 1} spring deflected {sd[k]:.4g} m at t = {t:.6g} s, "
                              f"above the limit max_spring_deflection_m = {self.max_spring_deflection_m:.4g} m")
        sp = np.abs(x[self._i_speed])
        k = int(np.argmax(sp))
        if sp[k] > self.max_actuator_speed_m_s:
            return self._fail("actuator_speed", t, sp[k], self.max_actuator_speed_m_s,
                              f"actuator_speed: leg {k + 1} nut speed {sp[k]:.4g} m/s at t = {t:.6g} s, above the "
                              f"limit {self.max_actuator_speed_m_s:.4g} m/s (max_actuator_speed_factor x "
                              f"actuator.speed_limit_m_s)")
        return None

    def _check_fk(self, t, q):
        ap, lim = self._ap, self._limits
        X = q[self._i_platform]
        d, s_W = self.bushing_deflections(q, with_axes=True)
        lengths = ap.leg_lengths_from_q(q) - np.einsum("ij,ij->i", s_W, d)  # joint centre to joint centre
        X0 = ap.geometry.home_pose if self._X_fk is None else self._X_fk
        try:
            X_fk = self._pk.forward(lengths, X0, tolerance_m=lim.fk_residual_tolerance_m, max_iterations=50)
            residual = float(np.max(np.abs(self._pk.lengths(X_fk) - lengths)))
        except (kin.ForwardKinematicsError, np.linalg.LinAlgError):
            X_fk, residual = None, float("inf")
        if X_fk is None or not residual < lim.fk_residual_tolerance_m:
            return self._fail("forward_kinematics", t, residual, lim.fk_residual_tolerance_m,
                              f"forward_kinematics: Newton forward kinematics did not converge at t = {t:.6g} s "
                              f"(leg length residual {residual:.3g} m, limit fk_residual_tolerance_m = "
                              f"{lim.fk_residual_tolerance_m:.3g} m)")
        self._X_fk = X_fk
        dp = float(np.linalg.norm(X_fk[:3] - X[:3]))
        angle = float(np.linalg.norm(kin.rotation_vector(kin.rpy_to_rotation(X[3:]) @ kin.rpy_to_rotation(X_fk[3:]).T)))
        if dp > lim.fk_position_tolerance_m:
            return self._fail("forward_kinematics", t, dp, lim.fk_position_tolerance_m,
                              f"forward_kinematics: pose from the leg lengths differs from the platform pose by "
                              f"{dp:.4g} m at t = {t:.6g} s, above the limit fk_position_tolerance_m = "
                              f"{lim.fk_position_tolerance_m:.4g} m")
        if angle > lim.fk_rotation_tolerance_rad:
            return self._fail("forward_kinematics", t, angle, lim.fk_rotation_tolerance_rad,
                              f"forward_kinematics: attitude from the leg lengths differs from the platform "
                              f"attitude by {angle:.4g} rad at t = {t:.6g} s, above the limit "
                              f"fk_rotation_tolerance_rad = {lim.fk_rotation_tolerance_rad:.4g} rad")
        return None
