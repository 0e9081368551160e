"""Model updating: recovers known parameters, reports sensitivities and identifiability."""

import numpy as np
import pytest

from antenna_drake.calibration import CalibrationError, calibrate, get_parameter, set_parameters


def spring_mass_model(s):
    """A closed-form stand-in with known structure: heave sqrt(k/m), yaw sqrt(k r^2/Izz), tilt sqrt(k r^2/I_t)."""
    k = 6 * s.legs.stiffness_n_per_m
    m = s.payload.mass_kg + s.platform.mass_kg
    I = s.payload.inertia_kg_m2
    r = 0.5
    f = np.sqrt([k / m, 0.3 * k * r**2 / (I[2] + 10.0), 0.5 * k * r**2 / (I[0] + 17.0 + m * s.payload.com_m[2] ** 2)])
    return np.sort(f / (2 * np.pi))


@pytest.fixture
def payload_scenario(scenario_k1):
    return set_parameters(scenario_k1, {"payload_mass_kg": 1000.0, "payload_transverse_inertia_kg_m2": 300.0,
                                        "payload_izz_kg_m2": 400.0, "payload_com_z_m": 0.3})


def test_recovers_known_parameters(payload_scenario):
    truth = {"payload_mass_kg": 2300.0, "payload_izz_kg_m2": 900.0, "payload_transverse_inertia_kg_m2": 700.0}
    target = spring_mass_model(set_parameters(payload_scenario, truth))
    res = calibrate(payload_scenario, target, {k: (10.0, 1e5) for k in truth}, frequency_model=spring_mass_model)
    assert res.success
    for k, v in truth.items():
        assert res.fitted[k] == pytest.approx(v, rel=1e-6)
    assert res.max_relative_error < 1e-9
    assert all(res.identifiable.values())
    # Sensitivity of heave to mass is -1/2 in log-log form (f ~ m^-1/2), independent of the code under test.
    m_total = truth["payload_mass_kg"] + payload_scenario.platform.mass_kg
    j = res.parameter_names.index("payload_mass_kg")
    f_heave = np.sqrt(6 * payload_scenario.legs.stiffness_n_per_m / m_total) / (2 * np.pi)
    i = int(np.argmin(np.abs(res.fitted_hz - f_heave)))
    assert res.sensitivity[i, j] == pytest.approx(-0.5 * truth["payload_mass_kg"] / m_total, rel=1e-4)
    assert get_parameter(res.scenario, "payload_mass_kg") == pytest.approx(2300.0, rel=1e-6)


def test_unidentifiable_pair_is_reported(payload_scenario):
    """Leg stiffness and payload mass both shift only the heave mode: with only that mode they are not separable."""

    def km_only(s):
        return np.array([np.sqrt(s.legs.stiffness_n_per_m / (s.payload.mass_kg + s.platform.mass_kg))])

    res = calibrate(payload_scenario, [100.0], {"payload_mass_kg": (10, 1e5), "leg_stiffness_n_per_m": (1e5, 1e10)},
                    frequency_model=km_only)
    assert res.max_relative_error < 1e-8  # a fit exists...
    assert not any(res.identifiable.values())  # ...but it is not unique
    assert res.singular_values.size == 1 or res.singular_values[-1] < 1e-6 * res.singular_values[0]


def test_bad_input_names_argument(payload_scenario):
    with pytest.raises(CalibrationError, match="target_hz .* > 0 Hz"):
        calibrate(payload_scenario, [-1.0], {"payload_mass_kg": (1, 10)}, frequency_model=spring_mass_model)
    with pytest.raises(CalibrationError, match="unknown parameter 'payload_colour'"):
        calibrate(payload_scenario, [1.0], {"payload_colour": (1, 10)}, frequency_model=spring_mass_model)
    with pytest.raises(CalibrationError, match=r"bounds \(10, 1\) must satisfy 0 < lower < upper"):
        calibrate(payload_scenario, [1.0], {"payload_mass_kg": (10, 1)}, frequency_model=spring_mass_model)
    with pytest.raises(CalibrationError, match="give at least one parameter"):
        calibrate(payload_scenario, [1.0], {}, frequency_model=spring_mass_model)


