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

    The same bushings as the modal model (no series compensation): then the plants are the same mechanism.
    """
    s = load_scenario(name)
    X = s.home_pose.copy()
    X[3] = np.radians(roll_deg)
    ap = build_plant(s, series_elastic=True, bushing_compensation=False)
    K, M, _ = _stiffness_and_mass(ap, X)
    keep = np.setdiff1d(np.arange(M.shape[0]), ap.actuator_v_index)
    w2 = scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
    f_locked = np.sqrt(np.maximum(w2[:6], 0.0)) / (2 * np.pi)
    ref = modal_analysis(s, X, method="linearize").frequencies_hz
    np.testing.assert_allclose(f_locked, ref, rtol=5e-4)  # the 0.05 %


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
    np.testing.assert_allclose(-ap.spring_stiffness_n_per_m * q[ap.leg_q_index], eq.actuator_forces_n, rtol=1e-6)


def test_series_spring_stiffness_restores_the_leg_stiffness():
    k, kb = 2e7, 4e7
    ks = series_spring_stiffness(k, kb)
    assert 1 / (1 / ks + 1 / kb) == pytest.approx(k, rel=1e-14)
    with pytest.raises(ValueError, match="must exceed the leg stiffness"):
        series_spring_stiffness(k, 1.5e7)


def test_compensated_soft_bushings_keep_the_mechanism_modes():
    """With 4e7 N/m bushings the compensated plant's locked modes stay within 0.5 % of the rigid loop."""
    s = load_scenario("paper_calibrated")
    soft = dataclasses.replace(s, bushing=dataclasses.replace(s.bushing, force_stiffness_n_per_m=4e7,
                                                              force_damping_n_s_per_m=4.5e3))
    ref = modal_analysis(s, s.home_pose, method="rigid_loop").frequencies_hz
    out = {}
    for comp in (True, False):
        ap = build_plant(soft, series_elastic=True, bushing_compensation=comp)
        K, M, _ = _stiffness_and_mass(ap, s.home_pose)
        keep = np.setdiff1d(np.arange(M.shape[0]), ap.actuator_v_index)
        w2 = scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
        out[comp] = np.sqrt(np.maximum(w2[:6], 0.0)) / (2 * np.pi)
    np.testing.assert_allclose(out[True], ref, rtol=5e-3)
    assert np.all(out[False] < 0.9 * ref)  # uncompensated, the series bushing would soften every mode by > 10 %


def test_committed_series_elastic_model_is_the_generated_one(scenario_k1):
    from antenna_drake.sdf_model import default_series_elastic_sdf_path, generate_sdf

    assert default_series_elastic_sdf_path().read_text() == generate_sdf(scenario_k1, series_elastic=True)
    assert build_plant(scenario_k1, series_elastic=True).sdf_source.endswith("antenna_6ups_series_elastic.sdf")
