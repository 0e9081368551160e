"""Exported linear models (``antenna-drake linearize``) checked by python-control against the project's own results.

python-control (a test dependency) reads the exported matrices and computes
poles, frequency responses, DC gains and stability margins with its own
arithmetic; the project's numbers come from ``modal`` (eigenvalues of its
first-order matrix), ``frf`` (complex modal superposition, physical damping)
and ``loop`` (balanced Schur evaluation, brentq crossovers). Tolerances: 1e-6
relative for poles and frequency responses, 1e-3 for margins (issue 15), at
the initial position and roll 20 deg, leg stiffness K1 and K2.
"""

from __future__ import annotations

import json

import control
import numpy as np
import pytest
import scipy.io

from antenna_drake import kinematics as kin
from antenna_drake.analysis import frf
from antenna_drake.analysis.modal import modal_analysis
from antenna_drake.cli import main
from antenna_drake.config.scenario import load_scenario
from antenna_drake.loop_analysis import linear_model as lm
from antenna_drake.loop_analysis import loop as lp

CASES = [("paper_k1", 0.0), ("paper_k1", 20.0), ("paper_k2", 0.0), ("paper_k2", 20.0)]


def _pose(s, roll_deg):
    return kin.pose_from_rpy_deg(roll_deg, 0.0, 0.0, home_pose=s.home_pose)


def _ss(d) -> control.StateSpace:
    return control.ss(d["A"], d["B"], d["C"], d["D"], float(np.asarray(d["Ts"]).ravel()[0]))


def _index(names, name) -> int:
    return [str(n) for n in np.asarray(names).ravel()].index(name)


def _force_at_centre(d) -> np.ndarray:
    """(12, 3) inputs of a pure force at the platform centre C (the wind inputs act at the centre of pressure)."""
    op = d["operating_point"]
    p = kin.rpy_to_rotation(np.asarray(op["pose"], float)[3:]) @ np.asarray(op["center_of_pressure_m"], float)
    E = np.zeros((12, 3))
    E[6:9] = np.eye(3)
    E[9:12] = -kin.skew(p)  # the moment that moves the force from the centre of pressure back to C
    return E


@pytest.fixture(scope="module")
def locked_models(tmp_path_factory):
    """Locked-actuator plants exported by the command line as .mat, read back by scipy.io.loadmat."""
    out = {}
    folder = tmp_path_factory.mktemp("linearize")
    for name, roll in CASES:
        path = folder / f"{name}_{roll:g}.mat"
        assert main(["linearize", "--scenario", name, "--roll-deg", str(roll), "--actuators", "locked",
                     "--out", str(path)]) == 0
        out[(name, roll)] = scipy.io.loadmat(path, simplify_cells=True)
    return out


@pytest.fixture(scope="module")
def modal_results():
    out = {}
    for name, roll in CASES:
        s = load_scenario(name)
        out[(name, roll)] = modal_analysis(s, _pose(s, roll))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[f"{n}-roll{r:g}" for n, r in CASES])
