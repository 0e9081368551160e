"""Harmonic response (antenna_drake.analysis.frf)."""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake.analysis.frf import HarmonicModel, default_f_max_hz, harmonic_response, paper_grid_hz
from antenna_drake.analysis.modal import ModalAnalyser, pose_from_angles
from antenna_drake.cli import main
from antenna_drake.config.scenario import load_scenario


@pytest.fixture(scope="module")
def heavy():
    return ModalAnalyser(load_scenario("paper_10t"))


@pytest.fixture(scope="module")
def modes(heavy):
    return {m: heavy.analyse(pose_from_angles(heavy, 20.0), method=m) for m in ("linearize", "rigid_loop")}


@pytest.mark.parametrize("method", ["linearize", "rigid_loop"])
def test_zero_frequency_is_static_compliance(modes, method):
    m = modes[method]
    r = harmonic_response(m, amplitude_n=500.0)
    # Static compliance by a direct solve of K (all coordinates, closure modes included).
    C = m.S @ np.linalg.solve(m.K, m.S.T)[:, :3]
    np.testing.assert_allclose(r.static_mm, np.abs(np.diag(C[:3])) * 500.0 * 1e3, rtol=1e-6)
    np.testing.assert_allclose(r.amplitude_mm[:, 0], r.static_mm, rtol=1e-12)


def test_exact_peak_matches_single_mode_formula():
    """Heave at the initial position is a single isolated mode in z: peak = (F/K)/(2 zeta)."""
    an = ModalAnalyser(load_scenario("paper_10t"))
    m = an.analyse(method="rigid_loop")
    j = m.labels.index("z")
    phi = m.Phi[:, j]  # mass-normalised
    K_modal = m.omega_rad_s[j] ** 2 / phi[2] ** 2
    for zeta in (0.02, 0.05):
        r = harmonic_response(m, directions=("z",), damping_ratio=zeta, amplitude_n=500.0)
        np.testing.assert_allclose(r.peak_amplitude_mm[0], 500.0 / K_modal / (2 * zeta) * 1e3, rtol=1e-2)
        np.testing.assert_allclose(r.peak_frequency_hz[0], m.frequencies_hz[j], rtol=2 * zeta**2)


def test_peaks_are_exact_not_grid_limited(modes):
    m = modes["linearize"]
    r = harmonic_response(m, num_frequencies=201)
    hm = HarmonicModel(m)
    for d in range(3):
        for p in r.peaks[d]:
            f = p["frequency_hz"]
            fine = np.linspace(f * (1 - 1e-3), f * (1 + 1e-3), 20001)
            a = hm.amplitude_m_per_n(fine, d) * 500e3
            assert a.max() <= p["amplitude_mm"] * (1 + 1e-9)
            assert a.max() >= p["amplitude_mm"] * (1 - 1e-6)
        # The paper's coarse grid under-samples the resonances.
        assert r.grid_peak_amplitude_mm[d] <= r.peak_amplitude_mm[d] * (1 + 1e-12)
        assert r.grid_peak_frequency_hz[d] in paper_grid_hz()


def test_paper_grid_is_50_per_decade():
    g = paper_grid_hz(1.0, 100.0)
    assert g.size == 101
    np.testing.assert_allclose(np.diff(np.log10(g)), 0.02)
    assert np.any(np.isclose(g, 12.589, rtol=1e-4)) and np.any(np.isclose(g, 38.019, rtol=1e-4))


def test_physical_damping_equals_modal_for_proportional_damping(heavy):
    """With D = 2 zeta omega in modal coordinates, both damping models give the same response."""
    import dataclasses

    m = heavy.analyse(method="rigid_loop")
    zeta = 0.03
    Minv_half = m.M @ m.Phi  # Phi^T M Phi = I  ->  D = M Phi diag(2 zeta w) Phi^T M
    D = Minv_half @ np.diag(2 * zeta * m.omega_rad_s) @ Minv_half.T
    mp = dataclasses.replace(m, D=D)
    a_modal = harmonic_response(m, damping_ratio=zeta, f_max_hz=30, num_frequencies=61).amplitude_mm
    a_phys = harmonic_response(mp, damping="physical", f_max_hz=30, num_frequencies=61).amplitude_mm
    np.testing.assert_allclose(a_phys, a_modal, rtol=1e-8)


