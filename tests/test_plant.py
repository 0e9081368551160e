"""The Drake plant assembled at workspace poses: loops closed, lengths equal inverse kinematics."""

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake.config.scenario import load_scenario
from antenna_drake.plant import build_plant


@pytest.fixture(scope="module")
def ap():
    return build_plant(load_scenario("paper_10t"))


def test_assembly_at_random_poses(ap, rng):
    """>= 50 seeded workspace poses: bushings undeflected, Drake leg lengths equal IK."""
    plant = ap.plant
    ctx = plant.CreateDefaultContext()
    X = kin.sample_workspace_poses(ap.geometry, 60, rng)
    worst_deflection = worst_length = worst_drake_length = 0.0
    for x in X:
        ap.set_pose(ctx, x)
        worst_deflection = max(worst_deflection, np.max(np.linalg.norm(ap.bushing_deflections(ctx), axis=1)))
        l_ik = kin.leg_lengths(ap.geometry, x)
        worst_length = max(worst_length, np.max(np.abs(ap.leg_lengths(ctx) - l_ik)))
        # Independently from Drake's forward kinematics: |p_WB - p_WA| of the bodies.
        for i in range(6):
            lower = plant.GetBodyByName(f"lower_link_{i + 1}")
            B = plant.GetFrameByName(f"B{i + 1}")
            d = np.linalg.norm(B.CalcPoseInWorld(ctx).translation() - lower.EvalPoseInWorld(ctx).translation())
            worst_drake_length = max(worst_drake_length, abs(d - l_ik[i]))
        np.testing.assert_allclose(ap.platform_pose(ctx), x, atol=0)
    assert worst_deflection < 1e-9
    assert worst_length < 1e-12
    assert worst_drake_length < 1e-12


def test_assembled_velocities_close_the_loops(ap, rng):
    plant = ap.plant
    ctx = plant.CreateDefaultContext()
    for x in kin.sample_workspace_poses(ap.geometry, 10, rng):
        V = rng.normal(size=6)
        ap.set_pose(ctx, x, V)
        for b in ap.bushings:
            v_rel = b.frameC().CalcSpatialVelocityInWorld(ctx).translational() - \
                b.frameA().CalcSpatialVelocityInWorld(ctx).translational()
            assert np.linalg.norm(v_rel) < 1e-10 * (1 + np.linalg.norm(V))
        np.testing.assert_allclose(ap.platform_twist(ctx), V, atol=0)
        # Platform spatial velocity from Drake equals the twist (v at C, w).
        V_WP = ap.platform_body.EvalSpatialVelocityInWorld(ctx)
        np.testing.assert_allclose(np.r_[V_WP.translational(), V_WP.rotational()], V, atol=1e-12)


def test_pose_outside_workspace_rejected(ap):
    ctx = ap.plant.CreateDefaultContext()
    X = ap.geometry.home_pose.copy()
    X[3] = np.radians(50)
    with pytest.raises(kin.WorkspaceError, match=r"roll, pitch, yaw\] = \[50.0, 0.0, 0.0\] deg is outside the workspace"):
        ap.set_pose(ctx, X)


def test_static_hold_force_equals_weight(ap):
    """At rest at home the gravity generalized force on the platform is the total weight."""
    plant = ap.plant
    ctx = plant.CreateDefaultContext()
    ap.set_pose(ctx, ap.geometry.home_pose)
    tau_g = plant.CalcGravityGeneralizedForces(ctx)
    s = ap.scenario
    m_platform = s.platform.mass_kg + s.payload.mass_kg
    assert tau_g[ap.platform_v_index[2]] == pytest.approx(-9.81 * m_platform, rel=1e-12)


def test_no_springs_option():
    ap = build_plant(load_scenario("paper_k1"), leg_springs=False)
    assert ap.leg_springs == [] and ap.plant.time_step() == 0.0


def test_scenario_gravity_is_used():
    import dataclasses

    s = load_scenario("paper_k1")
    moon = dataclasses.replace(s, gravity_m_s2=[0.0, 0.0, -1.62])
    ap = build_plant(moon)
    ctx = ap.plant.CreateDefaultContext()
    ap.set_pose(ctx, ap.geometry.home_pose)
    tau_g = ap.plant.CalcGravityGeneralizedForces(ctx)
    assert tau_g[ap.platform_v_index[2]] == pytest.approx(-1.62 * s.platform.mass_kg, rel=1e-12)
