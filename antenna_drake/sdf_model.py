"""SDFormat model of the 6-UPS mechanism, generated from a scenario.

The model (``sdf/antenna_6ups.sdf`` for the default scenario) contains:

* ``platform``: the moving platform with the reflector, a free body whose
  frame P has its origin at the platform centre C; frames ``B1`` ... ``B6`` at
  the platform joints, oriented like the leg at the initial position.
* per leg i: ``lower_link_i`` (frame at A_i, z along the leg), joined to the
  world by the universal joint ``universal_i`` (first axis x, fixed in the
  base; second axis y, in the link), and ``upper_link_i`` (frame at B_i)
  joined to it by the actuated prismatic joint ``leg_i`` along z. The
  prismatic coordinate is the leg's extension from its initial length.
* six ``drake:linear_bushing_rpy`` elements between ``B_i`` and
  ``upper_link_i`` with zero torque stiffness and damping: spherical joints
  with a stiff translational compliance that closes each kinematic loop.

Springs on the legs (``PrismaticSpring``), the payload, and the platform's
roll-pitch-yaw floating joint are added in Python by
:mod:`antenna_drake.plant`, since SDFormat cannot express them.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config.scenario import Scenario, layout_joint_positions
from antenna_drake.outputs.files import atomic_write_text

PACKAGE_NAME = "antenna_drake"
DEFAULT_SDF_FILENAME = "antenna_6ups.sdf"
DEFAULT_SDF_URL = f"package://{PACKAGE_NAME}/{DEFAULT_SDF_FILENAME}"
SERIES_ELASTIC_SDF_FILENAME = "antenna_6ups_series_elastic.sdf"
SERIES_ELASTIC_SDF_URL = f"package://{PACKAGE_NAME}/{SERIES_ELASTIC_SDF_FILENAME}"
MODEL_NAME = "antenna_6ups"
REFLECTOR_RADIUS_M = 0.9  # 1.8 m aperture, visual only


def sdf_package_dir() -> Path:
    """Folder holding ``package.xml`` and the shipped ``.sdf`` models.

    In a checkout this is the top-level ``sdf/``; in an installed wheel it is
    the package ``antenna_drake.sdf`` (pyproject maps one onto the other).
    """
    try:
        return Path(str(resources.files("antenna_drake.sdf")))
    except ModuleNotFoundError:  # running from a checkout without installing
        return Path(__file__).resolve().parent.parent / "sdf"


def default_sdf_path() -> Path:
    return sdf_package_dir() / DEFAULT_SDF_FILENAME


def matches_default_sdf(scenario: Scenario) -> bool:
    """True when the committed ``sdf/antenna_6ups.sdf`` is exactly the model generated from ``scenario``."""
    return matches_committed_sdf(generate_sdf(scenario), series_elastic=False)


def matches_committed_sdf(generated: str, series_elastic: bool) -> bool:
    """True when the committed model file (series-elastic or not) equals ``generated`` (header comments aside)."""
    try:
        committed = (default_series_elastic_sdf_path() if series_elastic else default_sdf_path()).read_text()
    except OSError:
        return False
    return _body(committed) == _body(generated)


def _body(text: str) -> str:
    """The model without its header comment (which names the scenario it was generated from)."""
    i = text.find("<sdf ")
    return text[i:] if i >= 0 else text


def _f(x: float) -> str:
    v = float(x)
    if abs(v) < 5e-13:
        v = 0.0
    return f"{v:.12g}"


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def _pose(p, rpy=(0.0, 0.0, 0.0)) -> str:
    return f"{_vec(p)} {_vec(rpy)}"


def _inertial(mass: float, inertia: list[float], com) -> str:
    Ixx, Iyy, Izz, Ixy, Ixz, Iyz = inertia
    return (
        f"      <inertial>\n"
        f"        <pose>{_pose(com)}</pose>\n"
        f"        <mass>{_f(mass)}</mass>\n"
        f"        <inertia><ixx>{_f(Ixx)}</ixx><ixy>{_f(Ixy)}</ixy><ixz>{_f(Ixz)}</ixz>"
        f"<iyy>{_f(Iyy)}</iyy><iyz>{_f(Iyz)}</iyz><izz>{_f(Izz)}</izz></inertia>\n"
        f"      </inertial>\n"
    )


def _cylinder_visual(name: str, radius: float, length: float, center_z: float, rgba: str) -> str:
    return (
        f"      <visual name=\"{name}\">\n"
        f"        <pose>0 0 {_f(center_z)} 0 0 0</pose>\n"
        f"        <geometry><cylinder><radius>{_f(radius)}</radius><length>{_f(length)}</length></cylinder></geometry>\n"
        f"        <material><diffuse>{rgba}</diffuse></material>\n"
        f"      </visual>\n"
    )


def generate_sdf(scenario: Scenario, series_elastic: bool = False) -> str:
    """SDFormat text of the mechanism of ``scenario`` at its initial position.

    ``series_elastic=False`` (``sdf/antenna_6ups.sdf``): each leg's actuated
    prismatic joint ``leg_i`` joins the lower and upper link (a force source on
    a leg whose axial spring, added in Python, rests at the home length: the
    actuators are locked). ``series_elastic=True``
    (``sdf/antenna_6ups_series_elastic.sdf``): per leg an actuated prismatic
    joint ``actuator_i`` moves the ball-screw nut ``nut_i`` along the lower
    link, with the rotor inertia reflected to the nut (``drake:rotor_inertia``,
    ``drake:gear_ratio``) and the screw's viscous friction as joint damping;
    the unactuated prismatic joint ``leg_i`` lets the upper link (the piston)
    slide on the nut; the leg's spring and damper join the nut to the
    platform's B_i (added in Python, :mod:`antenna_drake.plant`). Leg length =
    home length + ``q(actuator_i)`` + ``q(leg_i)``.
    """
    geometry = scenario.geometry()
    p_WA, p_PB = layout_joint_positions(scenario.layout)
    R_WF = kin.universal_joint_frames(geometry)
    home = geometry.home_pose
    R_WP0 = kin.rpy_to_rotation(home[3:])
    ik = kin.inverse_kinematics(geometry, home)
    l0 = ik.lengths[0]
    p_WB0 = ik.p_WB[0]
    lo, hi = scenario.legs.length_min_m, scenario.legs.length_max_m
    k_b = scenario.bushing.force_stiffness_n_per_m
    c_b = scenario.bushing.force_damping_n_s_per_m

    out = []
    out.append('<?xml version="1.0"?>\n')
    out.append(
        f"<!-- Generated by antenna_drake.sdf_model.generate_sdf from scenario "
        f"'{scenario.name.replace('--', '- -')}'.\n"
        f"     Do not edit: regenerate with `antenna-drake export-sdf`. Geometry is assumed\n"
        f"     (see README); masses and inertias are the paper's Table 1. -->\n"
    )
    out.append('<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n')
    out.append(f'  <model name="{MODEL_NAME}">\n')

    # Platform (free body; its floating joint is added in Python).
    out.append('    <link name="platform">\n')
    out.append(f"      <pose>{_pose(home[:3], home[3:])}</pose>\n")
    out.append(_inertial(scenario.platform.mass_kg, scenario.platform.inertia_kg_m2, (0, 0, 0)))
    out.append(_cylinder_visual("reflector", REFLECTOR_RADIUS_M, 0.04, 0.05, "0.85 0.85 0.9 1"))
    out.append(_cylinder_visual("platform_plate", scenario.layout.platform_radius_m * 1.1
                                if not scenario.layout.platform_joints_m else 0.5,
                                0.03, float(np.mean(p_PB[:, 2])), "0.4 0.4 0.45 1"))
    out.append("    </link>\n")
    for i in range(kin.NUM_LEGS):
        # Frame B_i on the platform, aligned with leg i's frame at the initial position.
        R_PB = R_WP0.T @ R_WF[i]
        rpy = kin.rotation_to_rpy(R_PB)
        out.append(f'    <frame name="B{i + 1}" attached_to="platform">\n')
        out.append(f'      <pose relative_to="platform">{_pose(p_PB[i], rpy)}</pose>\n')
        out.append("    </frame>\n")

    for i in range(kin.NUM_LEGS):
        n = i + 1
        rpy_F = kin.rotation_to_rpy(R_WF[i])
        lower, upper = scenario.lower_link, scenario.upper_link
        lower_len = min(lo, 0.9 * l0[i])
        out.append(f'    <link name="lower_link_{n}">\n')
        out.append(f"      <pose>{_pose(p_WA[i], rpy_F)}</pose>\n")
        out.append(_inertial(lower.mass_kg, lower.inertia_kg_m2, (0, 0, lower.com_offset_m)))
        out.append(_cylinder_visual("cylinder", 0.05, lower_len, lower_len / 2, "0.2 0.3 0.6 1"))
        out.append("    </link>\n")
        out.append(f'    <joint name="universal_{n}" type="universal">\n')
        out.append("      <parent>world</parent>\n")
        out.append(f"      <child>lower_link_{n}</child>\n")
        out.append("      <axis><xyz>1 0 0</xyz><limit><effort>0</effort></limit></axis>\n")
        out.append("      <axis2><xyz>0 1 0</xyz><limit><effort>0</effort></limit></axis2>\n")
        out.append("    </joint>\n")
        rod_len = max(l0[i] - lo * 0.5, 0.1)
        out.append(f'    <link name="upper_link_{n}">\n')
        out.append(f"      <pose>{_pose(p_WB0[i], rpy_F)}</pose>\n")
        out.append(_inertial(upper.mass_kg, upper.inertia_kg_m2, (0, 0, -upper.com_offset_m)))
        out.append(_cylinder_visual("rod", 0.03, rod_len, -rod_len / 2, "0.7 0.7 0.7 1"))
        out.append("    </link>\n")
        if series_elastic:
            out.append(_series_elastic_drive(scenario, n, p_WA[i], rpy_F, lower_len, lo - l0[i], hi - l0[i]))
            parent, effort = f"nut_{n}", 0.0
        else:
            parent, effort = f"lower_link_{n}", scenario.legs.force_limit_n
        out.append(f'    <joint name="leg_{n}" type="prismatic">\n')
        out.append(f"      <parent>{parent}</parent>\n")
        out.append(f"      <child>upper_link_{n}</child>\n")
        limits = "" if series_elastic else f"<lower>{_f(lo - l0[i])}</lower><upper>{_f(hi - l0[i])}</upper>"
        out.append(f"      <axis><xyz>0 0 1</xyz><limit>{limits}<effort>{_f(effort)}</effort></limit></axis>\n")
        out.append("    </joint>\n")

    for i in range(kin.NUM_LEGS):
        n = i + 1
        out.append("    <drake:linear_bushing_rpy>\n")
        out.append(f"      <drake:bushing_frameA>B{n}</drake:bushing_frameA>\n")
        out.append(f"      <drake:bushing_frameC>upper_link_{n}</drake:bushing_frameC>\n")
        out.append("      <drake:bushing_torque_stiffness>0 0 0</drake:bushing_torque_stiffness>\n")
        out.append("      <drake:bushing_torque_damping>0 0 0</drake:bushing_torque_damping>\n")
        out.append(f"      <drake:bushing_force_stiffness>{_vec([k_b] * 3)}</drake:bushing_force_stiffness>\n")
        out.append(f"      <drake:bushing_force_damping>{_vec([c_b] * 3)}</drake:bushing_force_damping>\n")
        out.append("    </drake:linear_bushing_rpy>\n")
    out.append("  </model>\n")
    out.append("</sdf>\n")
    return "".join(out)


def _series_elastic_drive(scenario: Scenario, n: int, p_WA, rpy_F, lower_len: float, lo: float, hi: float) -> str:
    """The nut link of leg ``n`` and the actuated joint ``actuator_n`` that drives it along the lower link."""
    a = scenario.actuator
    m = max(a.nut_mass_kg, 1e-6)
    r = 0.04  # nut radius for its (small) inertia, m; visual only otherwise
    I_axial, I_trans = 0.5 * m * r * r, 0.25 * m * r * r
    return (
        f'    <link name="nut_{n}">\n'
        f"      <pose>{_pose(p_WA, rpy_F)}</pose>\n"
        + _inertial(m, [I_trans, I_trans, I_axial, 0.0, 0.0, 0.0], (0, 0, lower_len))
        + f"    </link>\n"
        f'    <joint name="actuator_{n}" type="prismatic">\n'
        f"      <parent>lower_link_{n}</parent>\n"
        f"      <child>nut_{n}</child>\n"
        f"      <axis><xyz>0 0 1</xyz><limit><lower>{_f(lo)}</lower><upper>{_f(hi)}</upper>"
        f"<effort>{_f(scenario.legs.force_limit_n)}</effort></limit>"
        f"<dynamics><damping>{_f(a.viscous_friction_n_s_per_m)}</damping></dynamics></axis>\n"
        f"      <drake:rotor_inertia>{_f(a.rotor_inertia_kg_m2)}</drake:rotor_inertia>\n"
        f"      <drake:gear_ratio>{_f(a.transmission_rad_per_m)}</drake:gear_ratio>\n"
        f"    </joint>\n"
    )


def default_series_elastic_sdf_path() -> Path:
    return sdf_package_dir() / SERIES_ELASTIC_SDF_FILENAME


def matches_default_series_elastic_sdf(scenario: Scenario) -> bool:
    """True when ``sdf/antenna_6ups_series_elastic.sdf`` is the series-elastic model of ``scenario``."""
    return matches_committed_sdf(generate_sdf(scenario, series_elastic=True), series_elastic=True)


def write_sdf(scenario: Scenario, path: str | Path, series_elastic: bool = False) -> Path:
    """Write the scenario's model to ``path`` atomically; returns the path."""
    path = Path(path)
    atomic_write_text(path, generate_sdf(scenario, series_elastic))
    return path
