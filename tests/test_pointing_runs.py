"""Boresight pointing of closed-loop runs (summary, logs, CSV) against scipy, and the beam requirement."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from antenna_drake.config.antenna import AntennaConfig, pointing_requirement
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.scenario import load_scenario
from antenna_drake.control.simulate import simulate_closed_loop

AXIS = [0.3, -0.2, 1.0]  # a tilted dish axis in the platform frame (not a coordinate axis)


@pytest.fixture(scope="module")
def tilted_run():
    s = load_scenario("paper_calibrated", [f"antenna.boresight_axis={AXIS}", "antenna.final_window_s=0.05"])
    return simulate_closed_loop(s, "paper", SimulationConfig(duration_s=0.25, mode="fast"))


def _scipy_errors(X_d, X, axis):
    """Boresight and |polarization| (deg) from scipy's rotations (extrinsic xyz = Rz Ry Rx), swing-twist split."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    R_d = Rotation.from_euler("xyz", X_d[:, 3:])
    R = Rotation.from_euler("xyz", X[:, 3:])
    a_d, a_a = R_d.apply(a), R.apply(a)
    bore = np.degrees(2 * np.arcsin(np.linalg.norm(a_d - a_a, axis=1) / 2))  # chord length: exact at small angles
    q = (R_d.inv() * R).as_quat()  # x, y, z, w
    twist = 2 * np.arctan2(np.abs(q[:, :3] @ a), np.abs(q[:, 3]))
    return bore, np.degrees(twist)


def test_summary_and_logs_match_an_independent_computation_on_the_logged_poses(tilted_run):
    r = tilted_run
    lg, s = r.logs, r.summary
    bore, pol = _scipy_errors(lg["desired_pose"], lg["platform_pose"], AXIS)
    assert bore.max() > 1e-5  # the run has a pointing error to measure
    np.testing.assert_allclose(np.degrees(lg["boresight_error_rad"]), bore, atol=1e-6 * bore.max())
    np.testing.assert_allclose(np.degrees(np.abs(lg["polarization_error_rad"])), pol, atol=1e-6 * pol.max())
    assert s["max_boresight_error_deg"] == pytest.approx(bore.max(), rel=1e-6)
    assert s["rms_boresight_error_deg"] == pytest.approx(np.sqrt(np.mean(bore**2)), rel=1e-6)
    assert s["max_polarization_error_deg"] == pytest.approx(pol.max(), rel=1e-6)
    last = lg["time_s"] >= lg["time_s"][-1] - 0.05
    assert 10 < last.sum() < lg["time_s"].size
    assert s["final_boresight_error_deg"] == pytest.approx(bore[last].mean(), rel=1e-6)
    assert s["final_boresight_error_rms_deg"] == pytest.approx(np.sqrt(np.mean(bore[last] ** 2)), rel=1e-6)
    assert s["final_window_s"] == 0.05
    # the largest roll/pitch/yaw component stays as it was defined, and differs from the boresight figure
    assert s["max_tracking_error_deg"] == pytest.approx(np.degrees(np.abs(lg["rpy_error_rad"])).max(), rel=1e-12)
    assert s["max_tracking_error_deg"] != pytest.approx(s["max_boresight_error_deg"], rel=1e-3)


def test_the_axis_matters(tilted_run):
    """The same logs judged about the platform z axis give other numbers (the axis is really used)."""
    lg = tilted_run.logs
    bz, _ = _scipy_errors(lg["desired_pose"], lg["platform_pose"], [0, 0, 1])
    assert abs(bz.max() / tilted_run.summary["max_boresight_error_deg"] - 1) > 1e-3


def test_csv_and_npz_carry_the_pointing_columns(tilted_run, tmp_path):
    from antenna_drake.control.results import write_results

    s = load_scenario("paper_calibrated")
    write_results(tilted_run, tmp_path, s, plots=False)
    head = (tmp_path / "closed_loop.csv").read_text().splitlines()[0].split(",")
    tab = np.loadtxt(tmp_path / "closed_loop.csv", delimiter=",", skiprows=1)
    for name in ("boresight_error_rad", "polarization_error_rad"):
        np.testing.assert_allclose(tab[:, head.index(name)], tilted_run.logs[name], rtol=1e-9, atol=1e-16)
    npz = np.load(tmp_path / "closed_loop.npz")
    np.testing.assert_array_equal(npz["boresight_error_rad"], tilted_run.logs["boresight_error_rad"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["max_boresight_error_deg"] == tilted_run.summary["max_boresight_error_deg"]


def test_requirement_is_a_fraction_of_70_lambda_over_d():
    c = 299_792_458.0
    r = pointing_requirement(AntennaConfig(dish_diameter_m=1.8, beamwidth_fraction=0.1), frequency_ghz=12.0)
    assert r["beamwidth_deg"] == pytest.approx(70.0 * c / 12e9 / 1.8, rel=1e-12)  # 0.97 deg
    assert r["pointing_requirement_deg"] == pytest.approx(0.1 * r["beamwidth_deg"], rel=1e-12)
    assert r["requirement_source"] == "beamwidth"
    # the beam narrows as 1/f and 1/D
    r2 = pointing_requirement(AntennaConfig(dish_diameter_m=3.6, frequency_ghz=24.0))
    assert r2["beamwidth_deg"] == pytest.approx(r["beamwidth_deg"] / 4, rel=1e-12)
    none = pointing_requirement(AntennaConfig())
    assert none["beamwidth_deg"] is None and none["pointing_requirement_deg"] == 0.05
    assert none["requirement_source"] == "paper"


def test_cli_frequency_sets_the_requirement_and_bad_values_exit_2(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.02", "--frequency-ghz", "30", "--out", str(out),
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["frequency_ghz"] == 30.0 and d["beamwidth_deg"] == pytest.approx(70 * 299_792_458.0 / 30e9 / 1.8)
    assert d["pointing_requirement_deg"] == pytest.approx(0.1 * d["beamwidth_deg"])
    assert d["meets_requirement"] is (d["max_boresight_error_deg"] <= d["pointing_requirement_deg"])
    for argv, words in ((["--frequency-ghz", "0"], ["--frequency-ghz", "[0.01, 1000]"]),
                        (["--set", "antenna.frequency_ghz=2000"], ["antenna.frequency_ghz", "[0.01, 1000]"]),
                        (["--set", "antenna.boresight_axis=[0,0,0]"], ["antenna.boresight_axis", "zero vector"]),
                        (["--set", "antenna.beamwidth_fraction=1.5"], ["antenna.beamwidth_fraction", "(0, 1]"]),
                        (["--set", "antenna.dish_diameter_m=-1"], ["antenna.dish_diameter_m", "[0.05, 100] m"]),
                        (["--frequency-ghz", "12", "--set", "antenna.frequency_ghz=14"], ["give one"])):
        bad = tmp_path / "bad"
        try:
            code = main(["simulate", "--duration", "0.02", "--out", str(bad), *argv])
        except SystemExit as e:  # argparse's own range check
            code = e.code
        assert code == 2, argv
        err = capsys.readouterr().err
        assert all(w in err for w in words), (argv, err)
        assert len(err.strip().splitlines()) == 1 and not bad.exists()
