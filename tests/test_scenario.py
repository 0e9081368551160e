"""Scenarios: shipped files load, layering works, bad input names the field and range."""

import math

import numpy as np
import pytest

from antenna_drake.config import scenario as sc
from antenna_drake.config.scenario import ScenarioError, load_scenario, scenario_from_yaml_string


@pytest.mark.parametrize("name", sc.shipped_scenarios())
def test_every_shipped_scenario_loads_and_builds(name):
    from antenna_drake.plant import build_plant

    s = load_scenario(name)
    ap = build_plant(s)
    p = ap.plant
    assert p.num_velocities() == 24 and p.num_positions() == 24
    assert p.num_actuators() == 6
    assert len(ap.bushings) == 6 and len(ap.leg_springs) == 6
    expected_mass = s.platform.mass_kg + s.payload.mass_kg + 6 * (s.lower_link.mass_kg + s.upper_link.mass_kg)
    assert p.CalcTotalMass(p.CreateDefaultContext()) == pytest.approx(expected_mass, rel=1e-12)


def test_shipped_set_contains_paper_cases():
    names = sc.shipped_scenarios()
    assert {"paper_k1", "paper_k2", "paper_10t"} <= set(names)
    assert load_scenario("paper_k2").legs.stiffness_n_per_m == 3e7
    assert load_scenario("paper_10t").payload.mass_kg == 10000.0
    # Layering keeps the base values that are not overridden.
    assert load_scenario("paper_k2").layout == load_scenario("paper_k1").layout


def test_default_is_paper_k1():
    assert load_scenario(None).name == "paper_k1"
    assert load_scenario(None) == load_scenario("paper_k1")


def test_table1_values_are_the_papers(scenario_k1):
    assert scenario_k1.lower_link.mass_kg == 3.3813
    assert scenario_k1.upper_link.mass_kg == 2.3543
    assert scenario_k1.platform.mass_kg == 62.1669
    assert scenario_k1.platform.inertia_kg_m2[:3] == [17.0124, 10.2546, 10.2396]
    assert scenario_k1.legs.stiffness_n_per_m == 2e7


def test_yaml_round_trip(scenario_k1):
    text = sc.scenario_to_yaml(scenario_k1)
    assert scenario_from_yaml_string(text) == scenario_k1


def test_base_scenario_relative_file(tmp_path):
    (tmp_path / "mine.yaml").write_text("name: mine\nbase_scenario: paper_10t\nhome_height_m: 1.3\n")
    s = load_scenario(str(tmp_path / "mine.yaml"))
    assert s.payload.mass_kg == 10000.0 and s.home_height_m == 1.3


def test_base_scenario_cycle(tmp_path):
    (tmp_path / "a.yaml").write_text(f"name: a\nbase_scenario: {tmp_path / 'b.yaml'}\n")
    (tmp_path / "b.yaml").write_text(f"name: b\nbase_scenario: {tmp_path / 'a.yaml'}\n")
    with pytest.raises(ScenarioError, match="cycle"):
        load_scenario(str(tmp_path / "a.yaml"))


