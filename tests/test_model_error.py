"""Model error: the controller's model against the plant (config, model scenario, sensors, closed-form bias)."""

import dataclasses
import json

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake.config.model_error import ModelErrorConfig
from antenna_drake.config.run import SimulationConfig, load_run_config
from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.config.validation import ConfigError
from antenna_drake.control.model_error import controller_scenario, joint_offsets, sensor_errors, thermal_growth_m
from antenna_drake.control.simulate import scaled_model_scenario, simulate_closed_loop


@pytest.fixture(scope="module")
def cal():
    return load_scenario("paper_calibrated")


def test_exact_model_error_leaves_the_plant_scenario(cal):
    assert ModelErrorConfig().is_exact()
    assert controller_scenario(cal, ModelErrorConfig()) is None and sensor_errors(cal, ModelErrorConfig()) is None


@pytest.mark.parametrize("field,value,text", [
    ("leg_stiffness", 1.5, "model_error.leg_stiffness = 1.5 is outside"),
    ("joint_position_m", -1e-6, "model_error.joint_position_m"),
    ("leg_temperature_difference_k", float("nan"), "model_error.leg_temperature_difference_k"),
    ("base_joint_offsets_m", [[0.0, 0.0]], "model_error.base_joint_offsets_m must be 6 rows"),
])
def test_out_of_range_terms_name_the_field(field, value, text):
    with pytest.raises(ConfigError, match=text.replace(".", r"\.")):
        dataclasses.replace(ModelErrorConfig(), **{field: value}).validate()


def test_model_scenario_terms_are_relative_to_the_plant(cal):
    me = ModelErrorConfig(payload_mass=0.2, leg_stiffness=-0.1, reflected_mass=0.3, friction=-0.5)
    m = controller_scenario(cal, me)
    assert m.legs.stiffness_n_per_m == pytest.approx(0.9 * cal.legs.stiffness_n_per_m, rel=1e-15)
    assert m.actuator.reflected_mass_kg == pytest.approx(1.3 * cal.actuator.reflected_mass_kg, rel=1e-12)
    assert m.actuator.coulomb_friction_n == pytest.approx(0.5 * cal.actuator.coulomb_friction_n)
    assert m.actuator.viscous_friction_n_s_per_m == pytest.approx(0.5 * cal.actuator.viscous_friction_n_s_per_m)
    s12 = scaled_model_scenario(cal, 1.2)  # payload_mass 0.2 is the run file's model_scale 1.2
    assert m.payload.mass_kg == pytest.approx(s12.payload.mass_kg) and m.platform.mass_kg == s12.platform.mass_kg
    # the plant is untouched
    assert cal.legs.stiffness_n_per_m == load_scenario("paper_calibrated").legs.stiffness_n_per_m


def test_joint_offsets_have_the_stated_size_and_move_only_the_model(cal):
    me = ModelErrorConfig(joint_position_m=5e-5, joint_position_seed=3)
    dA, dB = joint_offsets(me)
    np.testing.assert_allclose(np.linalg.norm(np.r_[dA, dB], axis=1), 5e-5, rtol=1e-12)
    g, gm = cal.geometry(), controller_scenario(cal, me).geometry()
    np.testing.assert_allclose(gm.p_WA - g.p_WA, dA, atol=1e-15)
    np.testing.assert_allclose(gm.p_PB - g.p_PB, dB, atol=1e-15)
    assert not np.allclose(joint_offsets(ModelErrorConfig(joint_position_m=5e-5, joint_position_seed=4))[0], dA)
    explicit = [[1e-4, 0.0, 0.0]] * 6
    gx = controller_scenario(cal, ModelErrorConfig(base_joint_offsets_m=explicit)).geometry()
    np.testing.assert_allclose(gx.p_WA - g.p_WA, explicit, atol=1e-15)
    np.testing.assert_allclose(gx.p_PB, g.p_PB, atol=0)


