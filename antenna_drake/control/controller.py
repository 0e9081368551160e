"""Workspace inverse-dynamics controller (paper Sec. 5, Fig. 11) as a Drake system.

Control law (computed torque in task space, evaluated every control period and
held, as servo hardware does)::

    e     = [p_d - p,  log(R_d R^T)]            (m, rad; world)
    e_dot = V_d - V                             (m/s, rad/s; world)
    a     = Vdot_d + K_d e_dot + K_p e
    tau   = J(X)^-T (M(X) a + h(X, V) - w_ff)   (N)

with ``M, h`` from :meth:`antenna_drake.closed_form.ClosedFormModel.task_space_terms`
(``M Vdot + h = J^T tau + wrench``), ``w_ff`` the optional disturbance
feed-forward wrench ``[F, n about C]`` in world, and ``log(R_d R^T)`` the
rotation vector (axis times angle) of the orientation error in world
coordinates, whose time derivative is ``w_d - w`` to first order. The command
is clipped to ``+-scenario.legs.force_limit_n``; clipping is reported.

``law = "pd_legs"`` removes the inverse-dynamics terms: the same gains act as
a plain PD law on the legs, ``tau = K_pl (l_d - l) + K_dl (ldot_d - ldot)``
with the constant leg-space gain matrices ``K_pl = J0^-T M0 K_p J0^-1`` and
``K_dl = J0^-T M0 K_d J0^-1`` of the initial position (same closed-loop
stiffness and damping there, no acceleration feed-forward, no velocity or
gravity terms).
"""


import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from antenna_drake import kinematics as kin
from antenna_drake.config.controllers import WorkspaceControllerConfig
from antenna_drake.deprecation import moved, same_names
from antenna_drake.rotations import pose_error
from antenna_drake.rotations import pose_error_one as _pose_error_one

# Earlier names: the rotation helpers live in antenna_drake.rotations, the configuration is
# antenna_drake.config.controllers.WorkspaceControllerConfig.
__getattr__ = moved(__name__, {
    **same_names("antenna_drake.rotations", ["rotation_vector", "rpy_equivalent_error"]),
    "ControllerConfig": "antenna_drake.config.controllers.WorkspaceControllerConfig"})


