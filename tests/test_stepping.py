"""The step rule of closed-loop runs (antenna_drake.control.stepping): its mode, its stability bound, its accuracy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig

from antenna_drake.config.run import SimulationConfig
from antenna_drake.control import stepping as st
from antenna_drake.control.diagram import with_closed_loop_bushing, with_structural_damping
from antenna_drake.control.simulate import simulate_closed_loop
from antenna_drake.loop_analysis import linear_model as lm
from antenna_drake.plant import series_spring_stiffness
from antenna_drake.scenario import load_scenario

SCENARIOS = ["paper_k1", "paper_k2", "paper_calibrated", "paper_10t"]


def _plant_scenario(name):
    s = load_scenario(name)
    ps, kb = with_closed_loop_bushing(s)
    ps, _ = with_structural_damping(ps, 0.02)
    return s, ps, series_spring_stiffness(s.legs.stiffness_n_per_m, kb)


@pytest.mark.parametrize("name", SCENARIOS)
def test_fastest_mode_formula_and_the_chosen_step_against_the_plant_eigenvalues(name):
    """sqrt((k_s + k_b) / m_u) against the linearized series-elastic plant (free drives), and the step it gives
    stable for every eigenvalue of the plant (the formula is cheap; STEP_SAFETY covers its error)."""
    s, ps, k_s = _plant_scenario(name)
    mode = st.fastest_mode(ps, k_s)
    lam = np.linalg.eigvals(lm.open_loop_model(s, actuators="free").A)
    lam = lam[np.abs(lam) > 1.0]
    fast = lam[np.argmax(np.abs(lam))]
    assert mode.omega_rad_s == pytest.approx(abs(fast), rel=0.05)
    h = st.reference_simulator_config(ps, k_s, 1e-3, True)[0].max_step_size
    zeta = np.clip(-lam.real / np.abs(lam), 0.0, 1.0)
    margin = h * np.abs(lam) / np.array([st.stability_limit(z) for z in zeta])
    assert margin.max() < 0.95  # every mode inside the stability bound, with a margin


@pytest.mark.parametrize("zeta", [0.0, 0.16, 0.35, 0.9])
def test_stability_limit_is_where_the_step_matrix_leaves_the_unit_circle(zeta):
    """Semi-explicit Euler on x'' + 2 zeta w x' + w^2 x = 0: spectral radius of its step matrix around the bound."""
    def radius(a):  # a = h w
        M = np.array([[1 - a * a, a * (1 - 2 * zeta * a)], [-a, 1 - 2 * zeta * a]])  # [x, v/w] per step
        return max(abs(np.linalg.eigvals(M)))

    a_lim = st.stability_limit(zeta)
    assert radius(0.999 * a_lim) <= 1.0 + 1e-12 < radius(1.001 * a_lim)


@pytest.mark.parametrize("name", SCENARIOS)
def test_chosen_step_is_within_the_bound_and_divides_the_control_period(name):
    s, ps, k_s = _plant_scenario(name)
    cfg, info = st.reference_simulator_config(ps, k_s, 1e-3, True)
    n = info["steps_per_control_period"]
    assert cfg.integration_scheme == "semi_explicit_euler" and not cfg.use_error_control
    assert cfg.max_step_size * n == pytest.approx(1e-3, rel=1e-15)
    assert info["step_times_omega"] <= st.STEP_SAFETY * info["stability_limit"]
    # the smallest such n: one step fewer would exceed the safety fraction of the bound
    assert (1e-3 / (n - 1)) * st.fastest_mode(ps, k_s).omega_rad_s > st.STEP_SAFETY * info["stability_limit"]
    # locked-actuator legs keep the implicit scheme
    assert st.reference_simulator_config(ps, None, 1e-3, False)[0].integration_scheme == "radau3"


def test_a_plant_too_stiff_for_explicit_steps_is_refused_naming_the_remedy():
    s, ps, k_s = _plant_scenario("paper_k1")
    stiff = ps.__class__(**{**ps.__dict__, "bushing": ps.bushing.__class__(1e13, 1e4)})
    with pytest.raises(ValueError, match="bushing_stiffness_n_per_m"):
        st.reference_simulator_config(stiff, series_spring_stiffness(s.legs.stiffness_n_per_m, 1e13), 1e-3, True)


@pytest.mark.slow
def test_reference_mode_tracks_like_the_implicit_third_order_scheme():
    """The default (semi-explicit Euler, 4 steps per period) against radau3 at 1 ms: the same pointing error."""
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
