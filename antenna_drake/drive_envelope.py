"""The force a leg's drive can give at a nut speed: its torque-speed envelope (numpy only).

Two envelopes (``actuator.drive_envelope`` of a scenario):

``force_limit``
    ``-F_lim <= F <= F_lim`` at every speed (``legs.force_limit_n``); the
    speed limit is the controllers' (they clip their velocity commands to
    ``actuator.speed_limit_m_s``).
``torque_speed``
    A servo motor on a DC bus: the peak torque ``T_pk`` up to the corner speed
    ``w_c``, then the voltage line falling to zero torque at the no-load speed
    ``w_0``. At the nut (transmission ``n = 2 pi gear_ratio / screw_lead_m``
    rad/m, speeds ``v = w / n``, forces ``F = n T``, ``F_pk = min(n T_pk, F_lim)``)::

        F_max(v) = clip(F_pk (v_0 - v) / (v_0 - v_c), 0, F_pk)     (pushing)
        F_min(v) = -clip(F_pk (v_0 + v) / (v_0 - v_c), 0, F_pk)    (pulling)

    Full force is available against the motion (braking, v F < 0) at any speed;
    in the direction of motion it falls on the line and vanishes at ``v_0``,
    so the nut cannot be driven faster than the no-load speed. The rated
    (continuous, thermal) force ``n T_rated`` is a sizing figure, not an
    instantaneous limit.
"""

from __future__ import annotations

import math

import numpy as np

#: Envelopes of ``ActuatorParams.drive_envelope``.
DRIVE_ENVELOPES = ("force_limit", "torque_speed")


def _rpm_to_m_s(rpm: float, transmission_rad_per_m: float) -> float:
    return float(rpm) * 2.0 * math.pi / 60.0 / transmission_rad_per_m


def peak_force_n(actuator, force_limit_n: float) -> float:
    """The drive's peak force at the nut, N: ``min(n T_pk, F_lim)`` (``F_lim`` for the force_limit envelope or
    a peak torque of 0)."""
    F_lim = float(force_limit_n)
    if actuator.drive_envelope != "torque_speed" or actuator.motor_peak_torque_n_m <= 0:
        return F_lim
    return min(F_lim, float(actuator.motor_peak_torque_n_m) * actuator.transmission_rad_per_m)


def rated_force_n(actuator, force_limit_n: float) -> float:
    """The drive's rated (continuous) force at the nut, N (the peak force when no rated torque is given)."""
    if actuator.drive_envelope != "torque_speed" or actuator.motor_rated_torque_n_m <= 0:
        return peak_force_n(actuator, force_limit_n)
    return min(peak_force_n(actuator, force_limit_n), float(actuator.motor_rated_torque_n_m) *
               actuator.transmission_rad_per_m)


def corner_and_no_load_speed_m_s(actuator) -> tuple[float, float]:
    """(v_c, v_0): nut speeds of the corner and of the no-load point, m/s (inf for the force_limit envelope)."""
    if actuator.drive_envelope != "torque_speed":
        return math.inf, math.inf
    n = actuator.transmission_rad_per_m
    return (_rpm_to_m_s(actuator.motor_corner_speed_rpm, n), _rpm_to_m_s(actuator.motor_no_load_speed_rpm, n))


def drive_envelope(actuator, force_limit_n: float, speed_m_s) -> tuple[np.ndarray, np.ndarray]:
    """(F_min, F_max), N: the force range of the drive at nut speeds ``speed_m_s`` (any shape), module docstring.

    ``actuator``: an :class:`antenna_drake.config.scenario.ActuatorParams`; ``force_limit_n``: the leg's
    ``legs.force_limit_n``.
    """
    v = np.asarray(speed_m_s, dtype=float)
    F_pk = peak_force_n(actuator, force_limit_n)
    if actuator.drive_envelope != "torque_speed":
        return np.full(v.shape, -F_pk), np.full(v.shape, F_pk)
    v_c, v_0 = corner_and_no_load_speed_m_s(actuator)
    slope = F_pk / (v_0 - v_c)
    return -np.clip(slope * (v_0 + v), 0.0, F_pk), np.clip(slope * (v_0 - v), 0.0, F_pk)


def affine_line(actuator, force_limit_n: float) -> tuple[float, float, float]:
    """(F_pk, slope N s/m, intercept N) of the envelope's line: ``F_max(v) = clip(intercept - slope v, 0, F_pk)``,
    ``-F_min(v) = clip(intercept + slope v, 0, F_pk)`` (torque_speed envelope)."""
    F_pk = peak_force_n(actuator, force_limit_n)
    v_c, v_0 = corner_and_no_load_speed_m_s(actuator)
    slope = F_pk / (v_0 - v_c)
    return F_pk, slope, slope * v_0


__all__ = ["DRIVE_ENVELOPES", "affine_line", "corner_and_no_load_speed_m_s", "drive_envelope", "peak_force_n",
           "rated_force_n"]