class WorkspaceController(LeafSystem):
    """Fig. 11 controller with zero-order hold at ``config.control_period_s``.

    Parameters
    ----------
    model : object with ``task_space_terms(X, V) -> (M, h)`` and ``geometry``
        (normally :class:`antenna_drake.closed_form.ClosedFormModel`); may
        deliberately differ from the simulated plant (model error studies).
    config : WorkspaceControllerConfig
    force_limit_n : actuator force limit, N (``scenario.legs.force_limit_n``).
    initial_state : optional (X_0, V_0) to set the held command at t = 0 without
        waiting for the first update (the initialization event does the same).

    Input ports
    -----------
    desired_pose : 6, [x, y, z, roll, pitch, yaw] (m, rad)
    desired_twist : 6, [v_WC_W, w_WP_W] (m/s, rad/s)
    desired_acceleration : 6, [a_WC_W, alpha_WP_W] (m/s^2, rad/s^2)
    platform_pose : 6, measured pose (m, rad)
    platform_twist : 6, measured twist (m/s, rad/s)
    disturbance_wrench : 6, [F (N), n about C (N m)], world; used only with
        ``config.disturbance_feedforward`` and when connected.

    Output ports
    ------------
    actuator_forces : 6, leg forces u (N), legs 1..6, positive extends, held
    commanded_forces : 6, the unsaturated command (N), held
    saturated : 1, 1.0 when any leg was clipped at the last update, else 0.0
    """

    def __init__(self, model, config: WorkspaceControllerConfig, force_limit_n: float):
        super().__init__()
        config.validate()
        if not (math.isfinite(force_limit_n) and force_limit_n > 0):
            raise ValueError(f"force_limit_n = {force_limit_n} N must be > 0")
        self.set_name(f"workspace_controller_{config.law}")
        self._model = model
        self._config = config
        self._limit = float(force_limit_n)
        self._kp, self._kd = config.kp, config.kd
        g = model.geometry
        self._geometry = g
        # The model's single-pose inverse dynamics (ClosedFormModel.actuator_forces_single,
        # ~50 us) when it has one, else its general actuator_forces, else None (M, h path).
        self._inverse_dynamics = getattr(model, "actuator_forces_single", None) or \
            getattr(model, "actuator_forces", None)
        if config.law == "pd_legs":
            X0 = g.home_pose
            M0, _ = model.task_space_terms(X0, np.zeros(6))
            J0 = kin.jacobian(g, X0)
            J0inv = np.linalg.inv(J0)
            self._K_pl = J0inv.T @ M0 @ np.diag(self._kp) @ J0inv
            self._K_dl = J0inv.T @ M0 @ np.diag(self._kd) @ J0inv
        self._u_desired_pose = self.DeclareVectorInputPort("desired_pose", 6)
        self._u_desired_twist = self.DeclareVectorInputPort("desired_twist", 6)
        self._u_desired_acc = self.DeclareVectorInputPort("desired_acceleration", 6)
        self._u_pose = self.DeclareVectorInputPort("platform_pose", 6)
        self._u_twist = self.DeclareVectorInputPort("platform_twist", 6)
        self._u_dist = self.DeclareVectorInputPort("disturbance_wrench", 6)
        i_tau = self.DeclareDiscreteState(6)
        i_cmd = self.DeclareDiscreteState(6)
        i_sat = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("actuator_forces", i_tau)
        self.DeclareStateOutputPort("commanded_forces", i_cmd)
        self.DeclareStateOutputPort("saturated", i_sat)
        self.DeclarePeriodicDiscreteUpdateEvent(config.control_period_s, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)

    @property
    def config(self) -> WorkspaceControllerConfig:
        return self._config

    def compute(self, X_d, V_d, Vdot_d, X, V, wrench_ff=None) -> np.ndarray:
        """The unsaturated command tau (N), (6,), for one sample (numpy; no Drake context)."""
        X_d, V_d, Vdot_d, X, V = (np.asarray(a, float) for a in (X_d, V_d, Vdot_d, X, V))
        g = self._geometry
        if self._config.law == "pd_legs":
            ik_d = kin.inverse_kinematics(g, X_d)
            ik = kin.inverse_kinematics(g, X)
            ld_d = kin.jacobian(g, X_d, ik_d) @ V_d
            ld = kin.jacobian(g, X, ik) @ V
            return self._K_pl @ (ik_d.lengths[0] - ik.lengths[0]) + self._K_dl @ (ld_d - ld)
        e = _pose_error_one(X_d, X) if X.shape == X_d.shape == (6,) else pose_error(X_d, X)
        a = Vdot_d + self._kd * (V_d - V) + self._kp * e
        if self._inverse_dynamics is not None:
            # J^-T (M a + h - w_ff) in one call of the model's inverse dynamics.
            return self._inverse_dynamics(X, V, a, wrench_ff)
        M, h = self._model.task_space_terms(X, V)
        W = M @ a + h
        if wrench_ff is not None:
            W = W - wrench_ff
        return np.linalg.solve(kin.jacobian(g, X).T, W)

    def _update(self, context, discrete_state):
        ff = None
        if self._config.disturbance_feedforward and self._u_dist.HasValue(context):
            ff = self._u_dist.Eval(context)
        cmd = self.compute(self._u_desired_pose.Eval(context), self._u_desired_twist.Eval(context),
                           self._u_desired_acc.Eval(context), self._u_pose.Eval(context),
                           self._u_twist.Eval(context), ff)
        tau = np.clip(cmd, -self._limit, self._limit)
        discrete_state.get_mutable_vector(0).SetFromVector(tau)
        discrete_state.get_mutable_vector(1).SetFromVector(cmd)
        discrete_state.get_mutable_vector(2).SetFromVector([float(np.any(tau != cmd))])
