"""The controller's model of a run with model error, and the sensors' errors against the plant.

:func:`controller_scenario` builds the scenario the controller is designed for
from the simulated one and a :class:`~antenna_drake.config.model_error.ModelErrorConfig`
(the conventions are in :mod:`antenna_drake.config.model_error`);
:func:`sensor_errors` gives what the sensors read wrong (scale factors, and the
legs' thermal growth, which the motor encoders cannot see). The plant is never
changed: it is the truth.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config.model_error import ModelErrorConfig
from antenna_drake.parameters import scale_body_masses


@dataclasses.dataclass(frozen=True)
class SensorErrors:
    """What the sensors read beside the truth (:class:`antenna_drake.control.sensors.SensorSuite`).

    Encoder i reads ``l_home_i - length_offset_m[i] + (1 + encoder_scale) (l_i - l_home_i)`` (m); load cell i
    reads ``(1 + load_cell_scale) f_i`` (N).
    """

    encoder_scale: float = 0.0  # 1
    load_cell_scale: float = 0.0  # 1
    length_offset_m: tuple = (0.0,) * kin.NUM_LEGS  # (6,) m: the leg's growth the encoder does not see

    def is_exact(self) -> bool:
        return self.encoder_scale == 0.0 and self.load_cell_scale == 0.0 and not any(self.length_offset_m)


def joint_offsets(error: ModelErrorConfig) -> tuple[np.ndarray, np.ndarray]:
    """(dA (6, 3) world, dB (6, 3) platform frame), m: the model's joint centres minus the plant's."""
    rng = np.random.default_rng(int(error.joint_position_seed))
    d = rng.standard_normal((2 * kin.NUM_LEGS, 3))
    d *= float(error.joint_position_m) / np.linalg.norm(d, axis=1, keepdims=True)
    dA, dB = d[:kin.NUM_LEGS], d[kin.NUM_LEGS:]
    if error.base_joint_offsets_m:
        dA = np.asarray(error.base_joint_offsets_m, float)
    if error.platform_joint_offsets_m:
        dB = np.asarray(error.platform_joint_offsets_m, float)
    return dA, dB


def thermal_growth_m(scenario, error: ModelErrorConfig) -> np.ndarray:
    """(6,) m: each leg's thermal growth ``alpha L_i dT_i`` at home (module docstring of the config)."""
    dT = float(error.leg_temperature_difference_k)
    if dT == 0.0:
        return np.zeros(kin.NUM_LEGS)
    g = scenario.geometry()
    legs = kin.inverse_kinematics(g, g.home_pose)
    L = legs.lengths[0]
    R = kin.rpy_to_rotation(g.home_pose[3:])
    p_WB = g.home_pose[:3] + g.p_PB @ R.T
    mid = 0.5 * (g.p_WA + p_WB)[:, :2]
    az = np.radians(float(error.thermal_gradient_azimuth_deg))
    u = mid @ np.array([np.cos(az), np.sin(az)])
    span = float(u.max() - u.min())
    T = dT * (u - u.mean()) / span if span > 0 else np.zeros(kin.NUM_LEGS)
    return float(error.leg_expansion_coefficient_per_k) * L * T


def sensor_errors(scenario, error: ModelErrorConfig | None) -> SensorErrors | None:
    """The sensors' errors of a run on the plant ``scenario`` (None when they read exactly)."""
    if error is None:
        return None
    s = SensorErrors(float(error.encoder_scale), float(error.load_cell_scale),
                     tuple(float(x) for x in thermal_growth_m(scenario, error)))
    return None if s.is_exact() else s


def controller_scenario(scenario, error: ModelErrorConfig | None, model_scale: float = 1.0):
    """The scenario the controller is designed for: ``scenario`` (the plant) with ``error`` and ``model_scale``.

    Returns None when the model is exact (the controller then uses the plant's own scenario).
    """
    scale = float(model_scale) * (1.0 + (0.0 if error is None else float(error.payload_mass)))
    no_terms = error is None or (error.leg_stiffness == 0.0 and error.reflected_mass == 0.0 and
                                 error.friction == 0.0 and error.joint_position_m == 0.0 and
                                 not error.base_joint_offsets_m and not error.platform_joint_offsets_m)
    if scale == 1.0 and no_terms:
        return None
    s = scale_body_masses(scenario, scale) if scale != 1.0 else scenario
    if no_terms:
        return s
    assert error is not None
    rp = dataclasses.replace
    a = s.actuator
    f = 1.0 + float(error.friction)
    s = rp(s, legs=rp(s.legs, stiffness_n_per_m=s.legs.stiffness_n_per_m * (1.0 + float(error.leg_stiffness))),
           actuator=rp(a, rotor_inertia_kg_m2=a.rotor_inertia_kg_m2 * (1.0 + float(error.reflected_mass)),
                       viscous_friction_n_s_per_m=a.viscous_friction_n_s_per_m * f,
                       coulomb_friction_n=a.coulomb_friction_n * f, stiction_friction_n=a.stiction_friction_n * f))
    dA, dB = joint_offsets(error)
    if np.any(dA) or np.any(dB):
        g = scenario.geometry()
        s = rp(s, layout=rp(s.layout, base_joints_m=(g.p_WA + dA).tolist(), platform_joints_m=(g.p_PB + dB).tolist()))
    return s


__all__ = ["SensorErrors", "controller_scenario", "joint_offsets", "sensor_errors", "thermal_growth_m"]
