"""The paper's workspace inverse-dynamics law (Fig. 11) and the same gains as a leg PD law, on sensors.

Law (every control period, held)::

    X_est = FK(l_enc - f_lc / k)        (series-elastic legs; l_enc itself on locked-actuator legs)
    V_est = E-twist of (X_est - X_est_prev) / T
    e = [p_d - p, log(R_d R^T)],   a = Vdot_d + K_d (V_d - V_est) + K_p e
    inverse_dynamics:  u = J^-T (M a + h)      (ClosedFormModel.actuator_forces_single)
    pd_legs:           u = K_pl (IK(X_d) - l_est) + K_dl (J_d V_d - J V_est),
                       K_pl = J0^-T M0 K_p J0^-1, K_dl = J0^-T M0 K_d J0^-1 at home

On series-elastic legs the command goes to the drives, which act through the
reflected motor mass and the leg springs: the law was designed for ideal
force sources and is kept to show what it does there.

State: ``[u (6), X_est (6), X_est previous (6)]``.
"""

from __future__ import annotations

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config.controllers import WorkspaceControllerConfig
from antenna_drake.control.controllers.base import ControllerContext, SampledController
from antenna_drake.control.estimation import PoseKinematics, estimate_leg_lengths
from antenna_drake.rotations import pose_error_one, rpy_rates_to_twist


class WorkspaceLawController(SampledController):
    """See the module docstring; ports per :mod:`antenna_drake.control.controllers.base`."""

    INPUTS = ("desired_pose", "desired_twist", "desired_acceleration", "encoder_leg_lengths", "load_cell_forces")
    STATE_SIZE = 18

    def __init__(self, config: WorkspaceControllerConfig, context: ControllerContext):
        config.validate()
        self.config = config
        self._kp, self._kd = config.kp, config.kd
        self._pk = PoseKinematics(context.geometry)
        self._k = context.leg_stiffness_n_per_m
        self._se = context.series_elastic
        self._dynamics = context.model.actuator_forces_single
        if config.law == "pd_legs":
            g = context.geometry
            M0, _ = context.model.task_space_terms(g.home_pose, np.zeros(6))
            J0inv = np.linalg.inv(kin.jacobian(g, g.home_pose))
            self._K_pl = J0inv.T @ M0 @ np.diag(self._kp) @ J0inv
            self._K_dl = J0inv.T @ M0 @ np.diag(self._kd) @ J0inv
        super().__init__(context, f"workspace_controller_{config.law}")

    def state_labels(self) -> list[tuple[str, str]]:
        """(name, unit) of the state ``[u, X_est, X_est previous]``, one-based."""
        pose = [("x", "m"), ("y", "m"), ("z", "m"), ("roll", "rad"), ("pitch", "rad"), ("yaw", "rad")]
        return ([(f"force_command_{i}", "N") for i in range(1, 7)] + [(f"estimated_pose_{a}", u) for a, u in pose]
                + [(f"previous_estimated_pose_{a}", u) for a, u in pose])

    def declare_extra_outputs(self) -> None:
        self.state_output("estimated_pose", slice(6, 12))

    def _estimate(self, x, u):
        l = u["encoder_leg_lengths"]
        if self._se:
            l = estimate_leg_lengths(l, u["load_cell_forces"], self._k)
        X = self._pk.forward(l, x[6:12])
        V = rpy_rates_to_twist(X, (X - x[6:12]) / self.period_s)
        return l, X, V

    def update(self, x, u, t):
        X_d, V_d, A_d = u["desired_pose"], u["desired_twist"], u["desired_acceleration"]
        l, X, V = self._estimate(x, u)
        if self.config.law == "pd_legs":
            J_d, J = self._pk.jacobian(X_d), self._pk.jacobian(X)
            cmd = self._K_pl @ (self._pk.lengths(X_d) - l) + self._K_dl @ (J_d @ V_d - J @ V)
        else:
            a = A_d + self._kd * (V_d - V) + self._kp * pose_error_one(X_d, X)
            cmd = self._dynamics(X, V, a)
        return np.concatenate([cmd, X, X])

    def initial_state(self, u0: dict) -> np.ndarray:
        X_d = u0["desired_pose"]
        return self.update(np.concatenate([np.zeros(6), X_d, X_d]), u0, 0.0)


def build(config: WorkspaceControllerConfig, context: ControllerContext) -> WorkspaceLawController:
    return WorkspaceLawController(config, context)
