"""Margins of all six drives at once (disk, delay, gain interval), DC gain and refined peaks, pose sets."""

import json
import math
import subprocess
import sys

import control
import numpy as np
import pytest

from antenna_drake.config.scenario import load_scenario
from antenna_drake.loop_analysis import loop as L
from antenna_drake.loop_analysis import margins as M


@pytest.fixture(scope="module")
def home():
    s = load_scenario("paper_calibrated")
    cl, ctx, _ = L.build_loop_model(s)
    lp = L.discrete_loop(cl, ctx)
    return s, lp, M.drive_loop(lp)


@pytest.fixture(scope="module")
def tilted():
    """An asymmetric pose (the loop's six channels differ): structured and unstructured bounds part."""
    s = load_scenario("paper_calibrated")
    X = s.home_pose + np.r_[0, 0, 0, np.radians([20.0, -20.0, 0.0])]
    cl, ctx, _ = L.build_loop_model(s, pose=X)
    lp = L.discrete_loop(cl, ctx)
    return s, lp, M.drive_loop(lp)


def _raw_loop(lp, f_hz):
    """L(e^{jwT}) (K, 6, 6) by direct solves on the unbalanced loop matrices (independent of DriveLoop)."""
    A, _, B_v, _, C_u = lp.matrices(open_legs=range(6))
    out = []
    for f in np.atleast_1d(f_hz):
        z = np.exp(2j * np.pi * f * lp.T)
        out.append(-C_u @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B_v))
    return np.array(out)


def _closed_with_gain(lp, k):
    """The closed loop with a gain k on all six commands, from the loop's own matrices."""
    A_open = lp.matrices(open_legs=range(6))[0]
    return A_open + k * (lp.matrices()[0] - A_open)


def _rho(A):
    z = np.linalg.eigvals(A)
    z = z[np.abs(z - 1) > 1e-9]
    return np.abs(z).max()


def test_drive_loop_response_equals_direct_solves(home):
    _, lp, dl = home
    f = [0.3, 12.0, 48.0, 310.0]
    np.testing.assert_allclose(dl.response(f), _raw_loop(lp, f), rtol=1e-7, atol=1e-9 * np.abs(_raw_loop(lp, f)).max())
    np.testing.assert_allclose(dl.response(f[:2]), dl.response(f)[:2], rtol=1e-9)  # the few-point path


def test_one_leg_disk_margin_matches_python_control_disk_margins(tilted):
    """python-control's disk_margins on one leg's loop (the other five closed), balanced realization, around our
    worst frequency: the disk formulas, the refinement in frequency and the 1 x 1 case of the mu bound."""
    _, lp, _ = tilted
    dl = M.drive_loop(lp, leg=2)
    dm = M.disk_margin(dl)
    Lss = control.ss(dl.A, dl.B, dl.C, np.zeros((1, 1)), dl.T)
    f = dm["frequency_hz"] * np.linspace(0.97, 1.03, 7)
    DM, DGM, DPM = control.disk_margins(Lss, 2 * np.pi * f, skew=0.0, returnall=True)
    assert DM[3] == pytest.approx(dm["alpha"], rel=1e-5)
    assert DGM[3] == pytest.approx(dm["gain_high_db"], rel=1e-4) and DPM[3] == pytest.approx(dm["phase_deg"], rel=1e-4)
    assert DM.min() >= dm["alpha"] * (1 - 1e-6)  # ours is the minimum (refined in frequency)
    # the balanced disk of size alpha: +-dB and +-deg from alpha alone
    a = dm["alpha"]
    assert dm["gain_high_db"] == pytest.approx(20 * math.log10((1 + a / 2) / (1 - a / 2)), rel=1e-12)
    assert dm["gain_low_db"] == pytest.approx(-dm["gain_high_db"], rel=1e-12)
    assert dm["phase_deg"] == pytest.approx(math.degrees(2 * math.atan(a / 2)), rel=1e-9)
    # breaking one leg leaves five loops closed: all six at once have the smaller margin
    assert M.disk_margin(M.drive_loop(lp))["alpha"] < a


