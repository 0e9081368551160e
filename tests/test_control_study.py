"""Pointing error budget, operating envelope, the loop along a maneuver and the report's control study.

Physics that could fail: the budget's simulated wind and noise terms against the linear loop's
predictions; the structural term's assumption (error linear in the compliance) against a third
stiffness; the steady wind error's V^2 scaling in simulation; the linear recursion against the
frequency response and the stationary covariance; the superposition against a simulation at
another wind speed.
"""

import dataclasses
import json

import numpy as np
import pytest

from antenna_drake.config.controllers import CascadeControllerConfig
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.config.wind import WindConfig
from antenna_drake.control.simulate import scaled_model_scenario
from antenna_drake.control.wind import wind_wrench
from antenna_drake.loop_analysis import loop as L
from antenna_drake.loop_analysis.envelope import gust_rms, steady_error, validate, wind_envelope
from antenna_drake.loop_analysis.loop_response import build_path_loop, sensor_error_std, stationary_std
from antenna_drake.loop_analysis.pointing_budget import (
    BudgetSetup,
    derived_gains,
    ideal_sensors,
    pointing_budget,
    stiff_variant,
)
from antenna_drake.loop_analysis.runs import RunSpec, run_all

BOUND_DEG = 0.05  # the paper's +-0.05 deg (given)
NODES = (0.0, 0.5, 1.0)


@pytest.fixture(scope="module")
def calibrated():
    return load_scenario("paper_calibrated")


@pytest.fixture(scope="module")
def budget(calibrated):
    """The budget of the requirement run on paper_calibrated (five simulations of the paper maneuver)."""
    return pointing_budget(calibrated, BudgetSetup(nodes=NODES))


@pytest.fixture(scope="module")
def home_loop(calibrated):
    """The cascade's loop at the initial position (one node) under the hold maneuver."""
    return build_path_loop(calibrated, "hold", nodes=(0.0,))


@pytest.mark.slow
def test_budget_wind_term_agrees_with_the_linear_loop(budget):
    """Simulated wind term (run with wind minus the same run without) against the loop frozen along the slew."""
    w = budget.contribution("wind")
    assert w.max_deg > 0.1 * budget.measured_boresight_max_deg  # the 20 m/s wind is a term that matters here
    assert w.linear_max_deg == pytest.approx(w.max_deg, rel=0.03)  # measured 0.1 %
    assert w.linear_rms_deg == pytest.approx(w.rms_deg, rel=0.05)  # measured 1 %
    # Mean and gusts are the linear parts of the same response: the gust term is what the gusts add.
    mean, gust = budget.contribution("wind_mean"), budget.contribution("wind_gusts")
    assert 0 < gust.linear_max_deg < mean.linear_max_deg <= w.linear_max_deg + gust.linear_max_deg + 1e-12


@pytest.mark.slow
def test_budget_noise_term_agrees_with_the_loop_covariance(budget):
    """The simulated noise term's RMS against the stationary RMS of the loop driven by the readings' errors."""
    n = budget.contribution("noise")
    assert n.linear_rms_deg == pytest.approx(n.rms_deg, rel=0.3)  # 2 s of correlated noise; measured 2 %
    assert n.max_deg < 1e-3 * BOUND_DEG  # noise and quantisation are negligible here


@pytest.mark.slow
def test_contributions_combine_consistently_with_the_total(budget):
    """The chain adds up to the measured signal; max and RSS bracket the measured total as they must."""
    total = budget.runs["total"].rpy_error_deg
    np.testing.assert_allclose(sum(c.signal_deg for c in budget.chain), total, rtol=0, atol=1e-15)
    assert budget.measured_max_deg == pytest.approx(budget.runs["total"].summary["max_tracking_error_deg"], rel=1e-12)
    assert budget.measured_max_deg <= budget.sum_of_max_deg + 1e-15  # triangle inequality
    assert max(c.max_deg for c in budget.chain) <= budget.sum_of_max_deg
    # The envelope's superposition (no-wind run + linear wind) predicts the measured total (measured 0.2 %).
    assert budget.predicted_max_deg == pytest.approx(budget.measured_max_deg, rel=0.02)
    assert budget.measured_max_deg <= BOUND_DEG
    # At the beam: the lines mapped to boresight error vectors add up to the mapped total, whose length is the
    # run's exact boresight error to small-angle accuracy (errors of 1e-4 rad: relative 1e-6 expected, 1e-4 allowed).
    run = budget.runs["total"]
    mapped = run.boresight_vectors_deg(sum(c.signal_deg for c in budget.chain))
    np.testing.assert_allclose(mapped, run.boresight_vectors_deg(), rtol=0, atol=1e-15)
    assert budget.measured_boresight_max_deg == run.summary["max_boresight_error_deg"]
    assert np.linalg.norm(mapped, axis=1).max() == pytest.approx(budget.measured_boresight_max_deg, rel=1e-4)
    assert budget.measured_boresight_max_deg <= budget.sum_of_boresight_max_deg + 1e-12
    assert budget.predicted_boresight_max_deg == pytest.approx(budget.measured_boresight_max_deg, rel=0.02)
    assert budget.measured_boresight_max_deg <= BOUND_DEG


