"""The drive's torque-speed envelope: closed form, the Drake chain against it, and a run that saturates on it."""

import dataclasses
import math

import numpy as np
import pytest

from antenna_drake.config.scenario import ActuatorParams, load_scenario
from antenna_drake.config.validation import ScenarioError
from antenna_drake.drive_envelope import drive_envelope, peak_force_n, rated_force_n

TS = dict(drive_envelope="torque_speed", motor_peak_torque_n_m=150.0, motor_rated_torque_n_m=60.0,
          motor_corner_speed_rpm=600.0, motor_no_load_speed_rpm=900.0)


def test_force_limit_envelope_is_today_s_constant_limit():
    lo, hi = drive_envelope(ActuatorParams(), 60000.0, np.array([-1.0, 0.0, 0.3, 5.0]))
    np.testing.assert_array_equal(lo, -60000.0)
    np.testing.assert_array_equal(hi, 60000.0)


def test_torque_speed_envelope_against_the_motor_torque_line():
    a = ActuatorParams(**TS)
    n = 2 * math.pi * a.gear_ratio / a.screw_lead_m  # rad/m
    w = np.linspace(-1200.0, 1200.0, 241) * 2 * math.pi / 60  # motor speeds, rad/s
    wc, w0 = 600.0 * 2 * math.pi / 60, 900.0 * 2 * math.pi / 60

    def torque_available(w_dir):  # torque in the direction of a motor speed w_dir >= 0 ... or against it
        return np.where(w_dir <= wc, 150.0, np.clip(150.0 * (w0 - w_dir) / (w0 - wc), 0.0, None))

    push = np.where(w > 0, torque_available(w), 150.0) * n  # pushing force: reduced only when moving out
    pull = np.where(w < 0, torque_available(-w), 150.0) * n
    lo, hi = drive_envelope(a, 60000.0, w / n)
    np.testing.assert_allclose(hi, push, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(lo, -pull, rtol=1e-12, atol=1e-9)
    assert peak_force_n(a, 60000.0) == pytest.approx(150.0 * n)
    assert rated_force_n(a, 60000.0) == pytest.approx(60.0 * n)
    assert peak_force_n(a, 30000.0) == 30000.0  # the leg's own limit caps the motor's
    # zero force at the no-load speed in the direction of motion, full force against it
    lo0, hi0 = drive_envelope(a, 60000.0, np.array([w0 / n]))
    assert hi0[0] == pytest.approx(0.0, abs=1e-9) and lo0[0] == pytest.approx(-150.0 * n)


def test_the_envelope_settings_are_checked():
    s = load_scenario("paper_calibrated")
    from antenna_drake.config.scenario import validate_scenario

    bad = dataclasses.replace(s, actuator=dataclasses.replace(s.actuator, **{**TS, "motor_no_load_speed_rpm": 500.0}))
    with pytest.raises(ScenarioError, match="motor_no_load_speed_rpm = 500 must be above"):
        validate_scenario(bad)
    bad = dataclasses.replace(s, actuator=dataclasses.replace(s.actuator, drive_envelope="torque"))
    with pytest.raises(ScenarioError, match="actuator.drive_envelope"):
        validate_scenario(bad)


def test_drake_drive_chain_clips_to_the_envelope_at_the_nut_speed():
    from pydrake.systems.framework import DiagramBuilder

    from antenna_drake.control.actuators import add_actuator_drive
    from antenna_drake.plant import build_plant

    s = load_scenario("paper_calibrated")
    s = dataclasses.replace(s, actuator=dataclasses.replace(s.actuator, **TS))
    b = DiagramBuilder()
    ap = build_plant(s, b, series_elastic=True)
    drive = add_actuator_drive(b, ap, coulomb=False)
    b.ExportInput(drive.command_input, "actuator_force_command")
    d = b.Build()
    ctx = d.CreateDefaultContext()
    env = drive.systems["envelope"]
    rng = np.random.default_rng(1)
    pctx = ap.plant.GetMyMutableContextFromRoot(ctx)
    for _ in range(5):
        v = rng.uniform(-0.4, 0.4, 6)
        u = rng.uniform(-9e4, 9e4, 6)
        vel = np.zeros(ap.plant.num_velocities())
        vel[ap.actuator_v_index] = v
        ap.plant.SetVelocities(pctx, vel)
        d.get_input_port(0).FixValue(ctx, u)
        out = env.get_output_port().Eval(env.GetMyContextFromRoot(ctx))
        lo, hi = drive_envelope(s.actuator, s.legs.force_limit_n, v)
        np.testing.assert_allclose(out, np.clip(np.clip(u, -6e4, 6e4), lo, hi), rtol=1e-12, atol=1e-6)


@pytest.mark.slow
def test_a_run_saturates_on_the_envelope_and_is_not_aborted():
    """The paper maneuver asks about 0.12 m/s of the nuts; a drive whose voltage line ends at 0.11 m/s saturates
    (reported) and the nuts stay below its no-load speed; the run completes (the abort is for runaways)."""
    from antenna_drake.config.health import HealthLimits
    from antenna_drake.config.run import SimulationConfig
    from antenna_drake.config.sensors import SensorsConfig
    from antenna_drake.control.simulate import simulate_closed_loop
    from antenna_drake.drive_envelope import corner_and_no_load_speed_m_s

    s = load_scenario("paper_calibrated")
    a = dataclasses.replace(s.actuator, drive_envelope="torque_speed", motor_corner_speed_rpm=200.0,
                            motor_no_load_speed_rpm=330.0)
    s = dataclasses.replace(s, actuator=a)
    v_c, v_0 = corner_and_no_load_speed_m_s(a)
    r = simulate_closed_loop(s, "paper", SimulationConfig(sensors=SensorsConfig(noise=False),
                                                          health=HealthLimits(max_saturation_time_s=10.0)))
    sm = r.summary
    assert r.complete and sm["saturated"] and sm["saturated_fraction"] > 0.05
    assert v_c < sm["max_actuator_speed_m_s"] <= 1.02 * v_0