@pytest.mark.slow
def test_skew_one_unstructured_margin_is_min_singular_value_of_i_plus_l(home, tilted):
    """skew 1, no structure: alpha = min_w sigma_min(I + L), computed here on a dense grid by direct solves."""
    for _, lp, dl in (home, tilted):
        dm = M.disk_margin(dl, skew=1.0, structured=False)
        f = dm["frequency_hz"] * np.geomspace(0.8, 1.25, 121)
        s_min = np.linalg.svd(np.eye(6) + _raw_loop(lp, f), compute_uv=False)[:, -1]
        assert dm["alpha"] == pytest.approx(s_min.min(), rel=1e-4)
        assert dm["alpha"] <= s_min.min() * (1 + 1e-9)
        # the structured margin (independent drives) is at least the unstructured one
        assert M.disk_margin(dl, skew=1.0)["alpha"] >= dm["alpha"] * (1 - 1e-9)


def test_mu_bound_of_a_diagonal_matrix_and_a_scaled_one():
    """mu of a diagonal matrix is its largest entry; a similarity by a diagonal matrix leaves mu unchanged."""
    rng = np.random.default_rng(1)
    d = rng.normal(size=4) + 1j * rng.normal(size=4)
    assert M.mu_upper_bound(np.diag(d))[0] == pytest.approx(np.abs(d).max(), rel=1e-8)
    A = rng.normal(size=(4, 4)) + 1j * rng.normal(size=(4, 4))
    D = np.diag([1.0, 30.0, 0.01, 5.0])
    mu = M.mu_upper_bound(A)[0]
    assert M.mu_upper_bound(D @ A @ np.linalg.inv(D))[0] == pytest.approx(mu, rel=1e-5)
    assert mu <= np.linalg.svd(A, compute_uv=False)[0] + 1e-12
    assert mu >= max(np.abs(np.linalg.eigvals(A)).max(), np.abs(np.diag(A)).max()) - 1e-12  # rho <= mu


def test_gain_margin_interval_bounds_are_where_the_closed_loop_loses_stability(home):
    _, lp, dl = home
    gi = M.gain_margin_interval(dl)
    lo, hi = gi["gain_margin_interval_db"]
    assert gi["checked"] and -40 < lo < 0 < hi < 40  # conditionally stable: a gain reduction destabilises too
    for db, stable in ((lo + 0.05, True), (lo - 0.05, False), (hi - 0.05, True), (hi + 0.05, False), (0.0, True)):
        assert (_rho(_closed_with_gain(lp, 10 ** (db / 20))) < 1) == stable, db
    # no other stable island between the bounds: a scan of the interval is stable everywhere
    for db in np.linspace(lo + 0.1, hi - 0.1, 15):
        assert _rho(_closed_with_gain(lp, 10 ** (db / 20))) < 1


def test_open_loop_unstable_poles_are_the_cut_loops_poles_outside_the_unit_circle(home):
    _, lp, dl = home
    z = np.linalg.eigvals(lp.matrices(open_legs=range(6))[0])
    n = int(np.sum((np.abs(z) > 1 + 1e-12) & (z.imag >= 0)))
    poles = M.open_loop_unstable_poles(dl)
    assert len(poles) == n > 0
    assert all(p["real_1_per_s"] > 0 and p["magnitude_z"] > 1 for p in poles)


def _substep_growth(lp, delay_s, substeps, n_periods=1500, seed=0):
    """Growth of a free response of the loop with a command delay, simulated with the plant on a fine sub-step.

    Independent of :func:`margins.delayed_loop`: the continuous plant is stepped at T/substeps with the
    held command delayed by a whole number of sub-steps; the controller and the sensor line run at T.
    """
    T, n_p = lp.T, lp.Phi.shape[0]
    h = T / substeps
    m = int(round(delay_s / h))
    assert abs(m * h - delay_s) < 1e-12
    Phi_h, G_h = L._zoh(lp.A_cont, lp.Bu_cont, h)
    A0, _, _, _, C_u = lp.matrices(open_legs=range(6))
    x = np.random.default_rng(seed).normal(size=A0.shape[0]) * 1e-6
    x[:n_p] = 0.0  # start from the controller side
    held = [np.zeros(6)] * (m + substeps + 1)  # the command at each sub-step, newest last
    norms = []
    for _ in range(n_periods):
        u = C_u @ x
        nxt = A0 @ x  # sensor line and controller (the plant rows are replaced below)
        xp = x[:n_p]
        for _ in range(substeps):
            held.append(u)
            xp = Phi_h @ xp + G_h @ held[-1 - m]
        held = held[-(m + substeps + 1):]
        nxt[:n_p] = xp
        x = nxt
        norms.append(np.linalg.norm(C_u @ x))
    norms = np.array(norms)
    return norms[-200:].max() / norms[200:400].max()


