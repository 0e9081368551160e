"""Actuator sizing against independent answers: Drake's inverse dynamics, the work-energy balance, margins."""

import json
import shutil

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake import sizing
from antenna_drake.config.maneuver import Maneuver, get_maneuver
from antenna_drake.config.scenario import load_scenario


@pytest.fixture(scope="module")
def s10():
    return load_scenario("paper_10t")


@pytest.fixture(scope="module")
def paper10(s10):
    return sizing.size_maneuver(s10, "paper", samples=2001)


def test_closed_form_forces_match_drakes_inverse_dynamics(s10, paper10):
    from antenna_drake.control.trajectory import evaluate_maneuver
    from antenna_drake.drake_dynamics import DrakeInverseDynamics

    k = np.arange(0, 2001, 250)
    X, V, Vdot = evaluate_maneuver(get_maneuver("paper"), s10.home_pose, paper10.t_s[k])
    ref = DrakeInverseDynamics(s10).actuator_forces(X, V, Vdot)
    np.testing.assert_allclose(paper10.force_n[k], ref, rtol=1e-7, atol=1e-6 * np.abs(ref).max())


def _potential_energy(scenario, X):
    """Potential energy (J) of platform, payload and the 12 leg links at poses X (N, 6), from the joint layout."""
    g = np.asarray(scenario.gravity_m_s2, float)
    geo = scenario.geometry()
    ik = kin.inverse_kinematics(geo, X)
    m_p, m_l = scenario.platform.mass_kg, scenario.payload.mass_kg
    p_load = X[:, :3] + ik.R_WP @ np.asarray(scenario.payload.com_m, float)
    e = -(m_p * X[:, :3] + m_l * p_load) @ g
    lo, up = scenario.lower_link, scenario.upper_link
    p_lower = geo.p_WA[None] + lo.com_offset_m * ik.unit  # (N, 6, 3)
    p_upper = ik.p_WB - up.com_offset_m * ik.unit
    return e - (lo.mass_kg * p_lower.sum(axis=1) + up.mass_kg * p_upper.sum(axis=1)) @ g


@pytest.mark.parametrize("maneuver", ["paper", "heave"])
def test_work_of_the_legs_equals_the_change_of_potential_energy_rest_to_rest(s10, maneuver):
    """Rest to rest, no dissipation in the rigid model: sum_i integral F_i v_i dt = Delta(PE) (KE 0 at both ends)."""
    from antenna_drake.control.trajectory import evaluate_maneuver

    r = sizing.size_maneuver(s10, maneuver, samples=4001)
    work = np.trapezoid(r.power_w.sum(axis=1), r.t_s)
    X = evaluate_maneuver(get_maneuver(maneuver), s10.home_pose, r.t_s[[0, -1]])[0]
    dPE = np.diff(_potential_energy(s10, X))[0]
    assert abs(dPE) > 100.0  # the maneuver does work against gravity
    assert work == pytest.approx(dPE, rel=1e-5)
    # the same as the integral of F dl along the leg lengths (a second discretisation)
    F_dl = sum(np.trapezoid(r.force_n[:, i], r.length_m[:, i]) for i in range(6))
    assert F_dl == pytest.approx(dPE, rel=1e-4)


def test_margins_are_limit_over_used_and_motor_speed_follows_the_screw(s10, paper10):
    lim = paper10.limits
    for row in paper10.legs():
        i = row["leg"] - 1
        assert row["peak_force_n"] == np.abs(paper10.force_n[:, i]).max()
        assert row["force_margin"] == pytest.approx(s10.legs.force_limit_n / row["peak_force_n"], rel=1e-12)
        assert row["speed_margin"] == pytest.approx(s10.actuator.speed_limit_m_s / row["peak_speed_m_s"], rel=1e-12)
        l0 = lim.home_length_m[i]
        ext, ret = row["stroke_max_m"] - l0, l0 - row["stroke_min_m"]
        expect = min((s10.legs.length_max_m - l0) / ext if ext > 1e-12 else np.inf,
                     (l0 - s10.legs.length_min_m) / ret if ret > 1e-12 else np.inf)
        assert row["stroke_margin"] == pytest.approx(expect, rel=1e-9)
        # 20 mm lead, direct drive: 1 m/s of nut = 50 rev/s = 3000 rpm
        rpm = row["peak_speed_m_s"] * s10.actuator.gear_ratio / s10.actuator.screw_lead_m * 60.0
        assert row["motor_peak_speed_rpm"] == pytest.approx(rpm, rel=1e-12)
        # torque at least the leg force through the screw (rotor inertia and friction add to it)
        assert row["motor_peak_torque_n_m"] >= 0.95 * row["peak_force_n"] * s10.actuator.screw_lead_m / (2 * np.pi)
        assert row["ok"] and not row["tension"]


