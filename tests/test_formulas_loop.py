"""The sampled loop's structure: the sensors' latency is a delay of exactly that many samples."""

import dataclasses

import numpy as np
import pytest

from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.loop_analysis.loop import build_loop_model, discrete_loop


@pytest.mark.parametrize("latency", [1, 2, 3])
def test_a_plant_perturbation_reaches_the_command_after_exactly_latency_samples(latency):
    """Perturb the plant state only: the controller's command stays exactly zero for ``latency`` updates
    (the readings travel through the delay line) and then responds."""
    s = load_scenario("paper_calibrated")
    base = SensorsConfig(noise=False)
    sensors = dataclasses.replace(
        base, encoders=dataclasses.replace(base.encoders, latency_samples=latency),
        load_cells=dataclasses.replace(base.load_cells, latency_samples=latency))
    cl, ctx, _ = build_loop_model(s, sensors=sensors)
    loop = discrete_loop(cl, ctx)
    A, _, _, _, C_u = loop.matrices()
    n_p = loop.sizes[0]
    x = np.zeros(A.shape[0])
    rng = np.random.default_rng(1)
    x[:n_p] = rng.normal(size=n_p) * 1e-6
    assert np.linalg.norm(loop.Cy @ x[:n_p]) > 0
    first = None
    for k in range(latency + 3):
        if np.any(np.abs(C_u @ x) > 0):
            first = k
            break
        x = A @ x
    assert first == latency


def test_exported_pointing_error_is_desired_minus_actual_like_the_simulation():
    """The open-loop model's ``pointing_error_*`` outputs respond as ``pose_error(X_d, X)`` (desired fixed at the
    operating pose) does to the model's own platform response: at DC, under a moment about each axis."""
    from antenna_drake.loop_analysis.linear_model import open_loop_model
    from antenna_drake.rotations import pose_error

    s = load_scenario("paper_k1")
    m = open_loop_model(s, actuators="locked")
    out = list(m.output_names)
    inp = list(m.input_names)
    G = m.C @ np.linalg.solve(-m.A, m.B) + m.D  # DC gains
    rows_pose = [out.index(n) for n in ("platform_x", "platform_y", "platform_z",
                                        "platform_roll", "platform_pitch", "platform_yaw")]
    rows_err = [out.index(f"pointing_error_{a}") for a in ("roll", "pitch", "yaw")]
    X0 = np.asarray(m.operating_point["pose"], float)
    for axis in ("x", "y", "z"):
        col = inp.index(f"disturbance_moment_{axis}")
        moment = 1e3  # N m: small-signal
        dX = G[rows_pose, col] * moment
        expected = pose_error(X0, X0 + dX)[3:] / moment
        assert np.max(np.abs(expected)) > 0
        np.testing.assert_allclose(G[rows_err, col], expected, rtol=1e-3, atol=1e-3 * np.max(np.abs(expected)))
