"""The step rule of closed-loop runs (antenna_drake.control.stepping): its mode, its stability bound, its accuracy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig

from antenna_drake.config.health import HealthLimits
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.scenario import apply_overrides, load_scenario
from antenna_drake.config.validation import ConfigError
from antenna_drake.control import stepping as st
from antenna_drake.control.diagram import build_closed_loop, with_closed_loop_bushing, with_structural_damping
from antenna_drake.control.simulate import simulate_closed_loop
from antenna_drake.control.trajectory import get_maneuver
from antenna_drake.loop_analysis import linear_model as lm

SCENARIOS = ["paper_k1", "paper_k2", "paper_calibrated", "paper_10t"]


def _closed_loop(s, mode="reference"):
    ps, _ = with_closed_loop_bushing(s, mode=mode)
    ps, _ = with_structural_damping(ps, 0.02)
    cl = build_closed_loop(ps, get_maneuver("paper"), health=HealthLimits())
    ctx = cl.diagram.CreateDefaultContext()
    cl.initialize(ctx)
    return ps, cl, ctx


@pytest.mark.parametrize("name", SCENARIOS)
def test_rule_linearization_matches_drakes_and_its_step_is_stable_for_every_eigenvalue(name):
    """The finite-difference linearization of the diagram against Drake's AutoDiff one (the exported open-loop
    model with free drives), and every eigenvalue inside its semi-explicit Euler bound at the chosen step."""
    s = load_scenario(name)
    ps, cl, ctx = _closed_loop(s)
    lin = st.linearize_continuous(cl.diagram, ctx)
    cfg, info = st.reference_simulator_config(cl, ctx, ps)
    lam = lin.eigenvalues
    fast = lam[np.argsort(np.abs(lam))[-6:]]
    ref = np.linalg.eigvals(lm.open_loop_model(ps, actuators="free").A)
    ref = ref[np.argsort(np.abs(ref))[-6:]]
    np.testing.assert_allclose(np.sort(np.abs(fast)), np.sort(np.abs(ref)), rtol=1e-4)
    h = cfg.max_step_size
    bounds = np.array([st._limit(x) for x in lam])
    assert np.max(h * np.abs(lam) / bounds) < 1.0  # every mode inside its own bound
    assert info["step_matrix_spectral_radius"] <= math.exp(h * max(0.0, lam.real.max()) * 1.01 + 1e-3 * h)


@pytest.mark.parametrize("zeta", [0.0, 0.16, 0.35, 0.9])
def test_stability_limit_is_where_the_step_matrix_leaves_the_unit_circle(zeta):
    """Semi-explicit Euler on x'' + 2 zeta w x' + w^2 x = 0: the closed form and the rule's step matrix agree."""
    w = 1000.0
    lin = st.ContinuousLinearization(np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]]), 1, 1, 0)
    a_lim = st.stability_limit(zeta)
    assert lin.spectral_radius(0.999 * a_lim / w) <= 1.0 + 1e-12 < lin.spectral_radius(1.001 * a_lim / w)
    assert st.steps_per_period(lin, 1e-3, 1.0) == math.ceil(w * 1e-3 / a_lim)


def test_step_matrix_is_one_drake_semi_explicit_euler_step():
    """The rule's step matrix against Drake's integrator on the plant and its drives (the drives' lag is a misc
    continuous state, stepped explicitly): one step from a small perturbation of the equilibrium."""
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
    from pydrake.systems.framework import DiagramBuilder

    from antenna_drake.analysis import equilibrium as eqm
    from antenna_drake.control.actuators import add_actuator_drive
    from antenna_drake.plant import build_plant

    s = load_scenario("paper_calibrated")
    ps, _ = with_closed_loop_bushing(s)
    ps, _ = with_structural_damping(ps, 0.02)
    b = DiagramBuilder()
    ap = build_plant(ps, b, series_elastic=True)
    drive = add_actuator_drive(b, ap)
    b.ExportInput(drive.command_input, "command")
    diagram = b.Build()
    h = 2e-4
    runs = []
    for scale in (0.0, 1.0):
        sim = Simulator(diagram)
        ctx = sim.get_mutable_context()
        pctx = ap.plant.GetMyMutableContextFromRoot(ctx)
        u0 = eqm.solve_equilibrium(ap, pctx, s.home_pose).actuator_forces_n
        lag = drive.systems["force_loop"]
        lag.set_initial_output_value(lag.GetMyMutableContextFromRoot(ctx), 1e-3 * u0)
        diagram.get_input_port(0).FixValue(ctx, u0)
        x0 = ctx.get_continuous_state_vector().CopyToVector()
        if scale == 0.0:
            lin = st.linearize_continuous(diagram, ctx)
            dx = 1e-9 * np.random.default_rng(3).standard_normal(x0.size)
        ctx.SetContinuousState(x0 + scale * dx)
        ApplySimulatorConfig(SimulatorConfig(integration_scheme="semi_explicit_euler", max_step_size=h,
                                             use_error_control=False), sim)
        sim.AdvanceTo(h)
        runs.append(ctx.get_continuous_state_vector().CopyToVector() - x0)
    got = runs[1] - runs[0]  # the equilibrium's own drift (at rest to rounding) removed
    pred = lin.step_matrix(h) @ dx
    np.testing.assert_allclose(got, pred, rtol=0, atol=1e-4 * np.max(np.abs(pred)))
    assert np.max(np.abs(got - dx)) > 1e-3 * np.max(np.abs(pred))  # the step moved the state: not a trivial match


@pytest.mark.parametrize("name", SCENARIOS)
def test_chosen_step_divides_the_period_and_is_the_largest_stable_one(name):
    s = load_scenario(name)
    ps, cl, ctx = _closed_loop(s)
    cfg, info = st.reference_simulator_config(cl, ctx, ps)
    n = info["steps_per_control_period"]
    assert cfg.integration_scheme == "semi_explicit_euler" and not cfg.use_error_control
    assert cfg.max_step_size * n == pytest.approx(1e-3, rel=1e-15)
    lin = st.linearize_continuous(cl.diagram, ctx)
    mu = max(0.0, lin.eigenvalues.real.max())
    assert st._stable(lin, 1e-3 / (n * st.STEP_SAFETY), mu)
    if n > 1:  # one step fewer would not be stable at the safety fraction
        assert not st._stable(lin, 1e-3 / ((n - 1) * st.STEP_SAFETY), mu)


def test_locked_actuator_legs_keep_the_implicit_scheme():
    from antenna_drake.config.controllers import WorkspaceControllerConfig

    s = load_scenario("paper_k1")
    ps, _ = with_closed_loop_bushing(s, series_elastic=False)
    cl = build_closed_loop(ps, get_maneuver("paper"), leg_model="ideal_force", health=HealthLimits(),
                           controller=WorkspaceControllerConfig())
    ctx = cl.diagram.CreateDefaultContext()
    assert st.reference_simulator_config(cl, ctx, ps)[0].integration_scheme == "radau3"


def test_a_light_drive_is_refused_with_the_nuts_mass_and_its_allowed_range():
    """A reflected mass of 4e-5 kg (inside every field's range) puts the nut's own mode far beyond explicit steps:
    refused with the reason, never simulated unstably."""
    s = apply_overrides(load_scenario("paper_calibrated"),
                        ["actuator.rotor_inertia_kg_m2=1e-6", "actuator.screw_lead_m=1"])
    with pytest.raises(ConfigError, match=r"drive's mass at the nut, 3\.95e-05 kg.*allowed range >= "):
        simulate_closed_loop(s, "hold", SimulationConfig(duration_s=0.002))


def test_a_plant_too_stiff_for_explicit_steps_is_refused_naming_the_remedy():
    s = load_scenario("paper_k1")
    with pytest.raises(ValueError, match="bushing_stiffness_n_per_m"):
        simulate_closed_loop(s, "hold", SimulationConfig(duration_s=0.002, bushing_stiffness_n_per_m=1e13))


@pytest.mark.slow
def test_reference_mode_tracks_like_the_implicit_third_order_scheme():
    """The default (semi-explicit Euler at the rule's step) against radau3 at 1 ms: the same pointing error."""
    s = load_scenario("paper_calibrated")
    runs = {}
    for label, sc in (("rule", None), ("radau3", SimulatorConfig(integration_scheme="radau3", max_step_size=1e-3,
                                                                 use_error_control=False))):
        r = simulate_closed_loop(s, "paper", SimulationConfig(duration_s=0.6, simulator_config=sc))
        runs[label] = np.degrees(r.logs["rpy_error_rad"])
    a, b = runs["rule"], runs["radau3"]
    peak = np.max(np.abs(b))
    assert peak > 1e-4  # the move has started: the comparison is not of noise
    assert np.max(np.abs(a - b)) < 0.05 * peak
    assert math.isclose(np.max(np.abs(a)), peak, rel_tol=0.02)


def test_no_python_runs_inside_a_derivative_evaluation():
    """The closed loop's continuous dynamics (plant, drives, friction) are all C++: evaluating the diagram's
    derivatives calls no Python function of the project, whatever the state (controller, sensors, wind and
    health are sampled systems, evaluated once per their period)."""
    import sys

    from antenna_drake.control.wind import WindConfig

    s = load_scenario("paper_calibrated")
    ps, _ = with_closed_loop_bushing(s)
    ps, _ = with_structural_damping(ps, 0.02)
    cl = build_closed_loop(ps, get_maneuver("paper"), wind=WindConfig(mean_speed_m_s=10.0), health=HealthLimits())
    ctx = cl.diagram.CreateDefaultContext()
    cl.initialize(ctx)
    x0 = ctx.get_continuous_state_vector().CopyToVector()
    der = cl.diagram.AllocateTimeDerivatives()
    calls = []

    def profile(frame, event, arg):
        if event == "call" and "antenna_drake" in frame.f_code.co_filename:
            calls.append(frame.f_code.co_name)

    rng = np.random.default_rng(5)
    sys.setprofile(profile)
    try:
        for _ in range(20):
            ctx.SetContinuousState(x0 + 1e-7 * rng.standard_normal(x0.size))
            cl.diagram.CalcTimeDerivatives(ctx, der)
    finally:
        sys.setprofile(None)
    assert calls == []
    # and a short run updates each sampled system once per its period, not per integrator step
    counts = {}
    import antenna_drake.control.controllers.base as base

    orig = base.SampledController._do_update

    def counted(self, *a, **k):
        counts["controller"] = counts.get("controller", 0) + 1
        return orig(self, *a, **k)

    base.SampledController._do_update = counted
    try:
        r = simulate_closed_loop(s, "paper", SimulationConfig(duration_s=0.02))
    finally:
        base.SampledController._do_update = orig
    steps = r.integrator_statistics["num_derivative_evaluations"]
    assert steps >= 2 * 20 and counts["controller"] <= 21 + 1


def test_cli_refuses_the_light_drive_with_exit_2_and_the_reason(tmp_path, capsys):
    """``--set actuator.rotor_inertia_kg_m2=1e-6 --set actuator.screw_lead_m=1``: exit 2, one line naming the mass
    at the nut and its allowed range; no output folder left behind."""
    from antenna_drake.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.002", "--set", "actuator.rotor_inertia_kg_m2=1e-6",
                 "--set", "actuator.screw_lead_m=1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "mass at the nut, 3.95e-05 kg" in err and "allowed range >= " in err and "simulator_config" in err
    assert not out.exists()
