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

from antenna_drake.plant import AntennaPlant, build_plant
from antenna_drake.scenario import Scenario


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
        p, ctx, W = self.plant, self.context, self._world
        rows = []
        for fu, fb in zip(self._frames_upper, self._frames_B):
            Ju = p.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, fu, self._zero, W, W)
            Jb = p.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, fb, self._zero, W, W)
            rows.append(Ju - Jb)
        return np.vstack(rows)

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
