"""forces and sweep judge every sample against the actuator limits (within_limits and a count)."""

import json

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake import motion
from antenna_drake.config.scenario import load_scenario


def test_forces_counts_the_samples_beyond_the_force_limit(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "f.csv"
    assert main(["forces", "--scenario", "paper_10t", "--set", "legs.force_limit_n=30000", "--motion", "roll",
                 "--amplitude-deg", "20", "--samples", "401", "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    s = load_scenario("paper_10t")
    r = motion.force_study(s, motion.SwingProfile("roll", 20.0), num_samples=401)
    v = kin.leg_rates(s.geometry(), r.X, r.V).length_rates
    beyond = np.any(np.abs(r.tau_n) > 30000.0, axis=1) | np.any(np.abs(v) > s.actuator.speed_limit_m_s, axis=1)
    assert 0 < beyond.sum() < 401
    assert d["samples_beyond_limits"] == int(beyond.sum()) and d["within_limits"] is False
    assert d["legs_beyond_limits"] == [i + 1 for i in range(6) if np.abs(r.tau_n[:, i]).max() > 30000.0]
    head = out.read_text().splitlines()[0].split(",")
    tab = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(tab[:, head.index("within_limits")], (~beyond).astype(float))
    # the default limit: every sample of the same swing inside
    assert main(["forces", "--scenario", "paper_10t", "--motion", "roll", "--samples", "401", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["within_limits"] is True and d["samples_beyond_limits"] == 0
    # the 10 t roll swing pulls on some legs (weight and inertia of a load 0.5 m above C), flagged as tension
    r = motion.force_study(s, motion.SwingProfile("roll", 20.0), num_samples=401)
    pulls = [i + 1 for i in range(6) if r.tau_n[:, i].min() < 0.0]
    assert pulls and d["tension_legs"] == pulls and len(pulls) < 6


def test_sweep_marks_each_sample_beyond_a_limit():
    from antenna_drake.sweep import evaluate_samples

    s = load_scenario("paper_10t")
    rows = [[r, p] for r in (-20.0, 0.0, 20.0) for p in (-20.0, 0.0, 20.0)]
    c = evaluate_samples(s, ["roll_deg", "pitch_deg"], rows, metrics=["dynamic_forces"])
    lim = s.legs.force_limit_n
    expect = (c["dynamic_force_max_abs_n"] <= lim) & (c["leg_length_max_m"] <= s.legs.length_max_m) \
        & (c["leg_length_min_m"] >= s.legs.length_min_m)
    assert np.all(c["status"] == "ok")
    assert 0 < np.sum(~expect) < len(rows)  # the corners of +-20 deg with 10 t pass the 60 kN limit
    np.testing.assert_array_equal(c["within_limits"], expect.astype(float))


def test_sweep_result_counts_the_samples_beyond_limits(tmp_path):
    from antenna_drake.sweep import run_sweep
    from antenna_drake.sweep.spec import make_spec

    s = load_scenario("paper_10t", ["legs.force_limit_n=20000"])  # the static force alone is 19 kN
    res = run_sweep(make_spec(["roll_deg=-10:10:5"]), s, tmp_path / "s.csv", metrics=["static_forces"],
                    progress=False, workers=1)
    from antenna_drake.sweep.store import load_sweep_csv

    c = load_sweep_csv(tmp_path / "s.csv")
    beyond = int(np.sum(c["static_force_max_abs_n"] > 20000.0))
    assert 0 < beyond < 5 and res.samples_beyond_limits == beyond
    assert res.to_dict()["samples_beyond_limits"] == beyond


def test_a_metric_declaring_a_bad_limit_is_refused():
    from antenna_drake.sweep.errors import SweepSpecError
    from antenna_drake.sweep.metrics import Metric, register_metric

    class Bad(Metric):
        name, columns = "bad_limit", ("bad_limit_n",)
        limits = (("bad_limit_n", "<=", "legs.no_such_field"),)

    with pytest.raises(SweepSpecError, match="numeric scenario field"):
        register_metric("bad_limit", Bad)


def test_sweep_force_limit_is_the_drives_peak_force():
    """With a torque-speed drive whose peak torque gives less than legs.force_limit_n, the sweep judges the static
    force against n T_pk."""
    from antenna_drake.sweep import evaluate_samples

    s = load_scenario("paper_10t", ["actuator.drive_envelope=torque_speed", "actuator.motor_peak_torque_n_m=62"])
    peak = 62.0 * s.actuator.transmission_rad_per_m  # 19.5 kN, the static force alone is 19 kN
    c = evaluate_samples(s, ["roll_deg"], [[-10.0], [0.0], [10.0]], metrics=["static_forces"])
    np.testing.assert_array_equal(c["within_limits"], (c["static_force_max_abs_n"] <= peak).astype(float))
    assert 0 < np.sum(c["within_limits"] == 0.0) < 3
