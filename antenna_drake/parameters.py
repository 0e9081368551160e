"""The one registry of named parameters: what sweeps vary, calibration fits and studies scale.

Every parameter has a name with its unit, an allowed range, a meaning, and
either a getter and setter on a :class:`~antenna_drake.config.scenario.Scenario`
(``kind="scenario"``) or an offset of the platform pose from the home pose
(``kind="pose"``, applied by :func:`sample_poses`). ``sweep --help``,
``calibrate --help`` and ``predict`` list this same registry, and
``--model-scale`` is the parameter ``mass_scale``.

Different meanings have different names: ``payload_mass_kg`` keeps the
payload's shape (its inertia scales with the mass, the radii of gyration stay),
``payload_mass_fixed_inertia_kg`` changes the mass alone.

Errors are :class:`ParameterError` (a :class:`~antenna_drake.config.validation.ConfigError`)
and name the parameter, never a command-line flag.

Examples
--------
>>> from antenna_drake.config.scenario import load_scenario
>>> s = apply_parameters(load_scenario("paper_10t"), {"payload_mass_kg": 5000.0})
>>> round(s.payload.inertia_kg_m2[0], 3)
1354.167
>>> s = apply_parameters(load_scenario("paper_10t"), {"payload_mass_fixed_inertia_kg": 5000.0})
>>> round(s.payload.inertia_kg_m2[0], 3)
2708.333
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from antenna_drake.config.scenario import validate_scenario
from antenna_drake.config.validation import ConfigError, range_text

_rp = dataclasses.replace


class ParameterError(ConfigError):
    """An unknown parameter or a value outside its range; the message names the parameter."""


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One named quantity.

    Attributes
    ----------
    name : the name, ending in its unit.
    kind : ``"pose"`` (offset of the platform pose from home) or ``"scenario"``.
    lo, hi, lo_open : the allowed range (``hi`` closed).
    meaning : one line for help texts.
    get : ``get(scenario) -> float`` (scenario parameters).
    set : ``set(scenario, value) -> scenario`` (not validated; see :func:`apply_parameters`).
    pose_index : index into ``X = [x, y, z, roll, pitch, yaw]`` (pose parameters).
    """

    name: str
    kind: str
    lo: float
    hi: float
    lo_open: bool
    meaning: str
    get: Callable | None = None
    set: Callable | None = None
    pose_index: int = -1

    def range_text(self) -> str:
        return range_text(self.lo, self.hi, self.lo_open, False)

    def contains(self, v: float) -> bool:
        return math.isfinite(v) and (v > self.lo if self.lo_open else v >= self.lo) and v <= self.hi

    def check(self, v) -> float:
        """``v`` as a float inside the range, else ParameterError naming the parameter."""
        try:
            x = float(v)
        except (TypeError, ValueError, OverflowError):
            raise ParameterError(f"parameter {self.name} = {v!r} is not a number") from None
        if not self.contains(x):
            raise ParameterError(f"parameter {self.name} = {x:g} is outside the allowed range "
                                 f"{self.range_text()} ({self.meaning})")
        return x


# ----------------------------------------------------------------------
# Setters (one line each where possible)
# ----------------------------------------------------------------------
def _set_layout(key):
    def f(s, v):
        if key.startswith("base") and s.layout.base_joints_m or key.startswith("platform") and s.layout.platform_joints_m:
            raise ParameterError(f"parameter {key}: the scenario gives explicit joint coordinates "
                                 f"(layout.base_joints_m / layout.platform_joints_m); the circle parameters do not apply")
        return _rp(s, layout=_rp(s.layout, **{key: v}))
    return f


def _payload_mass_scaled(s, m):
    pl = s.payload
    if pl.mass_kg > 0:
        r = m / pl.mass_kg
        return _rp(s, payload=_rp(pl, mass_kg=m, inertia_kg_m2=[x * r for x in pl.inertia_kg_m2]))
    return _rp(s, payload=_rp(pl, mass_kg=m, inertia_kg_m2=[0.0] * 6))  # a point mass


def _payload_inertia(indices):
    def f(s, v):
        inertia = list(s.payload.inertia_kg_m2)
        for i in indices:
            inertia[i] = v
        return _rp(s, payload=_rp(s.payload, inertia_kg_m2=inertia))
    return f


def _payload_com(i):
    def f(s, v):
        com = list(s.payload.com_m)
        com[i] = v
        return _rp(s, payload=_rp(s.payload, com_m=com))
    return f


def scale_body_masses(s, scale: float):
    """``s`` with platform and payload mass and inertia multiplied by ``scale`` (a controller's model error)."""
    return _rp(s, platform=_rp(s.platform, mass_kg=s.platform.mass_kg * scale,
                               inertia_kg_m2=[x * scale for x in s.platform.inertia_kg_m2]),
               payload=_rp(s.payload, mass_kg=s.payload.mass_kg * scale,
                           inertia_kg_m2=[x * scale for x in s.payload.inertia_kg_m2]))