@pytest.mark.slow
def test_structural_term_is_linear_in_the_compliance(budget, calibrated):
    """A third stiffness (x1.5) lies on the line through the nominal and x2 servo runs (the budget's assumption)."""
    ideal = ideal_sensors(SensorsConfig())
    stiff, held, k_b = stiff_variant(calibrated, CascadeControllerConfig(), 1.5, ideal)
    r = run_all([RunSpec("x1.5", stiff, SimulationConfig(sensors=ideal, controller=held,
                                                         bushing_stiffness_n_per_m=k_b))])["x1.5"]
    g = budget.contribution("structural").signal_deg
    predicted = budget.contribution("servo").signal_deg + g / 1.5
    assert np.abs(predicted - r.rpy_error_deg).max() < 0.15 * np.abs(g).max()  # measured 6 %
    assert np.abs(g).max() > 3 * np.abs(predicted - r.rpy_error_deg).max()


def test_stiff_variant_holds_the_nominal_gains(calibrated):
    """The stiff run's controller really is the nominal one: every derived gain equal; IFF must stay active."""
    c = CascadeControllerConfig()
    stiff, held, _ = stiff_variant(calibrated, c, 2.0)
    g0, g1 = derived_gains(calibrated, c), derived_gains(stiff, held)
    for k in ("servo_kp_n_per_m", "servo_kv_n_s_per_m", "integral_gain_1_per_s", "iff_gain_m_per_n_s",
              "iff_leak_rad_s", "iff_highpass_rad_s"):
        assert g1[k] == pytest.approx(g0[k], rel=1e-12), k
    assert g1["first_mode_hz"] > 1.3 * g0["first_mode_hz"]  # the structure did get stiffer
    with pytest.raises(ValueError, match="switch integral force feedback off"):
        stiff_variant(calibrated, c, 10.0)


@pytest.mark.slow
def test_steady_wind_error_scales_with_v_squared_in_simulation(calibrated):
    """Without integral action a steady wind leaves an offset: simulated at 10 and 20 m/s, ratio 4, as predicted.

    Sensors without quantisation (the offset is a fraction of a micron at the legs, a few encoder steps) and no
    Coulomb friction (its stiction holds a part of so small an offset): the linear loop's steady state."""
    p_only = CascadeControllerConfig(integral_action=False)
    specs = [RunSpec(f"v{v:g}", calibrated, SimulationConfig(
        duration_s=3.0, controller=p_only, sensors=ideal_sensors(SensorsConfig()), coulomb_friction=False,
        wind=WindConfig(mean_speed_m_s=v, turbulence_intensity=0.0)), None, "hold") for v in (10.0, 20.0)]
    r = run_all(specs)
    final = {v: r[f"v{v:g}"].summary["final_tracking_error_deg"] for v in (10.0, 20.0)}
    assert final[20.0] / final[10.0] == pytest.approx(4.0, rel=0.02)  # dynamic pressure
    pl = build_path_loop(calibrated, "hold", p_only, nodes=(0.0,))
    lin = steady_error(pl, WindConfig(), [10.0, 20.0])
    assert lin[1] / lin[0] == pytest.approx(4.0, rel=1e-9)
    for k, v in enumerate((10.0, 20.0)):
        assert final[v] == pytest.approx(lin[k], rel=0.05), v
    assert final[20.0] > 1e-4  # a real offset (the integral's absence), not numerical noise


