"""The series-elastic leg model of the closed loop: its modes and damping are the rigid mechanism's.

References, computed independently of the bushing plant:

* locked actuators: the rigid-loop model (closure null space of the locked-actuator plant,
  ``ModalAnalyser.rigid_loop_matrices``), and with gravity off the numpy-only reduced model;
* free drives (constant actuator force): the rigid loop plus one nut per leg of the drive's
  reflected mass on the leg spring, ``K = [[K_r, -k J^T], [-k J, k I]]``, ``M = diag(M_r, m_n I)``,
  ``D = [[c J^T J, -c J^T], [-c J, (c + c_v) I]]``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from antenna_drake.analysis import equilibrium as eqm
from antenna_drake.analysis.modal import ModalAnalyser
from antenna_drake.analysis.reduced import reduced_model
from antenna_drake.config.scenario import load_scenario, shipped_scenarios
from antenna_drake.control.diagram import (
    CLOSURE_MODE_TOLERANCE,
    closure_frequency_error,
    with_closed_loop_bushing,
    with_structural_damping,
)
from antenna_drake.plant import build_plant

ZETA = 0.02  # the closed loop's structural damping ratio (SimulationConfig.structural_damping_ratio)


def _linearized(ap, X):
    """(K, D, M) in velocity coordinates of plant ``ap`` at its static equilibrium at X, actuator forces held."""
    from pydrake.systems.framework import InputPortSelection, OutputPortSelection
    from pydrake.systems.primitives import Linearize

    p = ap.plant
    ctx = p.CreateDefaultContext()
    eq = eqm.solve_equilibrium(ap, ctx, X)
    p.get_actuation_input_port().FixValue(ctx, np.zeros(p.num_actuators()))
    tau = np.zeros(p.num_velocities())
    tau[ap.actuated_v_index] = eq.actuator_forces_n
    p.get_applied_generalized_force_input_port().FixValue(ctx, tau)
    lin = Linearize(p, ctx, InputPortSelection.kNoInput, OutputPortSelection.kNoOutput,
                    equilibrium_check_tolerance=max(1e-6, 10 * eq.residual_acceleration))
    nq = p.num_positions()
    Nq = p.MakeVelocityToQDotMap(ctx)
    Nq = Nq.toarray() if hasattr(Nq, "toarray") else np.asarray(Nq)
    M = p.CalcMassMatrix(ctx)
    K = -M @ lin.A()[nq:, :nq] @ Nq
    D = -M @ lin.A()[nq:, nq:]
    return 0.5 * (K + K.T), 0.5 * (D + D.T), M


def _oscillatory(K, M, D, count):
    """Frequencies (Hz) and damping ratios of the ``count`` lowest oscillatory modes of M x'' + D x' + K x = 0."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 1e-3 * np.abs(lam)]
    lam = lam[np.argsort(np.abs(lam))][:count]
    return np.abs(lam) / (2 * np.pi), -lam.real / np.abs(lam)


def _closed_loop_plant(s):
    ps, _ = with_closed_loop_bushing(s)
    ps, c = with_structural_damping(ps, ZETA)
    return ps, c


@pytest.fixture(scope="module", params=shipped_scenarios())
def case(request):
    s = load_scenario(request.param)
    ps, c = _closed_loop_plant(s)
    M_r, K_r, _, _, J, _ = ModalAnalyser(s).rigid_loop_matrices(s.home_pose)
    ap = build_plant(ps, series_elastic=True)
    K, D, M = _linearized(ap, s.home_pose)
    return {"s": s, "ps": ps, "c": c, "M_r": M_r, "K_r": K_r, "J": J, "ap": ap, "K": K, "D": D, "M": M}


def test_locked_actuator_modes_and_damping_are_the_rigid_loops(case):
    """Nuts held: the six modes within 0.1 % of the rigid loop, their damping that of the legs' dampers c J^T J."""
    ap, K, D, M, J, c = case["ap"], case["K"], case["D"], case["M"], case["J"], case["c"]
    keep = np.setdiff1d(np.arange(M.shape[0]), ap.actuator_v_index)
    f, zeta = _oscillatory(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], D[np.ix_(keep, keep)], 6)
    f_ref, zeta_ref = _oscillatory(case["K_r"], case["M_r"], c * J.T @ J, 6)
    np.testing.assert_allclose(f, f_ref, rtol=1e-3)
    np.testing.assert_allclose(zeta, zeta_ref, rtol=2e-2)
    # the damping with_structural_damping states: ZETA at the highest mode (stiffness-proportional below it)
    assert zeta[-1] == pytest.approx(ZETA, rel=2e-2)


