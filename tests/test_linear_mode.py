"""The linear mode against the full simulation, its nodes and its loop against the loop analysis."""

import dataclasses
import json

import numpy as np
import pytest

from antenna_drake.config.maneuver import get_maneuver
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.config.wind import WindConfig
from antenna_drake.loop_analysis import linear_sim as ls

SCENARIO = "paper_calibrated"


def _config(friction: bool = True, **kw):
    """Sensors without noise (the two models would draw different realisations), friction on or off."""
    return SimulationConfig(sensors=dataclasses.replace(SensorsConfig(), noise=False), coulomb_friction=friction, **kw)


def test_nodes_are_at_most_the_spacing_apart_and_span_the_path():
    sc = load_scenario(SCENARIO)
    man = get_maneuver("paper")
    nodes = ls.path_nodes(man, sc.home_pose, 2.0)
    assert nodes.p[0] == 0.0 and nodes.p[-1] == 1.0
    assert np.allclose(nodes.poses[-1], sc.home_pose + man.delta)
    step = np.degrees(np.linalg.norm(np.diff(nodes.poses[:, 3:], axis=0), axis=1))
    assert np.all(step <= 2.0 + 1e-9) and len(nodes.p) == int(np.ceil(np.degrees(np.linalg.norm(man.delta[3:])) / 2)) + 1
    assert len(ls.path_nodes(get_maneuver("hold"), sc.home_pose).p) == 2


def test_node_loop_equals_the_loop_analysis_at_home():
    """The node builder reproduces loop.discrete_loop (built independently by build_loop_model) at rest at home."""
    from antenna_drake.loop_analysis.loop import build_loop_model, discrete_loop

    sc = load_scenario(SCENARIO)
    cfg = _config(duration_s=1e-3)
    m = ls.LinearPathModel(sc, get_maneuver("hold"), cfg)
    cl, ctx, _ = build_loop_model(sc, sensors=cfg.sensors)
    A_ref = discrete_loop(cl, ctx).matrices()[0]
    assert m.A[0].shape == A_ref.shape
    assert np.max(np.abs(m.A[0] - A_ref)) <= 1e-6 * np.max(np.abs(A_ref))
    assert np.max(np.abs(np.linalg.eigvals(m.A[0]))) < 1.0


def _compare(maneuver, cfg):
    from antenna_drake.control.simulate import simulate_closed_loop

    sc = load_scenario(SCENARIO)
    full = simulate_closed_loop(sc, maneuver, cfg)
    lin = ls.simulate_linear(sc, maneuver, cfg)
    return ls.compare_with_full(full.logs, lin.logs), lin


@pytest.mark.slow
@pytest.mark.parametrize("friction", [True, False])
def test_linear_mode_matches_the_simulation_on_the_paper_maneuver_with_wind(friction):
    c, lin = _compare(get_maneuver("paper"), _config(friction, wind=WindConfig(mean_speed_m_s=20.0)))
    assert c["max_boresight_full_deg"] > 1e-3
    assert c["departure_fraction"] < 0.05, c
    assert c["max_force_linear_n"] == pytest.approx(c["max_force_full_n"], rel=0.02)
    assert lin.summary["left_out"] and lin.summary["nodes"] >= 4


@pytest.mark.slow
def test_linear_mode_matches_the_simulation_on_a_satellite_pass_segment():
    from antenna_drake.orbits.passes import find_passes
    from antenna_drake.orbits.tle import load_tle_file
    from antenna_drake.orbits.topocentric import Site, parse_utc
    from antenna_drake.orbits.tracking import TrackSetup, pass_track, path_of

    tle, site = load_tle_file("iss")[0], Site(35.0, 139.0, 200.0)
    t0 = parse_utc("2023-09-05T20:40:00Z")
    p = find_passes(tle, site, t0, 1200.0)[0]
    setup = TrackSetup(max_flown_s=3.0)
    path = path_of(pass_track(tle, site, p, load_scenario(SCENARIO).geometry(), setup), setup, "iss")
    c, _ = _compare(path, _config(duration_s=path.move_duration_s, wind=WindConfig(mean_speed_m_s=10.0)))
    assert c["max_boresight_full_deg"] > 1e-4
    assert c["departure_fraction"] < 0.05, c


def test_simulate_model_linear_writes_its_summary_and_refuses_meshcat(tmp_path, capsys):
    from antenna_drake.cli import main

    code = main(["simulate", "--model", "linear", "--scenario", SCENARIO, "--maneuver", "hold", "--duration", "0.05",
                 "--wind-speed-m-s", "15", "--out", str(tmp_path / "o"), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["model"] == "linear" and d["max_boresight_error_deg"] > 0
    assert any("friction" in x for x in d["left_out"]) and (tmp_path / "o" / "linear_logs.npz").exists()
    code = main(["simulate", "--model", "linear", "--meshcat", "--maneuver", "hold", "--out", str(tmp_path / "m")])
    assert code == 2 and "--meshcat" in capsys.readouterr().err and not (tmp_path / "m").exists()
