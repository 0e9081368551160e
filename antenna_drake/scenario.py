"""Scenarios: typed, unit-carrying configuration loaded from YAML.

A scenario describes one mechanism (joint layout, masses, stiffnesses,
limits) and is loaded with Drake's :func:`pydrake.common.yaml.yaml_load_typed`,
so unknown keys and wrong types are errors. Every field name ends in its unit.

Shipped scenarios live in ``antenna_drake/scenarios/*.yaml`` and are found by
name (``paper_k1``) or by path. A scenario may name a ``base_scenario``; its
own keys then override that scenario's values (layered like Drake's
``hardware_sim`` scenarios).

Provenance of the defaults (see README "Assumed geometry"):
* Table 1 of the paper: link and platform masses and inertia tensors (given).
* Leg stiffness K1 = 2e7 N/m and K2 = 3e7 N/m (given).
* Joint layout, home height, link centre-of-mass offsets, stroke, force and
  joint-angle limits, bushing parameters, payload: assumed by this project.
"""


import dataclasses
import math
from dataclasses import field
from importlib import resources
from pathlib import Path

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.control.controller import ControllerConfig

DEFAULT_SCENARIO = "paper_k1"


class ScenarioError(ValueError):
    """A scenario field outside its allowed range; the message names the field."""


@dataclasses.dataclass
class JointLayout:
    """Where the 12 joints are. Leg i joins base joint A_i to platform joint B_i.

    The default is the classic symmetric 6-6 layout: base joints in three pairs
    centred at ``base_pair_center_deg + 0/120/240 deg``, platform joints in
    three pairs rotated by 60 deg, each leg running from one base pair to the
    neighbouring platform pair. Assumed (the paper gives no geometry).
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
    mass_kg: float = 1.0
    # Inertia about the centre of mass in the body frame,
    # [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], kg m^2.
    inertia_kg_m2: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0])


@dataclasses.dataclass
class LinkParams(BodyInertia):
    """A leg link. Its frame has z along the leg (from A_i towards B_i)."""

    # Distance of the centre of mass from the link's joint along the leg axis, m:
    # for the lower link c_i1 measured from A_i, for the upper link c_i2
    # measured from B_i (towards A_i), as in the paper's Fig. 2.
    com_offset_m: float = 0.3


@dataclasses.dataclass
class PayloadParams(BodyInertia):
    """A rigid load fixed to the platform (0 kg for none)."""

    # Centre of mass in the platform frame P (origin at C), m.
    com_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclasses.dataclass
class LegParams:
    """Actuated legs (prismatic joints)."""

    # Axial stiffness of each leg, N/m (paper K1 = 2e7, K2 = 3e7).
    stiffness_n_per_m: float = 2.0e7
    # Axial viscous damping of each leg, N s/m.
    damping_n_s_per_m: float = 0.0
    # Minimum and maximum leg length (joint centre to joint centre), m.
    length_min_m: float = 1.00
    length_max_m: float = 1.60
    # Maximum absolute actuator force, N.
    force_limit_n: float = 60000.0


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
    # Empty: generate it from this scenario (antenna_drake.sdf_model).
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
    layout: JointLayout = field(default_factory=JointLayout)
    # Height of the platform centre C above the base plane at the initial position, m.
    home_height_m: float = 1.25
    # Lower (actuation) link A_i P_i, Table 1; centre-of-mass offset assumed.
    lower_link: LinkParams = field(
        default_factory=lambda: LinkParams(3.3813, [0.0657, 0.0646, 0.0028, 0.0, 0.0, 0.0], 0.30)
    )
    # Upper (piston) link P_i B_i, Table 1; centre-of-mass offset assumed.
    upper_link: LinkParams = field(
        default_factory=lambda: LinkParams(2.3543, [0.0394, 0.0394, 0.0014, 0.0, 0.0, 0.0], 0.25)
    )
    # Moving platform and reflector, Table 1, centre of mass at C.
    platform: BodyInertia = field(
        default_factory=lambda: BodyInertia(62.1669, [17.0124, 10.2546, 10.2396, 0.0, 0.0, 0.0])
    )
    # Load carried by the platform.
    payload: PayloadParams = field(
        default_factory=lambda: PayloadParams(0.0, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    )
    legs: LegParams = field(default_factory=LegParams)
    bushing: BushingParams = field(default_factory=BushingParams)
    limits: JointLimits = field(default_factory=JointLimits)
    model: ModelConfig = field(default_factory=ModelConfig)
    # Gravitational acceleration in world, m/s^2.
    gravity_m_s2: list[float] = field(default_factory=lambda: [0.0, 0.0, -9.81])
    # Workspace controller gains (1/s^2, 1/s) and control period (s), paper Fig. 11;
    # see antenna_drake/control/controller.py.
    controller: ControllerConfig = field(default_factory=ControllerConfig)

    # ------------------------------------------------------------------
    def geometry(self) -> kin.Geometry:
        """The kinematic data of this scenario (validated)."""
        validate_scenario(self)
        return _geometry_unchecked(self)

    @property
    def home_pose(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.home_height_m, 0.0, 0.0, 0.0])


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
    candidate = scenario_dir() / f"{name_or_path}.yaml"
    if "/" not in name_or_path and not name_or_path.endswith((".yaml", ".yml")) and candidate.is_file():
        return candidate
    path = Path(name_or_path)
    if path.is_file():
        return path
    raise ScenarioError(
        f"scenario: '{name_or_path}' is neither a shipped scenario ({', '.join(shipped_scenarios())}) "
        f"nor an existing YAML file"
    )


def load_scenario(name_or_path: "str | Path | None" = None, *, _seen: tuple = ()) -> "Scenario":
    """Load and validate a scenario by shipped name or YAML path.

    ``None`` gives the default, the paper's mechanism with leg stiffness K1.
    Raises :class:`ScenarioError` with the offending field for bad content.
    """
    from pydrake.common.yaml import yaml_load_typed

    name_or_path = DEFAULT_SCENARIO if name_or_path is None else str(name_or_path)
    path = resolve_scenario_path(name_or_path)
    key = str(path.resolve())
    if key in _seen:
        raise ScenarioError(f"base_scenario: cycle through {path}")
    text = path.read_text()
    _parse_checked(text, f"scenario file {path}")
    try:
        first = yaml_load_typed(schema=Scenario, data=text)
        scenario = first
        if first.base_scenario:
            base = load_scenario(_resolve_relative(first.base_scenario, path), _seen=_seen + (key,))
            scenario = yaml_load_typed(schema=Scenario, data=text, defaults=base)
    except ScenarioError:
        raise
    except Exception as e:  # yaml syntax, unknown keys, wrong types
        raise ScenarioError(f"scenario file {path}: {_explain_yaml_error(e)}") from None
    validate_scenario(scenario)
    return scenario


def scenario_from_yaml_string(text: str, defaults: Scenario | None = None) -> Scenario:
    """Load a scenario from a YAML string (optionally over ``defaults``) and validate it."""
    from pydrake.common.yaml import yaml_load_typed

    _parse_checked(text, "scenario YAML")
    try:
        kwargs = {} if defaults is None else {"defaults": defaults}
        scenario = yaml_load_typed(schema=Scenario, data=text, **kwargs)
    except Exception as e:
        raise ScenarioError(f"scenario YAML: {_explain_yaml_error(e)}") from None
    validate_scenario(scenario)
    return scenario


def _check_keys(data, schema, path: str = "") -> None:
    """Reject unknown keys with their full path and the nearest known key (before Drake parses)."""
    import difflib
    import typing

    if not isinstance(data, dict) or not dataclasses.is_dataclass(schema):
        return
    hints = typing.get_type_hints(schema)
    names = [f.name for f in dataclasses.fields(schema)]
    for key, value in data.items():
        where = f"{path}{key}"
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1)
            hint = f"; did you mean '{path}{close[0]}'?" if close else ""
            section = f"section '{path[:-1]}'" if path else "the top level"
            raise ScenarioError(
                f"unknown key '{where}'{hint} (unknown keys are rejected; {section} accepts: {', '.join(names)})")
        if dataclasses.is_dataclass(hints.get(key)):
            _check_keys(value, hints[key], f"{where}.")


def _parse_checked(text: str, source: str):
    """YAML syntax and key check; returns nothing, raises ScenarioError naming the problem."""
    import yaml

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ScenarioError(f"{source}: malformed YAML: {' '.join(str(e).split())}") from None
    if data is None:
        return
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario must be a YAML mapping of keys to values; got {type(data).__name__}")
    try:
        _check_keys(data, Scenario)
    except ScenarioError as e:
        raise ScenarioError(f"{source}: {e}") from None


def _resolve_relative(name: str, including_file: Path) -> str:
    rel = including_file.parent / name
    return str(rel) if ("/" in name or name.endswith((".yaml", ".yml"))) and rel.is_file() else name


def _explain_yaml_error(e: Exception) -> str:
    msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    if "were unknown to the schema" in msg:
        return f"{msg} (unknown keys are rejected; see antenna_drake/scenario.py for the fields)"
    if "could not convert" in msg:
        return f"wrong type: {msg} (every numeric field takes a number in the unit its name ends in)"
    return f"{type(e).__name__}: {msg}"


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
                         np.zeros(6)], axis=1)
    if layout.platform_joints_m:
        p_PB = np.array(layout.platform_joints_m, dtype=float)
    else:
        # Leg 2k joins base joint 2k (first of pair k) to the second joint of
        # the platform pair before it; leg 2k+1 to the first of the pair after.
        c, d = layout.platform_pair_center_deg, layout.platform_pair_separation_deg / 2
        ang = []
        for k in range(3):
            ang.append(c + 120 * (k - 1) + d)
            ang.append(c + 120 * k - d)
        ang = np.radians(ang)
        p_PB = np.stack([layout.platform_radius_m * np.cos(ang), layout.platform_radius_m * np.sin(ang),
                         np.full(6, layout.platform_joint_z_m)], axis=1)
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
def _finite(value, field_name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ScenarioError(f"{field_name} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise ScenarioError(f"{field_name} = {v} must be a finite number")
    return v


def _positive(value, field_name: str, unit: str) -> float:
    v = _finite(value, field_name)
    if v <= 0:
        raise ScenarioError(f"{field_name} = {v:g} {unit} must be > 0 (allowed range (0, inf) {unit})")
    return v


def _nonnegative(value, field_name: str, unit: str) -> float:
    v = _finite(value, field_name)
    if v < 0:
        raise ScenarioError(f"{field_name} = {v:g} {unit} must be >= 0 (allowed range [0, inf) {unit})")
    return v


def _in_range(value, field_name: str, lo: float, hi: float, unit: str) -> float:
    v = _finite(value, field_name)
    if not (lo < v < hi):
        raise ScenarioError(f"{field_name} = {v:g} {unit} is outside the allowed range ({lo:g}, {hi:g}) {unit}")
    return v


def _vector(value, field_name: str, n: int) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ScenarioError(f"{field_name} must be a list of {n} numbers; got {value!r}")
    return np.array([_finite(x, f"{field_name}[{i}]") for i, x in enumerate(value)])


def inertia_matrix(values: list[float]) -> np.ndarray:
    """3x3 matrix from [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]."""
    Ixx, Iyy, Izz, Ixy, Ixz, Iyz = values
    return np.array([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]], dtype=float)


def validate_inertia(values, field_name: str, allow_zero: bool = False) -> None:
    """Positive definite (or zero when allowed) and satisfying the triangle inequality."""
    v = _vector(values, field_name, 6)
    I = inertia_matrix(list(v))
    if allow_zero and not np.any(v):
        return
    eig = np.linalg.eigvalsh(I)
    scale = max(float(np.max(np.abs(eig))), 1e-300)
    if eig[0] <= 1e-12 * scale:
        raise ScenarioError(
            f"{field_name} = {v.tolist()} kg m^2 is not positive definite (principal moments "
            f"{np.round(eig, 9).tolist()}); every principal moment must be > 0"
        )
    a, b, c = eig
    if c > a + b + 1e-9 * scale:
        raise ScenarioError(
            f"{field_name} = {v.tolist()} kg m^2 breaks the triangle inequality: largest principal "
            f"moment {c:.6g} > sum of the other two {a + b:.6g} (no rigid body has this inertia)"
        )


def _validate_joints(points: np.ndarray, field_name: str, min_separation_m: float = 1e-3) -> None:
    if points.shape != (6, 3):
        raise ScenarioError(f"{field_name} must be 6 rows of [x, y, z] m; got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ScenarioError(f"{field_name} contains NaN or infinite coordinates")
    d = np.linalg.norm(points[:, None] - points[None], axis=-1) + np.eye(6) * 1e9
    i, j = np.unravel_index(np.argmin(d), d.shape)
    if d[i, j] < min_separation_m:
        raise ScenarioError(
            f"{field_name}: joints {i + 1} and {j + 1} are {d[i, j]:.3g} m apart; joints must be "
            f"at least {min_separation_m:g} m apart (coincident joints)"
        )
    centred = points - points.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[1] < 1e-3 * max(sv[0], 1e-300):
        raise ScenarioError(
            f"{field_name}: the six joints are collinear; they must span a plane "
            f"(second singular value {sv[1]:.3g} m)"
        )


def validate_scenario(s: Scenario) -> None:
    """Check every field; raise :class:`ScenarioError` naming the first bad one."""
    L = s.layout
    if not L.base_joints_m:
        _positive(L.base_radius_m, "layout.base_radius_m", "m")
        _finite(L.base_pair_center_deg, "layout.base_pair_center_deg")
        _in_range(L.base_pair_separation_deg, "layout.base_pair_separation_deg", 0.0, 120.0, "deg")
    if not L.platform_joints_m:
        _positive(L.platform_radius_m, "layout.platform_radius_m", "m")
        _finite(L.platform_pair_center_deg, "layout.platform_pair_center_deg")
        _in_range(L.platform_pair_separation_deg, "layout.platform_pair_separation_deg", 0.0, 120.0, "deg")
        _finite(L.platform_joint_z_m, "layout.platform_joint_z_m")
    for name, rows in (("layout.base_joints_m", L.base_joints_m), ("layout.platform_joints_m", L.platform_joints_m)):
        if rows and (len(rows) != 6 or any(not isinstance(r, list) or len(r) != 3 for r in rows)):
            raise ScenarioError(f"{name} must be empty or 6 rows of [x, y, z] m")
    p_WA, p_PB = layout_joint_positions(L)
    _validate_joints(p_WA, "layout base joints (A_i)")
    _validate_joints(p_PB, "layout platform joints (B_i)")
    _positive(s.home_height_m, "home_height_m", "m")

    for name, link in (("lower_link", s.lower_link), ("upper_link", s.upper_link)):
        _positive(link.mass_kg, f"{name}.mass_kg", "kg")
        validate_inertia(link.inertia_kg_m2, f"{name}.inertia_kg_m2")
        _nonnegative(link.com_offset_m, f"{name}.com_offset_m", "m")
    _positive(s.platform.mass_kg, "platform.mass_kg", "kg")
    validate_inertia(s.platform.inertia_kg_m2, "platform.inertia_kg_m2")
    _nonnegative(s.payload.mass_kg, "payload.mass_kg", "kg")
    validate_inertia(s.payload.inertia_kg_m2, "payload.inertia_kg_m2", allow_zero=True)
    _vector(s.payload.com_m, "payload.com_m", 3)

    _positive(s.legs.stiffness_n_per_m, "legs.stiffness_n_per_m", "N/m")
    _nonnegative(s.legs.damping_n_s_per_m, "legs.damping_n_s_per_m", "N s/m")
    lo = _positive(s.legs.length_min_m, "legs.length_min_m", "m")
    hi = _positive(s.legs.length_max_m, "legs.length_max_m", "m")
    if lo >= hi:
        raise ScenarioError(
            f"legs.length_min_m = {lo:g} m must be < legs.length_max_m = {hi:g} m (stroke limits inverted or empty)"
        )
    _positive(s.legs.force_limit_n, "legs.force_limit_n", "N")
    for link in ("lower_link", "upper_link"):
        off = getattr(s, link).com_offset_m
        if off > hi:
            raise ScenarioError(
                f"{link}.com_offset_m = {off:g} m is longer than the longest leg (legs.length_max_m = {hi:g} m); "
                f"allowed range [0, {hi:g}] m"
            )
    _positive(s.bushing.force_stiffness_n_per_m, "bushing.force_stiffness_n_per_m", "N/m")
    _nonnegative(s.bushing.force_damping_n_s_per_m, "bushing.force_damping_n_s_per_m", "N s/m")
    _in_range(s.limits.universal_angle_limit_deg, "limits.universal_angle_limit_deg", 0.0, 90.0, "deg")
    _in_range(s.limits.spherical_angle_limit_deg, "limits.spherical_angle_limit_deg", 0.0, 90.0, "deg")
    c = _finite(s.limits.max_jacobian_condition, "limits.max_jacobian_condition")
    if c <= 1.0:
        raise ScenarioError(f"limits.max_jacobian_condition = {c:g} must be > 1 (allowed range (1, inf))")
    _vector(s.gravity_m_s2, "gravity_m_s2", 3)

    geometry = _geometry_unchecked(s)
    rep = kin.check_workspace(geometry, geometry.home_pose)
    if not rep.feasible[0]:
        raise ScenarioError(
            f"home_height_m = {s.home_height_m:g} m: the initial position is outside the workspace "
            f"({rep.describe(0)})"
        )
