"""Mechanism scenarios: typed, unit-carrying description of one 6-UPS mount, loaded from YAML.

A scenario describes one mechanism (joint layout, masses, stiffnesses,
actuators, limits) and is loaded with Drake's
:func:`pydrake.common.yaml.yaml_load_typed` after the strict checks of
:mod:`antenna_drake.config.yaml_io` (unknown or duplicate keys, sections that
are not mappings, size and depth limits). Every field name ends in its unit.

Shipped scenarios live in ``antenna_drake/scenarios/*.yaml`` and are found by
name (``paper_k1``) or by path. A scenario may name a ``base_scenario``; its
own keys then override that scenario's values (layered like Drake's
``hardware_sim`` scenarios). A file *without* ``base_scenario`` must give
every mechanism field marked required below (no silent antenna defaults for a
different mechanism). Dotted overrides (``--set legs.stiffness_n_per_m=3e7``)
are applied last, typed and validated like the file.

Provenance of the shipped values (see README "Assumed geometry"):
* Table 1 of the paper: link and platform masses and inertia tensors (given).
* Leg stiffness K1 = 2e7 N/m and K2 = 3e7 N/m (given).
* Joint layout, home height, link centre-of-mass offsets, stroke, force and
  joint-angle limits, bushing parameters, payload, actuator: assumed.
"""


import dataclasses
import math
from dataclasses import field
from importlib import resources
from pathlib import Path

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config import validation as v
from antenna_drake.config import yaml_io
from antenna_drake.config.controllers import ControllerConfigUnion
from antenna_drake.config.validation import ConfigError, ScenarioError, inertia_matrix  # noqa: F401 (ScenarioError: its import path)
from antenna_drake.config.yaml_io import required

DEFAULT_SCENARIO = "paper_k1"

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


@dataclasses.dataclass
class JointLayout:
    """Where the 12 joints are. Leg i joins base joint A_i to platform joint B_i.

    The default is the classic symmetric 6-6 layout: base joints in three pairs
    centred at ``base_pair_center_deg + 0/120/240 deg``, platform joints in
    three pairs rotated by 60 deg, each leg running from one base pair to the
    neighbouring platform pair. Assumed (the paper gives no geometry). Give
    either the circle parameters or the explicit joint coordinates.
    """

    # Radius of the base joint circle (plane z = 0 of the world frame), m.
    base_radius_m: float = 1.00
    # Angle of the first base pair's centre from the world x axis, deg.
    base_pair_center_deg: float = 0.0
    # Angular separation of the two joints of a base pair, deg.
    base_pair_separation_deg: float = 24.0
    # Radius of the platform joint circle, m.
    platform_radius_m: float = 0.55
    # Angle of the first platform pair's centre from the platform x axis, deg.
    platform_pair_center_deg: float = 60.0
    # Angular separation of the two joints of a platform pair, deg.
    platform_pair_separation_deg: float = 24.0
    # Height of the platform joints B_i in the platform frame (origin at the
    # platform centre C; negative = below C), m.
    platform_joint_z_m: float = -0.12
    # Explicit base joint coordinates [[x, y, z] x 6] in world, m. When given,
    # they replace the circle layout of the base.
    base_joints_m: list[list[float]] = field(default_factory=list)
    # Explicit platform joint coordinates [[x, y, z] x 6] in the platform frame, m.
    platform_joints_m: list[list[float]] = field(default_factory=list)


@dataclasses.dataclass
class BodyInertia:
    """Mass and rotational inertia of a rigid body about its centre of mass."""

    # Mass, kg.
    mass_kg: float = required(1.0)
    # Inertia about the centre of mass in the body frame,
    # [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], kg m^2.
    inertia_kg_m2: list[float] = required(default_factory=lambda: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0])