def test_free_drive_modes_and_damping_are_the_rigid_loop_with_the_nuts(case):
    """Drives at constant force: the six structural modes (nuts moving) and their damping within 0.1 % / 2 %."""
    ps, K, D, M, J, c = case["ps"], case["K"], case["D"], case["M"], case["J"], case["c"]
    k = ps.legs.stiffness_n_per_m
    a = ps.actuator
    m_n = a.reflected_mass_kg + max(a.nut_mass_kg, 1e-6)
    I6 = np.eye(6)
    Kf = np.block([[case["K_r"], -k * J.T], [-k * J, k * I6]])
    Mf = scipy.linalg.block_diag(case["M_r"], m_n * I6)
    Df = np.block([[c * J.T @ J, -c * J.T], [-c * J, (c + a.viscous_friction_n_s_per_m) * I6]])
    f_ref, zeta_ref = _oscillatory(Kf, Mf, Df, 6)
    f, zeta = _oscillatory(K, M, D, 6)
    assert f_ref[0] > 1.0  # the structural modes, not the drives' slow geometric drift
    np.testing.assert_allclose(f, f_ref, rtol=1e-3)
    np.testing.assert_allclose(zeta, zeta_ref, rtol=2e-2)
    assert np.all(zeta > 0.5 * ZETA * f / f[-1])  # the stated damping is obtained, not a third of it


def test_modes_above_the_mechanism_are_the_legs_own_closure_modes(case):
    """Above the 12 structural and drive modes only the 18 closure modes remain (3 per bushing: the piston and the
    leg swinging on the bushing, sqrt(k_b / m) with m between the leg's lumped mass at B_i and the piston's): no
    spring in series with a bushing, no mode of a stiffer combination."""
    ps, K, M = case["ps"], case["K"], case["M"]
    w = np.sqrt(np.maximum(scipy.linalg.eigh(K, M, eigvals_only=True), 0.0))
    k_b, m_u = ps.bushing.force_stiffness_n_per_m, ps.upper_link.mass_kg
    closure = w[12:]
    assert closure.size == 18
    assert np.all(closure > 0.8 * np.sqrt(k_b / m_u)) and np.all(closure < 1.6 * np.sqrt(k_b / m_u))
    assert closure.min() > 3 * w[11]


def test_gravity_free_locked_modes_match_the_reduced_model():
    """Gravity off (no preload stiffness): the locked plant against the numpy-only reduced model, 0.1 %."""
    for name in ("paper_k1", "paper_calibrated"):
        s = load_scenario(name)
        s = dataclasses.replace(s, gravity_m_s2=[0.0, 0.0, 0.0])
        ps, _ = _closed_loop_plant(s)
        ap = build_plant(ps, series_elastic=True)
        K, D, M = _linearized(ap, s.home_pose)
        keep = np.setdiff1d(np.arange(M.shape[0]), ap.actuator_v_index)
        w2 = scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)[:6]
        np.testing.assert_allclose(np.sqrt(w2) / (2 * np.pi), reduced_model(s, s.home_pose).frequencies_hz, rtol=1e-3)


def test_closure_error_estimate_against_the_linearized_plant():
    """The bushing sizing rule's Rayleigh estimate of the modes' lowering, within 15 % of the measured lowering."""
    s = load_scenario("paper_k1")
    M_r, K_r, _, _, _, _ = ModalAnalyser(s).rigid_loop_matrices(s.home_pose)
    f_ref = np.sqrt(scipy.linalg.eigh(K_r, M_r, eigvals_only=True))
    for k_b in (2e7, 2e8):
        sc = dataclasses.replace(s, bushing=dataclasses.replace(s.bushing, force_stiffness_n_per_m=k_b))
        ap = build_plant(sc, series_elastic=True)
        K, _, M = _linearized(ap, s.home_pose)
        keep = np.setdiff1d(np.arange(M.shape[0]), ap.actuator_v_index)
        f = np.sqrt(scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)[:6])
        measured = 1 - f / f_ref
        est = closure_frequency_error(s, k_b)
        np.testing.assert_allclose(est, measured, rtol=0.15, atol=2e-6)
    assert np.max(closure_frequency_error(s, with_closed_loop_bushing(s)[1])) <= CLOSURE_MODE_TOLERANCE * (1 + 1e-12)


