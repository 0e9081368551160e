"""Controllers as plug-ins: a controller defined here, registered in one place, run through the public API."""

import dataclasses
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from antenna_drake.config.controllers import (
    CascadeControllerConfig,
    controller_names,
    default_controller_config,
)
from antenna_drake.config.run import SimulationConfig, load_run_config
from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.control.controllers import SampledController, make_context, register_controller
from antenna_drake.control.estimation import PoseKinematics, leg_acceleration
from antenna_drake.control.simulate import simulate_closed_loop


@dataclasses.dataclass
class HoldStillConfig:
    """A minimal controller: static leg forces fed forward plus a motor PD on the encoders."""

    NAME: ClassVar[str] = "hold_still"
    # Motor position gain, N/m.
    kp_n_per_m: float = 1.0e7
    # Motor velocity gain, N s/m.
    kv_n_s_per_m: float = 3.0e5
    # Control period, s.
    control_period_s: float = 1.0e-3

    def validate(self):
        if not self.kp_n_per_m > 0:
            raise ValueError(f"controller.kp_n_per_m = {self.kp_n_per_m} must be > 0")

    @property
    def controller_name(self):
        return self.NAME


class HoldStill(SampledController):
    INPUTS = ("desired_pose", "encoder_leg_lengths")
    STATE_SIZE = 12  # [u, previous encoder reading]

    def __init__(self, config, context):
        self.config = config
        X0 = context.geometry.home_pose
        self._f0 = context.model.actuator_forces_single(X0, np.zeros(6), np.zeros(6))
        k = context.leg_stiffness_n_per_m
        self._target = PoseKinematics(context.geometry).lengths(X0) + self._f0 / k  # spring pre-compression
        super().__init__(context, "hold_still")

    def update(self, x, u, t):
        l = u["encoder_leg_lengths"]
        v = (l - x[6:]) / self.period_s
        cmd = self._f0 + self.config.kp_n_per_m * (self._target - l) - self.config.kv_n_s_per_m * v
        return np.concatenate([cmd, l])

    def initial_state(self, u0):
        return np.concatenate([self._f0, u0["encoder_leg_lengths"]])


def _BUILD(cfg, ctx):
    return HoldStill(cfg, ctx)


register_controller("hold_still", HoldStillConfig, _BUILD, "test plug-in: static feed-forward + motor PD")


def test_a_registered_plugin_runs_through_the_public_api_and_a_run_file(tmp_path):
    assert "hold_still" in controller_names()
    s = load_scenario("paper_calibrated")
    r = simulate_closed_loop(s, "hold", SimulationConfig(duration_s=0.3, controller=HoldStillConfig()))
    assert r.summary["controller"] == "hold_still" and r.complete
    assert r.summary["max_tracking_error_deg"] < 1e-3  # it holds the 2.2 t platform still
    # The same through a run file with the controller's YAML tag.
    f = tmp_path / "run.yaml"
    f.write_text("scenario: paper_calibrated\nmaneuver: hold\nduration_s: 0.3\n"
                 "controller: !HoldStillConfig\n  kp_n_per_m: 2.0e7\n")
    run = load_run_config(f)
    assert isinstance(run.controller, HoldStillConfig) and run.controller.kp_n_per_m == 2e7
    r2 = simulate_closed_loop(s, "hold", run)
    assert r2.complete and r2.summary["max_tracking_error_deg"] < 1e-3


def test_registry_errors_name_the_registered_controllers():
    with pytest.raises(ValueError, match=r"controller = 'lqr' is not allowed .*allowed: cascade, inverse_dynamics, pd_legs"):
        default_controller_config("lqr")