@pytest.mark.slow
def test_delay_margin_closing_the_loop_just_below_and_above(home):
    """The loop with the delay margin minus / plus 0.15 ms decays / grows, in the exact model and in a sub-stepped
    simulation of the held, delayed command (delays on a 50 us grid)."""
    _, lp, dl = home
    de = M.delay_margin(dl)
    tau = de["delay_margin_s"]
    assert 2e-4 < tau < 0.02
    assert M.spectral_radius(M.delayed_loop(lp, tau - 2e-6)) < 1 <= M.spectral_radius(M.delayed_loop(lp, tau + 2e-6))
    h = lp.T / 20
    below, above = math.floor((tau - 1.5e-4) / h) * h, math.ceil((tau + 1.5e-4) / h) * h
    assert _substep_growth(lp, below, 20) < 0.5
    assert _substep_growth(lp, above, 20) > 2.0
    # zero delay is the nominal loop; the eigenloci estimate is close to the exact value
    np.testing.assert_allclose(np.sort(np.abs(np.linalg.eigvals(M.delayed_loop(lp, 0.0))))[-20:],
                               np.sort(np.abs(np.linalg.eigvals(lp.matrices()[0])))[-20:], rtol=1e-9)
    assert de["estimate_s"] == pytest.approx(tau, rel=0.1)


def test_dc_gain_is_the_zero_frequency_limit_and_peaks_are_refined(home):
    s, lp, _ = home
    f = np.geomspace(0.01, 490.0, 200)
    d = L.disturbance_response(lp, 0.0, (0.0, 0.0, 0.25), f)
    low = L.disturbance_response(lp, 0.0, (0.0, 0.0, 0.25), [1e-7])
    np.testing.assert_allclose(d["dc_rotation_error_deg_per_n"][1], low["rotation_error_deg_per_n"][0][1], rtol=1e-4)
    # the integral removes the steady error: DC far below the 0.01 Hz value the grid starts at
    assert d["dc_max_rotation_error_deg_per_n"] < 0.1 * d["max_rotation_error_deg_per_n"][0]
    peak, fp = d["peak_max_rotation_error_deg_per_n"], d["peak_frequency_hz"]
    assert peak >= max(d["max_rotation_error_deg_per_n"])
    dense = np.linspace(fp * 0.98, fp * 1.02, 801)
    ref = np.array(L.disturbance_response(lp, 0.0, (0.0, 0.0, 0.25), dense)["max_rotation_error_deg_per_n"])
    assert peak == pytest.approx(ref.max(), rel=1e-6) and abs(fp - dense[ref.argmax()]) < 1e-4 * fp


def test_dc_gain_of_the_p_only_loop_holds_the_switched_off_integrator_at_rest():
    from antenna_drake.config.controllers import CascadeControllerConfig

    cl, ctx, _ = L.build_loop_model(load_scenario("paper_calibrated"), CascadeControllerConfig(integral_action=False))
    lp = L.discrete_loop(cl, ctx)
    d = L.disturbance_response(lp, 0.0, (0.0, 0.0, 0.25), [1e-6, 1e-3])
    assert d["dc_rotation_error_deg_per_n"][1] == pytest.approx(d["rotation_error_deg_per_n"][0][1], rel=1e-6)


