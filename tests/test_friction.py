"""Drive friction that sticks (LuGre) against closed forms, its small-signal equivalent in the linear loop, and
the limit-cycle report of a hold."""

import dataclasses
import math

import numpy as np
import pytest

from antenna_drake.config.scenario import ActuatorParams, load_scenario
from antenna_drake.config.validation import ScenarioError
from antenna_drake.control.actuators import lugre_small_signal, lugre_steady_force_n, lugre_system
from antenna_drake.control.limit_cycle import detect_limit_cycle

LUGRE = ActuatorParams(friction_model="lugre")


def _simulate(system, context, t):
    from pydrake.systems.analysis import Simulator

    sim = Simulator(system, context)
    sim.AdvanceTo(t)
    return sim


@pytest.mark.parametrize("speed", [-0.05, -2e-3, -5e-4, 3e-4, 1e-3, 4e-3, 0.1])
def test_lugre_slides_on_the_stribeck_curve(speed):
    """At constant speed the bristles settle at z = g(v) sgn(v) / sigma_0 and the force is -g(v) sgn(v)."""
    sys_ = lugre_system(LUGRE)
    ctx = sys_.CreateDefaultContext()
    sys_.get_input_port(0).FixValue(ctx, np.full(6, speed))
    # relaxation rate sigma_0 |v| / g: settle for 20 time constants (at least 0.05 s)
    g = -lugre_steady_force_n(LUGRE, speed) * np.sign(speed)
    _simulate(sys_, ctx, max(0.05, 20 * g / (LUGRE.bristle_stiffness_n_per_m * abs(speed))))
    F = sys_.get_output_port(0).Eval(ctx)
    fc, fs, vst = 300.0, 450.0, 1e-3  # the shipped values, written out: g(v) = F_c + (F_s - F_c) exp(-(v/v_st)^2)
    expected = -(fc + (fs - fc) * math.exp(-(speed / vst) ** 2)) * math.copysign(1.0, speed)
    np.testing.assert_allclose(F, expected, rtol=1e-6)


