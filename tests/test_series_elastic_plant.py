"""Series-elastic legs in the MultibodyPlant: locked actuators give the modal model, reflected mass, compensation."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from antenna_drake.analysis import equilibrium as eqm
from antenna_drake.analysis.modal import modal_analysis
from antenna_drake.config.scenario import load_scenario
from antenna_drake.plant import build_plant, series_spring_stiffness


def _stiffness_and_mass(ap, X):
    """K, M in velocity coordinates of the plant linearized at the static equilibrium at X."""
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
    return 0.5 * (K + K.T), M, eq


@pytest.mark.parametrize("name, roll_deg", [("paper_k1", 0.0), ("paper_calibrated", 0.0), ("paper_calibrated", 20.0),
                                            ("paper_10t", 0.0)])
def test_locked_actuators_give_the_modal_model(name, roll_deg):
    """Removing the actuator degrees of freedom (motors locked) leaves exactly the modal analysis' mechanism.

    The same bushings as the modal model: then the plants are the same mechanism.
    """
    s = load_scenario(name)
    X = s.home_pose.copy()
    X[3] = np.radians(roll_deg)
    ap = build_plant(s, series_elastic=True)
    K, M, _ = _stiffness_and_mass(ap, X)
    keep = np.setdiff1d(np.arange(M.shape[0]), ap.actuator_v_index)
    w2 = scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
    f_locked = np.sqrt(np.maximum(w2[:6], 0.0)) / (2 * np.pi)
    ref = modal_analysis(s, X, method="rigid_loop").frequencies_hz
    np.testing.assert_allclose(f_locked, ref, rtol=5e-4)
    # closer to the rigid loop than the locked-actuator modal model, whose leg spring is in series with the bushing
    lin = modal_analysis(s, X, method="linearize").frequencies_hz
    assert np.max(np.abs(f_locked / ref - 1)) < np.max(np.abs(lin / ref - 1))


def test_rotor_inertia_is_reflected_to_the_nut_axially(scenario_k1):
    """M on an actuator joint = J (2 pi N / lead)^2 + the moving masses; it adds nothing laterally."""
    a = scenario_k1.actuator
    ap = build_plant(scenario_k1, series_elastic=True)
    locked = build_plant(scenario_k1)
    ctx, ctx0 = ap.plant.CreateDefaultContext(), locked.plant.CreateDefaultContext()
    ap.set_pose(ctx, scenario_k1.home_pose)
    locked.set_pose(ctx0, scenario_k1.home_pose)
    M, M0 = ap.plant.CalcMassMatrix(ctx), locked.plant.CalcMassMatrix(ctx0)
    m_reflected = a.rotor_inertia_kg_m2 * (2 * np.pi * a.gear_ratio / a.screw_lead_m) ** 2
    assert m_reflected == pytest.approx(a.reflected_mass_kg, rel=1e-12)
    i = ap.actuator_v_index[0]
    assert M[i, i] == pytest.approx(m_reflected + scenario_k1.upper_link.mass_kg + max(a.nut_mass_kg, 1e-6), rel=1e-9)
    # The universal (swing) entries equal the locked model's but for the 1e-6 kg placeholder nut at ~1 m:
    # no lateral reflected mass (2961 kg reflected would add about 3000 kg m^2 here).
    iu = ap.universal_v_index.ravel()
    np.testing.assert_allclose(M[np.ix_(iu, iu)], M0[np.ix_(locked.universal_v_index.ravel(),
                                                           locked.universal_v_index.ravel())], rtol=0, atol=2e-6)


def test_spring_carries_the_leg_force_at_rest():
    """At equilibrium the actuator force equals the locked model's leg force and the spring is deflected by it."""
    s = load_scenario("paper_calibrated")
    X = s.home_pose.copy()
    X[4] = np.radians(10.0)
    ap = build_plant(s, series_elastic=True)
    ctx = ap.plant.CreateDefaultContext()
    eq = eqm.solve_equilibrium(ap, ctx, X)
    locked = modal_analysis(s, X, method="rigid_loop").leg_forces_n
    np.testing.assert_allclose(eq.actuator_forces_n, locked, rtol=1e-3)
    q = ap.plant.GetPositions(ctx)
    from antenna_drake import kinematics as kin

    # the spring (nut to B_i) is compressed by the leg force; the piston's joint coordinate differs from that
    # deflection only by the bushing's axial deflection under the piston's weight, m_u g s_z / k_b
    l = kin.inverse_kinematics(ap.geometry, X).lengths[0]
    deflection = l - ap.home_lengths_m - q[ap.actuator_q_index]
    np.testing.assert_allclose(-ap.spring_stiffness_n_per_m * deflection, eq.actuator_forces_n, rtol=1e-6)
    s_z = kin.inverse_kinematics(ap.geometry, X).unit[0][:, 2]
    np.testing.assert_allclose(q[ap.leg_q_index] - deflection,
                               -s.upper_link.mass_kg * 9.81 * s_z / s.bushing.force_stiffness_n_per_m, rtol=0.05)


def test_series_spring_stiffness_restores_the_leg_stiffness():
    k, kb = 2e7, 4e7
    ks = series_spring_stiffness(k, kb)
    assert 1 / (1 / ks + 1 / kb) == pytest.approx(k, rel=1e-14)
    with pytest.raises(ValueError, match="must exceed the leg stiffness"):
        series_spring_stiffness(k, 1.5e7)


def test_bushing_stiffness_changes_no_static_deflection():
    """The leg spring joins the nut to B_i directly: a 20 times softer bushing leaves the spring deflections (the
    leg's static compression) and the actuator forces unchanged; the old series model lost 1/(1 + k_b/k) of them."""
    s = load_scenario("paper_calibrated")
    out = []
    for k_b in (2e7, 4e8):
        sc = dataclasses.replace(s, bushing=dataclasses.replace(s.bushing, force_stiffness_n_per_m=k_b))
        ap = build_plant(sc, series_elastic=True)
        ctx = ap.plant.CreateDefaultContext()
        eq = eqm.solve_equilibrium(ap, ctx, s.home_pose)
        ik = ap.geometry
        from antenna_drake import kinematics as kin

        l = kin.inverse_kinematics(ik, s.home_pose).lengths[0]
        q = ap.plant.GetPositions(ctx)
        out.append((eq.actuator_forces_n, l - ap.home_lengths_m - q[ap.actuator_q_index]))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=1e-6)
    np.testing.assert_allclose(out[0][1], out[1][1], rtol=1e-6)  # spring deflection = leg length - motor side
    np.testing.assert_allclose(out[0][1], -out[0][0] / s.legs.stiffness_n_per_m, rtol=1e-6)


def test_committed_series_elastic_model_is_the_generated_one(scenario_k1):
    from antenna_drake.sdf_model import default_series_elastic_sdf_path, generate_sdf

    assert default_series_elastic_sdf_path().read_text() == generate_sdf(scenario_k1, series_elastic=True)
    assert build_plant(scenario_k1, series_elastic=True).sdf_source.endswith("antenna_6ups_series_elastic.sdf")