def test_cascade_gains_are_derived_from_the_plant():
    """K_p = ratio k, K_i = fraction x 2 pi f_1 (the config's ratio and fraction); IFF only where the first mode is
    below f_s / 40."""
    from antenna_drake.analysis.modal import modal_analysis
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.control.controllers.cascade import CascadeController

    for name, iff in (("paper_calibrated", True), ("paper_k1", False)):
        s = load_scenario(name)
        ctx = make_context(s, ClosedFormModel(s), 1e-3, True, sensors=SensorsConfig())
        c = CascadeController(CascadeControllerConfig(), ctx)
        f1 = modal_analysis(s, s.home_pose, method="rigid_loop").frequencies_hz[0]
        g = c.gains()
        cfg = CascadeControllerConfig()
        assert g["servo_kp_n_per_m"] == pytest.approx(cfg.servo_stiffness_ratio * s.legs.stiffness_n_per_m)
        assert g["integral_gain_1_per_s"] == pytest.approx(cfg.pointing_bandwidth_fraction * 2 * np.pi * f1)
        assert g["first_mode_hz"] == pytest.approx(f1)
        assert (g["iff_gain_m_per_n_s"] > 0) is iff


def test_cascade_starts_holding_the_static_load():
    """The first command equals the drives' forces of the static equilibrium (no start-up transient)."""
    from antenna_drake.control.diagram import build_closed_loop, with_closed_loop_bushing
    from antenna_drake.control.trajectory import get_maneuver

    s, _ = with_closed_loop_bushing(load_scenario("paper_10t"))
    cl = build_closed_loop(s, get_maneuver("hold"), sensors=SensorsConfig(noise=False))
    ctx = cl.diagram.CreateDefaultContext()
    info = cl.initialize(ctx)
    u = cl.command_port.Eval(cl.controller.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(u, info["actuator_forces_n"], rtol=2e-3)  # 18.8 kN each, quantised load cells


def test_controller_linearization_predicts_its_update():
    """x+ = f(x, y): the central-difference (A, B) predict f at a perturbed point to second order."""
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.control.controllers.cascade import CascadeController

    s = load_scenario("paper_calibrated")
    c = CascadeController(CascadeControllerConfig(), make_context(s, ClosedFormModel(s), 1e-3, True))
    X0 = s.home_pose
    l0 = PoseKinematics(s.geometry()).lengths(X0)
    u0 = {"desired_pose": X0, "desired_twist": np.zeros(6), "desired_acceleration": np.zeros(6),
          "encoder_leg_lengths": l0 + 1e-4, "load_cell_forces": np.full(6, 5000.0)}
    x0 = c.initial_state(u0)
    A, B, f0 = c.linearize(x0, u0)
    rng = np.random.default_rng(3)
    dl = rng.normal(0, 1e-6, 6)
    df = rng.normal(0, 1.0, 6)
    dx = np.zeros_like(x0)
    dx[18:24] = rng.normal(0, 1e-6, 6)
    got = c.update(x0 + dx, {**u0, "encoder_leg_lengths": u0["encoder_leg_lengths"] + dl,
                             "load_cell_forces": u0["load_cell_forces"] + df}, 0.0)
    pred = f0 + A @ dx + B["encoder_leg_lengths"] @ dl + B["load_cell_forces"] @ df
    scale = np.abs(got - f0).max()
    assert np.abs(got - pred).max() < 1e-5 * scale


@pytest.mark.parametrize("highpass", [0.0, 0.1])
def test_cascade_update_is_the_documented_servo_law(highpass):
    """The update's one matrix product against the law written out leg by leg (CascadeController._servo_matrix)."""
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.control.controllers.cascade import CascadeController
    from antenna_drake.rotations import pose_error_one

    s = load_scenario("paper_calibrated")  # IFF active: every term present
    c = CascadeController(CascadeControllerConfig(iff_highpass_fraction=highpass),
                          make_context(s, ClosedFormModel(s), 1e-3, True))
    assert c.g_iff > 0 and c.ki > 0
    assert c.w_hp == pytest.approx(highpass * 2 * np.pi * c.ctx.first_mode_hz, rel=1e-12)
    rng = np.random.default_rng(11)
    X_d = s.home_pose + np.r_[0.0, 0.0, 0.0, np.radians([2.0, -3.0, 4.0])]
    V_d, A_d = rng.normal(0, 0.05, 6), rng.normal(0, 0.1, 6)
    pk = PoseKinematics(s.geometry())
    u = {"desired_pose": X_d, "desired_twist": V_d, "desired_acceleration": A_d,
         "encoder_leg_lengths": pk.lengths(X_d) + rng.normal(0, 1e-4, 6), "load_cell_forces": rng.normal(9e3, 500, 6)}
    x = rng.normal(0, 1e-3, c.STATE_SIZE)
    x[6:12] = u["encoder_leg_lengths"] - rng.normal(0, 1e-5, 6)
    x[12:18] = X_d + rng.normal(0, 1e-5, 6)
    x[30:36] = X_d
    x[36:42] = rng.normal(0, 100, 6)
    x[42:48] = rng.normal(0, 300, 6)  # the low-pass of the force error
    got = c.update(x.copy(), u, 0.5)
    # the law, leg by leg, from the reference computed directly
    f_ff, J_d, A_inv, x_ff, v_ff, u_ff = c._reference_direct(X_d, V_d, A_d)
    T, g, w, m, k = c.period_s, c.g_iff, c.w_leak, c._m, s.legs.stiffness_n_per_m
    l_enc, f_lc = u["encoder_leg_lengths"], u["load_cell_forces"]
    l_est = l_enc - f_lc / k
    X1 = x[12:18] - A_inv @ (pk.lengths(x[12:18]) - l_est)
    X_est = X1 - A_inv @ (pk.lengths(X1) - l_est)
    eta = x[18:24] + c.ki * T * pose_error_one(x[30:36], X_est)
    df = f_lc - f_ff
    e = df - x[42:48]  # high-passed: the IFF's input
    lp = x[42:48] + T * c.w_hp * (df - x[42:48]) if c.w_hp > 0 else 0 * df  # no high-pass: held at zero
    v_iff = -g * e - w * x[24:30]
    iff = x[24:30] + T * v_iff
    a_iff = -g * (e - x[36:42]) / T
    cmd = (u_ff + m * a_iff + c.kp * (x_ff + J_d @ eta + iff - l_enc) + c.kv * (v_ff + v_iff - (l_enc - x[6:12]) / T))
    np.testing.assert_allclose(got[:6], cmd, rtol=1e-9, atol=1e-6)  # terms of 1e5 N cancel: rounding
    np.testing.assert_allclose(got[12:18], X_est, atol=1e-15)
    np.testing.assert_allclose(got[18:24], eta, atol=1e-15)
    np.testing.assert_allclose(got[24:30], iff, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got[36:42], e, rtol=1e-12)
    np.testing.assert_allclose(got[42:48], lp, rtol=1e-12, atol=0)
    # the reference: x_ff pre-compensates the spring, v_ff is the leg rate within the speed limit
    legs_d = pk.legs(X_d)
    ldot, lddot = leg_acceleration(pk, X_d, V_d, A_d, legs_d)
    np.testing.assert_allclose(x_ff, legs_d[0] + f_ff / k, atol=1e-15)
    np.testing.assert_allclose(v_ff, np.clip(ldot, -s.actuator.speed_limit_m_s, s.actuator.speed_limit_m_s))


# ----------------------------------------------------------------------
# One registry per plug-in kind, reachable from a package outside antenna_drake/ through entry points
# ----------------------------------------------------------------------
def test_a_built_in_name_or_tag_cannot_be_replaced_or_shadowed():
    from antenna_drake.config.controllers import register_controller as register

    @dataclasses.dataclass
    class OtherConfig:
        NAME: ClassVar[str] = "other"

        def validate(self):
            pass

    with pytest.raises(ValueError, match="controller 'cascade' is registered already"):
        register("cascade", OtherConfig, lambda c, x: None, "a replacement")
    Shadow = dataclasses.make_dataclass("CascadeControllerConfig", [("k", float, 1.0)],
                                        namespace={"validate": lambda self: None, "NAME": "shadow"})
    with pytest.raises(ValueError, match=r"YAML tag !CascadeControllerConfig is controller 'cascade''s"):
        register("shadow", Shadow, lambda c, x: None, "a shadow")
    assert "shadow" not in controller_names() and "other" not in controller_names()
    # the same registration again changes nothing (a module imported twice)
    register_controller("hold_still", HoldStillConfig, _BUILD, "test plug-in: static feed-forward + motor PD")


def test_a_sensor_port_log_or_noise_stream_in_use_is_refused():
    from antenna_drake.control.sensor_table import Sensor, register_sensor, sensors

    enc = next(s for s in sensors() if s.port == "encoder_leg_lengths")
    with pytest.raises(ValueError, match="port 'encoder_leg_lengths' is registered already"):
        register_sensor(dataclasses.replace(enc, unit="mm"))
    with pytest.raises(ValueError, match="noise stream 1 is sensor 'encoder_leg_lengths''s"):
        register_sensor(Sensor("other", 1, "m", "other_m", ("other_m",), lambda s, x, c: x[:1], None, "r", "n", 1,
                               object()))


PLUGIN = Path(__file__).resolve().parent / "data" / "example_plugin"


@pytest.fixture(scope="module")
def installed_plugin(tmp_path_factory):
    """The example package pip-installed (no dependencies, no build isolation) into a folder of its own."""
    import shutil
    import subprocess
    import sys

    root = tmp_path_factory.mktemp("plugin")
    src = shutil.copytree(PLUGIN, root / "src")  # the build leaves its files in the source: not in the tree
    target = root / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                    "--disable-pip-version-check", "--target", str(target), str(src)], check=True)
    return target