def _p(name, kind, lo, hi, lo_open, meaning, get=None, set=None, pose_index=-1):
    return Parameter(name, kind, float(lo), float(hi), lo_open, meaning, get, set, pose_index)


_POSE = [
    _p("x_offset_m", "pose", -0.5, 0.5, False, "platform centre x offset from home, m", pose_index=0),
    _p("y_offset_m", "pose", -0.5, 0.5, False, "platform centre y offset from home, m", pose_index=1),
    _p("z_offset_m", "pose", -0.5, 0.5, False, "platform centre z offset from home, m", pose_index=2),
    _p("roll_deg", "pose", -80, 80, False, "roll about world x (Eq. 22), deg", pose_index=3),
    _p("pitch_deg", "pose", -80, 80, False, "pitch about world y (Eq. 22), deg", pose_index=4),
    _p("yaw_deg", "pose", -90, 90, False, "yaw about world z (Eq. 22), deg", pose_index=5),
]

_SCENARIO = [
    _p("leg_stiffness_n_per_m", "scenario", 0, 1e12, True, "axial stiffness of each leg, N/m",
       lambda s: s.legs.stiffness_n_per_m, lambda s, v: _rp(s, legs=_rp(s.legs, stiffness_n_per_m=v))),
    _p("leg_damping_n_s_per_m", "scenario", 0, 1e9, False, "axial viscous damping of each leg, N s/m",
       lambda s: s.legs.damping_n_s_per_m, lambda s, v: _rp(s, legs=_rp(s.legs, damping_n_s_per_m=v))),
    _p("leg_force_limit_n", "scenario", 0, 1e9, True, "actuator force limit, N",
       lambda s: s.legs.force_limit_n, lambda s, v: _rp(s, legs=_rp(s.legs, force_limit_n=v))),
    _p("payload_mass_kg", "scenario", 0, 1e5, False,
       "payload mass, kg, same shape: the inertia scales with the mass (from no payload: a point mass)",
       lambda s: s.payload.mass_kg, _payload_mass_scaled),
    _p("payload_mass_fixed_inertia_kg", "scenario", 0, 1e5, False, "payload mass, kg, inertia unchanged",
       lambda s: s.payload.mass_kg, lambda s, v: _rp(s, payload=_rp(s.payload, mass_kg=v))),
    _p("payload_com_z_m", "scenario", -5, 5, False, "payload centre of mass height above C (platform frame z), m",
       lambda s: s.payload.com_m[2], _payload_com(2)),
    _p("payload_com_x_m", "scenario", -5, 5, False, "payload centre of mass x in the platform frame, m",
       lambda s: s.payload.com_m[0], _payload_com(0)),
    _p("payload_com_y_m", "scenario", -5, 5, False, "payload centre of mass y in the platform frame, m",
       lambda s: s.payload.com_m[1], _payload_com(1)),
    _p("payload_transverse_inertia_kg_m2", "scenario", 0, 1e7, False,
       "payload Ixx = Iyy about its centre of mass, kg m^2",
       lambda s: 0.5 * (s.payload.inertia_kg_m2[0] + s.payload.inertia_kg_m2[1]), _payload_inertia((0, 1))),
    _p("payload_ixx_kg_m2", "scenario", 0, 1e7, False, "payload Ixx about its centre of mass, kg m^2",
       lambda s: s.payload.inertia_kg_m2[0], _payload_inertia((0,))),
    _p("payload_iyy_kg_m2", "scenario", 0, 1e7, False, "payload Iyy about its centre of mass, kg m^2",
       lambda s: s.payload.inertia_kg_m2[1], _payload_inertia((1,))),
    _p("payload_izz_kg_m2", "scenario", 0, 1e7, False, "payload Izz about its centre of mass, kg m^2",
       lambda s: s.payload.inertia_kg_m2[2], _payload_inertia((2,))),
    _p("base_radius_m", "scenario", 0, 10, True, "radius of the base joint circle, m",
       lambda s: s.layout.base_radius_m, _set_layout("base_radius_m")),
    _p("platform_radius_m", "scenario", 0, 10, True, "radius of the platform joint circle, m",
       lambda s: s.layout.platform_radius_m, _set_layout("platform_radius_m")),
    _p("base_pair_separation_deg", "scenario", 0, 119, True, "angle between the two joints of a base pair, deg",
       lambda s: s.layout.base_pair_separation_deg, _set_layout("base_pair_separation_deg")),
    _p("platform_pair_separation_deg", "scenario", 0, 119, True,
       "angle between the two joints of a platform pair, deg",
       lambda s: s.layout.platform_pair_separation_deg, _set_layout("platform_pair_separation_deg")),
    _p("platform_joint_z_m", "scenario", -2, 2, False, "height of the platform joints in P, m",
       lambda s: s.layout.platform_joint_z_m, _set_layout("platform_joint_z_m")),
    _p("home_height_m", "scenario", 0, 10, True, "height of C above the base at home, m",
       lambda s: s.home_height_m, lambda s, v: _rp(s, home_height_m=v)),
    _p("lower_link_com_offset_m", "scenario", 0, 10, False, "lower link centre of mass from A_i (c_i1), m",
       lambda s: s.lower_link.com_offset_m, lambda s, v: _rp(s, lower_link=_rp(s.lower_link, com_offset_m=v))),
    _p("upper_link_com_offset_m", "scenario", 0, 10, False, "upper link centre of mass from B_i (c_i2), m",
       lambda s: s.upper_link.com_offset_m, lambda s, v: _rp(s, upper_link=_rp(s.upper_link, com_offset_m=v))),
    _p("bushing_stiffness_n_per_m", "scenario", 0, 1e14, True, "closure bushing force stiffness, N/m",
       lambda s: s.bushing.force_stiffness_n_per_m,
       lambda s, v: _rp(s, bushing=_rp(s.bushing, force_stiffness_n_per_m=v))),
    _p("actuator_rotor_inertia_kg_m2", "scenario", 0, 1e3, True,
       "motor rotor, brake and screw inertia at the motor shaft, kg m^2",
       lambda s: s.actuator.rotor_inertia_kg_m2,
       lambda s, v: _rp(s, actuator=_rp(s.actuator, rotor_inertia_kg_m2=v))),
    _p("mass_scale", "scenario", 0, 100, True,
       "platform and payload mass and inertia multiplied by this factor (relative: get gives 1), 1",
       lambda s: 1.0, scale_body_masses),
]

