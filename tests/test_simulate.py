"""Closed-loop requirements (issue 12) on the series-elastic plant with sensors, and the first round's plant.

Requirement runs (the issue's numbers, never tuned to): the `paper` maneuver with 20 m/s wind, the
controller's model wrong (20 % heavy, legs 10 % soft, joints 50 um off) and sensor noise on, for paper_calibrated and paper_10t; the `hold`
maneuver against a steady 20 m/s wind (integral action, and the P-only figure beside it).
"""

import dataclasses
import json

import numpy as np
import pytest

from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.controllers import WorkspaceControllerConfig
from antenna_drake.config.run import load_run_config, shipped_run_names
from antenna_drake.config.scenario import load_scenario
from antenna_drake.control.health import SimulationHealthError
from antenna_drake.control.simulate import SimulationConfig, simulate_closed_loop, simulate_run

PAPER_BOUND_DEG = 0.05  # the paper's +-0.05 deg (given)
_cache: dict = {}
# requirement: 20 m/s gusty wind, 20 % heavy model, noise on; hold: 3 s of steady 20 m/s wind
RUN_FILES = {"requirement": "requirement_{name}", "hold_integral": "hold_wind20", "hold_p_only": "hold_wind20_p_only"}


def _run(name, case):
    key = (name, case)
    if key in _cache:
        return _cache[key]
    s = load_scenario(name)
    if case in RUN_FILES:  # the shipped run files, exactly as `simulate --config NAME` runs them
        run = load_run_config(RUN_FILES[case].format(name=name))
        assert run.scenario == name
        r = simulate_run(run)
    elif case in ("legacy_nominal", "legacy_pd"):  # the first round's plant and idealised feedback
        law = "inverse_dynamics" if case == "legacy_nominal" else "pd_legs"
        r = simulate_closed_loop(s, "paper", SimulationConfig(leg_model="ideal_force", exact_state_feedback=True,
                                                              controller=WorkspaceControllerConfig(law=law),
                                                              bushing_stiffness_n_per_m=1e9))
    _cache[key] = r
    return r


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_calibrated", "paper_10t"])
def test_paper_maneuver_in_20_m_s_wind_with_model_error_and_noise_meets_the_paper_bound(name):
    r = _run(name, "requirement")
    s = r.summary
    assert r.complete and s["leg_model"] == "series_elastic" and s["controller"] == "cascade"
    # Judged at the beam: the angle between the commanded and the actual dish axis, against the paper's bound
    # (no frequency in these runs). The largest roll/pitch/yaw component is reported beside it.
    assert s["pointing_requirement_deg"] == PAPER_BOUND_DEG and s["requirement_source"] == "paper"
    assert s["max_boresight_error_deg"] <= PAPER_BOUND_DEG and s["meets_requirement"]
    assert s["max_boresight_error_deg"] <= s["max_rotation_angle_deg"] * (1 + 1e-9)  # the axis moves less than R
    me = s["model_error"]  # the run's model error (the minimum set of the requirement)
    assert me["leg_stiffness"] <= -0.1 and me["joint_position_m"] >= 5e-5 and me["payload_mass"] >= 0.2
    assert not s["saturated"]
    # The 20 m/s wind was acting: the logged force averages the steady (gust-free) force of the wind model
    # along the logged poses within 25 % of its size (2 s of gusts average out only roughly: 13 % seen).
    from antenna_drake.control.wind import wind_wrench

    w = load_run_config(RUN_FILES["requirement"].format(name=name)).wind
    steady = wind_wrench(dataclasses.replace(w, turbulence_intensity=0.0), r.logs["platform_pose"], r.logs["time_s"])
    assert np.linalg.norm(steady[:, :3], axis=1).min() > 200.0
    F_mean, F_steady = r.logs["wind_wrench"][:, :3].mean(axis=0), steady[:, :3].mean(axis=0)
    assert np.linalg.norm(F_mean - F_steady) < 0.25 * np.linalg.norm(F_steady)
    # The slew really happened, measured on the true pose: final attitude within 0.05 deg of the target.
    np.testing.assert_allclose(np.degrees(r.logs["platform_pose"][-1, 3:] - r.logs["platform_pose"][0, 3:]),
                               [5, 10, 10], atol=0.05)
    # The sensors were noisy and delayed: the controller's estimate differs from the true pose.
    assert s["max_estimation_error_deg"] > 1e-3


