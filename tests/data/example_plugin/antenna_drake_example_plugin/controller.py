"""A controller outside antenna-drake: static leg forces fed forward plus a motor PD on the encoders.

Importing this module registers it (the entry point ``hold_still`` of the group ``antenna_drake.controllers``
names the module): ``antenna-drake simulate --controller hold_still`` and a run file's
``controller: !HoldStillConfig {kp_n_per_m: 2.0e7}`` then choose it.
"""

import dataclasses
from typing import ClassVar

import numpy as np

from antenna_drake.control.controllers import SampledController, register_controller
from antenna_drake.control.estimation import PoseKinematics


@dataclasses.dataclass
class HoldStillConfig:
    """The controller's settings (a run file's ``controller: !HoldStillConfig`` section)."""

    NAME: ClassVar[str] = "hold_still"
    # Motor position gain, N/m.
    kp_n_per_m: float = 1.0e7
    # Motor velocity gain, N s/m.
    kv_n_s_per_m: float = 3.0e5
    # Control period, s.
    control_period_s: float = 1.0e-3

    def validate(self):
        if not self.kp_n_per_m > 0:
            raise ValueError(f"controller.kp_n_per_m = {self.kp_n_per_m} must be > 0")

    @property
    def controller_name(self):
        return self.NAME


class HoldStill(SampledController):
    """Holds the initial pose: u = f_0 + K_p (l_0 + f_0 / k - l_enc) - K_v dl_enc/dt."""

    INPUTS = ("desired_pose", "encoder_leg_lengths")
    STATE_SIZE = 12  # [command, previous encoder reading]

    def __init__(self, config, context):
        self.config = config
        X0 = context.geometry.home_pose
        self._f0 = context.model.actuator_forces_single(X0, np.zeros(6), np.zeros(6))
        k = context.leg_stiffness_n_per_m
        self._target = PoseKinematics(context.geometry).lengths(X0) + self._f0 / k  # spring pre-compression
        super().__init__(context, "hold_still")

    def update(self, x, u, t):
        l = u["encoder_leg_lengths"]
        v = (l - x[6:]) / self.period_s
        cmd = self._f0 + self.config.kp_n_per_m * (self._target - l) - self.config.kv_n_s_per_m * v
        return np.concatenate([cmd, l])

    def initial_state(self, u0):
        return np.concatenate([self._f0, u0["encoder_leg_lengths"]])


register_controller("hold_still", HoldStillConfig, HoldStill, "static feed-forward + motor PD (example plug-in)")