#: Every parameter by name.
PARAMETERS: dict[str, Parameter] = {p.name: p for p in _POSE + _SCENARIO}

#: Order of the pose offsets in X.
POSE_PARAMETERS = tuple(p.name for p in _POSE)


def require_parameter(name: str) -> Parameter:
    """The parameter ``name``; ParameterError with the nearest known name otherwise."""
    if name not in PARAMETERS:
        close = difflib.get_close_matches(str(name), list(PARAMETERS), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ParameterError(f"unknown parameter '{name}'{hint} (known parameters: {', '.join(PARAMETERS)})")
    return PARAMETERS[name]


def scenario_parameters() -> dict[str, Parameter]:
    return {k: p for k, p in PARAMETERS.items() if p.kind == "scenario"}


def get_parameter(scenario, name: str) -> float:
    """The current value of scenario parameter ``name``."""
    p = require_parameter(name)
    if p.get is None:
        raise ParameterError(f"parameter {name} is a pose offset; it has no value in a scenario")
    return float(p.get(scenario))


def apply_parameters(scenario, values: Mapping[str, float]):
    """A validated copy of ``scenario`` with the scenario parameters in ``values`` set.

    Pose parameters in ``values`` are ignored here (see :func:`sample_poses`).
    Parameters are applied in registry order (so ``payload_mass_kg`` scales the
    inertia before an explicit inertia parameter sets it). Raises
    :class:`ParameterError` or :class:`~antenna_drake.config.scenario.ScenarioError`
    naming the field.
    """
    vals = {}
    for name, v in values.items():
        p = require_parameter(name)
        if p.kind == "scenario":
            vals[name] = p.check(v)
    if not vals:
        return scenario
    s = scenario
    for name, p in PARAMETERS.items():
        if name in vals and p.set is not None:
            s = p.set(s, vals[name])
    validate_scenario(s)
    return s


def sample_poses(scenario, names: Sequence[str], rows) -> np.ndarray:
    """Poses X (n, 6) [m, rad]: the scenario's home pose plus the pose parameters of ``rows`` (n, P)."""
    rows = np.atleast_2d(np.asarray(rows, float))
    X = np.tile(scenario.home_pose, (rows.shape[0], 1))
    for j, name in enumerate(names):
        p = require_parameter(name)
        if p.kind != "pose":
            continue
        X[:, p.pose_index] += np.radians(rows[:, j]) if name.endswith("_deg") else rows[:, j]
    return X


def help_table(kind: str | None = None) -> str:
    """One line per parameter (name, range, meaning) for ``--help`` texts."""
    rows = [p for p in PARAMETERS.values() if kind is None or p.kind == kind]
    w = max(len(p.name) for p in rows)
    return "\n".join(f"  {p.name:<{w}}  {p.range_text():<18} {p.meaning}" for p in rows)
