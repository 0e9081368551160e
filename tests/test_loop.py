"""Closed-loop linear analysis: requirements, numerics, and agreement with time simulation."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import LeafSystem

from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.control.simulate import simulate_closed_loop
from antenna_drake.loop_analysis import loop as L

R_CP = np.array([0.0, 0.0, 0.25])  # centre of pressure in P, m (the wind default)


@pytest.fixture(scope="module")
def calibrated_loop():
    s = load_scenario("paper_calibrated")
    cl, ctx, _ = L.build_loop_model(s, sensors=SensorsConfig(noise=False))
    return s, cl, ctx, L.discrete_loop(cl, ctx)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_k1", "paper_k2", "paper_calibrated", "paper_10t"])
def test_default_controller_is_stable_with_margins(name):
    """Issue requirement: stable, gain margin >= 6 dB, phase margin >= 40 deg (worst leg)."""
    cl, ctx, _ = L.build_loop_model(load_scenario(name))
    r = L.analyse(cl, ctx, f_hz=np.geomspace(0.01, 490, 50))
    assert r["stable"]
    assert abs(r["gain_margin_db"]) >= 6.0 and r["phase_margin_deg"] >= 40.0
    assert max(p["magnitude_z"] for p in r["closed_loop_poles"]) < 1.0


def test_paper_law_is_unstable_on_series_elastic_legs():
    """The Fig. 11 law with 25 Hz error dynamics acting through the drives and springs: the loop is unstable."""
    from antenna_drake.config.controllers import default_controller_config

    cl, ctx, _ = L.build_loop_model(load_scenario("paper_calibrated"), default_controller_config("inverse_dynamics"))
    assert not L.analyse(cl, ctx, f_hz=[1.0])["stable"]


def test_balanced_schur_response_equals_direct_solves(calibrated_loop):
    *_, lp = calibrated_loop
    A, B_w, _, C_pose, _ = lp.matrices()
    b = B_w @ np.r_[1.0, 0, 0, np.cross(R_CP, [1.0, 0, 0])][:, None]
    f = [0.05, 2.0, 9.0, 44.0, 300.0]
    H = L.frequency_response(A, b, C_pose, np.zeros((6, 1)), lp.T, f)[:, :, 0]
    for k, fk in enumerate(f):
        z = np.exp(2j * np.pi * fk * lp.T)
        Hd = C_pose @ np.linalg.solve(z * np.eye(A.shape[0]) - A, b)[:, 0]
        np.testing.assert_allclose(H[k], Hd, rtol=1e-8, atol=1e-9 * np.abs(Hd).max())


class _SineForce(LeafSystem):
    """A held sinusoidal force along world x at the centre of pressure (held like the wind load)."""

    def __init__(self, amplitude_n, f_hz, period_s, pulse=False):
        super().__init__()
        self.a, self.f, self.pulse = amplitude_n, f_hz, pulse
        i = self.DeclareDiscreteState(6)
        self.DeclareStateOutputPort("wind_wrench", i)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)

    def _update(self, ctx, ds):
        t = ctx.get_time()
        F = self.a * (float(t < 0.0015) if self.pulse else math.sin(2 * math.pi * self.f * t))
        ds.get_mutable_vector(0).SetFromVector(np.r_[F, 0.0, 0.0, np.cross(R_CP, [F, 0.0, 0.0])])


def _sim(s, disturbance, duration):
    cfg = SimulationConfig(duration_s=duration, sensors=SensorsConfig(noise=False), coulomb_friction=False,
                           simulator_config=SimulatorConfig(integration_scheme="radau3", max_step_size=1e-3,
                                                            use_error_control=False))
    return simulate_closed_loop(s, "hold", cfg, disturbance=disturbance)


@pytest.mark.slow
@pytest.mark.parametrize("f_hz", [2.0, 9.0, "structural peak"])
def test_sinusoidal_disturbance_amplitude_matches_the_linear_prediction(calibrated_loop, f_hz):
    """Steady pitch amplitude under a sinusoidal force at the centre of pressure: simulation against the loop model,
    at two frequencies and at the structural resonance the linear model predicts (its peak response)."""
    s, cl, ctx, lp = calibrated_loop
    if f_hz == "structural peak":
        f = np.geomspace(5.0, 200.0, 600)
        resp = np.asarray(L.disturbance_response(lp, 0.0, R_CP, f)["rotation_error_deg_per_n"])[:, 1]
        k = int(np.argmax(resp))
        half = int(np.argmin(np.abs(f - 0.5 * f[k])))
        assert 0 < k < f.size - 1 and resp[k] > 1.5 * resp[half]  # a resonance inside the range, not its end
        f_hz = float(f[k])
    pred = L.disturbance_response(lp, 0.0, R_CP, [f_hz])["rotation_error_deg_per_n"][0]
    amp = 500.0
    res = _sim(s, _SineForce(amp, f_hz, 1e-3), 1.6)
    t, e = res.logs["time_s"], np.degrees(res.logs["rpy_error_rad"])
    m = t > 0.7  # past the transient of the pointing integral (1.2 Hz)
    basis = np.column_stack([np.sin(2 * np.pi * f_hz * t[m]), np.cos(2 * np.pi * f_hz * t[m]), np.ones(m.sum()), t[m]])
    sim_pitch = np.hypot(*np.linalg.lstsq(basis, e[m, 1], rcond=None)[0][:2]) / amp
    assert sim_pitch == pytest.approx(pred[1], rel=0.05)  # the 5 % (measured 0.05 %)
    # symmetric mount: an x force only pitches (roll and yaw at the finite-difference noise of the
    # controller's linearization, a few 1e-6 of the pitch)
    assert pred[0] < 1e-5 * pred[1] and pred[2] < 1e-5 * pred[1]


@pytest.mark.slow
def test_lightest_pole_is_seen_in_a_simulated_free_decay(calibrated_loop):
    """Poles identified from a simulated impulse response (matrix pencil) contain the predicted lightest pole."""
    s, cl, ctx, lp = calibrated_loop
    poles = L.poles(lp)
    light = min((p for p in poles if 5 < p["frequency_hz"] < 200), key=lambda p: p["damping_ratio"])
    res = _sim(s, _SineForce(2000.0, 0.0, 1e-3, pulse=True), 0.35)
    y = res.logs["rpy_error_rad"][3:, 1]  # pitch, from the first sample after the pulse
    n = y.size
    order = 24
    H = np.array([y[i:i + order + 1] for i in range(n - order - 1)])
    _, sv, Vt = np.linalg.svd(H, full_matrices=False)
    V = Vt[:order].T
    z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:])
    sp = np.log(z[np.abs(z) > 1e-6].astype(complex)) / lp.T
    f_id = np.abs(sp) / (2 * np.pi)
    zeta_id = -sp.real / np.abs(sp)
    k = int(np.argmin(np.abs(f_id - light["frequency_hz"]) + 10 * np.abs(zeta_id - light["damping_ratio"])))
    assert f_id[k] == pytest.approx(light["frequency_hz"], rel=0.02)


@pytest.mark.slow
def test_loop_command_json_and_csv(tmp_path):
    out = tmp_path / "bode.csv"
    r = subprocess.run([sys.executable, "-m", "antenna_drake.cli", "loop", "--scenario", "paper_10t", "--json",
                        "--num-frequencies", "20", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("stable", "gain_margin_db", "phase_margin_deg", "sensitivity_peak_db", "closed_loop_poles",
                "disturbance_response"):
        assert key in d
    assert {"frequency_hz", "damping_ratio"} <= set(d["closed_loop_poles"][0])
    assert len(d["disturbance_response"]["frequencies_hz"]) == 20
    lines = out.read_text().splitlines()
    assert lines[1] == "frequency_hz,loop_magnitude_db,loop_phase_deg,pointing_error_deg_per_n,position_error_m_per_n"
    assert len(lines) == 22
    bad = subprocess.run([sys.executable, "-m", "antenna_drake.cli", "loop", "--out", str(tmp_path / "x.txt")],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "unknown extension" in bad.stderr and "Traceback" not in bad.stderr


def test_simulated_pulse_response_is_the_linear_loop_s(calibrated_loop):
    """The loop analysed is the loop simulated: the pitch error after a two-period force pulse at the centre of
    pressure, simulated (Drake, nonlinear plant, the controller's update) and predicted by the linear sampled
    loop (x[k+1] = A x[k] + B_w w[k]) sample by sample."""
    s, cl, ctx, lp = calibrated_loop
    amp = 2000.0
    res = _sim(s, _SineForce(amp, 0.0, 1e-3, pulse=True), 0.3)
    t = res.logs["time_s"]
    e_sim = res.logs["rpy_error_rad"][:, 1]
    A, B_w, _, C_pose, _ = lp.matrices()
    w = np.r_[amp, 0.0, 0.0, np.cross(R_CP, [amp, 0.0, 0.0])]
    k_log = np.rint(t / lp.T).astype(int)
    n = int(k_log.max()) + 1
    x = np.zeros(A.shape[0])
    e_lin = np.empty(n)
    for k in range(n):
        e_lin[k] = -(C_pose[4] @ x)  # desired minus true pitch
        x = A @ x + B_w @ (w if k * lp.T < 0.0015 else np.zeros(6))
    e_lin = e_lin[k_log]
    peak = np.abs(e_lin).max()
    assert peak > 1e-6  # a visible response (rad)
    assert np.abs(e_sim - e_lin).max() < 0.03 * peak