@dataclasses.dataclass
class LinkParams(BodyInertia):
    """A leg link. Its frame has z along the leg (from A_i towards B_i)."""

    # Distance of the centre of mass from the link's joint along the leg axis, m:
    # for the lower link c_i1 measured from A_i, for the upper link c_i2
    # measured from B_i (towards A_i), as in the paper's Fig. 2.
    com_offset_m: float = required(0.3)


@dataclasses.dataclass
class PayloadParams:
    """A rigid load fixed to the platform (0 kg for none)."""

    # Mass, kg.
    mass_kg: float = 0.0
    # Inertia about its centre of mass in the platform frame, [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], kg m^2.
    inertia_kg_m2: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    # Centre of mass in the platform frame P (origin at C), m.
    com_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclasses.dataclass
class LegParams:
    """Legs: the axial spring between the actuator and the piston, stroke and force limit."""

    # Axial stiffness of each leg, N/m (paper K1 = 2e7, K2 = 3e7).
    stiffness_n_per_m: float = required(2.0e7)
    # Axial viscous damping of each leg, N s/m.
    damping_n_s_per_m: float = 0.0
    # Minimum and maximum leg length (joint centre to joint centre), m.
    length_min_m: float = required(1.00)
    length_max_m: float = required(1.60)
    # Maximum absolute actuator force, N.
    force_limit_n: float = required(60000.0)


@dataclasses.dataclass
class ActuatorParams:
    """Motor, ball screw and drive of each leg (series-elastic leg model).

    The motor drives the nut through a ball screw; the nut pushes the piston
    through the leg's axial spring (``legs.stiffness_n_per_m``). The rotor
    inertia reflected to the nut is ``rotor_inertia_kg_m2 * (2 pi
    gear_ratio / screw_lead_m)^2`` (kg), a Drake joint actuator's reflected
    inertia on the nut's prismatic joint (axial only, no gravity, no lateral
    mass). Shipped values (assumed, documented in the README): a 60 kN
    direct-drive ball-screw actuator, 20 mm lead, rotor plus screw 0.03 kg m^2
    at the motor (reflected mass 2961 kg), 1 m/s mechanical speed at 3000 rpm,
    limited by the drive to 0.25 m/s.
    """

    # Rotor, brake and screw inertia referred to the motor shaft, kg m^2.
    rotor_inertia_kg_m2: float = 0.03
    # Motor revolutions per screw revolution (belt or gear), 1.
    gear_ratio: float = 1.0
    # Screw lead (nut travel per screw revolution), m.
    screw_lead_m: float = 0.02
    # Mass of the nut and the spring's motor-side end beyond the Table 1 link masses (which count them), kg.
    nut_mass_kg: float = 0.0
    # Viscous friction of screw and bearings at the nut, N s/m.
    viscous_friction_n_s_per_m: float = 2000.0
    # Coulomb friction at the nut, N.
    coulomb_friction_n: float = 300.0
    # Speed below which Coulomb friction is smoothed (a linear ramp to +-coulomb_friction_n), m/s.
    coulomb_smoothing_speed_m_s: float = 1.0e-3
    # Largest nut speed the drive allows, m/s.
    speed_limit_m_s: float = 0.25
    # Time constant of the drive's force (current) loop, a first-order lag, s.
    drive_time_constant_s: float = 5.0e-4

    @property
    def transmission_rad_per_m(self) -> float:
        """Motor angle per nut travel, rad/m."""
        return 2.0 * math.pi * self.gear_ratio / self.screw_lead_m

    @property
    def reflected_mass_kg(self) -> float:
        """Rotor inertia seen at the nut, kg."""
        return self.rotor_inertia_kg_m2 * self.transmission_rad_per_m ** 2


@dataclasses.dataclass
class BushingParams:
    """The six linear bushings that close the loops at B_i (spherical joints)."""

    # Translational stiffness of each bushing (same in x, y, z), N/m.
    force_stiffness_n_per_m: float = 1.0e10
    # Translational damping of each bushing, N s/m.
    force_damping_n_s_per_m: float = 2.0e4