def test_lugre_sticks_where_the_smoothed_model_creeps():
    """A nut of mass m pushed by half the Coulomb force from rest: LuGre holds it on its bristles (after the
    step's overshoot, a displacement of a few F / sigma_0 that no longer grows), the smoothed Coulomb ramp lets it
    creep at F v_s / F_c."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, LinearSystem

    m, F = 100.0, 150.0
    results = {}
    for model in ("lugre", "ramp"):
        b = DiagramBuilder()
        # mass: x' = v, v' = (F + f) / m; output v (6 nuts at once)
        n = 6
        Z, I = np.zeros((n, n)), np.eye(n)
        mass = b.AddSystem(LinearSystem(np.block([[Z, I], [Z, Z]]), np.vstack([Z, I / m]), np.hstack([Z, I]), Z))
        push = b.AddSystem(ConstantVectorSource(np.full(n, F)))
        from pydrake.systems.primitives import Adder, MatrixGain, Saturation

        add = b.AddSystem(Adder(2, n))
        if model == "lugre":
            fr = b.AddSystem(lugre_system(LUGRE))
            b.Connect(mass.get_output_port(), fr.get_input_port(0))
            b.Connect(fr.get_output_port(0), add.get_input_port(1))
        else:
            fc, vs = LUGRE.coulomb_friction_n, LUGRE.coulomb_smoothing_speed_m_s
            gain = b.AddSystem(MatrixGain(-fc / vs * I))
            clip = b.AddSystem(Saturation(np.full(n, -fc), np.full(n, fc)))
            b.Connect(mass.get_output_port(), gain.get_input_port())
            b.Connect(gain.get_output_port(), clip.get_input_port())
            b.Connect(clip.get_output_port(), add.get_input_port(1))
        b.Connect(push.get_output_port(), add.get_input_port(0))
        b.Connect(add.get_output_port(), mass.get_input_port())
        d = b.Build()
        ctx = d.CreateDefaultContext()
        sim = _simulate(d, ctx, 1.0)
        x1 = mass.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()[0]
        sim.AdvanceTo(2.0)
        x2 = mass.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()[0]
        results[model] = (x2, (x2 - x1) / 1.0)
    presliding = F / LUGRE.bristle_stiffness_n_per_m
    creep = F * LUGRE.coulomb_smoothing_speed_m_s / LUGRE.coulomb_friction_n  # m/s
    assert results["ramp"][1] == pytest.approx(creep, rel=0.02)
    assert abs(results["lugre"][0]) < 4 * presliding
    assert abs(results["lugre"][1]) < 1e-3 * creep


def test_small_signal_equivalent_is_the_lugre_model_linearised_at_rest():
    """Central differences of the LuGre system at z = 0, v = 0 (each side of the |v| kink) give the linear model."""
    sys_ = lugre_system(LUGRE)
    A, B, C, D = lugre_small_signal(LUGRE)
    ctx = sys_.CreateDefaultContext()

    def f(z, v):
        ctx.SetContinuousState(z)
        sys_.get_input_port(0).FixValue(ctx, v)
        return (sys_.EvalTimeDerivatives(ctx).CopyToVector(), sys_.get_output_port(0).Eval(ctx).copy())

    h_z, h_v = 1e-3, 1e-9  # the state in um (1 nm), the speed in m/s
    J = {k: np.zeros((6, 6)) for k in "ABCD"}
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        dxp, yp = f(h_z * e, np.zeros(6))
        dxm, ym = f(-h_z * e, np.zeros(6))
        J["A"][:, j], J["C"][:, j] = (dxp - dxm) / (2 * h_z), (yp - ym) / (2 * h_z)
        dxp, yp = f(np.zeros(6), h_v * e)
        dxm, ym = f(np.zeros(6), -h_v * e)
        J["B"][:, j], J["D"][:, j] = (dxp - dxm) / (2 * h_v), (yp - ym) / (2 * h_v)
    for k, M in zip("ABCD", (A, B, C, D)):
        np.testing.assert_allclose(J[k], M, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(M).max()))


def test_friction_settings_are_checked():
    from antenna_drake.config.scenario import validate_scenario

    s = load_scenario("paper_calibrated")
    for changes, text in (({"friction_model": "stiction"}, "actuator.friction_model"),
                          ({"friction_model": "lugre", "stiction_friction_n": 100.0}, "must be at least"),
                          ({"friction_model": "lugre", "coulomb_friction_n": 0.0}, "must be > 0 N")):
        with pytest.raises(ScenarioError, match=text):
            validate_scenario(dataclasses.replace(s, actuator=dataclasses.replace(s.actuator, **changes)))


def _pulse(W, t0, t1):
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    b = DiagramBuilder()
    vals = np.array([np.zeros(6), np.zeros(6), W, W, np.zeros(6), np.zeros(6)]).T
    src = b.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, t0, t0 + 1e-9, t1, t1 + 1e-9, 100.0],
                                                                          vals)))
    b.ExportOutput(src.get_output_port(), "wind_wrench")
    d = b.Build()
    d.set_name("pulse_wrench")
    return d


def _era_poles(y: np.ndarray, T: float, order: int, rows: int = 60):
    """(frequency Hz, damping ratio) of the modes of a free response y (N, p) by the eigensystem realisation
    algorithm (Juang and Pappa, 1985): Hankel matrices of the samples, a rank-``order`` SVD."""
    N = y.shape[0]
    cols = N - 2 * rows
    H0 = np.vstack([y[i:i + cols].T for i in range(rows)])
    H1 = np.vstack([y[i + 1:i + 1 + cols].T for i in range(rows)])
    U, S, Vt = np.linalg.svd(H0, full_matrices=False)
    Si = np.diag(S[:order] ** -0.5)
    z = np.linalg.eigvals(Si @ U[:, :order].T @ H1 @ Vt[:order].T @ Si)
    s = np.log(z.astype(complex)) / T
    s = s[s.imag > 0]
    return np.abs(s) / (2 * np.pi), -s.real / np.abs(s)


def _identified_and_linear(friction_model):
    from antenna_drake.config.run import SimulationConfig
    from antenna_drake.config.sensors import EncoderConfig, LoadCellConfig, SensorsConfig
    from antenna_drake.control.simulate import simulate_closed_loop
    from antenna_drake.loop_analysis.loop import build_loop_model, discrete_loop, poles

    s = load_scenario("paper_calibrated")
    s = dataclasses.replace(s, actuator=dataclasses.replace(s.actuator, friction_model=friction_model))
    # exact, noiseless sensors: the loop is then linear up to the friction itself
    sens = SensorsConfig(noise=False, encoders=EncoderConfig(resolution_m=0.0), load_cells=LoadCellConfig(resolution_n=0.0))
    t0, t1 = 0.5, 0.503  # a 3 ms pulse of 200 N m about x and 140 N m about y: the nut friction stays presliding
    r = simulate_closed_loop(s, "hold", SimulationConfig(duration_s=1.2, sensors=sens),
                             disturbance=_pulse(np.array([0, 0, 0, 200.0, 140.0, 0]), t0, t1))
    t, X = r.logs["time_s"], r.logs["platform_pose"]
    k = int(np.searchsorted(t, t1 + 0.002))
    y = X[k:k + 600] - X[200:450].mean(axis=0)
    amp = np.abs(y).max(axis=0)
    y = y[:, amp > 1e-3 * amp.max()] / amp[amp > 1e-3 * amp.max()]
    f, zeta = _era_poles(y, float(t[1] - t[0]), 12)
    cl, ctx, _ = build_loop_model(s)
    all_poles = poles(discrete_loop(cl, ctx))
    assert max(p["magnitude_z"] for p in all_poles) < 1.0  # stable, and no marginal pole from the friction model
    lin = [(p["frequency_hz"], p["damping_ratio"]) for p in all_poles if 1.0 < p["frequency_hz"] < 200]
    return sorted(zip(f, zeta), key=lambda p: p[1]), sorted(lin, key=lambda p: p[1])


@pytest.mark.slow
def test_pulse_identified_poles_match_the_linear_loop_with_lugre_friction():
    """Least-damped closed-loop poles identified from a simulated pulse (LuGre friction on) against the linear loop
    with its small-signal equivalent: frequency and damping ratio within 5 %."""
    ident, lin = _identified_and_linear("lugre")
    ident = [p for p in ident if p[0] > 1.0]
    for f_l, z_l in lin[:2]:  # the two least-damped poles of the linear loop (the 44 Hz pair)
        f_i, z_i = min(ident, key=lambda p: abs(p[0] - f_l) / f_l + abs(p[1] - z_l) / z_l)
        assert f_i == pytest.approx(f_l, rel=0.05) and z_i == pytest.approx(z_l, rel=0.05)
    # and the two least-damped identified poles are those of the linear loop
    for f_i, z_i in ident[:2]:
        assert any(abs(f_i - f) <= 0.05 * f and abs(z_i - z) <= 0.05 * z for f, z in lin)


@pytest.mark.slow
def test_smoothed_coulomb_friction_is_left_out_of_the_linear_loop():
    """The smoothed ramp acts as a stiff damper at rest, which the linear analysis leaves out: the pulse shows a
    well-damped pole near 12 Hz that the linear loop does not have (the documented limitation)."""
    ident, lin = _identified_and_linear("smoothed_coulomb")
    low = [p for p in ident if 5.0 < p[0] < 20.0 and p[1] < 0.6]
    assert low, ident
    for f_i, z_i in low:
        assert not any(abs(f_i - f) <= 0.05 * f and abs(z_i - z) <= 0.1 for f, z in lin)


def test_limit_cycle_detector_on_known_signals():
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 3.0, 1e-3)
    cyc = np.zeros((t.size, 3))
    cyc[:, 1] = np.radians(2e-4) * np.sin(2 * np.pi * 7.3 * t) + np.radians(1e-6) * rng.standard_normal(t.size)
    d = detect_limit_cycle(t, cyc, 1.0)
    assert d["detected"] and d["axis"] == "pitch"
    assert d["frequency_hz"] == pytest.approx(7.3, rel=0.01) and d["amplitude_deg"] == pytest.approx(2e-4, rel=0.02)
    decay = cyc.copy()
    decay[:, 1] = np.radians(2e-4) * np.exp(-3.0 * t) * np.sin(2 * np.pi * 7.3 * t)
    assert not detect_limit_cycle(t, decay, 1.0)["detected"]
    noise = np.radians(1e-5) * rng.standard_normal((t.size, 3))
    assert not detect_limit_cycle(t, noise, 1.0)["detected"]
    # a 40 Hz mode of damping ratio 0.1 rung by white noise: narrow-band, but it decorrelates over periods
    from scipy.signal import lfilter

    w, zeta, T = 2 * np.pi * 40.0, 0.1, 1e-3
    r, th = np.exp(-zeta * w * T), w * T * np.sqrt(1 - zeta ** 2)
    rung = np.zeros((t.size, 3))
    rung[:, 0] = np.radians(1e-5) * lfilter([1.0], [1.0, -2 * r * np.cos(th), r * r], rng.standard_normal(t.size))
    res = detect_limit_cycle(t, rung, 1.0)
    assert 30.0 < res["frequency_hz"] < 50.0 and not res["detected"]  # (a 1 s spectrum of a 8 Hz wide peak)
    assert not detect_limit_cycle(t[:500], cyc[:500], 0.3)["analysed"]  # too short a settled window


@pytest.mark.slow
def test_hold_reports_its_limit_cycle_figures():
    from antenna_drake.config.run import load_run_config
    from antenna_drake.control.simulate import simulate_run

    run = load_run_config("hold_wind20")
    run = dataclasses.replace(run, duration_s=2.0, scenario_overrides=["actuator.friction_model=lugre"])
    lc = simulate_run(run).summary["limit_cycle"]
    assert lc["analysed"] and lc["window_s"][0] >= 1.0
    assert set(lc) >= {"detected", "amplitude_deg", "frequency_hz", "periodicity"}
    assert lc["amplitude_deg"] < 1e-3  # the integral holds the pointing still against steady wind