def test_poles_equal_modal_eigenvalues(case, locked_models, modal_results):
    d, m = locked_models[case], modal_results[case]
    sys = _ss(d)
    assert sys.dt == 0 and sys.nstates == 48
    p_pc = sys.poles()
    lam = np.linalg.eigvals(m.A)
    assert p_pc.size == lam.size
    # every python-control pole matches one of modal's eigenvalues, one to one
    used = np.zeros(lam.size, bool)
    for p in p_pc:
        k = int(np.argmin(np.where(used, np.inf, np.abs(lam - p))))
        assert abs(lam[k] - p) <= 1e-6 * abs(lam[k]), (p, lam[k])
        used[k] = True
    # the six mechanism modes: |lambda| is the natural frequency up to the light physical damping
    osc = np.sort(np.abs(p_pc[p_pc.imag > 0]))[:6] / (2 * np.pi)
    np.testing.assert_allclose(osc, m.frequencies_hz, rtol=1e-3)
    assert np.all(p_pc.real < 0)  # the locked mount is asymptotically stable


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[f"{n}-roll{r:g}" for n, r in CASES])
def test_frequency_response_and_dc_gain_equal_frf(case, locked_models, modal_results):
    d, m = locked_models[case], modal_results[case]
    rows = [_index(d["output_names"], f"platform_{a}") for a in "xyz"]
    sys = _ss(d)
    G = control.ss(sys.A, sys.B @ _force_at_centre(d), sys.C[rows], sys.D[rows] @ _force_at_centre(d))
    f = np.sort(np.r_[np.linspace(1.0, 100.0, 34), m.frequencies_hz * (1 + 1e-4), 2.5 * m.frequencies_hz[-1]])
    H_pc = np.moveaxis(np.asarray(control.frequency_response(G, 2 * np.pi * f).complex), -1, 0)  # (n_f, 3, 3)
    H_frf = frf.HarmonicModel(m, damping="physical").receptance(f)
    scale = np.abs(H_frf).max(axis=(1, 2), keepdims=True)  # per frequency: the largest entry
    assert (np.abs(H_pc - H_frf) / scale).max() < 1e-6
    # the collocated amplitude and phase the frf command reports (500 N)
    r = frf.harmonic_response(m, damping="physical", f_min_hz=0.0, f_max_hz=100.0, num_frequencies=11)
    H_c = np.diagonal(np.moveaxis(np.asarray(control.frequency_response(G, 2 * np.pi * r.frequencies_hz).complex),
                                  -1, 0),
                      axis1=1, axis2=2).T
    np.testing.assert_allclose(np.abs(H_c) * 500.0 * 1e3, r.amplitude_mm, rtol=1e-6)
    np.testing.assert_allclose(np.degrees(np.angle(H_c[:, 1:])), r.phase_deg[:, 1:], atol=1e-4)
    # DC gain: the static compliance at C
    dc = control.dcgain(G)
    np.testing.assert_allclose(np.diagonal(dc), r.static_mm / 500.0 / 1e3, rtol=1e-6)
    np.testing.assert_allclose(dc, frf.HarmonicModel(m, damping="physical").receptance([0.0])[0],
                               rtol=1e-6, atol=1e-6 * np.abs(dc).max())


def _python_control_margins(d, leg: int, Ts: float):
    """Gain margins (dB, at each phase crossover) and the phase margin of leg ``leg`` (0-based), by python-control."""
    sys = _ss(d)
    T = sys[_index(d["output_names"], f"actuator_force_command_{leg + 1}"),
            _index(d["input_names"], f"drive_command_disturbance_{leg + 1}")]
    L = control.feedback(-T, 1, sign=1)  # L = -T / (1 + T), the loop broken at the drive command
    f_nyq = 0.5 / Ts * (1 - 1e-9)
    # logarithmic to 20 Hz, then 0.7 Hz steps to Nyquist: python-control interpolates between grid points
    omega = 2 * np.pi * np.r_[np.geomspace(0.01, 20.0, 300, endpoint=False), np.linspace(20.0, f_nyq, 700)]
    gm, pm, *_ = control.stability_margins(control.frd(L, omega), returnall=True)
    return np.sort(20 * np.log10(np.atleast_1d(gm))), float(np.min(pm))


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[f"{n}-roll{r:g}" for n, r in CASES])
def test_closed_loop_margins_equal_loop(case, tmp_path):
    name, roll = case
    s = load_scenario(name)
    X = _pose(s, roll)
    path = tmp_path / "loop.npz"
    assert main(["linearize", "--scenario", name, "--roll-deg", str(roll), "--closed-loop",
                 "--out", str(path)]) == 0
    d = lm.load(path)
    Ts = float(d["Ts"])
    assert Ts == pytest.approx(1e-3)
    cl, ctx, _ = lp.build_loop_model(s, pose=X)
    dl = lp.discrete_loop(cl, ctx)
    r = lp.analyse(cl, ctx, f_hz=np.geomspace(0.1, 100.0, 5))
    # stability from python-control's poles of the exported loop
    assert bool(np.all(np.abs(_ss(d).poles()) < 1.0)) == r["stable"]
    leg = r["worst_leg"] - 1  # the leg whose margins the loop command reports
    ours = lp.margins(dl, leg)
    gm_pc, pm_pc = _python_control_margins(d, leg, Ts)
    gm_ours = np.sort([c["gain_margin_db"] for c in ours["phase_crossovers"]])
    assert gm_pc.size == gm_ours.size >= 1
    np.testing.assert_allclose(gm_pc, gm_ours, rtol=1e-3)
    assert pm_pc == pytest.approx(ours["phase_margin_deg"], rel=1e-3)
    assert r["gain_margin_db"] in gm_ours and r["phase_margin_deg"] <= ours["phase_margin_deg"]