@dataclasses.dataclass
class JointLimits:
    """Kinematic limits used by the workspace check."""

    # Maximum angle of a leg from its home direction at the universal joint, deg.
    universal_angle_limit_deg: float = 45.0
    # Maximum angle of a leg from its home direction seen from the platform
    # (spherical joint), deg.
    spherical_angle_limit_deg: float = 45.0
    # Poses whose dimensionless Jacobian condition number is above this count
    # as near-singular (see kinematics.jacobian_condition), 1.
    max_jacobian_condition: float = 100.0


@dataclasses.dataclass
class ModelConfig:
    """Where the Drake model comes from."""

    # SDFormat model of this mechanism: a package:// URL or a file path.
    # Empty: generate it from this scenario (antenna_drake.sdf_model). The
    # shipped package model is used only when it equals the generated one.
    sdf_url: str = ""


@dataclasses.dataclass
class Scenario:
    """One mechanism configuration. See the module docstring for provenance."""

    # Short name used in reports.
    name: str = "paper_k1"
    # One line saying what this scenario is.
    description: str = ""
    # Name or path of a scenario whose values this one starts from ("" for none).
    base_scenario: str = ""
    # Joint layout (assumed).
    layout: JointLayout = required(default_factory=JointLayout)
    # Height of the platform centre C above the base plane at the initial position, m.
    home_height_m: float = required(1.25)
    # Lower (actuation) link A_i P_i, Table 1; centre-of-mass offset assumed.
    lower_link: LinkParams = required(
        default_factory=lambda: LinkParams(3.3813, [0.0657, 0.0646, 0.0028, 0.0, 0.0, 0.0], 0.30))
    # Upper (piston) link P_i B_i, Table 1; centre-of-mass offset assumed.
    upper_link: LinkParams = required(
        default_factory=lambda: LinkParams(2.3543, [0.0394, 0.0394, 0.0014, 0.0, 0.0, 0.0], 0.25))
    # Moving platform and reflector, Table 1, centre of mass at C.
    platform: BodyInertia = required(
        default_factory=lambda: BodyInertia(62.1669, [17.0124, 10.2546, 10.2396, 0.0, 0.0, 0.0]))
    # Load carried by the platform.
    payload: PayloadParams = field(default_factory=PayloadParams)
    legs: LegParams = required(default_factory=LegParams)
    # Motor, screw and drive of each leg (leg_model series_elastic).
    actuator: ActuatorParams = field(default_factory=ActuatorParams)
    # Leg model of closed-loop runs: "series_elastic" (actuator degree of freedom in series with
    # the leg spring) or "ideal_force" (a massless force source on a rigid leg, the first round's).
    leg_model: str = "series_elastic"
    bushing: BushingParams = field(default_factory=BushingParams)
    limits: JointLimits = field(default_factory=JointLimits)
    model: ModelConfig = field(default_factory=ModelConfig)
    # Gravitational acceleration in world, m/s^2.
    gravity_m_s2: list[float] = field(default_factory=lambda: [0.0, 0.0, -9.81])
    # A controller for this mechanism (optional; a run file or --controller takes precedence).
    controller: ControllerConfigUnion | None = None

    # ------------------------------------------------------------------
    def geometry(self) -> kin.Geometry:
        """The kinematic data of this scenario (validated; a scenario equal to one validated before, field by
        field as its ``repr`` shows, is not validated again)."""
        key = repr(self)
        if key not in _VALIDATED:
            validate_scenario(self)
            if len(_VALIDATED) >= 64:
                _VALIDATED.pop(next(iter(_VALIDATED)))
            _VALIDATED[key] = None
        return _geometry_unchecked(self)

    @property
    def home_pose(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.home_height_m, 0.0, 0.0, 0.0])


#: ``repr`` of the scenarios that passed :func:`validate_scenario` (a pure function of the fields), at most 64.
_VALIDATED: dict[str, None] = {}


# ----------------------------------------------------------------------
# Loading
# ----------------------------------------------------------------------
def scenario_dir() -> Path:
    """Folder of the shipped scenario YAML files."""
    return Path(str(resources.files("antenna_drake") / "scenarios"))