@pytest.mark.slow
def test_envelope_superposition_matches_a_simulation_at_another_speed(budget, calibrated):
    """The envelope predicts a 25 m/s run (not used to build it) from the no-wind run and the linear loop."""
    wind = WindConfig(mean_speed_m_s=25.0)
    r = run_all([RunSpec("v25", calibrated, SimulationConfig(wind=wind), scaled_model_scenario(calibrated, 1.2))])
    env = wind_envelope(budget.path_loop, budget.runs["no_wind"], wind, speeds=[0.0, 10.0, 25.0])
    rows = validate(env, budget.path_loop, budget.runs["no_wind"], {25.0: r["v25"]}, wind)
    assert rows[0]["predicted_max_deg"] == pytest.approx(rows[0]["simulated_max_deg"], rel=0.02)
    assert rows[0]["linear_wind_max_deg"] == pytest.approx(rows[0]["simulated_wind_max_deg"], rel=0.05)
    assert env.at(25.0) == pytest.approx(rows[0]["predicted_max_deg"], rel=1e-9)
    assert env.exceeds_at_m_s is None and env.bound_speed_lower_estimate_m_s > 25.0
    # the same at the beam: the superposition's boresight maximum against the simulated run's
    assert rows[0]["predicted_boresight_max_deg"] == pytest.approx(rows[0]["simulated_boresight_max_deg"], rel=0.02)
    assert env.boresight_at(25.0) == pytest.approx(rows[0]["predicted_boresight_max_deg"], rel=1e-9)


def test_path_loop_recursion_matches_the_frequency_response(home_loop):
    """A held sinusoidal wind force through the one-node recursion: steady amplitude = |H| of loop.py."""
    f, amp = 2.0, 500.0
    lp = home_loop.loops[0]
    t = np.arange(4001) * lp.T
    r_cp = np.array([0.0, 0.0, 0.25])
    F = amp * np.sin(2 * np.pi * f * t)
    w = np.zeros((t.size, 6))
    w[:, 0] = F
    w[:, 3:] = np.cross(r_cp, [1.0, 0.0, 0.0])[None] * F[:, None]
    e = np.degrees(home_loop.response(t, w))[:, 1]
    m = t > 2.0
    basis = np.column_stack([np.sin(2 * np.pi * f * t[m]), np.cos(2 * np.pi * f * t[m]), np.ones(m.sum())])
    fitted = np.hypot(*np.linalg.lstsq(basis, e[m], rcond=None)[0][:2]) / amp
    pred = L.disturbance_response(lp, 0.0, r_cp, [f])["rotation_error_deg_per_n"][0][1]
    assert fitted == pytest.approx(pred, rel=1e-3)


@pytest.mark.slow
def test_stationary_std_matches_a_long_realisation(home_loop):
    """The covariance by squared Smith iteration against the sample std of 30 s of white reading errors."""
    std = sensor_error_std(SensorsConfig())
    pred = np.degrees(stationary_std(home_loop.A[0], home_loop.B_n, home_loop.C_rpy, std))
    t = np.arange(30001) * home_loop.T
    e = np.degrees(home_loop.response(t, sensor_errors=np.random.default_rng(7).standard_normal((t.size, 12)) * std))
    np.testing.assert_allclose(e[1000:].std(axis=0), pred, rtol=0.05)


@pytest.mark.slow
def test_gust_rms_from_the_spectrum_matches_the_harmonic_realisation(home_loop, calibrated):
    """Stationary gust RMS (frequency response x Kaimal spectrum) against 60 s of the seeded gusts (pitch)."""
    wind = WindConfig(mean_speed_m_s=15.0, turbulence_intensity=0.05, seed=4)
    t = np.arange(60001) * home_loop.T
    X = home_loop.desired_poses(t)
    gusts = home_loop.response(t, wind_wrench(wind, X, t)) - home_loop.response(
        t, wind_wrench(dataclasses.replace(wind, turbulence_intensity=0.0), X, t))
    sim_rms = np.degrees(gusts[5000:, 1].std())
    pred = gust_rms(home_loop.loops[0], wind, [15.0], calibrated.home_pose, axis=1)[0]
    assert pred == pytest.approx(sim_rms, rel=0.15)  # a 64-harmonic realisation, drag linearised