@pytest.mark.parametrize("kwargs, match", [
    ({"damping_ratio": 1.0}, "damping_ratio"),
    ({"damping_ratio": -0.1}, "damping_ratio"),
    ({"f_min_hz": 10.0, "f_max_hz": 5.0}, "frequency range"),
    ({"f_min_hz": -1.0}, "frequency range"),
    ({"directions": ("w",)}, "direction"),
    ({"amplitude_n": 0.0}, "amplitude_n"),
    ({"damping": "hysteretic"}, "damping"),
])
def test_bad_arguments_named(modes, kwargs, match):
    with pytest.raises(ValueError, match=match):
        harmonic_response(modes["rigid_loop"], **kwargs)


def test_cli_frf_json(capsys):
    assert main(["frf", "--scenario", "paper_10t", "--direction", "y", "--method", "rigid_loop", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    f, a = np.array(d["frequencies_hz"]), np.array(d["amplitude_mm"])
    f_max = 2 * max(d["mechanism_frequencies_hz"])
    assert f.shape == a.shape and f[0] == 0.0 and f_max <= f[-1] <= 1.1 * f_max
    assert d["peak_amplitude_mm"] >= a.max() * (1 - 1e-12)
    assert 0 < d["peak_frequency_hz"] < 100


@pytest.mark.parametrize("args, option", [
    (["--damping-ratio", "1"], "--damping-ratio"),
    (["--amplitude-n", "-5"], "--amplitude-n"),
    (["--f-min-hz", "-1"], "--f-min-hz"),
])
def test_cli_frf_bad_options(capsys, args, option):
    with pytest.raises(SystemExit) as e:
        main(["frf", "--direction", "x", *args])
    assert e.value.code == 2
    assert option in capsys.readouterr().err


def test_cli_frf_empty_range(capsys):
    assert main(["frf", "--direction", "x", "--f-min-hz", "50", "--f-max-hz", "20"]) == 2
    assert "--f-min-hz" in capsys.readouterr().err


# ---------------------------------------------------------------------------
# Complex receptance and phase against direct solves (no eigendecomposition)
# ---------------------------------------------------------------------------
def _point_displacement_map(X, p_P):
    """(3, 6): displacement of platform point p_P for a twist displacement [dp_C, dtheta], built by cross products."""
    r = kin.rpy_to_rotation(np.asarray(X)[3:]) @ np.asarray(p_P, float)
    T = np.zeros((3, 6))
    T[:, :3] = np.eye(3)
    for j in range(3):
        T[:, 3 + j] = np.cross(np.eye(3)[j], r)  # dtheta_j e_j x r
    return T


def _direct_receptance(m, f_hz, damping, zeta=0.02, force_P=(0, 0, 0), response_P=(0, 0, 0)):
    """H (n_f, 3, 3) m/N by one linear solve per frequency of the second- or first-order model."""
    T_in = _point_displacement_map(m.pose, force_P) @ m.S
    T_out = _point_displacement_map(m.pose, response_P) @ m.S
    n = m.M.shape[0]
    out = []
    for f in np.atleast_1d(f_hz):
        w = 2 * np.pi * f
        if damping == "modal":  # C = M Phi diag(2 zeta w_i) Phi^T M (Phi mass-normalised)
            C = m.M @ m.Phi @ np.diag(2 * zeta * m.omega_rad_s) @ m.Phi.T @ m.M
            out.append(T_out @ np.linalg.solve(m.K - w**2 * m.M + 1j * w * C, T_in.T))
        else:  # C_x (j w I - A)^-1 B_x
            Bx = np.vstack([np.zeros((n, 3)), np.linalg.solve(m.M, T_in.T)])
            Cx = np.hstack([T_out, np.zeros((3, n))])
            out.append(Cx @ np.linalg.solve(1j * w * np.eye(2 * n) - m.A, Bx))
    return np.array(out)


@pytest.mark.parametrize("method", ["linearize", "rigid_loop"])
@pytest.mark.parametrize("damping", ["modal", "physical"])
def test_receptance_equals_direct_solve(modes, method, damping):
    m = modes[method]
    f = np.array([0.0, 3.0, 11.7, 12.4, 25.0, 40.0, 95.0])
    kw = {"force_point_P": (0.1, -0.2, 0.05), "response_point_P": (0.3, 0.0, -0.1)}
    H = HarmonicModel(m, damping=damping, **kw).receptance(f)
    H_ref = _direct_receptance(m, f, damping, force_P=kw["force_point_P"], response_P=kw["response_point_P"])
    scale = np.max(np.abs(H_ref), axis=(1, 2), keepdims=True)
    np.testing.assert_allclose(H / scale, H_ref / scale, atol=1e-9)
    # Collocated receptance is reciprocal (symmetric M, K, D): H_ij = H_ji.
    Hc = HarmonicModel(m, damping=damping).receptance(f)
    np.testing.assert_allclose(Hc, np.swapaxes(Hc, 1, 2), atol=1e-9 * np.max(np.abs(Hc)))


@pytest.mark.parametrize("damping", ["modal", "physical"])
def test_amplitude_and_phase_equal_direct_solve(modes, damping):
    m = modes["linearize"]
    r = harmonic_response(m, damping=damping, f_max_hz=60.0, num_frequencies=121, amplitude_n=500.0)
    H = _direct_receptance(m, r.frequencies_hz, damping)
    Hdd = np.stack([H[:, d, d] for d in range(3)])
    # 24 coordinates with 10 kHz closure modes: both sides carry ~1e-8 relative rounding near resonances.
    np.testing.assert_allclose(r.amplitude_mm, np.abs(Hdd) * 500e3, rtol=1e-6)
    np.testing.assert_allclose(r.phase_deg, np.degrees(np.angle(Hdd)), atol=1e-4)
    # Collocated: the displacement lags the force by 0..180 deg (passive system).
    assert np.all(r.phase_deg[:, 1:] < 0) and np.all(r.phase_deg >= -180.0)
    np.testing.assert_allclose(r.phase_deg[:, 0], 0.0, atol=1e-9)


def test_phase_matches_single_mode_formula():
    """Heave alone answers a vertical force at C at the initial position: phase = -atan2(2 zeta r, 1 - r^2)."""
    an = ModalAnalyser(load_scenario("paper_10t"))
    m = an.analyse(method="rigid_loop")
    fn = m.frequencies_hz[m.labels.index("z")]
    zeta = 0.05
    r = harmonic_response(m, directions=("z",), damping_ratio=zeta, f_min_hz=0.5 * fn, f_max_hz=1.5 * fn,
                          num_frequencies=41)
    ratio = r.frequencies_hz / fn
    np.testing.assert_allclose(r.phase_deg[0], -np.degrees(np.arctan2(2 * zeta * ratio, 1 - ratio**2)), atol=1e-6)
    np.testing.assert_allclose(r.phase_deg[0][20], -90.0, atol=1e-6)  # at the natural frequency


# ---------------------------------------------------------------------------
# Default range and warnings
# ---------------------------------------------------------------------------
STIFF_HEXAPOD = str(Path(__file__).parent / "data" / "small_stiff_hexapod.yaml")


def _run_json(capsys, argv):
    assert main(argv + ["--json"]) == 0
    cap = capsys.readouterr()
    return json.loads(cap.out, parse_constant=_reject_constant), cap.err


def _reject_constant(token):
    raise AssertionError(f"non-strict JSON token {token}")


def test_default_f_max_rule_examples():
    from types import SimpleNamespace

    def rule(fmax):
        return default_f_max_hz(SimpleNamespace(frequencies_hz=np.array([1.0, fmax])))

    assert rule(174.36) == 350.0 and rule(1020.3) == 2100.0 and rule(48.098) == 97.0 and rule(50.0) == 100.0


@pytest.mark.parametrize("scenario, first_mode_range_hz", [(None, (50, 80)), (STIFF_HEXAPOD, (200, 1000))])
def test_cli_default_range_covers_the_mechanism_modes(capsys, scenario, first_mode_range_hz):
    sc = [] if scenario is None else ["--scenario", scenario]
    modal, _ = _run_json(capsys, ["modal", *sc])
    f_modes = np.array(modal["frequencies_hz"])
    assert first_mode_range_hz[0] < f_modes[0] < first_mode_range_hz[1]
    for d in "xyz":
        out, err = _run_json(capsys, ["frf", *sc, "--direction", d])
        f_max = out["frequencies_hz"][-1]
        assert 2 * f_modes[-1] <= f_max <= 2 * f_modes[-1] * 1.1 and out["f_max_hz"] == f_max
        assert out["f_max_rule"] == "twice the highest mechanism mode"
        np.testing.assert_allclose(out["mechanism_frequencies_hz"], f_modes, rtol=1e-9)
        assert out["warnings"] == [] and err == ""
        # The largest response is a resonance peak strictly inside the range, near a mechanism mode.
        assert out["peaks"] and out["peak_amplitude_mm"] == out["peaks"][0]["amplitude_mm"]
        assert np.min(np.abs(f_modes / out["peak_frequency_hz"] - 1)) < 0.01


@pytest.mark.parametrize("scenario, f_max", [(None, "100"), (STIFF_HEXAPOD, "100")])
def test_cli_warns_when_the_peak_is_the_range_end(capsys, scenario, f_max):
    sc = [] if scenario is None else ["--scenario", scenario]
    out, err = _run_json(capsys, ["frf", *sc, "--direction", "z", "--f-max-hz", f_max])
    assert out["peak_frequency_hz"] == float(f_max) and out["f_max_rule"] == "given"
    assert len(out["warnings"]) == 1 and "upper end of the range (100 Hz)" in out["warnings"][0]
    assert err.startswith("antenna-drake frf: warning: direction z: the largest response lies at the upper end")
    assert err.count("\n") == 1


def test_cli_no_warning_when_peak_is_static_at_zero(capsys):
    """With heavy damping the response falls from 0 Hz: the 0 Hz end is a true maximum, not truncation."""
    out, err = _run_json(capsys, ["frf", "--scenario", STIFF_HEXAPOD, "--direction", "z", "--damping-ratio", "0.9"])
    assert out["peak_frequency_hz"] == 0.0 and out["warnings"] == [] and err == ""


def test_cli_warns_at_a_lower_end_above_zero(capsys):
    out, err = _run_json(capsys, ["frf", "--direction", "y", "--f-min-hz", "80", "--f-max-hz", "120"])
    assert out["peak_frequency_hz"] == 80.0 and "lower end" in out["warnings"][0] and "lower end" in err


# ---------------------------------------------------------------------------
# Non-zero pitch from the command line against independently built poses
# ---------------------------------------------------------------------------
def test_cli_modal_nonzero_pitch_and_roll(capsys):
    sc = load_scenario("paper_k1")
    X = np.array(sc.geometry().home_pose, float)
    X[3], X[4] = 3.5 * np.pi / 180, -8.0 * np.pi / 180
    out, _ = _run_json(capsys, ["modal", "--roll-deg", "3.5", "--pitch-deg", "-8"])
    np.testing.assert_allclose(out["pose"], X, atol=1e-12)
    ref = ModalAnalyser(sc).analyse(X)
    np.testing.assert_allclose(out["frequencies_hz"], ref.frequencies_hz, rtol=1e-9)
    home, _ = _run_json(capsys, ["modal"])
    assert np.max(np.abs(np.array(out["frequencies_hz"]) / home["frequencies_hz"] - 1)) > 1e-3
    # Static leg forces at that pose from the independent Newton-Euler model (closed_form).
    from antenna_drake.closed_form import ClosedFormModel

    tau = ClosedFormModel(sc).actuator_forces(X, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(out["leg_forces_n"], tau, rtol=1e-5, atol=1e-6 * np.max(np.abs(tau)))


@pytest.mark.parametrize("method", ["linearize", "rigid_loop"])
def test_cli_frf_nonzero_pitch_against_direct_solve(capsys, method):
    sc = load_scenario("paper_10t")
    X = np.array(sc.geometry().home_pose, float)
    X[4] = 12.0 * np.pi / 180
    out, _ = _run_json(capsys, ["frf", "--scenario", "paper_10t", "--direction", "x", "--pitch-deg", "12",
                                "--method", method, "--f-max-hz", "40", "--num-frequencies", "81"])
    m = ModalAnalyser(sc).analyse(X, method=method)
    H = _direct_receptance(m, np.array(out["frequencies_hz"]), "modal")[:, 0, 0]
    np.testing.assert_allclose(out["amplitude_mm"], np.abs(H) * 500e3, rtol=1e-7)
    np.testing.assert_allclose(out["phase_deg"], np.degrees(np.angle(H)), atol=1e-5)
    flat, _ = _run_json(capsys, ["frf", "--scenario", "paper_10t", "--direction", "x", "--method", method,
                                 "--f-max-hz", "40", "--num-frequencies", "81"])
    assert abs(out["peak_frequency_hz"] / flat["peak_frequency_hz"] - 1) > 1e-4  # 0.075 % at 12 deg


# ---------------------------------------------------------------------------
# --out tables
# ---------------------------------------------------------------------------
def _read_csv(path):
    import csv

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_cli_modal_out_table(tmp_path, capsys):
    path = tmp_path / "modes.csv"
    out, _ = _run_json(capsys, ["modal", "--pitch-deg", "5", "--out", str(path)])
    header, rows = _read_csv(path)
    assert header == ["mode", "frequency_hz", "damping_ratio", "label", "shape_x_m", "shape_y_m", "shape_z_m",
                      "shape_roll_rad", "shape_pitch_rad", "shape_yaw_rad"]
    assert [int(r[0]) for r in rows] == [1, 2, 3, 4, 5, 6] and out["output_path"] == str(path)
    np.testing.assert_array_equal([float(r[1]) for r in rows], out["frequencies_hz"])  # full precision
    np.testing.assert_array_equal([float(r[2]) for r in rows], out["damping_ratios"])
    assert [r[3] for r in rows] == out["mode_labels"]
    np.testing.assert_array_equal([[float(v) for v in r[4:]] for r in rows], out["mode_shapes"])
    assert list(tmp_path.iterdir()) == [path]  # atomic: no temporary file left


def test_cli_frf_out_table(tmp_path, capsys):
    path = tmp_path / "frf.csv"
    out, _ = _run_json(capsys, ["frf", "--direction", "y", "--pitch-deg", "-4", "--num-frequencies", "31",
                                "--out", str(path)])
    header, rows = _read_csv(path)
    assert header == ["frequency_hz", "amplitude_y_mm", "phase_y_deg"]
    table = np.array(rows, float)
    np.testing.assert_array_equal(table[:, 0], out["frequencies_hz"])
    np.testing.assert_array_equal(table[:, 1], out["amplitude_mm"])
    np.testing.assert_array_equal(table[:, 2], out["phase_deg"])


@pytest.mark.parametrize("command", [["modal"], ["frf", "--direction", "x"]])
def test_cli_out_refusals(tmp_path, capsys, command):
    def refused(argv, match):
        assert main(command + argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and match in err, err

    path = tmp_path / "t.csv"
    refused(["--out", str(tmp_path / "t.txt")], "unknown extension '.txt'; allowed: .csv")
    (tmp_path / "dir.csv").mkdir()
    refused(["--out", str(tmp_path / "dir.csv"), "--force"], "is a folder")
    refused(["--out", str(path), "--roll-deg", "80"], "is outside the workspace")
    assert not path.exists()
    extra = ["--num-frequencies", "5"] if command[0] == "frf" else []
    assert main(command + ["--out", str(path), *extra]) == 0
    capsys.readouterr()
    before = path.read_bytes()
    refused(["--out", str(path)], "file exists; pass --force")
    assert path.read_bytes() == before
    assert main(command + ["--out", str(path), "--force"]) == 0  # its own earlier output: replaced
    assert path.read_bytes() != before or command[0] == "modal"
    capsys.readouterr()
    foreign = tmp_path / "mine.csv"
    foreign.write_text("my,own,data\n1,2,3\n")
    refused(["--out", str(foreign), "--force"], "was not written by this command")
    assert foreign.read_text() == "my,own,data\n1,2,3\n"
    os.mkfifo(tmp_path / "fifo.csv")
    refused(["--out", str(tmp_path / "fifo.csv"), "--force"], "not a regular file")
    os.symlink(path, tmp_path / "link.csv")
    refused(["--out", str(tmp_path / "link.csv"), "--force"], "not a regular file")
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    if os.geteuid() != 0:  # root writes anywhere
        refused(["--out", str(locked / "t.csv")], "not a writable folder")


# ---------------------------------------------------------------------------
# Strict JSON and bounded options
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("argv, message", [
    (["frf", "--direction", "x", "--f-max-hz", "1e308", "--num-frequencies", "5"],
     "--f-max-hz = 1e308 is outside the allowed range (0, 1e+06]"),
    (["frf", "--direction", "x", "--num-frequencies", "1"], "--num-frequencies = 1 is outside the allowed range [2, 100000]"),
    (["frf", "--direction", "x", "--num-frequencies", "100001"], "outside the allowed range [2, 100000]"),
    (["frf", "--direction", "x", "--num-frequencies", "10.5"], "--num-frequencies must be a whole number; got '10.5'"),
    (["frf", "--direction", "x", "--num-frequencies", "many"], "--num-frequencies must be a number; got 'many'"),
    (["frf", "--direction", "x", "--amplitude-n", "1e300"], "--amplitude-n = 1e300 is outside the allowed range (0, 1e+09]"),
    (["frf", "--direction", "x", "--f-min-hz", "2e6"], "--f-min-hz 2e+06 must be < the default --f-max-hz"),
    (["modal", "--leg-stiffness", "1e300"], "--leg-stiffness = 1e300 is outside the allowed range [1, 1e+15]"),
    (["modal", "--pitch-deg", "90"], "--pitch-deg = 90 is outside the allowed range (-90, 90)"),
])
def test_cli_numeric_options_bounded(capsys, argv, message):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse
        code = e.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


def test_cli_frf_json_is_strict_where_numbers_are_undefined(capsys):
    out, _ = _run_json(capsys, ["frf", "--direction", "x", "--f-max-hz", "1e-4", "--num-frequencies", "5"])
    assert out["grid_50_per_decade_peak_amplitude_mm"] is None
    assert "50-per-decade grid has no point" in out["null_reasons"]["grid_50_per_decade_peak_amplitude_mm"]
    assert set(out["null_reasons"]) == {"grid_50_per_decade_peak_amplitude_mm", "grid_50_per_decade_peak_frequency_hz"}


def test_cli_modal_json_null_reasons(capsys):
    out, _ = _run_json(capsys, ["modal", "--method", "rigid_loop"])
    assert out["lowest_closure_mode_hz"] is None and "no closure modes" in out["null_reasons"]["lowest_closure_mode_hz"]
    lin, _ = _run_json(capsys, ["modal"])
    assert lin["null_reasons"] == {} and lin["lowest_closure_mode_hz"] > 1e3
