"""Static equilibrium of the bushing plant (antenna_drake.analysis.equilibrium)."""

import dataclasses

import numpy as np
import pytest

from antenna_drake.analysis import equilibrium as eqm
from antenna_drake.config.scenario import ModelConfig, load_scenario
from antenna_drake.kinematics import WorkspaceError, jacobian
from antenna_drake.plant import build_plant


def light_legs(s, mass_kg=1e-4):
    link = dict(mass_kg=mass_kg, inertia_kg_m2=[1e-7, 1e-7, 1e-7, 0.0, 0.0, 0.0])
    return dataclasses.replace(s, lower_link=dataclasses.replace(s.lower_link, **link),
                               upper_link=dataclasses.replace(s.upper_link, **link), model=ModelConfig(sdf_url=""))


@pytest.fixture(scope="module")
def plant_10t():
    ap = build_plant(load_scenario("paper_10t"))
    return ap, ap.plant.CreateDefaultContext()


def pose(s, roll_deg=0.0, pitch_deg=0.0):
    X = s.home_pose.copy()
    X[3:5] = np.radians([roll_deg, pitch_deg])
    return X


@pytest.mark.parametrize("roll_deg, pitch_deg", [(0.0, 0.0), (20.0, 0.0), (-10.0, 15.0)])
def test_equilibrium_state_derivative_vanishes(plant_10t, roll_deg, pitch_deg):
    ap, ctx = plant_10t
    p = ap.plant
    eq = eqm.solve_equilibrium(ap, ctx, pose(ap.scenario, roll_deg, pitch_deg))
    assert eq.residual_force < 1e-3
    # Independent check: Drake's own time derivatives with the forces applied.
    p.get_actuation_input_port().FixValue(ctx, np.zeros(6))
    tau = np.zeros(p.num_velocities())
    tau[ap.leg_v_index] = eq.actuator_forces_n
    p.get_applied_generalized_force_input_port().FixValue(ctx, tau)
    xdot = p.EvalTimeDerivatives(ctx).CopyToVector()
    assert np.max(np.abs(xdot)) < 1e-5
    np.testing.assert_allclose(ap.platform_pose(ctx), pose(ap.scenario, roll_deg, pitch_deg), atol=1e-15)
    # The bushings deflect (they carry the joint reactions), but by less than 10 um.
    s = np.array([np.linalg.norm(d) for d in eq.bushing_deflections_m])
    assert 0 < s.max() < 1e-5


def test_light_legs_static_balance_closed_form():
    """Massless legs: J^T f equals minus the weight wrench of platform + payload about C."""
    s = light_legs(load_scenario("paper_10t"))
    ap = build_plant(s)
    ctx = ap.plant.CreateDefaultContext()
    X = pose(s, 20.0, 0.0)
    eq = eqm.solve_equilibrium(ap, ctx, X)
    g = np.array(s.gravity_m_s2)
    m_p, m_l = s.platform.mass_kg, s.payload.mass_kg
    from antenna_drake.kinematics import rpy_to_rotation

    r = rpy_to_rotation(X[3:]) @ np.array(s.payload.com_m)
    W = np.concatenate([(m_p + m_l) * g, np.cross(r, m_l * g)])
    J = jacobian(s.geometry(), X)
    np.testing.assert_allclose(J.T @ eq.leg_forces_n, -W, rtol=0, atol=1e-6 * np.abs(W).max())
    # Each bushing carries its leg's axial force: deflection = |f| / k_bushing.
    d = np.linalg.norm(eq.bushing_deflections_m, axis=1)
    np.testing.assert_allclose(d, np.abs(eq.leg_forces_n) / s.bushing.force_stiffness_n_per_m, rtol=1e-3)


def test_rigid_loop_leg_forces_match_bushing_equilibrium(plant_10t):
    ap, ctx = plant_10t
    X = pose(ap.scenario, 10.0, -5.0)
    ap.set_pose(ctx, X)
    f_rigid = eqm.rigid_loop_leg_forces(ap, ctx)
    eq = eqm.solve_equilibrium(ap, ctx, X)
    np.testing.assert_allclose(eq.leg_forces_n, f_rigid, rtol=1e-5, atol=1e-3)


def test_null_space_annihilates_closure_jacobian(plant_10t):
    ap, ctx = plant_10t
    ap.set_pose(ctx, pose(ap.scenario, 15.0, 5.0))
    G = eqm.closure_jacobian(ap, ctx)
    N = eqm.closure_null_space(ap, ctx, G=G)
    assert np.max(np.abs(G @ N)) < 1e-12
    # Its prismatic rows are the leg Jacobian (ldot = J V).
    J = jacobian(ap.geometry, pose(ap.scenario, 15.0, 5.0))
    np.testing.assert_allclose(N[ap.leg_v_index], J, atol=1e-12)


def test_bad_inputs_named(plant_10t):
    ap, ctx = plant_10t
    with pytest.raises(WorkspaceError):
        eqm.solve_equilibrium(ap, ctx, pose(ap.scenario, 60.0))
    with pytest.raises(ValueError, match="tolerance_force_n"):
        eqm.solve_equilibrium(ap, ctx, ap.geometry.home_pose, tolerance_force_n=-1.0)
    with pytest.raises(ValueError, match="pose X"):
        eqm.solve_equilibrium(ap, ctx, [0.0, 1.0])