def _cli(*args, timeout=900):
    return subprocess.run([sys.executable, "-m", "antenna_drake.cli", "loop", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.slow
def test_loop_json_reports_the_drive_margins_and_csv_header(tmp_path):
    out = tmp_path / "b.csv"
    r = _cli("--scenario", "paper_calibrated", "--num-frequencies", "20", "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for k in ("disk_margin_db", "disk_margin_deg", "delay_margin_ms", "gain_margin_interval_db",
              "open_loop_unstable_poles", "gain_margin_db", "phase_margin_deg"):
        assert d[k] is not None, k
    lo, hi = d["gain_margin_interval_db"]
    assert lo < 0 < hi and d["disk_margin_db"] < hi and d["disk_margin_db"] < -lo  # a disk is inside the interval
    head = out.read_text().splitlines()[0]
    assert f"disk_margin_deg={d['disk_margin_deg']:.6g}" in head and "delay_margin_ms=" in head
    dr = d["disturbance_response"]
    assert dr["dc_max_rotation_error_deg_per_n"] < dr["max_rotation_error_deg_per_n"][0]


@pytest.mark.slow
def test_loop_over_maneuver_and_workspace_reports_the_worst_pose(tmp_path):
    out = tmp_path / "poses.csv"
    r = _cli("--scenario", "paper_calibrated", "--maneuver", "paper", "--num-poses", "2", "--num-frequencies", "20",
             "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    poses = d["poses"]
    assert [p["t_s"] for p in poses] == [0.0, 2.0]
    assert poses[1]["roll_deg"] == pytest.approx(5.0) and poses[1]["yaw_deg"] == pytest.approx(10.0)
    assert d["disk_margin_deg"] == min(p["disk_margin_deg"] for p in poses)
    assert d["delay_margin_ms"] == min(p["delay_margin_ms"] for p in poses)
    assert d["gain_margin_interval_db"] == [max(p["gain_margin_interval_db"][0] for p in poses),
                                            min(p["gain_margin_interval_db"][1] for p in poses)]
    w = min(poses, key=lambda p: p["disk_margin_deg"])
    assert d["worst_pose"] == {k: w[k] for k in ("t_s", "roll_deg", "pitch_deg", "yaw_deg")}
    assert d["disk_margin_hz"] == w["disk_margin_hz"]  # each worst figure with its own frequency
    wd = min(poses, key=lambda p: p["delay_margin_ms"])
    assert d["delay_margin_hz"] == wd["delay_margin_hz"]
    rows = out.read_text().splitlines()
    assert rows[1].startswith("t_s,roll_deg,pitch_deg,yaw_deg,disk_margin_db") and len(rows) == 4
    g = _cli("--scenario", "paper_calibrated", "--workspace-grid", "2", "--num-frequencies", "20", "--json")
    assert g.returncode == 0, g.stderr
    dg = json.loads(g.stdout)
    assert sorted((p["roll_deg"], p["pitch_deg"]) for p in dg["poses"]) == [(-20.0, -20.0), (-20.0, 20.0),
                                                                           (20.0, -20.0), (20.0, 20.0)]
    assert dg["disk_margin_db"] == min(p["disk_margin_db"] for p in dg["poses"])


@pytest.mark.parametrize("args, msg", [(("--workspace-grid", "1"), "--workspace-grid"),
                                       (("--workspace-grid", "99"), "--workspace-grid"),
                                       (("--maneuver", "nosuch"), "--maneuver"),
                                       (("--num-poses", "1"), "--num-poses"),
                                       (("--maneuver", "paper", "--workspace-grid", "3"), "not allowed with")])
@pytest.mark.slow
def test_loop_pose_options_refuse_bad_input_in_one_line(args, msg):
    r = _cli(*args, timeout=120)
    assert r.returncode == 2 and msg in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_calibrated", "paper_10t"])
def test_default_cascade_margin_requirement_over_the_paper_maneuver_and_the_workspace(name):
    """Disk margin >= 6 dB and 40 deg, delay margin >= 2 control periods at every pose of the paper maneuver (start,
    middle, end) and of the 3 x 3 grid over +-20 deg; a grid pose whose static drive forces exceed the drive limit
    cannot be held (and is not analysed)."""
    from antenna_drake.config.maneuver import get_maneuver
    from antenna_drake.loop_analysis.pose_margins import maneuver_poses, workspace_poses

    s = load_scenario(name)
    poses = maneuver_poses(get_maneuver("paper"), s.home_pose, 3)[1:] + workspace_poses(s.home_pose, 3)
    analysed = 0
    for p in poses:
        home = np.allclose(p["X"], s.home_pose)
        cl, ctx, setup = L.build_loop_model(s, pose=None if home else p["X"])
        if np.abs(setup["static_drive_forces_n"]).max() > s.legs.force_limit_n:
            assert not home and abs(p["X"][4]) > 0  # only tilted poses of the heavy load
            continue
        lp = L.discrete_loop(cl, ctx)
        r = M.drive_margins(lp)
        where = np.degrees(p["X"][3:]).round(3).tolist()
        assert r["disk_margin_db"] >= 6.0 and r["disk_margin_deg"] >= 40.0, (where, r["disk_margin_deg"])
        assert r["delay_margin_ms"] >= 2e3 * lp.T, (where, r["delay_margin_ms"])
        analysed += 1
    assert analysed >= 8
