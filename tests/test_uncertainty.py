"""Uncertainty propagation: linearised vs Monte Carlo, zero ranges give zero bands, seeded reruns, the conditional
calibration against an independent joint computation, and the configuration's checks."""

import dataclasses

import numpy as np
import pytest

from antenna_drake.config.uncertainty import (
    UncertainQuantity,
    UncertaintyConfig,
    UncertaintyError,
    uncertainty_from_yaml_string,
)
from antenna_drake.uncertainty.inputs import InputError, build_input_model, conditional_calibration
from antenna_drake.uncertainty.metrics import StudyMetric
from antenna_drake.uncertainty.propagation import Entry, Study, propagate


class ReducedFrequencyMetric(StudyMetric):
    """Heave and first lateral frequency of the independent reduced model at home (numpy, fast)."""

    name = "reduced_frequency"
    columns = ("lateral_hz", "heave_hz")

    def compute(self, scenario, values):
        from antenna_drake.analysis.reduced import reduced_model

        r = reduced_model(scenario, scenario.home_pose)
        f = r.frequencies_hz
        heave = f[int(np.argmax(np.abs(r.mode_shapes[2]) / np.linalg.norm(r.mode_shapes[:3], axis=0).clip(1e-30)))]
        return {"lateral_hz": float(f[0]), "heave_hz": float(heave)}


def _normal(name, mean, std):
    return UncertainQuantity(name, "normal", mean=mean, std=std, source="test")


def _geometry_config(scale=1.0):
    return UncertaintyConfig(quantities=[_normal("base_radius_m", 1.0, 0.01 * scale),
                                         _normal("platform_radius_m", 0.55, 0.01 * scale),
                                         _normal("home_height_m", 1.25, 0.01 * scale)])


def _frequency_study():
    return Study("f", "reduced-model frequencies", ReducedFrequencyMetric(),
                 [Entry("lateral", "lateral_hz", "Hz"), Entry("heave", "heave_hz", "Hz")])


@pytest.mark.slow
def test_linearized_and_montecarlo_bands_agree_for_a_frequency(scenario_k1):
    """Normal inputs, a near-linear output: the 2.5/97.5 % points agree within 10 % of the band width."""
    inputs = build_input_model(scenario_k1, _geometry_config(), {})
    p = propagate(scenario_k1, _frequency_study(), inputs, method="both", samples=400, seed=11)
    assert p.num_ok == 400 and not p.failures
    for r in p.results:
        lin, mc = r.linearized, r.montecarlo
        width = lin.p97_5 - lin.p2_5
        assert width > 1e-3 * abs(lin.mean)  # a real band
        assert abs(mc.p2_5 - lin.p2_5) < 0.1 * width, r.entry.name
        assert abs(mc.p97_5 - lin.p97_5) < 0.1 * width, r.entry.name
        # The shares of the three independent inputs add up to the whole variance.
        assert sum(c.variance_share for c in r.contributions) == pytest.approx(1.0, abs=1e-9)


def test_linearized_band_scales_with_the_ranges_and_vanishes_with_them(scenario_k1):
    study = _frequency_study()
    stds = []
    for scale in (1.0, 0.5, 0.0):
        p = propagate(scenario_k1, study, build_input_model(scenario_k1, _geometry_config(scale), {}),
                      method="both", samples=8, seed=0)
        stds.append([r.linearized.std for r in p.results])
        if scale == 0.0:
            for r in p.results:
                assert r.montecarlo.p97_5 - r.montecarlo.p2_5 == 0.0 and r.linearized.std == 0.0
    np.testing.assert_allclose(np.array(stds[1]) / np.array(stds[0]), 0.5, rtol=0.02)


@pytest.mark.slow
def test_calibrated_band_shrinks_to_zero_when_every_range_does():
    """paper_calibrated, Table 2 study: zero-width ranges and exact frequencies leave no band at all."""
    from antenna_drake.config.uncertainty import load_uncertainty
    from antenna_drake.paper.predictions import default_uncertainty_path, predict

    cfg = load_uncertainty(default_uncertainty_path())
    zero = dataclasses.replace(cfg, frequency_uncertainty_rel=0.0, quantities=[
        dataclasses.replace(q, lower=q.distribution_mean(), upper=q.distribution_mean()) for q in cfg.quantities])
    p = predict("table2", "paper_calibrated", uncertainty=zero, samples=6, seed=1)
    assert p.num_ok == 6
    for r in p.results:
        assert r.linearized.std == 0.0
        assert r.montecarlo.p97_5 - r.montecarlo.p2_5 <= 1e-9 * abs(r.nominal), r.entry.name
    full = predict("table2", "paper_calibrated", uncertainty=cfg, method="linearized")
    assert min(r.linearized.std for r in full.results) > 0