def _cli(target, *argv):
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(target)}
    return subprocess.run([sys.executable, "-m", "antenna_drake.cli", *argv], capture_output=True, text=True, env=env)


@pytest.mark.slow
def test_the_example_package_adds_a_controller_and_a_sensor_through_entry_points(installed_plugin, tmp_path):
    """The README's worked examples from a package outside antenna_drake/: --controller NAME, a run-file tag, the
    sensor sampled, logged (npz, CSV) and read back against the plant state."""
    import json

    out = tmp_path / "run"
    r = _cli(installed_plugin, "simulate", "--controller", "hold_still", "--maneuver", "hold", "--duration", "0.2",
             "--out", str(out), "--json", "--no-progress")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["controller"] == "hold_still" and d["max_tracking_error_deg"] < 1e-3
    header = (out / "closed_loop.csv").read_text().splitlines()[0].split(",")
    assert header[-1] == "laser_height_m"  # after every column of the built-in format
    logs = np.load(out / "closed_loop.npz")
    z, laser = logs["platform_pose"][:, 2], logs["laser_height_m"][:, 0]
    # each reading is the height one sample earlier, with 2 um noise, quantised to 1 um
    err = laser[2:] - z[1:-1]
    assert np.max(np.abs(err)) < 6 * 2e-6 + 1e-6 and 0.5e-6 < np.std(err) < 4e-6
    np.testing.assert_allclose(np.round(laser / 1e-6) * 1e-6, laser, atol=1e-12)
    run_file = tmp_path / "run.yaml"
    run_file.write_text("scenario: paper_calibrated\nmaneuver: hold\nduration_s: 0.05\n"
                        "controller: !HoldStillConfig\n  kp_n_per_m: 2.0e7\n")
    r = _cli(installed_plugin, "simulate", "--config", str(run_file), "--out", str(tmp_path / "run2"), "--json",
             "--no-progress")
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "run2" / "metadata.json").read_text())
    assert meta["setup"]["controller_config"]["kp_n_per_m"] == 2e7
    # without the package neither is known
    r = _cli(tmp_path, "simulate", "--controller", "hold_still", "--out", str(tmp_path / "run3"))
    assert r.returncode == 2 and "invalid choice: 'hold_still'" in r.stderr


def test_no_shipped_controller_reads_the_ideal_imu():
    """The IMU ports are an ideal attitude reference (true angles): no pointing figure may depend on them."""
    from antenna_drake.control.controllers.cascade import CascadeController
    from antenna_drake.control.controllers.workspace import WorkspaceLawController

    for cls in (CascadeController, WorkspaceLawController):
        assert not {"imu_attitude", "imu_angular_velocity"} & set(cls.INPUTS), cls
