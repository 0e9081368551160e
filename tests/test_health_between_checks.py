"""Health checks cannot be outrun: a run shorter than a check period, or one that breaks a limit between two
periodic checks, is not reported complete; the first offending logged sample names the time."""

import dataclasses

import numpy as np
import pytest

from antenna_drake.config.health import HealthLimits
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.scenario import load_scenario
from antenna_drake.control.health import SimulationHealthError
from antenna_drake.control.simulate import simulate_closed_loop


@pytest.fixture(scope="module")
def slow_drives():
    s = load_scenario("paper_calibrated")
    return dataclasses.replace(s, actuator=dataclasses.replace(s.actuator, speed_limit_m_s=1e-4))


def test_a_speed_beyond_the_limit_between_periodic_checks_stops_the_run(slow_drives):
    limit = 1.2 * 1e-4
    cfg = SimulationConfig(duration_s=0.03, health=HealthLimits(check_period_s=1.0))  # one periodic check, at t=0
    with pytest.raises(SimulationHealthError) as e:
        simulate_closed_loop(slow_drives, "paper", cfg)
    f, result = e.value.failure, e.value.result
    assert f.condition == "actuator_speed"
    assert f.limit == pytest.approx(limit)
    speed = np.abs(result.logs["actuator_speed_m_s"]).max(axis=1)
    t = result.logs["time_s"]
    first = int(np.argmax(speed > limit))
    assert speed[first] > limit and np.all(speed[:first] <= limit)
    assert f.time_s == pytest.approx(t[first])  # the first offending logged sample
    assert f.value == pytest.approx(speed[first])
    assert result.summary["complete"] is False


def test_the_same_run_with_frequent_checks_fails_at_about_the_same_time(slow_drives):
    cfg = SimulationConfig(duration_s=0.03, health=HealthLimits(check_period_s=1e-3))
    with pytest.raises(SimulationHealthError) as e:
        simulate_closed_loop(slow_drives, "paper", cfg)
    with pytest.raises(SimulationHealthError) as e2:
        simulate_closed_loop(slow_drives, "paper", dataclasses.replace(cfg, health=HealthLimits(check_period_s=1.0)))
    assert e.value.failure.condition == e2.value.failure.condition == "actuator_speed"
    assert abs(e.value.failure.time_s - e2.value.failure.time_s) <= 1.5e-3


def test_check_logs_finds_the_first_non_finite_sample(slow_drives):
    from antenna_drake.config.maneuver import get_maneuver
    from antenna_drake.control.diagram import build_closed_loop

    cl = build_closed_loop(slow_drives, get_maneuver("hold"), leg_model="series_elastic", health=HealthLimits())
    t = np.arange(10) * 1e-3
    logs = {"time_s": t, "platform_pose": np.zeros((10, 6)), "bushing_deflection_m": np.zeros((10, 6, 3)),
            "spring_deflection_m": np.zeros((10, 6)), "actuator_speed_m_s": np.zeros((10, 6))}
    assert cl.health.check_logs(logs) is None
    logs["platform_pose"][7, 3] = np.nan
    logs["actuator_speed_m_s"][8, 2] = 1.0
    f = cl.health.check_logs(logs)
    assert f.condition == "non_finite_state" and f.time_s == pytest.approx(7e-3)
    assert "platform_pose" in f.message