def test_thermal_growth_spans_the_temperature_difference(cal):
    me = ModelErrorConfig(leg_temperature_difference_k=5.0, thermal_gradient_azimuth_deg=30.0,
                          leg_expansion_coefficient_per_k=1.2e-5)
    d = thermal_growth_m(cal, me)
    L = kin.inverse_kinematics(cal.geometry(), cal.geometry().home_pose).lengths[0]
    T = d / (1.2e-5 * L)  # each leg's temperature offset, K
    assert T.max() - T.min() == pytest.approx(5.0, rel=1e-12)
    assert T.mean() == pytest.approx(0.0, abs=1e-12)


def test_sensors_read_with_the_stated_scale_and_growth(cal):
    from pydrake.systems.framework import DiagramBuilder

    from antenna_drake.control.sensors import SensorSuite
    from antenna_drake.plant import build_plant

    ap = build_plant(cal, DiagramBuilder(), series_elastic=True)
    me = ModelErrorConfig(encoder_scale=2e-3, load_cell_scale=-0.01, leg_temperature_difference_k=4.0)
    err = sensor_errors(cal, me)
    x = np.random.default_rng(0).normal(0.0, 1e-3, ap.plant.num_positions() + ap.plant.num_velocities())
    exact = SensorSuite(ap, SensorsConfig()).true_values(x)
    wrong = SensorSuite(ap, SensorsConfig(), err).true_values(x)
    home = ap.home_lengths_m
    growth = thermal_growth_m(cal, me)
    np.testing.assert_allclose(wrong["encoder_leg_lengths"], home - growth + 1.002 * (exact["encoder_leg_lengths"] - home),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(wrong["load_cell_forces"], 0.99 * exact["load_cell_forces"], rtol=1e-14)
    np.testing.assert_array_equal(wrong["imu_attitude"], exact["imu_attitude"])


@pytest.mark.slow
def test_hold_settles_where_the_models_kinematics_put_it(cal):
    """Joint positions and thermal growth the controller does not know: the integral drives its estimate
    (the model's forward kinematics of the encoder lengths) to the desired pose, so the true pose settles at
    X = FK_plant(IK_model(X_d) + growth), computed here by the kinematics alone."""
    me = ModelErrorConfig(joint_position_m=5e-5, joint_position_seed=2, leg_temperature_difference_k=5.0)
    r = simulate_closed_loop(cal, "hold", SimulationConfig(duration_s=3.0, sensors=SensorsConfig(noise=False),
                                                           model_error=me))
    g, gm = cal.geometry(), controller_scenario(cal, me).geometry()
    X_d = g.home_pose
    l_true = kin.inverse_kinematics(gm, X_d).lengths[0] + thermal_growth_m(cal, me)
    X = kin.forward_kinematics(g, l_true, X_d).pose[0]
    X_sim = r.logs["platform_pose"][-200:].mean(axis=0)
    from antenna_drake.pointing import boresight_errors_rad

    b_pred = float(np.degrees(boresight_errors_rad(kin.rpy_to_rotation(X_d[3:]), kin.rpy_to_rotation(X[3:]))[0]))
    b_sim = r.summary["final_boresight_error_deg"]
    assert b_pred > 1e-3  # a visible bias (50 um on a 1.1 m base, 5 K on 1.3 m legs)
    assert b_sim == pytest.approx(b_pred, rel=0.05)
    np.testing.assert_allclose(X_sim[3:], X[3:], atol=0.05 * np.abs(X[3:] - X_d[3:]).max())
    assert r.summary["model_error"]["joint_position_m"] == 5e-5


def test_requirement_runs_state_the_model_error_set():
    for name in ("requirement_paper_calibrated", "requirement_paper_10t"):
        me = load_run_config(name).model_error
        assert me.leg_stiffness <= -0.1 and me.joint_position_m >= 5e-5 and me.payload_mass >= 0.2


def test_model_scale_and_payload_mass_together_are_refused(tmp_path):
    p = tmp_path / "run.yaml"
    p.write_text("model_scale: 1.2\nmodel_error: {payload_mass: 0.2}\n")
    with pytest.raises(ConfigError, match="give one of them"):
        load_run_config(p)


@pytest.mark.slow
def test_cli_model_error_is_reported_and_reruns_bit_identical(tmp_path, capsys):
    from antenna_drake.cli import main
    from antenna_drake.control.simulate import simulate_run

    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "paper_calibrated", "--duration", "0.05", "--out", str(out), "--json",
                 "--model-error", "leg_stiffness=-0.1", "--model-error", "joint_position_m=5e-5"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["model_error"]["leg_stiffness"] == -0.1 and d["model_error"]["joint_position_m"] == 5e-5
    assert d["limit_cycle"]["analysed"] is False  # 0.05 s: no settled window to look at
    meta = json.loads((out / "metadata.json").read_text())
    rerun_file = tmp_path / "rerun.yaml"
    rerun_file.write_text(meta["run_config_yaml"])
    rerun = load_run_config(rerun_file)
    assert rerun.model_error == ModelErrorConfig(leg_stiffness=-0.1, joint_position_m=5e-5)
    r = simulate_run(rerun)
    logged = np.load(out / "closed_loop.npz")
    np.testing.assert_array_equal(r.logs["platform_pose"], logged["platform_pose"])
    for bad, text in ((["--model-error", "no_such=1"], "unknown key 'no_such'"),
                      (["--model-error", "leg_stiffness"], "give KEY=VALUE"),
                      (["--model-error", "leg_stiffness=-2"], "model_error.leg_stiffness = -2"),
                      (["--model-error", "friction=0.1", "--set", "model_error.friction=0.2"], "both set")):
        dest = tmp_path / "bad"
        assert main(["simulate", "--duration", "0.05", "--out", str(dest), *bad]) == 2
        assert text in capsys.readouterr().err and not dest.exists()


def test_study_parameters_are_the_model_error_terms():
    from antenna_drake.paper.predictions import ALL_STUDY_PARAMETERS, make_study
    from antenna_drake.uncertainty.model_error import STUDY_PARAMETERS, TERMS, model_error_from_values

    st = make_study("control")
    assert set(STUDY_PARAMETERS) <= set(ALL_STUDY_PARAMETERS) and set(st.parameters) == set(STUDY_PARAMETERS)
    assert set(TERMS) <= {f.name for f in dataclasses.fields(ModelErrorConfig)}
    me = model_error_from_values({"model_error_leg_stiffness": -0.05, "swing_period_s": 3.0})
    assert me == ModelErrorConfig(leg_stiffness=-0.05)


@pytest.mark.slow
def test_control_study_propagates_a_model_error_range_to_the_boresight_error(cal):
    """Linearised propagation of one model-error range (uniform 0-50 um joint positions) to the boresight error:
    the band's standard deviation equals |dy/dx| sigma from two direct runs at mean +- h, and the term is ranked."""
    import math

    from antenna_drake.config.uncertainty import UncertainQuantity, UncertaintyConfig
    from antenna_drake.paper.predictions import control_study, predict
    from antenna_drake.uncertainty.metrics import closed_loop_metrics
    from antenna_drake.uncertainty.propagation import FD_STEP_STD

    q = UncertainQuantity(parameter="model_error_joint_position_m", distribution="uniform", lower=0.0, upper=5e-5,
                          source="test: 0-50 um")
    cfg = UncertaintyConfig(description="test", quantities=[q], calibration_covariance="none")
    st = control_study(controller_scenario=cal, duration_s=0.3)
    p = predict(st, "paper_calibrated", uncertainty=cfg, method="linearized")
    d = p.to_dict()
    e = next(x for x in d["entries"] if x["name"] == "control.max_boresight_error_deg")
    sigma = 5e-5 / math.sqrt(12.0)
    h = FD_STEP_STD * sigma
    y = [closed_loop_metrics(cal, "paper", 0.3, cal, model_error=ModelErrorConfig(joint_position_m=2.5e-5 + s * h))
         ["max_boresight_error_deg"] for s in (1.0, -1.0)]
    assert e["std"] == pytest.approx(abs(y[0] - y[1]) / (2 * h) * sigma, rel=1e-6)
    assert e["std"] > 0 and e["p97_5"] > e["p2_5"]
    assert d["ranking"][0]["parameter"] == "model_error_joint_position_m"
