"""Closed-form Newton-Euler model against Drake, energy, virtual work and statics."""

import dataclasses

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.scenario import PayloadParams, load_scenario
from antenna_drake.drake_dynamics import DrakeInverseDynamics


def _offset_payload_scenario():
    """10 t load with an off-axis centre of mass and products of inertia (exercises the COM offset)."""
    s = load_scenario("paper_10t")
    pl = PayloadParams(10000.0, [2708.3, 2500.0, 3750.0, 120.0, -80.0, 60.0], [0.08, -0.05, 0.5])
    return dataclasses.replace(s, payload=pl)


def _random_states(geometry, n, rng, wrench):
    X = kin.sample_workspace_poses(geometry, n, rng)
    V = np.c_[rng.normal(0, 0.2, (n, 3)), rng.normal(0, 0.6, (n, 3))]
    A = np.c_[rng.normal(0, 1.0, (n, 3)), rng.normal(0, 3.0, (n, 3))]
    W = np.c_[rng.normal(0, 2000, (n, 3)), rng.normal(0, 1000, (n, 3))] if wrench else None
    return X, V, A, W


CASES = {
    "no_payload": lambda: load_scenario("paper_k1"),
    "paper_10t": lambda: load_scenario("paper_10t"),
    "offset_payload": _offset_payload_scenario,
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_actuator_forces_match_drake(case, rng):
    """40 seeded states per case (120 in all; half with a disturbance wrench): rel. error < 1e-6.

    Real Table 1 link inertias (axial 0.0028 / 0.0014 kg m^2). The closure
    forces Drake solves for must equal minus the closed-form joint forces f_B.
    """
    s = CASES[case]()
    cf = ClosedFormModel(s)
    dk = DrakeInverseDynamics(s)
    assert cf.I_links_L[2, 2] == pytest.approx(0.0028 + 0.0014)
    for wrench in (False, True):
        X, V, A, W = _random_states(cf.geometry, 20, rng, wrench)
        ref = dk.solve(X, V, A, W)
        assert ref.residual.max() < 1e-6
        tau = cf.actuator_forces(X, V, A, W)
        scale = np.max(np.abs(ref.tau), axis=1, keepdims=True)
        np.testing.assert_array_less(np.abs(tau - ref.tau) / scale, 1e-6)
        f_B = cf.leg_reactions(X, V, A, W).f_B
        assert np.max(np.abs(f_B + ref.closure_force_W)) < 1e-6 * scale.max()


def test_leg_axial_spin_is_not_negligible(rng):
    """Without gravity and payload (so the legs' inertia matters), dropping the legs' axial
    inertia (the spherical-spherical textbook assumption) misses Drake by far more than the
    tolerance, while the exact model agrees to rounding."""
    s = dataclasses.replace(load_scenario("paper_k1"), gravity_m_s2=[0.0, 0.0, 0.0])
    X, V, A, _ = _random_states(s.geometry(), 20, rng, False)
    V = 3.0 * V  # fast swings: the spin term grows with the square of the rates
    ref = DrakeInverseDynamics(s).solve(X, V, A).tau
    scale = np.max(np.abs(ref), axis=1, keepdims=True)
    exact = np.max(np.abs(ClosedFormModel(s).actuator_forces(X, V, A) - ref) / scale)
    no_spin = ClosedFormModel(s)
    no_spin.I_links_L = no_spin.I_links_L.copy()
    no_spin.I_links_L[2, 2] = 0.0  # what a spherical-spherical leg model assumes (not a valid body)
    dropped = np.max(np.abs(no_spin.actuator_forces(X, V, A) - ref) / scale)
    assert exact < 1e-9
    print(f"relative error: exact {exact:.2e}, without axial spin {dropped:.2e}")
    assert dropped > 1e-5  # ten times the cross-check tolerance


def test_task_space_terms_consistent_and_energy(rng):
    """M Vdot + h = J^T tau + w; M symmetric positive definite; 1/2 V^T M V = Drake's kinetic energy."""
    from antenna_drake.plant import build_plant

    s = _offset_payload_scenario()
    cf = ClosedFormModel(s)
    ap = build_plant(s, leg_springs=False)
    ctx = ap.plant.CreateDefaultContext()
    X, V, A, W = _random_states(cf.geometry, 20, rng, True)
    M, h = cf.task_space_terms(X, V)
    tau = cf.actuator_forces(X, V, A, W)
    JT = cf.jacobian_transpose(X)
    lhs = np.einsum("nij,nj->ni", M, A) + h
    rhs = np.einsum("nij,nj->ni", JT, tau) + W
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-8 * np.abs(rhs).max())
    np.testing.assert_allclose(M, M.transpose(0, 2, 1), atol=1e-9 * np.abs(M).max())
    assert np.all(np.linalg.eigvalsh(M) > 0)
    for k in range(X.shape[0]):
        ap.set_pose(ctx, X[k], V[k])
        T_drake = ap.plant.CalcKineticEnergy(ctx)
        assert 0.5 * V[k] @ M[k] @ V[k] == pytest.approx(T_drake, rel=1e-9)
    # Unbatched single-pose path equals the batch.
    M1, h1 = cf.task_space_terms(X[3], V[3])
    assert M1.shape == (6, 6) and h1.shape == (6,)
    np.testing.assert_allclose(M1, M[3], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(h1, h[3], rtol=1e-12, atol=1e-9)


def _potential_energy(s, X):
    """Gravitational potential energy (J) of platform, payload and all 12 links, from kinematics only."""
    g = np.asarray(s.gravity_m_s2)
    ik = kin.inverse_kinematics(s.geometry(), X)
    R, p_C = ik.R_WP[0], X[:3]
    m_l = s.payload.mass_kg
    U = -s.platform.mass_kg * g @ p_C - m_l * g @ (p_C + R @ np.asarray(s.payload.com_m))
    A = s.geometry().p_WA
    u, l = ik.unit[0], ik.lengths[0]
    p1 = A + s.lower_link.com_offset_m * u
    p2 = A + (l - s.upper_link.com_offset_m)[:, None] * u
    return U - s.lower_link.mass_kg * np.sum(p1 @ g) - s.upper_link.mass_kg * np.sum(p2 @ g)


def _rotvec_to_rotation(phi):
    th = np.linalg.norm(phi)
    if th == 0:
        return np.eye(3)
    K = kin.skew(phi / th)
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


@pytest.mark.parametrize("name", ["paper_k1", "paper_10t"])
def test_static_forces_by_virtual_work(name, rng):
    """At rest J^T tau equals the gradient of the total potential energy (platform, payload
    AND legs) along the twist directions (central differences, independent of the model)."""
    s = load_scenario(name)
    cf = ClosedFormModel(s)
    zero = np.zeros(6)
    eps = 1e-6
    for X in kin.sample_workspace_poses(cf.geometry, 5, rng):
        tau = cf.actuator_forces(X, zero, zero)
        grad = np.zeros(6)
        R = kin.rpy_to_rotation(X[3:])
        for j in range(6):
            Xp, Xm = X.copy(), X.copy()
            if j < 3:
                Xp[j] += eps
                Xm[j] -= eps
            else:
                e = np.zeros(3)
                e[j - 3] = eps
                Xp[3:] = kin.rotation_to_rpy(_rotvec_to_rotation(e) @ R)
                Xm[3:] = kin.rotation_to_rpy(_rotvec_to_rotation(-e) @ R)
            grad[j] = (_potential_energy(s, Xp) - _potential_energy(s, Xm)) / (2 * eps)
        JT = cf.jacobian_transpose(X)
        np.testing.assert_allclose(JT @ tau, grad, rtol=0, atol=1e-6 * np.abs(grad).max())


def test_static_weight_sharing():
    """At rest at home, what is asserted exactly:

    * with (nearly) massless legs, tau = J^-T [-m g; -r x m g] and the vertical components
      of the six leg forces tau_i s_i sum to the platform + payload weight;
    * with the Table 1 legs, the platform joints B_i carry exactly the platform + payload
      weight (sum of f_B,z), the base joints A_i carry everything (platform, payload and the
      legs, sum of f_A,z), and the actuators' vertical sum lies between the two: part of each
      leg's weight goes straight to its base joint.
    """
    s = load_scenario("paper_10t")
    g = 9.81
    m_top = s.platform.mass_kg + s.payload.mass_kg
    X = s.geometry().home_pose
    zero = np.zeros(6)
    # links of 1e-6 kg, the lightest body the validation accepts: the 12 links weigh 1.2e-4 N, about
    # 1e-9 of the platform's weight, so the comparisons below hold to 1e-8.
    light = dataclasses.replace(
        s,
        lower_link=dataclasses.replace(s.lower_link, mass_kg=1e-6, inertia_kg_m2=[1e-12, 1e-12, 1e-12, 0, 0, 0]),
        upper_link=dataclasses.replace(s.upper_link, mass_kg=1e-6, inertia_kg_m2=[1e-12, 1e-12, 1e-12, 0, 0, 0]),
    )
    cf0 = ClosedFormModel(light)
    tau0 = cf0.actuator_forces(X, zero, zero)
    r = cf0.p_PoPcm_P  # at home R = I
    w = np.r_[0, 0, m_top * g, np.cross(r, [0, 0, m_top * g])]
    np.testing.assert_allclose(tau0, np.linalg.solve(cf0.jacobian_transpose(X), w), rtol=1e-8)
    s_unit = kin.inverse_kinematics(s.geometry(), X).unit[0]
    assert np.sum(tau0 * s_unit[:, 2]) == pytest.approx(m_top * g, rel=1e-8)

    cf = ClosedFormModel(s)
    rx = cf.leg_reactions(X, zero, zero)
    m_legs = 6 * (s.lower_link.mass_kg + s.upper_link.mass_kg)
    assert np.sum(rx.f_B[0, :, 2]) == pytest.approx(m_top * g, rel=1e-12)  # legs push the platform up
    assert np.sum(rx.f_A[0, :, 2]) == pytest.approx((m_top + m_legs) * g, rel=1e-12)  # base holds all
    vertical = np.sum(rx.tau[0] * s_unit[:, 2])
    assert m_top * g < vertical < (m_top + m_legs) * g


def test_bad_input_is_rejected():
    cf = ClosedFormModel(load_scenario("paper_k1"))
    X = cf.geometry.home_pose
    with pytest.raises(ValueError, match="X must have shape"):
        cf.actuator_forces(np.zeros(5), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="Vdot has 3 samples"):
        cf.actuator_forces(np.tile(X, (2, 1)), np.zeros(6), np.zeros((3, 6)))
    with pytest.raises(ValueError, match="V contains NaN"):
        cf.task_space_terms(X, np.full(6, np.nan))


@pytest.mark.parametrize("case", ["no_payload", "offset_payload"])
def test_single_pose_path_equals_batched_path(case, rng):
    """actuator_forces_single / task_space_terms_single (plain-float code written separately for
    the 1 kHz controller) agree with the vectorised reference to 1e-12 relative, on 50 seeded
    states with a disturbance wrench (offset-COM payload with products of inertia included)."""
    cf = ClosedFormModel(CASES[case]())
    X, V, A, W = _random_states(cf.geometry, 50, rng, True)
    V = 3.0 * V  # large rates: the velocity-product terms are not small
    ref = cf.actuator_forces(X, V, A, W)
    single = np.array([cf.actuator_forces_single(X[k], V[k], A[k], W[k]) for k in range(50)])
    scale = np.max(np.abs(ref), axis=1, keepdims=True)
    np.testing.assert_array_less(np.abs(single - ref) / scale, 1e-12)
    no_wrench = np.array([cf.actuator_forces_single(list(X[k]), V[k], A[k]) for k in range(5)])
    np.testing.assert_allclose(no_wrench, cf.actuator_forces(X[:5], V[:5], A[:5]), rtol=1e-12,
                               atol=1e-12 * np.abs(no_wrench).max())
    M, h = cf.task_space_terms(X[:10], V[:10])
    for k in range(10):
        M1, h1 = cf.task_space_terms_single(X[k], V[k])
        assert M1.shape == (6, 6) and h1.shape == (6,)
        np.testing.assert_allclose(M1, M[k], rtol=0, atol=1e-12 * np.abs(M[k]).max())
        np.testing.assert_allclose(h1, h[k], rtol=0, atol=1e-12 * np.abs(h[k]).max())


def test_single_pose_path_follows_changed_attributes_and_rejects_bad_input(rng):
    """The single-pose path reads the model's attributes on every call (a model edited after
    construction, as in the axial-spin test, stays consistent), and names bad inputs."""
    cf = ClosedFormModel(load_scenario("paper_k1"))
    X, V, A, _ = _random_states(cf.geometry, 3, rng, False)
    cf.I_links_L = cf.I_links_L.copy()
    cf.I_links_L[2, 2] = 0.0
    cf.gravity_W = np.array([0.0, 0.0, -1.62])
    np.testing.assert_allclose(cf.actuator_forces_single(X[0], 3 * V[0], A[0]),
                               cf.actuator_forces(X[0], 3 * V[0], A[0]), rtol=1e-12)
    with pytest.raises(ValueError, match="X must have shape"):
        cf.actuator_forces_single(np.zeros(5), V[0], A[0])
    with pytest.raises(ValueError, match="X must have shape"):
        cf.actuator_forces_single(X[:1], V[0], A[0])
    with pytest.raises(ValueError, match="Vdot contains NaN"):
        cf.actuator_forces_single(X[0], V[0], np.full(6, np.nan))
    with pytest.raises(ValueError, match="wrench_W must have shape"):
        cf.actuator_forces_single(X[0], V[0], A[0], np.zeros(3))
