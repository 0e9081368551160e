"""Hypothesis strategies: random but valid 6-UPS geometries and poses near home."""

import dataclasses

import numpy as np
from hypothesis import strategies as st

from antenna_drake import kinematics as kin
from antenna_drake.config.scenario import Scenario, layout_joint_positions


@st.composite
def scenarios(draw, payload: bool = False):
    """A scenario with a random symmetric-pair layout and a stroke around its home length."""
    base = Scenario()
    layout = dataclasses.replace(
        base.layout,
        base_radius_m=draw(st.floats(0.5, 1.2)),
        platform_radius_m=draw(st.floats(0.3, 0.9)),
        base_pair_separation_deg=draw(st.floats(8.0, 50.0)),
        platform_pair_separation_deg=draw(st.floats(8.0, 50.0)),
        base_pair_center_deg=draw(st.floats(-30.0, 30.0)),
        platform_pair_center_deg=draw(st.floats(40.0, 80.0)),
        platform_joint_z_m=draw(st.floats(-0.2, 0.1)),
    )
    home = draw(st.floats(0.8, 1.6))
    p_WA, p_PB = layout_joint_positions(layout)
    l0 = np.linalg.norm(p_PB + [0, 0, home] - p_WA, axis=1)
    s = dataclasses.replace(
        base,
        name="random",
        layout=layout,
        home_height_m=home,
        legs=dataclasses.replace(base.legs, length_min_m=0.5 * float(l0.min()), length_max_m=1.6 * float(l0.max()),
                                 stiffness_n_per_m=draw(st.floats(1e6, 1e8))),
        limits=dataclasses.replace(base.limits, universal_angle_limit_deg=80.0, spherical_angle_limit_deg=80.0,
                                   max_jacobian_condition=1e3),
        model=dataclasses.replace(base.model, sdf_url=""),
    )
    if payload:
        m = draw(st.one_of(st.just(0.0), st.floats(1.0, 3000.0)))
        s = dataclasses.replace(s, payload=dataclasses.replace(
            s.payload, mass_kg=m, inertia_kg_m2=[0.3 * m + 1e-9, 0.3 * m + 1e-9, 0.4 * m + 1e-9, 0, 0, 0] if m > 0 else [0.0] * 6,
            com_m=[draw(st.floats(-0.05, 0.05)), draw(st.floats(-0.05, 0.05)), draw(st.floats(0.0, 0.6))]))
    return s


def feasible_or_none(geometry: kin.Geometry, X: np.ndarray):
    return X if kin.check_workspace(geometry, X).feasible[0] else None


@st.composite
def poses_near_home(draw, geometry: kin.Geometry, max_angle_deg: float = 10.0, max_translation_m: float = 0.05):
    d = np.array([draw(st.floats(-max_translation_m, max_translation_m)) for _ in range(3)]
                 + [np.radians(draw(st.floats(-max_angle_deg, max_angle_deg))) for _ in range(3)])
    return geometry.home_pose + d