BAD = [
    ("legs: {stifness_n_per_m: 1.0}", r"stifness_n_per_m.*unknown"),
    ("platform: {mass_kg: -1.0}", r"platform.mass_kg = -1 kg must be > 0 \(allowed range \(0, 1e\+06\] kg\)"),
    ("platform: {mass_kg: .nan}", r"platform.mass_kg = nan must be a finite number"),
    ("lower_link: {mass_kg: .inf}", r"lower_link.mass_kg = inf must be a finite number"),
    ("upper_link: {mass_kg: 0.0}", r"upper_link.mass_kg = 0 kg must be > 0"),
    ("platform: {inertia_kg_m2: [1.0, 1.0, -1.0, 0.0, 0.0, 0.0]}", r"platform.inertia_kg_m2 .* not positive definite"),
    ("platform: {inertia_kg_m2: [1.0, 1.0, 3.0, 0.0, 0.0, 0.0]}", r"platform.inertia_kg_m2 .* triangle inequality"),
    ("lower_link: {inertia_kg_m2: [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]}", r"lower_link.inertia_kg_m2 .* not positive definite"),
    ("legs: {stiffness_n_per_m: 0.0}", r"legs.stiffness_n_per_m = 0 N/m must be > 0 \(allowed range \(0, 1e\+15\] N/m\)"),
    ("legs: {stiffness_n_per_m: -2.0e7}", r"legs.stiffness_n_per_m = -2e\+07 N/m must be > 0"),
    ("bushing: {force_stiffness_n_per_m: 0.0}", r"bushing.force_stiffness_n_per_m = 0 N/m must be > 0"),
    ("legs: {length_min_m: 1.7, length_max_m: 1.6}", r"legs.length_min_m = 1.7 m must be < legs.length_max_m = 1.6 m"),
    ("legs: {length_min_m: 1.3}", r"home_height_m = 1.25 m: the initial position is outside the workspace .*stroke \[1.3, 1.6\] m"),
    ("home_height_m: -1.0", r"home_height_m = -1 m must be > 0"),
    ("layout: {base_radius_m: 0.0}", r"layout.base_radius_m = 0 m must be > 0"),
    ("layout: {base_pair_separation_deg: 0.0}", r"layout.base_pair_separation_deg = 0 deg is outside the allowed range \(0, 120\) deg"),
    ("limits: {universal_angle_limit_deg: 95.0}", r"limits.universal_angle_limit_deg = 95 deg is outside the allowed range \(0, 90\) deg"),
    ("payload: {mass_kg: -5.0}", r"payload.mass_kg = -5 kg must be >= 0"),
    ("payload: {com_m: [0.0, 0.0]}", r"payload.com_m must be a list of 3 numbers"),
    ("platform: {mass_kg: heavy}", r"wrong type"),
    ("platform: [mass_kg: 1", r"scenario YAML"),
    ("layout: {platform_joints_m: [[0.5, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [-0.5, 0, 0], [0, -0.5, 0], [0.3, 0.3, 0]]}",
     r"platform joints.*joints 1 and 2 are 0 m apart"),
    ("layout: {base_joints_m: [[0.1, 0, 0], [0.2, 0, 0], [0.3, 0, 0], [0.4, 0, 0], [0.5, 0, 0], [0.6, 0, 0]]}",
     r"base joints.*collinear"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[b[1][:40] for b in BAD])
def test_bad_scenario_names_field_and_range(scenario_k1, text, message):
    with pytest.raises(ScenarioError, match=message):
        scenario_from_yaml_string(text, defaults=scenario_k1)


def test_bad_file_reports_path(tmp_path):
    f = tmp_path / "typo.yaml"
    f.write_text("legs:\n  stroke_m: 0.5\n")
    with pytest.raises(ScenarioError, match=r"typo.yaml.*stroke_m.*unknown"):
        load_scenario(str(f))
    with pytest.raises(ScenarioError, match="neither a shipped scenario"):
        load_scenario(str(tmp_path / "missing.yaml"))


def test_validation_happens_before_any_model_is_built(scenario_k1, monkeypatch):
    """A bad scenario is rejected by geometry() itself, before Drake is touched."""
    import dataclasses

    from antenna_drake import plant as plant_mod

    bad = dataclasses.replace(scenario_k1, legs=dataclasses.replace(scenario_k1.legs, stiffness_n_per_m=math.nan))
    called = []
    monkeypatch.setattr(plant_mod, "MultibodyPlant", lambda *a, **k: called.append(1))
    with pytest.raises(ScenarioError, match="legs.stiffness_n_per_m"):
        plant_mod.build_plant(bad)
    assert not called


def test_explicit_joint_coordinates_equal_circle_layout(scenario_k1):
    import dataclasses

    p_WA, p_PB = sc.layout_joint_positions(scenario_k1.layout)
    explicit = dataclasses.replace(
        scenario_k1,
        layout=dataclasses.replace(scenario_k1.layout, base_joints_m=p_WA.tolist(), platform_joints_m=p_PB.tolist()),
    )
    g1, g2 = scenario_k1.geometry(), explicit.geometry()
    np.testing.assert_array_equal(g1.p_WA, g2.p_WA)
    np.testing.assert_array_equal(g1.p_PB, g2.p_PB)


@pytest.mark.parametrize("name", sc.shipped_scenarios())
def test_every_shipped_scenario_runs(name):
    """Each shipped scenario goes through the studies: statics, modes, and a short closed-loop run."""
    from antenna_drake.analysis.modal import modal_analysis
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.control.simulate import SimulationConfig, simulate_closed_loop

    s = load_scenario(name)
    from antenna_drake import kinematics as kin

    tau = ClosedFormModel(s).actuator_forces(s.home_pose, np.zeros(6), np.zeros(6))
    s_z = kin.inverse_kinematics(s.geometry(), s.home_pose).unit[0, :, 2]
    # The legs' vertical thrust carries the platform and payload and part of the legs' own weight.
    m_top = s.platform.mass_kg + s.payload.mass_kg
    m_legs = 6 * (s.lower_link.mass_kg + s.upper_link.mass_kg)
    assert 9.81 * m_top < tau @ s_z < 9.81 * (m_top + m_legs)
    modes = modal_analysis(s, s.home_pose, method="rigid_loop")
    assert np.all(np.diff(modes.frequencies_hz) >= 0) and modes.frequencies_hz[0] > 0
    r = simulate_closed_loop(s, "hold", SimulationConfig(duration_s=0.05))
    assert r.summary["max_position_error_m"] < 1e-5 and not r.summary["saturated"]