@pytest.mark.slow
def test_short_control_study_writes_consistent_tables(tmp_path):
    """reproduce --short --only control: every control table and figure, the numbers consistent across tables."""
    import csv

    from antenna_drake.paper import reproduce

    out = tmp_path / "c"
    summary = reproduce.run(reproduce.ReproduceOptions(out=out, short=True, only=("control",)))
    files = {p.name for p in out.iterdir()}
    for t in ("tracking_error", "control_margins", "control_pose_margins", "pointing_budget", "operating_envelope",
              "envelope_validation"):
        assert {f"{t}.csv", f"{t}.md"} <= files, t
    for fig in ("fig12_tracking_error", "control_loop_bode", "control_disturbance_response", "pointing_budget",
                "operating_envelope"):
        assert f"{fig}.png" in files, fig
    c = summary["studies"]["control"]
    b = c["budget"]["paper_calibrated"]
    track = {(r["scenario"], r["controller"]): r for r in csv.DictReader((out / "tracking_error.csv").open())}
    assert float(track[("paper_calibrated", "cascade")]["max (deg)"]) == pytest.approx(b["measured_max_deg"])
    budget_rows = {r["contribution"]: r for r in csv.DictReader((out / "pointing_budget.csv").open())}
    assert float(budget_rows["measured total"]["paper_calibrated max (deg)"]) == pytest.approx(b["measured_max_deg"])
    assert float(track[("paper_calibrated", "cascade")]["max boresight (deg)"]) == pytest.approx(
        b["measured_boresight_max_deg"])
    assert float(budget_rows["measured total"]["paper_calibrated boresight max (deg)"]) == pytest.approx(
        b["measured_boresight_max_deg"])
    val = next(csv.DictReader((out / "envelope_validation.csv").open()))
    assert float(val["simulated max (deg)"]) == pytest.approx(b["measured_max_deg"])
    assert float(val["predicted max (deg)"]) == pytest.approx(b["predicted_max_deg"])
    margins = list(csv.DictReader((out / "control_margins.csv").open()))
    law = {r["controller"]: r for r in margins if r["scenario"] == "paper_calibrated"}
    assert law["cascade"]["stable"] == "True" and law["inverse_dynamics"]["stable"] == "False"
    # all drives at once: a disk inside the gain interval; the pose table agrees with the summary
    cas = law["cascade"]
    assert float(cas["gain interval low (dB)"]) < -float(cas["all drives: disk margin (+-dB)"]) < 0
    pm = c["pose_margins"]["paper_calibrated: maneuver"]
    row = next(r for r in csv.DictReader((out / "control_pose_margins.csv").open())
               if r["scenario"] == "paper_calibrated" and r["pose set"] == "maneuver")
    assert float(row["disk margin (+-deg)"]) == pytest.approx(pm["disk_margin_deg"], rel=1e-3)
    assert float(row["delay margin (ms)"]) == pytest.approx(pm["delay_margin_ms"], rel=1e-3)
    assert row["meets the margin requirement"] == str(pm["disk_margin_db"] >= 6 and pm["disk_margin_deg"] >= 40
                                                      and pm["delay_margin_ms"] >= 2e3 * pm["control_period_s"])
    json.dumps(c)  # the summary is JSON-ready


def test_envelope_table_rows_follow_the_study_order():
    """The operating-envelope table lists its rows in the study's order, not in a set's (string-hash) order."""
    from types import SimpleNamespace

    from antenna_drake.paper.control_study import TABLE_SPEEDS, _envelope_tables

    names = [f"scenario_{k}" for k in range(8)]  # 8 names: a hash order equal to this one by chance is 1 in 40320
    speeds = np.array(TABLE_SPEEDS)
    env = SimpleNamespace(speeds_m_s=speeds, exceeds_at_m_s=None, bound_speed_lower_estimate_m_s=100.0,
                          max_error_deg=0.01 + 0 * speeds, steady_error_deg=0 * speeds, gust_rms_deg=0 * speeds,
                          validation=[])
    envelopes = {(n, "cascade"): env for n in names}
    path = {(n, "cascade"): SimpleNamespace(stability=lambda: (0.99, 0)) for n in names}
    loops = {n: {"inverse_dynamics": {"stable": False, "max_abs_z": 1.07}} for n in names}
    table, _ = _envelope_tables(envelopes, loops, path, 0.05)
    rows = [(r[0], r[1]) for r in table.rows]
    assert rows == [(n, "cascade") for n in names] + [(n, "inverse_dynamics") for n in names]


@pytest.mark.slow
def test_closed_loop_metric_uses_the_design_scenario_for_gains_and_model(calibrated):
    """A controller designed for the nominal mount flying a stiffer drawn mount: gains and model are the design's."""
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.control.simulate import simulate_closed_loop
    from antenna_drake.paper.control_study import short_maneuver
    from antenna_drake.uncertainty.metrics import closed_loop_metrics

    drawn = dataclasses.replace(calibrated, legs=dataclasses.replace(
        calibrated.legs, stiffness_n_per_m=1.3 * calibrated.legs.stiffness_n_per_m))
    man = short_maneuver(0.2)
    m = closed_loop_metrics(drawn, man, None, calibrated)
    designed = simulate_closed_loop(drawn, man, SimulationConfig(), controller_scenario=calibrated).summary
    tuned = simulate_closed_loop(drawn, man, SimulationConfig(), controller_model=ClosedFormModel(calibrated)).summary
    assert m["max_tracking_error_deg"] == pytest.approx(designed["max_tracking_error_deg"], rel=1e-12)
    # Gains derived from the drawn plant's modes instead (the old behaviour) fly differently.
    assert abs(tuned["max_tracking_error_deg"] / designed["max_tracking_error_deg"] - 1) > 1e-3
