"""The controller's, sensors' and drives' formulas asserted against their documented form.

Each test computes the documented expression independently (from the configuration, not from the code
under test) at non-trivial values: tilted attitudes, non-zero accelerations, latencies above one sample.
"""

import dataclasses
import math

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.controllers import CascadeControllerConfig
from antenna_drake.config.scenario import load_scenario
from antenna_drake.control.controllers.base import make_context
from antenna_drake.control.controllers.cascade import CascadeController
from antenna_drake.rotations import pose_error_one


@pytest.fixture(scope="module")
def calibrated():
    return load_scenario("paper_calibrated")


@pytest.fixture(scope="module")
def cascade(calibrated):
    ctx = make_context(calibrated, ClosedFormModel(calibrated), 1e-3, True)
    return CascadeController(CascadeControllerConfig(), ctx), ctx


def test_force_feedforward_carries_the_reflected_mass_times_the_leg_acceleration(cascade, calibrated, rng):
    ctrl, _ = cascade
    a = calibrated.actuator
    f_ff, l_d = rng.normal(scale=1e4, size=6), 2.0 + rng.normal(scale=0.01, size=6)
    ldot = rng.normal(scale=0.05, size=6)
    lddot = rng.normal(scale=3.0, size=6)
    x_ff, v_ff, u_ff = ctrl._servo_feedforward(f_ff, l_d, ldot, lddot)
    v = np.clip(ldot, -a.speed_limit_m_s, a.speed_limit_m_s)
    expected = (f_ff + a.reflected_mass_kg * lddot + a.viscous_friction_n_s_per_m * v
                + a.coulomb_friction_n * np.clip(v / a.coulomb_smoothing_speed_m_s, -1, 1))
    np.testing.assert_allclose(u_ff, expected, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(x_ff, l_d + f_ff / calibrated.legs.stiffness_n_per_m, rtol=1e-12)
    # the acceleration term is not negligible at these values (a dropped term would fail above)
    assert np.max(np.abs(a.reflected_mass_kg * lddot)) > 1e3


def test_iff_gain_is_the_tuning_times_two_pi_f1_over_k(cascade, calibrated):
    ctrl, ctx = cascade
    cfg = CascadeControllerConfig()
    assert ctrl.iff_active
    g = ctrl.gains()
    k = calibrated.legs.stiffness_n_per_m
    assert g["iff_gain_m_per_n_s"] == pytest.approx(cfg.iff_tuning * 2 * math.pi * ctx.first_mode_hz / k, rel=1e-12)
    assert g["iff_leak_rad_s"] == pytest.approx(cfg.iff_leak_fraction * 2 * math.pi * ctx.first_mode_hz, rel=1e-12)
    assert g["integral_gain_1_per_s"] == pytest.approx(
        cfg.pointing_bandwidth_fraction * 2 * math.pi * ctx.first_mode_hz, rel=1e-12)


def test_integral_compares_the_estimate_with_the_desired_pose_of_the_measurement_instant(calibrated):
    """With a latency of 2 periods the integral uses the desired pose of 2 periods ago, not the current one."""
    ctx = make_context(calibrated, ClosedFormModel(calibrated), 1e-3, True)
    ctx.measurement_delay_periods = 2
    ctrl = CascadeController(CascadeControllerConfig(), ctx)
    g = calibrated.geometry()
    home = np.asarray(g.home_pose, float)
    X_old = home + np.r_[0, 0, 0, 1e-3, -2e-3, 0]
    X_mid = home + np.r_[0, 0, 0, 2e-3, -1e-3, 0]
    X_now = home + np.r_[0, 0, 0, 3e-3, 0.0, 5e-4]
    X_meas = home + np.r_[1e-5, 0, 0, 5e-4, -5e-4, 0]  # where the encoders say the platform is
    l_meas = kin.inverse_kinematics(g, X_meas).lengths[0]
    z = np.zeros(6)
    u = {"desired_pose": X_now, "desired_twist": z, "desired_acceleration": z,
         "encoder_leg_lengths": l_meas, "load_cell_forces": z.copy()}
    x = np.zeros(ctrl.STATE_SIZE)
    x[6:12] = l_meas
    x[12:18] = X_meas  # previous estimate: the estimator is converged on X_meas
    x[30:42] = np.r_[X_old, X_mid]  # the delay line, oldest first
    x_next = ctrl.update(x.copy(), u, 0.0)
    np.testing.assert_allclose(x_next[12:18], X_meas, atol=1e-10)  # the estimate (checks the layout too)
    eta = x_next[18:24]
    np.testing.assert_allclose(eta, ctrl.ki * ctrl.period_s * pose_error_one(X_old, X_meas), rtol=1e-8, atol=1e-15)
    assert np.max(np.abs(pose_error_one(X_now, X_meas) - pose_error_one(X_old, X_meas))) > 1e-3
    np.testing.assert_allclose(x_next[30:42], np.r_[X_mid, X_now])  # the line shifts: the newest last


def test_wind_axis_drag_and_lift_are_the_wrench_projected_on_the_wind_axes():
    """C_D and C_L of ``wind_axes`` against the force of ``wrench_from_velocity`` projected on the wind
    direction and on the lift direction cos(alpha) x + sin(alpha) z (level dish, wind in the x-z plane)."""
    from antenna_drake.config.wind import WindConfig
    from antenna_drake.control.wind import dish_coefficients, wrench_from_velocity

    cfg = WindConfig()
    k = dish_coefficients(cfg)
    area = math.pi * cfg.reflector_diameter_m ** 2 / 4
    speed = 12.0
    qa = 0.5 * cfg.air_density_kg_m3 * area * speed ** 2
    alphas = np.array([10.0, 35.0, 60.0, 100.0, 150.0])
    a = np.radians(alphas)
    V_W = speed * np.stack([np.sin(a), 0 * a, -np.cos(a)], axis=1)
    F = wrench_from_velocity(cfg, np.broadcast_to(np.eye(3), (a.size, 3, 3)), V_W, k)[:, :3]
    drag = np.einsum("ij,ij->i", F, V_W / speed) / qa
    lift = np.einsum("ij,ij->i", F, np.stack([np.cos(a), 0 * a, np.sin(a)], axis=1)) / qa
    cd_cl = k.wind_axes(alphas)
    np.testing.assert_allclose(cd_cl[:, 0], drag, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cd_cl[:, 1], lift, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(lift)) > 0.05  # a lift worth checking


def test_linearized_derivatives_have_the_sign_and_size_of_a_direct_difference(scenario_k1):
    """d f / d home_height from ``propagate`` against a central difference of the reduced model."""
    from antenna_drake.analysis.reduced import reduced_model
    from antenna_drake.config.uncertainty import UncertainQuantity, UncertaintyConfig
    from antenna_drake.parameters import apply_parameters
    from antenna_drake.uncertainty.inputs import build_input_model
    from antenna_drake.uncertainty.metrics import StudyMetric
    from antenna_drake.uncertainty.propagation import Entry, Study, propagate

    class Lateral(StudyMetric):
        name = "lateral_for_sign"
        columns = ("lateral_hz",)

        def compute(self, scenario, values):
            return {"lateral_hz": float(reduced_model(scenario, scenario.home_pose).frequencies_hz[0])}

    h0 = float(scenario_k1.home_height_m)
    std = 0.01
    cfg = UncertaintyConfig(quantities=[UncertainQuantity("home_height_m", "normal", mean=h0, std=std, source="t")])
    p = propagate(scenario_k1, Study("s", "sign", Lateral(), [Entry("lateral", "lateral_hz", "Hz")]),
                  build_input_model(scenario_k1, cfg, {}), method="linearized")
    (c,) = p.results[0].contributions
    h = 1e-4
    f = [reduced_model(s, s.home_pose).frequencies_hz[0]
         for s in (apply_parameters(scenario_k1, {"home_height_m": h0 + d}) for d in (h, -h))]
    direct = (f[0] - f[1]) / (2 * h)
    assert abs(direct) > 1e-3
    assert c.derivative == pytest.approx(direct, rel=2e-2)
    assert c.std_contribution == pytest.approx(direct * std, rel=2e-2)


@pytest.fixture(scope="module")
def se_plant(calibrated):
    from antenna_drake.plant import build_plant

    return build_plant(calibrated, series_elastic=True)


def test_gyro_reads_the_angular_velocity_in_the_platform_frame_at_a_tilted_attitude(se_plant, rng):
    from scipy.spatial.transform import Rotation

    from antenna_drake.config.sensors import SensorsConfig
    from antenna_drake.control.sensors import SensorSuite

    ap = se_plant
    sens = SensorSuite(ap, SensorsConfig(noise=False))
    nq = ap.plant.num_positions()
    x = np.zeros(nq + ap.plant.num_velocities())
    rpy = np.radians([12.0, -15.0, 30.0])
    w_W = np.array([0.02, -0.05, 0.03])
    x[np.asarray(ap.platform_q_index)[3:]] = rpy
    x[nq + np.asarray(ap.platform_v_index)[3:]] = w_W
    R_WP = Rotation.from_euler("ZYX", rpy[::-1]).as_matrix()  # Rz(yaw) Ry(pitch) Rx(roll)
    w_P = sens.true_values(x)["imu_angular_velocity"]
    np.testing.assert_allclose(w_P, R_WP.T @ w_W, rtol=1e-12, atol=1e-15)
    assert np.linalg.norm(R_WP @ w_W - R_WP.T @ w_W) > 1e-2  # R w and R^T w differ here


def test_each_sensor_samples_at_its_own_period(se_plant):
    """A state that changes every 1 ms: encoders follow each change, the IMU only every imu.sample_period_s."""
    from pydrake.systems.analysis import Simulator

    from antenna_drake.config.sensors import SensorsConfig
    from antenna_drake.control.sensors import SensorSuite

    ap = se_plant
    cfg = SensorsConfig(noise=False)
    T_enc, T_imu = cfg.encoders.sample_period_s, cfg.imu.sample_period_s
    assert T_imu >= 2 * T_enc
    sens = SensorSuite(ap, cfg)
    sim = Simulator(sens)
    ctx = sim.get_mutable_context()
    sens.GetInputPort("actuator_force").FixValue(ctx, np.zeros(6))
    nq = ap.plant.num_positions()
    base = np.zeros(nq + ap.plant.num_velocities())
    i_roll, i_act = int(np.asarray(ap.platform_q_index)[3]), np.asarray(ap.actuator_q_index)
    n = int(round(4 * T_imu / T_enc))
    imu, enc = [], []
    for k in range(n):
        x = base.copy()
        x[i_roll] = 1e-3 * (k + 1)  # far above the IMU's resolution
        x[i_act] = 1e-5 * (k + 1)  # far above the encoders' resolution
        sens.GetInputPort("plant_state").FixValue(ctx, x)
        sim.AdvanceTo((k + 0.5) * T_enc)
        imu.append(float(sens.GetOutputPort("imu_attitude").Eval(ctx)[0]))
        enc.append(float(sens.GetOutputPort("encoder_leg_lengths").Eval(ctx)[0]))
    imu_changes = int(np.count_nonzero(np.diff(imu)))
    enc_changes = int(np.count_nonzero(np.diff(enc)))
    assert enc_changes == n - 1
    assert imu_changes == pytest.approx((n - 1) * T_enc / T_imu, abs=1)


def _nut_friction(scenario, x_nut, v_nut, **drive_options):
    """Applied minus drive force at the nuts (N, 6): the drive chain's friction for nut positions ``x_nut`` (m)
    and speeds ``v_nut`` (m/s), the rest of the plant at its default state, a zero command."""
    from pydrake.systems.framework import DiagramBuilder

    from antenna_drake.control.actuators import add_actuator_drive
    from antenna_drake.plant import build_plant

    builder = DiagramBuilder()
    ap = build_plant(scenario, builder, series_elastic=True)
    drive = add_actuator_drive(builder, ap, **drive_options)
    builder.ExportInput(drive.command_input, "command")
    builder.ExportOutput(drive.applied_force_output, "applied")
    builder.ExportOutput(drive.drive_force_output, "drive")
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    diagram.get_input_port(0).FixValue(ctx, np.zeros(6))
    pctx = ap.plant.GetMyMutableContextFromRoot(ctx)
    q, v = ap.plant.GetPositions(pctx).copy(), np.zeros(ap.plant.num_velocities())
    q[np.asarray(ap.actuator_q_index)] = x_nut
    v[np.asarray(ap.actuator_v_index)] = v_nut
    ap.plant.SetPositions(pctx, q)
    ap.plant.SetVelocities(pctx, v)
    return diagram.get_output_port(0).Eval(ctx) - diagram.get_output_port(1).Eval(ctx)


def test_coulomb_friction_opposes_the_nut_velocity_not_its_position(calibrated):
    """Applied actuator force = drive force - F_c sat(v_nut / v_s): zero friction at rest whatever the nut's
    position, the ramp below v_s and the full F_c above it, against the sign of each nut's velocity."""
    a = calibrated.actuator
    fc, vs = a.coulomb_friction_n, a.coulomb_smoothing_speed_m_s
    assert fc > 0
    x_nut = np.array([1e-3, -2e-3, 5e-4, 0.0, 3e-3, -1e-3])  # displaced nuts
    np.testing.assert_allclose(_nut_friction(calibrated, x_nut, np.zeros(6), coulomb=True), 0.0, atol=1e-9)
    v_nut = np.array([0.5, -0.25, 2.0, -3.0, 0.0, 0.1]) * vs
    np.testing.assert_allclose(_nut_friction(calibrated, x_nut, v_nut, coulomb=True),
                               -fc * np.clip(v_nut / vs, -1, 1), rtol=1e-12, atol=1e-9)


def test_lugre_steady_friction_is_the_documented_stribeck_curve(calibrated):
    """-g(v) sgn(v), g(v) = F_c + (F_s - F_c) exp(-(v / v_st)^2), at speeds around the Stribeck speed."""
    from antenna_drake.control.actuators import lugre_steady_force_n

    a = dataclasses.replace(calibrated.actuator, friction_model="lugre")
    fc, fs, vst = a.coulomb_friction_n, a.stiction_friction_n, a.stribeck_speed_m_s
    assert fs > fc > 0
    v = np.array([-3.0, -1.0, -0.3, 0.2, 0.5, 1.0, 2.0, 4.0]) * vst
    g = fc + (fs - fc) * np.exp(-(v / vst) ** 2)
    np.testing.assert_allclose(lugre_steady_force_n(a, v), -g * np.sign(v), rtol=1e-12)
    np.testing.assert_allclose(lugre_steady_force_n(a, [1e3 * vst]), [-fc], rtol=1e-9)  # fast: Coulomb
    np.testing.assert_allclose(lugre_steady_force_n(a, [1e-6 * vst]), [-fs], rtol=1e-9)  # slow: breakaway


def test_lugre_small_signal_friction_is_a_spring_and_damper_at_the_nut(calibrated):
    """For linear analyses: F = -sigma_0 (x_nut - x_nut0) - sigma_1 v on each nut, and only with lugre."""
    def friction(model, x_nut, v_nut, x0):
        s = dataclasses.replace(calibrated, actuator=dataclasses.replace(calibrated.actuator, friction_model=model))
        return _nut_friction(s, x_nut, v_nut, coulomb=False, small_signal_friction=True, nut_positions_m=x0), \
            s.actuator

    x_nut = np.array([1e-5, -2e-5, 0.0, 3e-6, 5e-6, -1e-6])
    v_nut = np.array([1e-4, 0.0, -2e-4, 5e-5, -1e-5, 0.0])
    x0 = np.array([0.0, 1e-6, 0.0, -1e-6, 0.0, 2e-6])
    f, a = friction("lugre", x_nut, v_nut, x0)
    expected = -a.bristle_stiffness_n_per_m * (x_nut - x0) - a.bristle_damping_n_s_per_m * v_nut
    assert np.max(np.abs(a.bristle_damping_n_s_per_m * v_nut)) > 1e-3 * np.max(np.abs(expected))
    np.testing.assert_allclose(f, expected, rtol=1e-10, atol=1e-9)
    f_coulomb, _ = friction("smoothed_coulomb", x_nut, v_nut, x0)
    np.testing.assert_allclose(f_coulomb, 0.0, atol=1e-12)  # the smoothed ramp is left out of linear analyses
