"""Actuator forces from Drake's multibody inverse dynamics with the loop closures solved.

This is the reference path against which :mod:`antenna_drake.closed_form` is
checked. Per sample (a Python loop: this is a reference, not a hot path):

1. Positions: every joint assembled from inverse kinematics
   (:meth:`AntennaPlant.assembled_positions`), bushings undeflected.
2. Closure Jacobian ``G`` (18 x 24): for each loop i the translational velocity
   Jacobian of the upper link's origin minus that of the platform frame B_i
   (``CalcJacobianTranslationalVelocity``, world). The 18 leg velocities solve
   ``G v = 0`` for the given platform twist, the 18 leg accelerations solve
   ``G vdot + G_bias = 0`` (``CalcBiasTranslationalAcceleration``) for the given
   platform acceleration: Drake's own kinematics, not the closed-form one.
3. Generalized forces: ``M vdot + C v - tau_g - J_P^T W = B u + G^T lambda``
   (tree inverse dynamics with ``CalcInverseDynamics``, gravity with
   ``CalcGravityGeneralizedForces``, ``W`` the external wrench at C), 24
   equations for the 6 actuator forces ``u`` and the 18 closure forces
   ``lambda`` (force on each upper link at B_i from the platform, world).

The plant is built without leg springs and with zero leg damping; the bushings
are undeflected and have zero relative velocity, so their forces vanish.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces

from antenna_drake import kinematics as kin
from antenna_drake.config.scenario import Scenario
from antenna_drake.plant import AntennaPlant, build_plant


def rigid_loop_scenario(scenario: Scenario) -> Scenario:
    """The scenario with zero leg damping (the Drake reference plant has no leg springs either)."""
    return dataclasses.replace(scenario, legs=dataclasses.replace(scenario.legs, damping_n_s_per_m=0.0))


@dataclasses.dataclass
class DrakeForces:
    """Result of :meth:`DrakeInverseDynamics.solve` for N samples.

    tau : (N, 6) N actuator forces; closure_force_W : (N, 6, 3) N, force on each
    upper link from the platform at B_i (= minus the force the leg exerts on
    the platform); residual : (N,) max |A x - b| of the 24 equations, N or N m.
    """

    tau: np.ndarray
    closure_force_W: np.ndarray
    residual: np.ndarray


class DrakeInverseDynamics:
    """Actuator forces of the 6-UPS plant from Drake (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
    ap : optional prebuilt :class:`AntennaPlant` (must have no leg springs and zero leg damping).
    """

    def __init__(self, scenario: Scenario, ap: AntennaPlant | None = None):
        self.ap = ap if ap is not None else build_plant(rigid_loop_scenario(scenario), leg_springs=False)
        if self.ap.leg_springs:
            raise ValueError("DrakeInverseDynamics needs a plant built with leg_springs=False")
        plant = self.ap.plant
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        self.B = self.ap.actuation_matrix
        self._frames_upper = [b.frameC() for b in self.ap.bushings]
        self._frames_B = [b.frameA() for b in self.ap.bushings]
        self._world = plant.world_frame()
        self._platform_frame = self.ap.platform_body.body_frame()
        nv = plant.num_velocities()
        self._pv = self.ap.platform_v_index
        self._lv = np.setdiff1d(np.arange(nv), self._pv)
        self._forces = MultibodyForces(plant)
        self._zero = np.zeros((3, 1))

    def _closure_jacobian(self) -> np.ndarray:
        return self.ap.closure_jacobian(self.context)

    def _closure_bias(self) -> np.ndarray:
        p, ctx, W = self.plant, self.context, self._world
        out = []
        for fu, fb in zip(self._frames_upper, self._frames_B):
            bu = p.CalcBiasTranslationalAcceleration(ctx, JacobianWrtVariable.kV, fu, self._zero, W, W)
            bb = p.CalcBiasTranslationalAcceleration(ctx, JacobianWrtVariable.kV, fb, self._zero, W, W)
            out.append((bu - bb)[:, 0])
        return np.concatenate(out)

    def set_state(self, X, V) -> np.ndarray:
        """Assemble the plant at pose X with platform twist V; returns the closure Jacobian G (18, 24)."""
        ap, p = self.ap, self.plant
        p.SetPositions(self.context, ap.assembled_positions(X))
        G = self._closure_jacobian()
        v = np.zeros(p.num_velocities())
        v[self._pv] = V
        v[self._lv] = np.linalg.solve(G[:, self._lv], -G[:, self._pv] @ np.asarray(V, float))
        p.SetVelocities(self.context, v)
        return G

    def solve(self, X, V, Vdot, wrench_W=None) -> DrakeForces:
        """Actuator and closure forces for samples (N, 6) (or (6,), returned with N = 1)."""
        X, V, Vdot = (np.atleast_2d(np.asarray(a, float)) for a in (X, V, Vdot))
        n = X.shape[0]
        V = np.broadcast_to(V, (n, 6))
        Vdot = np.broadcast_to(Vdot, (n, 6))
        Wr = np.zeros((n, 6)) if wrench_W is None else np.broadcast_to(np.atleast_2d(wrench_W), (n, 6))
        p, ctx = self.plant, self.context
        tau = np.zeros((n, 6))
        lam = np.zeros((n, 6, 3))
        res = np.zeros(n)
        for k in range(n):
            G = self.set_state(X[k], V[k])
            vdot = np.zeros(p.num_velocities())
            vdot[self._pv] = Vdot[k]
            bias = self._closure_bias()
            vdot[self._lv] = np.linalg.solve(G[:, self._lv], -G[:, self._pv] @ Vdot[k] - bias)
            tau_id = p.CalcInverseDynamics(ctx, vdot, self._forces)
            tau_g = p.CalcGravityGeneralizedForces(ctx)
            J_P = p.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, self._platform_frame,
                                                self._zero[:, 0], self._world, self._world)
            tau_w = J_P[:3].T @ Wr[k, 3:] + J_P[3:].T @ Wr[k, :3]
            A = np.hstack([self.B, G.T])
            rhs = tau_id - tau_g - tau_w
            x = np.linalg.solve(A, rhs)
            tau[k] = x[:6]
            lam[k] = x[6:].reshape(6, 3)
            res[k] = np.max(np.abs(A @ x - rhs))
        return DrakeForces(tau, lam, res)

    def actuator_forces(self, X, V, Vdot, wrench_W=None) -> np.ndarray:
        """Leg forces (N): (N, 6) -> (N, 6), (6,) -> (6,). Same conventions as ClosedFormModel."""
        single = np.asarray(X).ndim == 1
        tau = self.solve(X, V, Vdot, wrench_W).tau
        return tau[0] if single else tau


@dataclasses.dataclass
class OpenLoopResult:
    """Platform motion of the Drake plant driven open loop by prescribed leg forces.

    t_s (N,), X (N, 6) simulated platform poses; X_ref (N, 6) the reference
    trajectory at the same times; position_error_m (N,) |p_WC - p_ref|;
    angle_error_deg (N,) rotation angle of R_ref^T R_WP; wall_time_s.
    """

    t_s: np.ndarray
    X: np.ndarray
    X_ref: np.ndarray
    position_error_m: np.ndarray
    angle_error_deg: np.ndarray
    initial_bushing_deflection_m: np.ndarray
    wall_time_s: float


def preloaded_positions(ap: AntennaPlant, X, closure_force_W: np.ndarray) -> np.ndarray:
    """Plant positions at pose X with each bushing pre-deflected to carry ``closure_force_W`` (6, 3) N.

    A bushing of translational stiffness k pulls the upper link's origin back
    towards B_i with ``-k d``; the deflection ``d_i = -lambda_i / k`` makes the
    bushing force equal the closure force ``lambda_i`` of the rigid loop, so the
    compliant plant starts in the rigid solution's force state (the static sag).
    """
    k = np.array([b.force_stiffness_constants() for b in ap.bushings])  # (6, 3), in frame A (= B_i)
    q = ap.assembled_positions(X)
    ctx = ap.plant.CreateDefaultContext()
    ap.plant.SetPositions(ctx, q)
    d = np.zeros((6, 3))
    for i, b in enumerate(ap.bushings):
        R_WA = b.frameA().CalcPoseInWorld(ctx).rotation().matrix()
        d[i] = -R_WA @ ((R_WA.T @ closure_force_W[i]) / k[i])
    ik = kin.inverse_kinematics(ap.geometry, X)
    p_AB = ik.p_AB_W[0] + d
    lengths = np.linalg.norm(p_AB, axis=1)
    unit = p_AB / lengths[:, None]
    q[ap.leg_q_index] = lengths - ap.home_lengths_m
    q[ap.universal_q_index] = kin.universal_joint_angles(ap.geometry, unit)
    return q


def require_increasing_times(t_s, name: str = "t_s") -> np.ndarray:
    """``t_s`` as a float array of >= 2 finite, strictly increasing sample times (s), else ValueError."""
    t = np.asarray(t_s, dtype=float).ravel()
    if t.size < 2:
        raise ValueError(f"{name} must hold at least 2 sample times; got {t.size}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{name} contains NaN or infinite times")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(f"{name} must be strictly increasing (sample {i}: {t[i]:g} s after {t[i - 1]:g} s)")
    return t


def simulate_open_loop(scenario: Scenario, t_s: np.ndarray, tau_n: np.ndarray, X_ref: np.ndarray,
                       V0: np.ndarray, Vdot0: np.ndarray, *, accuracy: float = 1e-8,
                       integrator: str = "radau3", max_step_s: float = 1e-3) -> OpenLoopResult:
    """Drive the Drake plant (no leg springs, zero leg damping) with leg forces ``tau_n`` (N, 6) at ``t_s``.

    The forces are interpolated by a cubic spline. The plant starts at
    ``X_ref[0]`` with twist ``V0``, its bushings pre-deflected by the closure
    forces of the rigid loop for (X_ref[0], V0, Vdot0, tau_n[0]) (see
    :func:`preloaded_positions`). Returns the simulated platform poses at ``t_s``.
    """
    import time

    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    t_s = require_increasing_times(t_s, "t_s")
    tau_n = np.asarray(tau_n, float)
    if tau_n.shape != (t_s.size, 6):
        raise ValueError(f"tau_n must have shape ({t_s.size}, 6) like t_s; got {tau_n.shape}")
    sc = rigid_loop_scenario(scenario)
    builder = DiagramBuilder()
    ap = build_plant(sc, builder, leg_springs=False)
    traj = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(t_s, np.asarray(tau_n, float).T)
    src = builder.AddSystem(TrajectorySource(traj))
    builder.Connect(src.get_output_port(), ap.plant.get_actuation_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pctx = ap.plant.GetMyMutableContextFromRoot(ctx)
    ref = DrakeInverseDynamics(sc)
    lam = ref.solve(X_ref[0], V0, Vdot0).closure_force_W[0]
    ap.plant.SetPositions(pctx, preloaded_positions(ap, X_ref[0], lam))
    ap.plant.SetVelocities(pctx, ap.assembled_velocities(X_ref[0], V0))
    d0 = ap.bushing_deflections(pctx)
    ResetIntegratorFromFlags(sim, integrator, max_step_s)
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.Initialize()
    X = np.zeros((t_s.size, 6))
    X[0] = ap.platform_pose(pctx)
    w0 = time.perf_counter()
    for k in range(1, t_s.size):
        sim.AdvanceTo(t_s[k])
        X[k] = ap.platform_pose(pctx)
    wall = time.perf_counter() - w0
    pos_err = np.linalg.norm(X[:, :3] - X_ref[:, :3], axis=1)
    R = kin.rpy_to_rotation(X[:, 3:])
    Rr = kin.rpy_to_rotation(X_ref[:, 3:])
    c = (np.einsum("nji,nji->n", Rr, R) - 1.0) / 2.0
    ang = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
    return OpenLoopResult(t_s, X, np.asarray(X_ref), pos_err, ang, d0, wall)