def test_every_shipped_run_file_is_run_by_a_requirement_test():
    used = {RUN_FILES["requirement"].format(name=n) for n in ("paper_calibrated", "paper_10t")}
    used |= {RUN_FILES["hold_integral"], RUN_FILES["hold_p_only"]}
    assert set(shipped_run_names()) == used


def test_cli_config_takes_a_shipped_run_by_name(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "hold"
    assert main(["simulate", "--config", "hold_wind20", "--duration", "0.05", "--out", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["controller"] == "cascade" and s["leg_model"] == "series_elastic"
    meta = json.loads((out / "metadata.json").read_text())
    assert "mean_speed_m_s: 20.0" in meta["run_config_yaml"] and "scenario: paper_calibrated" in meta["run_config_yaml"]
    assert main(["simulate", "--config", "nosuch_run", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "no shipped run of that name" in err and "hold_wind20" in err and not (tmp_path / "x").exists()


@pytest.mark.slow
def test_integral_action_removes_the_steady_wind_offset():
    """Final boresight error (mean over the last 0.2 s) <= 0.005 deg after 3 s of steady 20 m/s wind; P-only is far
    worse."""
    i = _run("paper_calibrated", "hold_integral").summary
    p = _run("paper_calibrated", "hold_p_only").summary
    assert i["final_window_s"] == 0.2
    assert i["final_boresight_error_deg"] <= 0.005
    assert p["final_boresight_error_deg"] >= 10 * i["final_boresight_error_deg"]
    assert p["final_position_error_m"] > 1e-5  # the wind pushes the P-only loop off by tens of microns


def test_paper_law_acting_through_series_elastic_legs_goes_unstable():
    """The Fig. 11 law (25 Hz error dynamics, force commands) on the drives and springs: the health monitor stops it."""
    s = load_scenario("paper_calibrated")
    with pytest.raises(SimulationHealthError) as e:
        simulate_closed_loop(s, "paper", SimulationConfig(duration_s=1.0, controller=WorkspaceControllerConfig()))
    f = e.value.failure
    assert f.condition in ("actuator_speed", "spring_deflection", "actuator_saturation", "bushing_deflection")
    assert f.time_s < 1.0 and e.value.result.summary["max_tracking_error_deg"] > 10 * PAPER_BOUND_DEG / 10


@pytest.mark.slow
def test_first_round_plant_and_law_are_kept_for_comparison():
    """ideal_force legs + exact state: the first round's tiny error, and the leg PD law >= 10 x worse."""
    id_ = _run("paper_k1", "legacy_nominal").summary
    pd = _run("paper_k1", "legacy_pd").summary
    assert id_["leg_model"] == "ideal_force" and id_["max_tracking_error_deg"] <= 0.005
    assert pd["max_tracking_error_deg"] >= 10 * id_["max_tracking_error_deg"]


@pytest.mark.slow
def test_cli_simulate_writes_logs_and_refuses_non_empty_folder(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "paper_calibrated", "--maneuver", "paper", "--duration", "0.05",
                 "--out", str(out), "--json", "--plots"]) == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("max_tracking_error_deg", "max_position_error_m", "max_actuator_force_n", "saturated",
              "wall_time_s", "real_time_factor", "final_tracking_error_deg", "leg_model", "controller", "law",
              "complete", "files"):
        assert k in d
    assert d["leg_model"] == "series_elastic" and d["controller"] == "cascade"
    names = {p.name for p in out.iterdir()}
    assert {"closed_loop.npz", "closed_loop.csv", "metadata.json", "tracking_error.png",
            "actuator_forces.png"} <= names
    capsys.readouterr()
    bare = tmp_path / "bare"  # plots only when asked (--plots): they are most of a short run's process time
    assert main(["simulate", "--scenario", "paper_calibrated", "--duration", "0.02", "--out", str(bare)]) == 0
    assert {"closed_loop.npz", "closed_loop.csv", "metadata.json"} <= {p.name for p in bare.iterdir()}
    assert not list(bare.glob("*.png")) and "pass --plots" in capsys.readouterr().out
    meta = json.loads((out / "metadata.json").read_text())
    # the integrator chosen by the step rule (antenna_drake.control.stepping), recorded with its reasons
    assert meta["simulation"]["simulator_config"]["integration_scheme"] == "semi_explicit_euler"
    integ = meta["setup"]["integrator"]
    assert integ["steps_per_control_period"] * integ["step_s"] == pytest.approx(1e-3, rel=1e-12)
    assert integ["step_times_omega"] < integ["stability_limit"] and integ["step_matrix_spectral_radius"] < 1.001
    assert "drake" in meta["versions"]
    assert meta["leg_model"] == "series_elastic" and "controller: !CascadeControllerConfig" in meta["run_config_yaml"]
    logs = np.load(out / "closed_loop.npz")
    assert logs["actuator_forces_n"].shape == (51, 6)
    for k in ("encoder_leg_lengths_m", "load_cell_forces_n", "imu_attitude_rad", "estimated_pose",
              "commanded_forces_n", "platform_pose"):
        assert logs[k].shape[0] == 51
    # At rest at the initial position every leg pushes (carries weight).
    assert 0 < logs["actuator_forces_n"][0].min()
    assert main(["simulate", "--duration", "0.05", "--out", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err


@pytest.mark.slow
def test_metadata_run_yaml_reruns_the_same_run(tmp_path, capsys):
    """metadata.json records the resolved run as YAML; simulate --config of it gives identical logs."""
    from antenna_drake.cli import main

    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["simulate", "--scenario", "paper_10t", "--maneuver", "heave", "--duration", "0.05", "--wind-speed-m-s",
                 "12", "--sensor-seed", "4", "--set", "controller.pointing_bandwidth_fraction=0.08", "--no-plots",
                 "--out", str(a)]) == 0
    run_yaml = json.loads((a / "metadata.json").read_text())["run_config_yaml"]
    f = tmp_path / "run.yaml"
    f.write_text(run_yaml)
    assert main(["simulate", "--config", str(f), "--out", str(b)]) == 0
    capsys.readouterr()
    la, lb = np.load(a / "closed_loop.npz"), np.load(b / "closed_loop.npz")
    for k in la.files:
        np.testing.assert_array_equal(la[k], lb[k])
    assert "pointing_bandwidth_fraction: 0.08" in run_yaml and "mean_speed_m_s: 12.0" in run_yaml


@pytest.mark.parametrize("argv, msg", [
    (["--duration", "-1"], "--duration"),
    (["--maneuver", "loop"], "--maneuver"),
    (["--bushing-stiffness", "5"], "--bushing-stiffness"),
    (["--controller", "lqr"], "--controller"),
    (["--wind-speed-m-s", "99"], "--wind-speed-m-s = 99 is outside the allowed range [0, 60]"),
    (["--set", "controller.integral_gain_1_per_s=-1"], "controller.integral_gain_1_per_s = -1"),
    (["--set", "wind.mean_sped_m_s=3"], "did you mean 'wind.mean_speed_m_s'"),
    (["--config", "/no/such/run.yaml"], "run file /no/such/run.yaml: no such file"),
])
def test_cli_bad_arguments_name_the_option(argv, msg, tmp_path, capsys):
    from antenna_drake.cli import main

    try:
        rc = main(["simulate", "--out", str(tmp_path / "x"), *argv])
    except SystemExit as e:
        rc = e.code
    assert rc == 2
    assert msg in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_meshcat_option_writes_self_contained_animation(tmp_path):
    """--meshcat is optional and headless: it records the run and writes one HTML file."""
    import subprocess
    import sys

    out = tmp_path / "viz"
    r = subprocess.run([sys.executable, "-m", "antenna_drake.cli", "simulate", "--scenario", "paper_calibrated",
                        "--maneuver", "hold", "--duration", "0.02", "--out", str(out), "--meshcat", "--json",
                        "--no-plots"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    html = (out / "animation.html").read_text()
    assert len(html) > 100_000 and "<html" in html.lower() and "meshcat" in html.lower()
    assert summary["max_position_error_m"] < 1e-5


def test_controller_model_argument_still_accepted(scenario_k1):
    """The Python API's controller_model keeps working (a model object with actuator_forces_single)."""
    r = simulate_closed_loop(scenario_k1, "hold", SimulationConfig(duration_s=0.02),
                             controller_model=ClosedFormModel(scenario_k1))
    assert r.complete
