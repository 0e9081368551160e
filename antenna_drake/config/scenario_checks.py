"""Joint positions, the kinematic geometry and the field-by-field validation of a scenario.

Used by :class:`antenna_drake.config.scenario.Scenario` (``geometry()``) and re-exported from
:mod:`antenna_drake.config.scenario` (``layout_joint_positions``, ``validate_scenario``,
``validate_inertia``), where users import them. Works on the scenario's fields only, so it imports
no scenario class at run time.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config import validation as v
from antenna_drake.config.plausibility import check_scenario
from antenna_drake.config.validation import ConfigError, ScenarioError

if TYPE_CHECKING:
    from antenna_drake.config.scenario import ActuatorParams, JointLayout, Scenario

#: Leg models of the closed loop (modal analysis always holds the actuators locked).
LEG_MODELS = ("series_elastic", "ideal_force")

# Physical bounds: beyond these a value is a typo, not a mechanism.
MAX_LENGTH_M = 100.0
MAX_BODY_MASS_KG = 1.0e6
MAX_INERTIA_KG_M2 = 1.0e9
MAX_STIFFNESS_N_PER_M = 1.0e15
MAX_DAMPING_N_S_PER_M = 1.0e12
MAX_FORCE_N = 1.0e9
MAX_GRAVITY_M_S2 = 100.0


# ----------------------------------------------------------------------
# Geometry
# ----------------------------------------------------------------------
def layout_joint_positions(layout: JointLayout) -> tuple[np.ndarray, np.ndarray]:
    """Base joints ``p_WA`` (6, 3) in world and platform joints ``p_PB`` (6, 3) in P."""
    if layout.base_joints_m:
        p_WA = np.array(layout.base_joints_m, dtype=float)
    else:
        c, d = layout.base_pair_center_deg, layout.base_pair_separation_deg / 2
        ang = np.radians([c + 120 * k + sgn * d for k in range(3) for sgn in (-1, 1)])
        p_WA = np.stack([layout.base_radius_m * np.cos(ang), layout.base_radius_m * np.sin(ang),
                         np.zeros(kin.NUM_LEGS)], axis=1)
    if layout.platform_joints_m:
        p_PB = np.array(layout.platform_joints_m, dtype=float)
    else:
        # Leg 2k joins base joint 2k (first of pair k) to the second joint of
        # the platform pair before it; leg 2k+1 to the first of the pair after.
        c, d = layout.platform_pair_center_deg, layout.platform_pair_separation_deg / 2
        angles = []
        for k in range(3):
            angles.append(c + 120 * (k - 1) + d)
            angles.append(c + 120 * k - d)
        ang = np.radians(angles)
        p_PB = np.stack([layout.platform_radius_m * np.cos(ang), layout.platform_radius_m * np.sin(ang),
                         np.full(kin.NUM_LEGS, layout.platform_joint_z_m)], axis=1)
    return p_WA, p_PB


def _geometry_unchecked(s: Scenario) -> kin.Geometry:
    p_WA, p_PB = layout_joint_positions(s.layout)
    return kin.Geometry(
        p_WA=p_WA,
        p_PB=p_PB,
        home_pose=s.home_pose,
        leg_length_min_m=s.legs.length_min_m,
        leg_length_max_m=s.legs.length_max_m,
        universal_angle_limit_rad=math.radians(s.limits.universal_angle_limit_deg),
        spherical_angle_limit_rad=math.radians(s.limits.spherical_angle_limit_deg),
        max_jacobian_condition=s.limits.max_jacobian_condition,
    )


# ----------------------------------------------------------------------
# Validation
# ----------------------------------------------------------------------
E = ScenarioError


def validate_inertia(values, field_name: str, allow_zero: bool = False) -> None:
    """Positive definite (or zero when allowed) and satisfying the triangle inequality."""
    v.inertia(values, field_name, allow_zero=allow_zero, bound=MAX_INERTIA_KG_M2, error=E)


def _validate_joints(points: np.ndarray, field_name: str, min_separation_m: float = 1e-3) -> None:
    if points.shape != (kin.NUM_LEGS, 3):
        raise E(f"{field_name} must be 6 rows of [x, y, z] m; got shape {points.shape}")
    d = np.linalg.norm(points[:, None] - points[None], axis=-1) + np.eye(kin.NUM_LEGS) * 1e9
    i, j = np.unravel_index(np.argmin(d), d.shape)
    if d[i, j] < min_separation_m:
        raise E(f"{field_name}: joints {i + 1} and {j + 1} are {d[i, j]:.3g} m apart; joints must be "
                f"at least {min_separation_m:g} m apart (coincident joints)")
    centred = points - points.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[1] < 1e-3 * max(sv[0], 1e-300):
        raise E(f"{field_name}: the six joints are collinear; they must span a plane "
                f"(second singular value {sv[1]:.3g} m)")


def _validate_layout(L: JointLayout) -> None:
    if not L.base_joints_m:
        v.positive(L.base_radius_m, "layout.base_radius_m", "m", hi=MAX_LENGTH_M, error=E)
        v.in_range(L.base_pair_center_deg, "layout.base_pair_center_deg", -360.0, 360.0, "deg", error=E)
        v.in_range(L.base_pair_separation_deg, "layout.base_pair_separation_deg", 0.0, 120.0, "deg",
                   lo_open=True, hi_open=True, error=E)
    if not L.platform_joints_m:
        v.positive(L.platform_radius_m, "layout.platform_radius_m", "m", hi=MAX_LENGTH_M, error=E)
        v.in_range(L.platform_pair_center_deg, "layout.platform_pair_center_deg", -360.0, 360.0, "deg", error=E)
        v.in_range(L.platform_pair_separation_deg, "layout.platform_pair_separation_deg", 0.0, 120.0, "deg",
                   lo_open=True, hi_open=True, error=E)
        v.in_range(L.platform_joint_z_m, "layout.platform_joint_z_m", -MAX_LENGTH_M, MAX_LENGTH_M, "m", error=E)
    for name, rows in (("layout.base_joints_m", L.base_joints_m), ("layout.platform_joints_m", L.platform_joints_m)):
        if rows and (len(rows) != kin.NUM_LEGS or any(not isinstance(r, list) or len(r) != 3 for r in rows)):
            raise E(f"{name} must be empty or 6 rows of [x, y, z] m")
        for i, r in enumerate(rows):
            v.vector(r, f"{name}[{i}]", 3, bound=MAX_LENGTH_M, unit="m", error=E)
    p_WA, p_PB = layout_joint_positions(L)
    _validate_joints(p_WA, "layout base joints (A_i)")
    _validate_joints(p_PB, "layout platform joints (B_i)")


def _validate_bodies(s: Scenario) -> None:
    for name, link in (("lower_link", s.lower_link), ("upper_link", s.upper_link)):
        v.positive(link.mass_kg, f"{name}.mass_kg", "kg", hi=MAX_BODY_MASS_KG, error=E)
        validate_inertia(link.inertia_kg_m2, f"{name}.inertia_kg_m2")
        v.nonnegative(link.com_offset_m, f"{name}.com_offset_m", "m", hi=MAX_LENGTH_M, error=E)
    v.positive(s.platform.mass_kg, "platform.mass_kg", "kg", hi=MAX_BODY_MASS_KG, error=E)
    validate_inertia(s.platform.inertia_kg_m2, "platform.inertia_kg_m2")
    m = v.nonnegative(s.payload.mass_kg, "payload.mass_kg", "kg", hi=MAX_BODY_MASS_KG, error=E)
    validate_inertia(s.payload.inertia_kg_m2, "payload.inertia_kg_m2", allow_zero=True)
    v.vector(s.payload.com_m, "payload.com_m", 3, bound=MAX_LENGTH_M, unit="m", error=E)
    if m == 0 and any(s.payload.inertia_kg_m2):
        raise E(f"payload.inertia_kg_m2 = {list(s.payload.inertia_kg_m2)} kg m^2 with payload.mass_kg = 0: "
                f"a payload without mass has no inertia (set both, or both to 0)")


def _validate_legs(s: Scenario) -> None:
    v.positive(s.legs.stiffness_n_per_m, "legs.stiffness_n_per_m", "N/m", hi=MAX_STIFFNESS_N_PER_M, error=E)
    v.nonnegative(s.legs.damping_n_s_per_m, "legs.damping_n_s_per_m", "N s/m", hi=MAX_DAMPING_N_S_PER_M, error=E)
    lo = v.positive(s.legs.length_min_m, "legs.length_min_m", "m", hi=MAX_LENGTH_M, error=E)
    hi = v.positive(s.legs.length_max_m, "legs.length_max_m", "m", hi=MAX_LENGTH_M, error=E)
    if lo >= hi:
        raise E(f"legs.length_min_m = {lo:g} m must be < legs.length_max_m = {hi:g} m (stroke limits inverted or empty)")
    v.positive(s.legs.force_limit_n, "legs.force_limit_n", "N", hi=MAX_FORCE_N, error=E)
    for link in ("lower_link", "upper_link"):
        off = getattr(s, link).com_offset_m
        if off > hi:
            raise E(f"{link}.com_offset_m = {off:g} m is longer than the longest leg (legs.length_max_m = {hi:g} m); "
                    f"allowed range [0, {hi:g}] m")


def _validate_actuator(a: ActuatorParams) -> None:
    p = "actuator"
    v.positive(a.rotor_inertia_kg_m2, f"{p}.rotor_inertia_kg_m2", "kg m^2", hi=1e3, error=E)
    v.in_range(a.gear_ratio, f"{p}.gear_ratio", 1e-3, 1e4, error=E)
    v.in_range(a.screw_lead_m, f"{p}.screw_lead_m", 1e-5, 1.0, "m", error=E)
    v.nonnegative(a.nut_mass_kg, f"{p}.nut_mass_kg", "kg", hi=MAX_BODY_MASS_KG, error=E)
    v.nonnegative(a.viscous_friction_n_s_per_m, f"{p}.viscous_friction_n_s_per_m", "N s/m",
                  hi=MAX_DAMPING_N_S_PER_M, error=E)
    v.nonnegative(a.coulomb_friction_n, f"{p}.coulomb_friction_n", "N", hi=MAX_FORCE_N, error=E)
    v.in_range(a.coulomb_smoothing_speed_m_s, f"{p}.coulomb_smoothing_speed_m_s", 1e-7, 1.0, "m/s", error=E)
    v.in_range(a.speed_limit_m_s, f"{p}.speed_limit_m_s", 1e-4, 100.0, "m/s", error=E)
    v.choice(a.friction_model, f"{p}.friction_model", ("smoothed_coulomb", "lugre"), error=E)
    v.nonnegative(a.stiction_friction_n, f"{p}.stiction_friction_n", "N", hi=MAX_FORCE_N, error=E)
    v.in_range(a.stribeck_speed_m_s, f"{p}.stribeck_speed_m_s", 1e-7, 1.0, "m/s", error=E)
    v.in_range(a.bristle_stiffness_n_per_m, f"{p}.bristle_stiffness_n_per_m", 1e2, MAX_STIFFNESS_N_PER_M, "N/m",
               error=E)
    v.nonnegative(a.bristle_damping_n_s_per_m, f"{p}.bristle_damping_n_s_per_m", "N s/m", hi=MAX_DAMPING_N_S_PER_M,
                  error=E)
    if a.friction_model == "lugre" and a.stiction_friction_n < a.coulomb_friction_n:
        raise E(f"{p}.stiction_friction_n = {a.stiction_friction_n:g} N must be at least {p}.coulomb_friction_n = "
                f"{a.coulomb_friction_n:g} N (breakaway above sliding friction)")
    if a.friction_model == "lugre" and a.coulomb_friction_n <= 0:
        raise E(f"{p}.coulomb_friction_n must be > 0 N for friction_model lugre (choose smoothed_coulomb for none)")
    v.choice(a.drive_envelope, f"{p}.drive_envelope", ("force_limit", "torque_speed"), error=E)
    v.in_range(a.motor_peak_torque_n_m, f"{p}.motor_peak_torque_n_m", 0.0, 1e6, "N m", error=E)
    v.in_range(a.motor_rated_torque_n_m, f"{p}.motor_rated_torque_n_m", 0.0, 1e6, "N m", error=E)
    v.in_range(a.motor_corner_speed_rpm, f"{p}.motor_corner_speed_rpm", 1.0, 1e6, "rpm", error=E)
    v.in_range(a.motor_no_load_speed_rpm, f"{p}.motor_no_load_speed_rpm", 1.0, 1e6, "rpm", error=E)
    if a.drive_envelope == "torque_speed" and not a.motor_no_load_speed_rpm > a.motor_corner_speed_rpm:
        raise E(f"{p}.motor_no_load_speed_rpm = {a.motor_no_load_speed_rpm:g} must be above "
                f"{p}.motor_corner_speed_rpm = {a.motor_corner_speed_rpm:g} (the torque-speed line falls from the "
                f"corner to zero at no-load)")
    v.in_range(a.drive_time_constant_s, f"{p}.drive_time_constant_s", 1e-6, 1.0, "s", error=E)
    m = a.reflected_mass_kg
    if not (math.isfinite(m) and 1e-6 <= m <= 1e9):
        raise E(f"actuator: reflected mass rotor_inertia_kg_m2 (2 pi gear_ratio / screw_lead_m)^2 = {m:.4g} kg is "
                f"outside the allowed range [1e-06, 1e+09] kg")


def validate_scenario(s: Scenario) -> None:
    """Check every field; raise :class:`ScenarioError` naming the first bad one."""
    for name in ("name", "description", "base_scenario"):
        if not isinstance(getattr(s, name), str):
            raise E(f"{name} must be a string; got {getattr(s, name)!r}")
    _validate_layout(s.layout)
    v.positive(s.home_height_m, "home_height_m", "m", hi=MAX_LENGTH_M, error=E)
    _validate_bodies(s)
    _validate_legs(s)
    _validate_actuator(s.actuator)
    v.choice(s.leg_model, "leg_model", LEG_MODELS, error=E)
    v.positive(s.bushing.force_stiffness_n_per_m, "bushing.force_stiffness_n_per_m", "N/m",
               hi=MAX_STIFFNESS_N_PER_M, error=E)
    v.nonnegative(s.bushing.force_damping_n_s_per_m, "bushing.force_damping_n_s_per_m", "N s/m",
                  hi=MAX_DAMPING_N_S_PER_M, error=E)
    v.in_range(s.limits.universal_angle_limit_deg, "limits.universal_angle_limit_deg", 0.0, 90.0, "deg",
               lo_open=True, hi_open=True, error=E)
    v.in_range(s.limits.spherical_angle_limit_deg, "limits.spherical_angle_limit_deg", 0.0, 90.0, "deg",
               lo_open=True, hi_open=True, error=E)
    c = v.finite(s.limits.max_jacobian_condition, "limits.max_jacobian_condition", error=E)
    if c <= 1.0:
        raise E(f"limits.max_jacobian_condition = {c:g} must be > 1 (allowed range (1, inf))")
    v.vector(s.gravity_m_s2, "gravity_m_s2", 3, bound=MAX_GRAVITY_M_S2, unit="m/s^2", error=E)
    if not isinstance(s.model.sdf_url, str):
        raise E(f"model.sdf_url must be a string; got {s.model.sdf_url!r}")
    if s.controller is not None:
        try:
            s.controller.validate()
        except ConfigError as e:
            raise E(str(e)) from None
    s.antenna.validate(error=E)

    check_scenario(s)  # plausibility: a real mechanism (masses, inertias, stiffness order), not only ranges
    geometry = _geometry_unchecked(s)
    rep = kin.check_workspace(geometry, geometry.home_pose)
    if not rep.feasible[0]:
        raise E(f"home_height_m = {s.home_height_m:g} m: the initial position is outside the workspace "
                f"({rep.describe(0)})")