def test_a_platform_pulled_down_faster_than_gravity_puts_every_leg_in_tension():
    s = load_scenario("paper_k1")
    # 50 mm down in T: peak acceleration 5.77 * 0.05 / T^2 (quintic), > g for T = 0.1 s, << g for T = 2 s
    fast = sizing.size_maneuver(s, Maneuver("drop", "", 0.1, translation_m=(0.0, 0.0, -0.05)), samples=801)
    slow = sizing.size_maneuver(s, Maneuver("sink", "", 2.0, translation_m=(0.0, 0.0, -0.05)), samples=801)
    assert all(r["tension"] and r["min_force_n"] < 0 for r in fast.legs())
    assert not any(r["tension"] for r in slow.legs())
    assert fast.to_dict()["tension_legs"] == [1, 2, 3, 4, 5, 6]


def test_samples_beyond_a_limit_are_counted(s10):
    tight = load_scenario("paper_10t", ["legs.force_limit_n=25000"])
    r = sizing.size_maneuver(tight, "paper", samples=1001)
    expect = int(np.sum(np.any(np.abs(r.force_n) > 25000.0, axis=1)))
    d = r.to_dict()
    assert 0 < expect < 1001 and d["samples_beyond_limits"] == expect and not d["ok"]
    bad = {row["leg"] for row in d["legs"] if not row["ok"]}
    assert bad == {row["leg"] for row in d["legs"] if row["peak_force_n"] > 25000.0} and bad


def test_load_definitions_are_named_and_exclusive():
    s = load_scenario("paper_calibrated")
    m0 = s.payload.mass_kg
    added, la = sizing.apply_load(s, added_load_kg=10000.0)
    replaced, lr = sizing.apply_load(s, load_kg=10000.0)
    assert added.payload.mass_kg == pytest.approx(m0 + 10000.0) and la.semantics == "added"
    assert replaced.payload.mass_kg == 10000.0 and lr.semantics == "replaced"
    assert "ADDED" in sizing.ten_tonne_reading(la) and "REPLACED" in sizing.ten_tonne_reading(lr)
    with pytest.raises(ValueError, match="give one of them"):
        sizing.apply_load(s, added_load_kg=1.0, load_kg=1.0)


