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

Provenance of the shipped values (see docs/scenarios.md, "Assumed geometry"):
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
from antenna_drake.config import yaml_io
from antenna_drake.config.antenna import AntennaConfig
from antenna_drake.config.controllers import (
    ControllerConfigUnion,
    choose_controller,
    controller_config_class_by_tag,
)
from antenna_drake.config.scenario_checks import (  # noqa: F401 (re-exported: users import them from here)
    LEG_MODELS,
    MAX_BODY_MASS_KG,
    MAX_DAMPING_N_S_PER_M,
    MAX_FORCE_N,
    MAX_GRAVITY_M_S2,
    MAX_INERTIA_KG_M2,
    MAX_LENGTH_M,
    MAX_STIFFNESS_N_PER_M,
    _geometry_unchecked,
    layout_joint_positions,
    validate_inertia,
    validate_scenario,
)
from antenna_drake.config.validation import ConfigError, ScenarioError, inertia_matrix  # noqa: F401 (ScenarioError: its import path)
from antenna_drake.config.yaml_io import required

DEFAULT_SCENARIO = "paper_k1"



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
    mass). Shipped values (assumed, documented in docs/closed_loop.md): a 60 kN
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
    # Friction model of the drives (antenna_drake.control.actuators): "smoothed_coulomb" (the Coulomb force on
    # a linear ramp below coulomb_smoothing_speed_m_s; no stiction) or "lugre" (LuGre: a bristle state, stiction
    # and a Stribeck curve; it sticks). Viscous friction is the screw's in both.
    friction_model: str = "smoothed_coulomb"
    # Breakaway (static) friction force of the lugre model, N (at least coulomb_friction_n).
    stiction_friction_n: float = 450.0
    # Stribeck speed of the lugre model: the friction falls from stiction to Coulomb over about this speed, m/s.
    stribeck_speed_m_s: float = 1.0e-3
    # Bristle stiffness sigma_0 of the lugre model (the presliding stiffness at the nut), N/m.
    bristle_stiffness_n_per_m: float = 5.0e6
    # Bristle damping sigma_1 of the lugre model, N s/m.
    bristle_damping_n_s_per_m: float = 1.0e4
    # Largest nut speed the drive allows, m/s.
    speed_limit_m_s: float = 0.25
    # Time constant of the drive's force (current) loop, a first-order lag, s.
    drive_time_constant_s: float = 5.0e-4
    # Force envelope of the drive (antenna_drake.drive_envelope): "force_limit" (+-legs.force_limit_n at any
    # speed) or "torque_speed" (peak torque to the corner speed, then the bus-voltage line to zero at no-load).
    drive_envelope: str = "force_limit"
    # Peak motor torque, N m (0: legs.force_limit_n at the nut).
    motor_peak_torque_n_m: float = 0.0
    # Rated (continuous) motor torque, N m (0: the peak torque); a sizing figure, not a limit in the simulation.
    motor_rated_torque_n_m: float = 0.0
    # Motor speed up to which the peak torque is available (torque_speed), rpm.
    motor_corner_speed_rpm: float = 750.0
    # Motor speed at which the bus voltage leaves no torque, the end of the torque-speed line (torque_speed), rpm.
    motor_no_load_speed_rpm: float = 1050.0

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
    # the leg spring) or "ideal_force" (a massless force source on a rigid leg, the idealised model).
    leg_model: str = "series_elastic"
    bushing: BushingParams = field(default_factory=BushingParams)
    limits: JointLimits = field(default_factory=JointLimits)
    model: ModelConfig = field(default_factory=ModelConfig)
    # Gravitational acceleration in world, m/s^2.
    gravity_m_s2: list[float] = field(default_factory=lambda: [0.0, 0.0, -9.81])
    # A controller for this mechanism (optional; a run file or --controller takes precedence).
    controller: ControllerConfigUnion | None = None
    # The reflector: dish diameter, frequency, boresight axis, and the pointing requirement they give.
    antenna: AntennaConfig = field(default_factory=AntennaConfig)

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


_TAGS = {"controller": controller_config_class_by_tag}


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
    ctrl = choose_controller(None, scenario.controller)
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


__all__ = ["ActuatorParams", "AntennaConfig", "BodyInertia", "BushingParams", "DEFAULT_SCENARIO", "JointLayout", "JointLimits",
           "LEG_MODELS", "LegParams", "LinkParams", "ModelConfig", "PayloadParams", "Scenario", "ScenarioError",
           "apply_overrides", "inertia_matrix", "layout_joint_positions", "load_scenario", "resolve_scenario_path",
           "scenario_dir", "scenario_from_yaml_string", "scenario_to_yaml", "shipped_scenarios", "validate_inertia",
           "validate_scenario"]