@pytest.mark.slow
def test_formats_hold_the_same_model(tmp_path):
    paths = {ext: tmp_path / f"m{ext}" for ext in lm.FORMATS}
    for p in paths.values():
        assert main(["linearize", "--scenario", "paper_k1", "--actuators", "locked", "--out", str(p)]) == 0
    models = {ext: lm.load(p) for ext, p in paths.items()}
    ref = models[".npz"]
    for ext, d in models.items():
        for k in ("A", "B", "C", "D"):
            np.testing.assert_array_equal(np.asarray(d[k], float).reshape(ref[k].shape), ref[k], err_msg=f"{ext} {k}")
        assert [str(n) for n in np.asarray(d["input_names"]).ravel()] == list(map(str, ref["input_names"]))
        assert len(np.asarray(d["output_units"]).ravel()) == ref["C"].shape[0]
        assert len(np.asarray(d["state_names"]).ravel()) == ref["A"].shape[0]
    # the scenario YAML that produced the model is in every file and loads back to the same mechanism
    from antenna_drake.config.scenario import scenario_from_yaml_string, scenario_to_yaml

    for d in models.values():
        s = scenario_from_yaml_string(str(d["scenario_yaml"]))
        assert scenario_to_yaml(s) == scenario_to_yaml(load_scenario("paper_k1"))
    # equilibrium forces: the static legs carry the weight of platform and payload
    op = json.loads(json.dumps(models[".json"]["operating_point"]))
    assert len(op["actuator_forces_n"]) == kin.NUM_LEGS and min(op["leg_forces_n"]) > 0


def test_bad_requests_exit_2_and_leave_files(tmp_path, capsys):
    p = tmp_path / "m.json"
    assert main(["linearize", "--out", str(tmp_path / "m.txt")]) == 2
    assert "unknown extension" in capsys.readouterr().err
    p.write_text("my own notes\n")
    assert main(["linearize", "--out", str(p)]) == 2
    assert main(["linearize", "--out", str(p), "--force"]) == 2
    assert p.read_text() == "my own notes\n"
    assert main(["linearize", "--roll-deg", "40", "--out", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3 and "outside the workspace" in err[-1] and "roll" in err[-1]
    assert not (tmp_path / "r.json").exists()
    assert main(["linearize", "--closed-loop", "--actuators", "locked", "--out", str(tmp_path / "c.mat")]) == 2
    # a file this command wrote is replaced with --force
    q = tmp_path / "ok.json"
    assert main(["linearize", "--actuators", "locked", "--out", str(q)]) == 0
    first = q.read_text()
    assert main(["linearize", "--actuators", "locked", "--roll-deg", "10", "--out", str(q), "--force"]) == 0
    assert q.read_text() != first
    assert sorted(x.name for x in tmp_path.iterdir()) == ["m.json", "ok.json"]  # no temporary file left
