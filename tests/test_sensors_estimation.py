"""Sensors (latency, quantisation, seeded noise, physics of each reading) and the pose estimator."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from antenna_drake import kinematics as kin
from antenna_drake.analysis import equilibrium as eqm
from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.sensors import EncoderConfig, SensorsConfig
from antenna_drake.control.estimation import PoseKinematics, estimate_leg_lengths, leg_acceleration
from antenna_drake.control.sensors import SensorSuite
from antenna_drake.plant import build_plant


@pytest.fixture(scope="module")
def se_plant():
    return build_plant(load_scenario("paper_calibrated"), series_elastic=True)


def _equilibrium_state(ap, X):
    ctx = ap.plant.CreateDefaultContext()
    eq = eqm.solve_equilibrium(ap, ctx, X)
    return ap.plant.GetPositionsAndVelocities(ctx), eq


def _run_sensors(ap, config, states, period):
    """Readings of a SensorSuite fed the plant state ``states[k]`` on [k T, (k+1) T)."""
    sens = SensorSuite(ap, config)
    sim = Simulator(sens)
    ctx = sim.get_mutable_context()
    sens.GetInputPort("actuator_force").FixValue(ctx, np.zeros(6))
    port = sens.GetInputPort("plant_state")
    out = []
    for k, x in enumerate(states):
        port.FixValue(ctx, x)
        sim.AdvanceTo(k * period + 0.5 * period)
        out.append({n: np.array(sens.GetOutputPort(n).Eval(ctx)) for n in
                    ("encoder_leg_lengths", "load_cell_forces", "imu_attitude", "imu_angular_velocity")})
    return out


def test_latency_quantisation_and_physics_of_each_reading(se_plant):
    ap = se_plant
    s = ap.scenario
    X = s.home_pose.copy()
    X[3:] = np.radians([3.0, -4.0, 5.0])
    x1, eq = _equilibrium_state(ap, X)
    x0, _ = _equilibrium_state(ap, s.home_pose)
    L = 3
    enc = EncoderConfig(latency_samples=L, resolution_m=1e-6, noise_std_m=0.0)
    cfg = SensorsConfig(encoders=enc, noise=False)
    T = enc.sample_period_s
    states = [x0] * 5 + [x1] * 8
    r = _run_sensors(ap, cfg, states, T)
    q1 = x1[: ap.plant.num_positions()]
    true_enc = ap.motor_lengths_from_q(q1)
    # The change sampled at t = 5 T is output from t = (5 + L - 1) T on (read here half a period after each
    # sample instant); a controller updating at the sample instants sees it L periods after it was taken.
    for k in range(5 + L - 1):
        assert not np.allclose(r[k]["encoder_leg_lengths"], np.round(true_enc / 1e-6) * 1e-6)
    np.testing.assert_allclose(r[5 + L - 1]["encoder_leg_lengths"], np.round(true_enc / 1e-6) * 1e-6, atol=1e-12)
    assert np.allclose(r[-1]["encoder_leg_lengths"] / 1e-6, np.round(r[-1]["encoder_leg_lengths"] / 1e-6), atol=1e-6)
    # The load cells read the spring force, which at rest is the actuator force of the equilibrium.
    np.testing.assert_allclose(r[-1]["load_cell_forces"], eq.actuator_forces_n, atol=cfg.load_cells.resolution_n)
    # The inclinometer reads roll and pitch; the gyro reads zero at rest.
    np.testing.assert_allclose(r[-1]["imu_attitude"], X[3:5], atol=cfg.imu.angle_resolution_rad)
    np.testing.assert_allclose(r[-1]["imu_angular_velocity"], 0.0, atol=1e-12)


def test_noise_is_seeded_and_has_its_standard_deviation(se_plant):
    ap = se_plant
    x0, _ = _equilibrium_state(ap, ap.scenario.home_pose)
    enc = EncoderConfig(latency_samples=1, resolution_m=0.0, noise_std_m=1e-6)
    runs = {}
    for seed in (1, 1, 2):
        cfg = SensorsConfig(encoders=enc, seed=seed)
        r = _run_sensors(ap, cfg, [x0] * 400, enc.sample_period_s)
        runs.setdefault(seed, []).append(np.array([v["encoder_leg_lengths"] for v in r]))
    a, b = runs[1]
    np.testing.assert_array_equal(a, b)  # bit-identical reruns
    assert not np.array_equal(a, runs[2][0])
    true = ap.motor_lengths_from_q(x0[: ap.plant.num_positions()])
    std = np.std(a[2:] - true, axis=0)
    np.testing.assert_allclose(std, 1e-6, rtol=0.15)  # 398 samples per leg


def test_single_pose_kinematics_equal_the_batched_ones(geometry, rng):
    pk = PoseKinematics(geometry)
    for _ in range(20):
        X = geometry.home_pose + rng.uniform(-1, 1, 6) * np.r_[[0.05] * 3, np.radians([10, 10, 10])]
        np.testing.assert_allclose(pk.lengths(X), np.ravel(kin.leg_lengths(geometry, X)), atol=1e-13)
        np.testing.assert_allclose(pk.jacobian(X), np.reshape(kin.jacobian(geometry, X), (6, 6)), atol=1e-12)
        X0 = X + rng.normal(0, 1e-3, 6)
        np.testing.assert_allclose(pk.forward(pk.lengths(X), X0), X, atol=1e-10)


def test_leg_acceleration_matches_finite_differences(geometry):
    from antenna_drake.control.trajectory import evaluate_maneuver, get_maneuver

    pk = PoseKinematics(geometry)
    man = get_maneuver("paper")
    h = 1e-5
    for t in (0.3, 0.9, 1.6):
        X, V, A = evaluate_maneuver(man, geometry.home_pose, t)
        ldot, lddot = leg_acceleration(pk, X, V, A)
        lp = pk.lengths(evaluate_maneuver(man, geometry.home_pose, t + h)[0])
        lm = pk.lengths(evaluate_maneuver(man, geometry.home_pose, t - h)[0])
        l0 = pk.lengths(X)
        np.testing.assert_allclose(ldot, (lp - lm) / (2 * h), rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(lddot, (lp - 2 * l0 + lm) / h**2, rtol=1e-3, atol=1e-5)


def test_encoders_corrected_by_load_cells_give_the_true_pose(se_plant):
    """l_enc - F / k is the joint-to-joint length (spring and compensated bushing in series)."""
    ap = se_plant
    X = ap.scenario.home_pose.copy()
    X[3:] = np.radians([8.0, -6.0, 4.0])
    x, eq = _equilibrium_state(ap, X)
    q = x[: ap.plant.num_positions()]
    l_enc = ap.motor_lengths_from_q(q)
    f_lc = -ap.spring_stiffness_n_per_m * q[ap.leg_q_index]
    l_est = estimate_leg_lengths(l_enc, f_lc, ap.scenario.legs.stiffness_n_per_m)
    X_est = PoseKinematics(ap.geometry).forward(l_est, ap.geometry.home_pose)
    X_true = q[ap.platform_q_index]
    assert np.max(np.abs(X_est - X_true)) < 1e-8  # compared with a deflection of F/k ~ 2e-4 m
    assert np.max(np.abs(l_enc - kin.leg_lengths(ap.geometry, X_true)[0])) > 1e-4  # the correction matters


def test_bad_sensor_settings_name_the_field():
    with pytest.raises(ValueError, match=r"sensors\.encoders\.latency_samples = 0 is outside the allowed range \[1, 1000\]"):
        SensorsConfig(encoders=dataclasses.replace(EncoderConfig(), latency_samples=0)).validate()
    with pytest.raises(ValueError, match=r"sensors\.load_cells\.noise_std_n"):
        SensorsConfig(load_cells=dataclasses.replace(SensorsConfig().load_cells, noise_std_n=-1.0)).validate()


def test_batched_leg_reference_equals_the_single_pose_path(geometry):
    """leg_reference_batch (the controllers' tabulation) against PoseKinematics and leg_acceleration per sample."""
    from antenna_drake.control.estimation import leg_reference_batch
    from antenna_drake.control.trajectory import evaluate_maneuver, get_maneuver

    pk = PoseKinematics(geometry)
    t = np.linspace(0.0, 2.0, 37)
    X, V, A = evaluate_maneuver(get_maneuver("paper"), geometry.home_pose, t)
    l, J, ldot, lddot, Ad = leg_reference_batch(geometry, X, V, A)
    for k in range(t.size):
        np.testing.assert_allclose(l[k], pk.lengths(X[k]), atol=1e-14)
        np.testing.assert_allclose(J[k], pk.jacobian(X[k]), atol=1e-13)
        ld, ldd = leg_acceleration(pk, X[k], V[k], A[k])
        np.testing.assert_allclose(ldot[k], ld, atol=1e-14)
        np.testing.assert_allclose(lddot[k], ldd, atol=1e-13)
        # dl/dX: by central differences of the leg lengths in the pose coordinates
        h = 1e-6
        fd = np.column_stack([(pk.lengths(X[k] + h * e) - pk.lengths(X[k] - h * e)) / (2 * h) for e in np.eye(6)])
        np.testing.assert_allclose(Ad[k], fd, atol=1e-8)
    assert np.max(np.abs(ldot)) > 1e-2  # the maneuver moves the legs (the comparison is not of zeros)


@pytest.mark.slow
@pytest.mark.parametrize("latency", [1, 3])
def test_fused_rate_groups_give_the_per_channel_readings(se_plant, latency):
    """The events sample each rate's channels together; every reading equals the per-channel path's, bit for bit."""
    ap = se_plant
    x0, _ = _equilibrium_state(ap, ap.scenario.home_pose)
    enc = EncoderConfig(latency_samples=latency)
    sens = SensorSuite(ap, SensorsConfig(encoders=enc))
    ctx = sens.CreateDefaultContext()
    sens.GetInputPort("actuator_force").FixValue(ctx, np.zeros(6))
    rng = np.random.default_rng(3)
    for k in range(1500):  # crosses a noise block
        x = x0 + rng.normal(0.0, 1e-5, x0.size)
        sens.GetInputPort("plant_state").FixValue(ctx, x)
        ctx.SetTime(k * 1e-3)
        for group in sens._groups.values():
            assert group.fused
            fused, per_channel = sens.AllocateDiscreteVariables(), sens.AllocateDiscreteVariables()
            for ds in (fused, per_channel):
                for i in range(ctx.num_discrete_state_groups()):
                    ds.get_mutable_vector(i).SetFromVector(ctx.get_discrete_state(i).get_value())
            sens._update_group(ctx, fused, group)
            sens._update_channels(ctx, per_channel, group.channels)
            for ch in group.channels:
                np.testing.assert_array_equal(fused.get_vector(ch.index).get_value(),
                                              per_channel.get_vector(ch.index).get_value())