@pytest.mark.slow
def test_seeded_reruns_are_identical():
    from antenna_drake.paper.predictions import predict

    a = predict("table2", samples=6, seed=5).to_dict()
    b = predict("table2", samples=6, seed=5).to_dict()
    c = predict("table2", samples=6, seed=6).to_dict()
    for d in (a, b, c):
        d.pop("wall_time_s")
    assert a == b
    assert a["entries"] != c["entries"]


def test_conditional_calibration_equals_the_joint_gaussian_posterior():
    """The block formulas (G, Sigma_p, C_a) against the inverse of the full joint precision matrix."""
    rng = np.random.default_rng(0)
    m, k, n = 5, 4, 6
    S_p, S_a = rng.normal(size=(m, k)), rng.normal(size=(m, n))
    sigma = 0.05
    prior_p = np.array([0.0, 0.0, 2.0, 0.5])  # two flat, two informative priors (precisions)
    var_a = rng.uniform(0.1, 1.0, n)
    Sig, G, C_a, _ = conditional_calibration(S_p, S_a, sigma, prior_p, var_a)
    J = np.hstack([S_a, S_p])
    Lam = J.T @ J / sigma**2 + np.diag(np.r_[1.0 / var_a, prior_p])
    joint = np.linalg.inv(Lam)
    np.testing.assert_allclose(C_a, joint[:n, :n], rtol=1e-8, atol=1e-12)
    # p given a: regression of the joint normal, E[ln p | a] = Cov(p, a) Cov(a)^-1 a, and its covariance.
    np.testing.assert_allclose(G, joint[n:, :n] @ np.linalg.inv(joint[:n, :n]), rtol=1e-7, atol=1e-10)
    cond = joint[n:, n:] - joint[n:, :n] @ np.linalg.inv(joint[:n, :n]) @ joint[:n, n:]
    np.testing.assert_allclose(Sig, cond, rtol=1e-7, atol=1e-12)
    # The model's prediction of the fitted data is never more uncertain than the data (linear-Gaussian).
    T = S_a + S_p @ G
    pred = T @ C_a @ T.T + S_p @ Sig @ S_p.T
    assert np.linalg.eigvalsh(pred).max() <= sigma**2 * (1 + 1e-9)


def test_config_checks_name_the_entry(scenario_k1):
    with pytest.raises(UncertaintyError, match=r"quantities\[0\] \(base_radius_m\): lower = 2 must be <= upper = 1"):
        uncertainty_from_yaml_string("quantities: [{parameter: base_radius_m, lower: 2, upper: 1, source: x}]")
    with pytest.raises(UncertaintyError, match=r"std is required for a normal distribution"):
        uncertainty_from_yaml_string("quantities: [{parameter: base_radius_m, distribution: normal, mean: 1, "
                                     "source: x}]")
    with pytest.raises(UncertaintyError, match=r"unknown key 'quantities\.lowr'|lowr"):
        uncertainty_from_yaml_string("quantities: [{parameter: base_radius_m, lowr: 1, upper: 2, source: x}]")
    with pytest.raises(UncertaintyError, match="source"):
        uncertainty_from_yaml_string("quantities: [{parameter: base_radius_m, lower: 1, upper: 2}]")
    bad = UncertaintyConfig(quantities=[_normal("base_radius", 1.0, 0.1)])
    with pytest.raises(InputError, match="unknown quantity 'base_radius'; did you mean 'base_radius_m'"):
        build_input_model(scenario_k1, bad, {})
    with pytest.raises(InputError, match="pose offset"):
        build_input_model(scenario_k1, UncertaintyConfig(quantities=[_normal("roll_deg", 0.0, 1.0)]), {})


def test_covariance_of_another_fit_is_refused(scenario_k1):
    """The calibrated scenario's covariance does not describe paper_k1 (no payload)."""
    from antenna_drake.calibration import covariance_path
    from antenna_drake.config.scenario import resolve_scenario_path
    from antenna_drake.config.uncertainty import load_covariance

    cov = load_covariance(covariance_path(resolve_scenario_path("paper_calibrated")))
    with pytest.raises(InputError, match="belongs to a fit"):
        build_input_model(scenario_k1, _geometry_config(), {}, cov, "paper_calibrated.covariance.yaml")