def shipped_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package."""
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def resolve_scenario_path(name_or_path: str) -> Path:
    """A shipped scenario's file by name, or the given path. Raises ScenarioError."""
    if not isinstance(name_or_path, str) or not name_or_path.strip():
        raise ScenarioError(f"scenario: give a shipped scenario name ({', '.join(shipped_scenarios())}) "
                            f"or a YAML file; got {name_or_path!r}")
    candidate = scenario_dir() / f"{name_or_path}.yaml"
    if "/" not in name_or_path and not name_or_path.endswith((".yaml", ".yml")) and candidate.is_file():
        return candidate
    path = Path(name_or_path)
    if path.exists():
        return path
    raise ScenarioError(
        f"scenario: '{name_or_path}' is neither a shipped scenario ({', '.join(shipped_scenarios())}) "
        f"nor an existing YAML file")


_TAGS = {"controller": lambda tag: __import__(
    "antenna_drake.config.controllers", fromlist=["x"]).controller_config_class_by_tag(tag)}


def _checked_data(text: str, source: str) -> dict:
    try:
        data = yaml_io.parse_mapping(text, source)
        yaml_io.check_keys(data, Scenario, tag_resolvers=_TAGS)
    except ScenarioError:
        raise
    except ConfigError as e:
        msg = str(e)
        raise ScenarioError(msg if msg.startswith(source) else f"{source}: {msg}") from None
    return data


def _check_standalone(data: dict, source: str) -> None:
    """A file without base_scenario gives every required mechanism field."""
    yaml_io.check_required(data, Scenario, source,
                           "a scenario without base_scenario must give every mechanism field; or start from "
                           "a shipped one with base_scenario: paper_k1", error=ScenarioError)
    layout = data.get("layout") or {}
    need = []
    if not layout.get("base_joints_m"):
        need += [f"layout.{k}" for k in ("base_radius_m", "base_pair_center_deg", "base_pair_separation_deg")
                 if k not in layout]
    if not layout.get("platform_joints_m"):
        need += [f"layout.{k}" for k in ("platform_radius_m", "platform_pair_center_deg",
                                         "platform_pair_separation_deg", "platform_joint_z_m") if k not in layout]
    if need:
        raise ScenarioError(f"{source}: missing required field{'s' if len(need) > 1 else ''} {', '.join(need)} "
                            f"(give the circle layout or layout.base_joints_m / layout.platform_joints_m)")


def _resolve_relative(name: str, including_file: Path) -> str:
    rel = including_file.parent / name
    return str(rel) if ("/" in name or name.endswith((".yaml", ".yml"))) and rel.exists() else name


def _load_file(name_or_path: str, seen: tuple) -> Scenario:
    path = resolve_scenario_path(name_or_path)
    source = f"scenario file {path}"
    key = str(path.resolve())
    if key in seen:
        raise ScenarioError(f"base_scenario: cycle through {path}")
    if len(seen) >= yaml_io.MAX_BASE_CHAIN:
        raise ScenarioError(f"base_scenario: chain longer than {yaml_io.MAX_BASE_CHAIN} files at {path}")
    text = yaml_io.read_config_text(path, "scenario file", ScenarioError)
    data = _checked_data(text, source)
    base_name = data.get("base_scenario", "")
    if base_name not in ("", None) and not isinstance(base_name, str):
        raise ScenarioError(f"{source}: base_scenario must be a scenario name or path; got {base_name!r}")
    if not base_name:
        _check_standalone(data, source)
        return yaml_io.load_typed(Scenario, text, source, error=ScenarioError)
    base = _load_file(_resolve_relative(base_name, path), seen + (key,))
    return yaml_io.load_typed(Scenario, text, source, defaults=base, error=ScenarioError)