def test_spring_joins_nut_and_platform_and_the_bushing_carries_only_the_leg():
    """Static equilibrium: the spring's force (from its length, nut to B_i) is the rigid loop's leg force; the
    bushing's axial load is only the piston's weight component (m_u g s_z), whatever the payload."""
    s = load_scenario("paper_10t")
    ps, _ = _closed_loop_plant(s)
    ap = build_plant(ps, series_elastic=True)
    ctx = ap.plant.CreateDefaultContext()
    eq = eqm.solve_equilibrium(ap, ctx, s.home_pose)
    f_rigid = ModalAnalyser(s).analyse(s.home_pose, method="rigid_loop").leg_forces_n
    np.testing.assert_allclose(eq.actuator_forces_n, f_rigid, rtol=1e-3)
    lengths = []
    for sp in ap.leg_springs:
        p_P = sp.bodyA().body_frame().CalcPoseInWorld(ctx).multiply(sp.p_AP())
        p_Q = sp.bodyB().body_frame().CalcPoseInWorld(ctx).multiply(sp.p_BQ())
        lengths.append(np.linalg.norm(p_Q - p_P) - sp.free_length())
    spring_force = -ps.legs.stiffness_n_per_m * np.array(lengths)  # compression positive, like the leg force
    np.testing.assert_allclose(spring_force, eq.actuator_forces_n, rtol=1e-6)
    from antenna_drake import kinematics as kin

    s_W = kin.inverse_kinematics(ap.geometry, s.home_pose).unit[0]
    axial = np.einsum("ij,ij->i", eq.bushing_deflections_m, s_W) * ps.bushing.force_stiffness_n_per_m
    m_u, g = ps.upper_link.mass_kg, 9.81
    np.testing.assert_allclose(np.abs(axial), m_u * g * np.abs(s_W[:, 2]), rtol=0.05)


def test_spring_extension_from_the_state_against_the_force_element_and_its_linearization(rng):
    """AntennaPlant's spring extension and rate (what the load cells read) against the LinearSpringDamper's own
    length and a finite difference of it, at a moving, tilted state; and its Jacobian at rest."""
    s = load_scenario("paper_calibrated")
    ps, _ = _closed_loop_plant(s)
    ap = build_plant(ps, series_elastic=True)
    p = ap.plant
    ctx = p.CreateDefaultContext()
    X = s.home_pose + np.r_[0.01, -0.02, 0.03, np.radians([8.0, -5.0, 12.0])]
    V = rng.normal(size=6) * np.r_[0.1, 0.1, 0.1, 0.3, 0.3, 0.3]
    ap.set_pose(ctx, X, V, spring_deflection_m=rng.normal(size=6) * 1e-4)
    v = p.GetVelocities(ctx)
    v[ap.actuator_v_index] += 0.05 * rng.normal(size=6)  # the nuts slip against the legs: the springs move
    p.SetVelocities(ctx, v)
    x = p.GetPositionsAndVelocities(ctx)

    def lengths(context):
        out = []
        for sp in ap.leg_springs:
            p_P = sp.bodyA().body_frame().CalcPoseInWorld(context).multiply(sp.p_AP())
            p_Q = sp.bodyB().body_frame().CalcPoseInWorld(context).multiply(sp.p_BQ())
            out.append(np.linalg.norm(p_Q - p_P) - sp.free_length())
        return np.array(out)

    d, rate = ap.spring_deflection_one(x)
    np.testing.assert_allclose(d, lengths(ctx), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ap.spring_deflections_from_state(x[None])[0][0], d, rtol=0, atol=1e-15)
    h = 1e-7
    c2 = p.CreateDefaultContext()
    nq = p.num_positions()
    qdot = p.MapVelocityToQDot(ctx, x[nq:])
    p.SetPositions(c2, x[:nq] + h * qdot)
    d_plus = lengths(c2)
    p.SetPositions(c2, x[:nq] - h * qdot)
    assert np.min(np.abs(rate)) > 1e-3
    np.testing.assert_allclose(rate, (d_plus - lengths(c2)) / (2 * h), rtol=1e-6, atol=1e-8)
    # the Jacobian at rest: a small platform displacement and nut travel
    ap.set_pose(ctx, X)
    x0 = p.GetPositionsAndVelocities(ctx)
    Cq, Cv = ap.spring_deflection_jacobian(x0)
    dx = np.zeros_like(x0)
    dx[ap.platform_q_index] = 1e-6 * rng.normal(size=6)
    dx[ap.actuator_q_index] = 1e-6 * rng.normal(size=6)
    dx[nq + ap.platform_v_index] = rng.normal(size=6)
    dx[nq + ap.actuator_v_index] = rng.normal(size=6)
    d1, r1 = ap.spring_deflection_one(x0 + dx)
    d0, _ = ap.spring_deflection_one(x0)
    np.testing.assert_allclose(d1 - d0, Cq @ dx, rtol=1e-4, atol=1e-12)
    np.testing.assert_allclose(r1, Cv @ dx, rtol=1e-4, atol=1e-9)