@pytest.mark.slow
def test_shipped_calibrated_scenario_is_the_fit():
    """paper_calibrated.yaml is what calibrate_paper() computes (not typed in), and it matches the fitted row."""
    from antenna_drake.analysis.modal import modal_analysis
    from antenna_drake.config.scenario import load_scenario
    from antenna_drake.paper.calibration import calibrate_paper
    from antenna_drake.paper.values import TABLE3_FREQUENCIES_HZ

    shipped = load_scenario("paper_calibrated")
    fresh = calibrate_paper()
    assert fresh.success
    np.testing.assert_allclose(shipped.payload.inertia_kg_m2, fresh.scenario.payload.inertia_kg_m2, rtol=1e-6)
    assert shipped.payload.mass_kg == pytest.approx(fresh.scenario.payload.mass_kg, rel=1e-6)
    assert shipped.payload.com_m[2] == pytest.approx(fresh.scenario.payload.com_m[2], rel=1e-4)
    target = np.array(TABLE3_FREQUENCIES_HZ[("initial", "K1")])
    for method in ("rigid_loop", "linearize"):
        f = modal_analysis(shipped, shipped.home_pose, method=method).frequencies_hz[:5]
        assert np.max(np.abs(f - target) / target) < 0.01, method
    # The shipped covariance is the fresh fit's: same parameters, values, sensitivities and covariance.
    from antenna_drake.calibration import covariance_path
    from antenna_drake.config.scenario import resolve_scenario_path
    from antenna_drake.config.uncertainty import load_covariance

    cov = load_covariance(covariance_path(resolve_scenario_path("paper_calibrated")))
    assert cov.parameters == fresh.parameter_names and cov.scenario == "paper_calibrated"
    np.testing.assert_allclose(cov.values, [fresh.fitted[n] for n in fresh.parameter_names], rtol=1e-6)
    np.testing.assert_allclose(cov.sensitivity, fresh.sensitivity, rtol=1e-4, atol=1e-8)
    np.testing.assert_allclose(cov.log_covariance, fresh.log_covariance, rtol=1e-3, atol=1e-12)
    # ...and it is sigma^2 (S^T S)^-1 of its own sensitivities (computed here independently).
    S = np.array(cov.sensitivity)
    np.testing.assert_allclose(cov.log_covariance, cov.frequency_uncertainty_rel ** 2 * np.linalg.inv(S.T @ S),
                               rtol=1e-8)


@pytest.mark.slow
def test_calibrate_cli_writes_the_covariance_beside_the_scenario(tmp_path, capsys):
    """calibrate --out writes FILE.yaml and FILE.covariance.yaml; the covariance scales with the stated uncertainty."""
    import json

    from antenna_drake.cli import main
    from antenna_drake.config.scenario import load_scenario
    from antenna_drake.config.uncertainty import load_covariance

    out = tmp_path / "fit.yaml"
    assert main(["calibrate", "--scenario", "paper_calibrated", "--target-hz", "12.38,12.39,22.53",
                 "--param", "payload_mass_fixed_inertia_kg=100:20000", "--param", "payload_izz_kg_m2=10:20000",
                 "--uncertainty", "0.01", "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["covariance_path"] == str(tmp_path / "fit.covariance.yaml")
    cov = load_covariance(d["covariance_path"])
    assert cov.frequency_uncertainty_rel == 0.01 and cov.scenario == "fit"
    np.testing.assert_allclose(cov.log_covariance, d["log_covariance"], rtol=1e-12)
    S = np.array(cov.sensitivity)
    np.testing.assert_allclose(cov.log_covariance, 1e-4 * np.linalg.inv(S.T @ S), rtol=1e-8)
    assert load_scenario(str(out)).payload.mass_kg == pytest.approx(cov.values[0], rel=1e-9)
    # A second run refuses to overwrite either file.
    assert main(["calibrate", "--target-hz", "12.4", "--param", "payload_mass_kg=100:20000", "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