@pytest.mark.slow
def test_cli_size_closed_form_and_bad_input(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "size"
    assert main(["size", "--scenario", "paper_calibrated", "--added-load-kg", "10000", "--maneuver", "roll20",
                 "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["load_semantics"] == "added" and d["added_load_kg"] == 10000.0 and "ADDED" in d["ten_tonne_reading"]
    assert d["closed_loop"] is None and len(d["closed_form"]["legs"]) == 6
    assert {"sizing.json", "sizing_legs.csv", "sizing_closed_form.png"} <= {p.name for p in out.iterdir()}
    for argv, words in ((["--added-load-kg", "1", "--load-kg", "1"], ["--added-load-kg", "--load-kg"]),
                        (["--run-dir", str(tmp_path), "--load-kg", "5"], ["--run-dir", "--load-kg"]),
                        (["--run-dir", str(tmp_path / "none")], ["--run-dir", "not a folder"]),
                        (["--run-dir", str(out)], ["closed_loop.npz"])):
        assert main(["size", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert all(w in err for w in words) and len(err.strip().splitlines()) == 1, err


@pytest.mark.slow
def test_cli_size_of_a_run_folder_reads_its_logs_npz_or_csv(tmp_path, capsys):
    from antenna_drake.cli import main

    run = tmp_path / "run"
    assert main(["simulate", "--scenario", "paper_10t", "--maneuver", "paper", "--duration", "0.3", "--fast",
                 "--out", str(run), "--json"]) == 0
    capsys.readouterr()
    assert main(["size", "--run-dir", str(run), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    logs = np.load(run / "closed_loop.npz")
    loop = d["closed_loop"]
    for row in loop["legs"]:
        i = row["leg"] - 1
        assert row["peak_force_n"] == pytest.approx(np.abs(logs["actuator_forces_n"][:, i]).max(), rel=1e-12)
        assert row["peak_speed_m_s"] == pytest.approx(np.abs(logs["actuator_speed_m_s"][:, i]).max(), rel=1e-12)
        assert row["stroke_max_m"] == pytest.approx(logs["leg_lengths_m"][:, i].max(), rel=1e-12)
    assert d["load_semantics"] == "scenario" and d["payload_mass_kg"] == 10000.0
    # the commanded motion's closed form: the slew at 0.3 s of 2 s, forces close to the loop's (same poses)
    cf = d["closed_form"]
    assert cf["num_samples"] == logs["time_s"].size
    # a copy with the CSV only gives the same closed-loop numbers (10 significant digits in the CSV)
    csv_only = tmp_path / "csv_only"
    csv_only.mkdir()
    for name in ("closed_loop.csv", "metadata.json", "summary.json"):
        shutil.copy(run / name, csv_only / name)
    assert main(["size", "--run-dir", str(csv_only), "--json"]) == 0
    d2 = json.loads(capsys.readouterr().out)
    for a, b in zip(d2["closed_loop"]["legs"], loop["legs"]):
        assert a["peak_force_n"] == pytest.approx(b["peak_force_n"], rel=1e-8)
        assert a["peak_power_w"] == pytest.approx(b["peak_power_w"], rel=1e-7)


@pytest.mark.slow
def test_report_section_sizes_the_three_readings_of_ten_tonnes():
    from antenna_drake.paper.sizing_study import READINGS, study_sizing
    from antenna_drake.paper.studies import ReproduceOptions

    sec = study_sizing(ReproduceOptions(short=True))
    rows = {r[0]: r for r in sec.tables[0].rows}
    assert set(rows) == {label for label, *_ in READINGS}
    whole, added, replaced = (rows[label] for label, *_ in READINGS)
    assert [whole[3], added[3], replaced[3]] == ["scenario", "added", "replaced"]
    cal = load_scenario("paper_calibrated").payload.mass_kg
    assert added[2] == pytest.approx(cal + 10000.0) and whole[2] == replaced[2] == 10000.0
    assert added[4] > replaced[4]  # 10 t on top of the calibrated payload needs more force than 10 t instead of it
    direct = sizing.size_maneuver(load_scenario("paper_10t"), "paper", samples=401).to_dict()
    assert whole[4] == pytest.approx(direct["peak_force_n"], rel=1e-12)
    assert "whole payload" in sec.text and "10 t" in sec.text


def test_force_margin_follows_the_drives_torque_speed_envelope():
    """With a torque-speed envelope the margin is the force available at each sample's speed, in the direction of
    the force, over the force used (checked against antenna_drake.drive_envelope directly)."""
    from antenna_drake.drive_envelope import drive_envelope

    # corner and no-load speeds within the paper slew's nut speeds (0.12 m/s = 373 rpm at 20 mm lead)
    s = load_scenario("paper_10t", ["actuator.drive_envelope=torque_speed", "actuator.motor_peak_torque_n_m=150",
                                    "actuator.motor_rated_torque_n_m=60", "actuator.motor_corner_speed_rpm=200",
                                    "actuator.motor_no_load_speed_rpm=500"])
    r = sizing.size_maneuver(s, "paper", samples=801)
    lo, hi = drive_envelope(s.actuator, s.legs.force_limit_n, r.speed_m_s)
    F = r.force_n
    expect = np.where(F >= 0, hi, -lo) / np.abs(F)
    flat = sizing.size_maneuver(load_scenario("paper_10t"), "paper", samples=801)
    for row, row_flat in zip(r.legs(), flat.legs()):
        i = row["leg"] - 1
        assert row["force_margin"] == pytest.approx(expect[:, i].min(), rel=1e-12)
        assert row["force_margin"] < row_flat["force_margin"]  # less force available at speed
        assert row["rms_force_margin"] == pytest.approx(60.0 * s.actuator.transmission_rad_per_m / row["rms_force_n"])
    assert r.limits.force_limit_source == "torque_speed" and flat.limits.force_limit_source == "force_limit"
    inside = np.all((F >= lo) & (F <= hi) & (np.abs(r.speed_m_s) <= s.actuator.speed_limit_m_s), axis=1)
    np.testing.assert_array_equal(r.sample_within_limits(), inside)