def _override_controller(scenario: Scenario, item: str) -> Scenario:
    """``--set controller.KEY=VALUE``: a field of the scenario's controller, or of the default (cascade) one."""
    from antenna_drake.config.controllers import DEFAULT_CONTROLLER, default_controller_config

    ctrl = scenario.controller if scenario.controller is not None else default_controller_config(DEFAULT_CONTROLLER)
    try:
        parts, value = yaml_io.split_override(item)
        text = yaml_io.override_text(".".join(parts[1:]) + "=" + value, type(ctrl), section="controller")
    except ConfigError as e:
        raise ScenarioError(str(e)) from None
    new = yaml_io.load_typed(type(ctrl), text, f"--set {item}", defaults=ctrl, error=ScenarioError)
    return dataclasses.replace(scenario, controller=new)


def apply_overrides(scenario: Scenario, overrides=()) -> Scenario:
    """``scenario`` with dotted ``KEY=VALUE`` overrides applied (typed like the file; not validated)."""
    for item in overrides or ():
        if isinstance(item, str) and item.split("=", 1)[0].strip().startswith("controller."):
            scenario = _override_controller(scenario, item)  # a field of the controller the scenario runs
            continue
        try:
            text = yaml_io.override_text(item, Scenario)
            data = yaml_io.parse_mapping(text, f"--set {item}")
            yaml_io.check_keys(data, Scenario, tag_resolvers=_TAGS)
        except ConfigError as e:
            raise ScenarioError(str(e)) from None
        scenario = yaml_io.load_typed(Scenario, text, f"--set {item}", defaults=scenario, error=ScenarioError)
    return scenario


def load_scenario(name_or_path: "str | Path | None" = None, overrides=()) -> Scenario:
    """Load and validate a scenario by shipped name or YAML path, then apply dotted ``overrides``.

    ``None`` gives the default, the paper's mechanism with leg stiffness K1.
    Raises :class:`ScenarioError` with the offending field for bad content.
    """
    name_or_path = DEFAULT_SCENARIO if name_or_path is None else str(name_or_path)
    scenario = apply_overrides(_load_file(name_or_path, ()), overrides)
    validate_scenario(scenario)
    return scenario


def scenario_from_yaml_string(text: str, defaults: Scenario | None = None) -> Scenario:
    """Load a scenario from a YAML string (optionally over ``defaults``) and validate it."""
    source = "scenario YAML"
    data = _checked_data(text, source)
    if defaults is None and not data.get("base_scenario"):
        _check_standalone(data, source)
    if defaults is None and data.get("base_scenario"):
        defaults = _load_file(str(data["base_scenario"]), ())
    scenario = yaml_io.load_typed(Scenario, text, source, defaults=defaults, error=ScenarioError)
    validate_scenario(scenario)
    return scenario


def scenario_to_yaml(scenario: Scenario) -> str:
    """The scenario as YAML (every field), loadable by :func:`load_scenario`."""
    from pydrake.common.yaml import yaml_dump_typed

    return yaml_dump_typed(scenario)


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
    from antenna_drake.config.plausibility import check_scenario

    check_scenario(s)  # plausibility: a real mechanism (masses, inertias, stiffness order), not only ranges
    geometry = _geometry_unchecked(s)
    rep = kin.check_workspace(geometry, geometry.home_pose)
    if not rep.feasible[0]:
        raise E(f"home_height_m = {s.home_height_m:g} m: the initial position is outside the workspace "
                f"({rep.describe(0)})")


__all__ = ["ActuatorParams", "BodyInertia", "BushingParams", "DEFAULT_SCENARIO", "JointLayout", "JointLimits",
           "LEG_MODELS", "LegParams", "LinkParams", "ModelConfig", "PayloadParams", "Scenario", "ScenarioError",
           "apply_overrides", "inertia_matrix", "layout_joint_positions", "load_scenario", "resolve_scenario_path",
           "scenario_dir", "scenario_from_yaml_string", "scenario_to_yaml", "shipped_scenarios", "validate_inertia",
           "validate_scenario"]
