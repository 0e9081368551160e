"""Issue 8 (simulation parts): health checks stop a run with a clear error and a partial log marked
incomplete; outputs are staged (a killed run leaves the previous results intact); runs are deterministic."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from antenna_drake.config.scenario import load_scenario
from antenna_drake.control.health import (
    HealthLimits,
    SimulationHealthError,
    SimulationInterrupted,
    StopRequest,
)
from antenna_drake.control.simulate import SimulationConfig, simulate_closed_loop

REF_DURATION_S = 0.5


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper_calibrated")


@pytest.fixture(scope="module")
def reference(scenario):
    """A healthy run of the paper maneuver's first part with the default limits (series-elastic legs, cascade)."""
    return simulate_closed_loop(scenario, "paper", SimulationConfig(duration_s=REF_DURATION_S))


def _fail(scenario, config, **kw):
    with pytest.raises(SimulationHealthError) as e:
        simulate_closed_loop(scenario, "paper", config, **kw)
    return e.value


def _assert_partial(err, condition, reference=None):
    """The error names condition, time and limit; the partial log ends at the failure and is marked."""
    f, r = err.failure, err.result
    assert f.condition == condition
    assert str(err).startswith(condition) and f"t = {f.time_s:.6g} s" in str(err)
    assert r.summary["complete"] is False and not r.complete
    assert r.summary["failure"]["condition"] == condition
    t = r.logs["time_s"]
    assert t[-1] <= f.time_s + 1e-12 and f.time_s - t[-1] < 1.0e-3 + 1e-12  # kept up to the failure
    assert r.summary["simulated_time_s"] == pytest.approx(f.time_s)
    if reference is not None:  # the kept samples are exactly those of a healthy run (the monitor only reads)
        n = t.size
        for k in ("time_s", "platform_pose", "actuator_forces_n", "bushing_deflection_m"):
            np.testing.assert_array_equal(r.logs[k], reference.logs[k][:n])
    return f, r


def test_default_limits_pass_the_nominal_run_and_resolve_the_bushing_limit(reference, scenario):
    assert reference.complete and reference.summary["complete"] is True
    limit = reference.health_limits["max_bushing_deflection_m"]
    k_b = reference.setup["bushing_stiffness_n_per_m"]
    # Default: twice the actuator force limit carried by the simulated bushing (chosen from the model).
    assert limit == pytest.approx(2 * scenario.legs.force_limit_n / k_b)
    # The bushing carries the leg's own inertia and weight only (the leg spring joins the nut to B_i directly):
    # at least the piston's weight component, far below the leg force and so far inside the limit.
    force_n = k_b * reference.summary["max_bushing_deflection_m"]
    assert 0.5 * scenario.upper_link.mass_kg * 9.81 < force_n < 0.1 * reference.summary["max_actuator_force_n"]
    # The spring limit likewise: 1.5 x force limit / leg stiffness, and far from the run's deflection.
    assert reference.health_limits["max_spring_deflection_m"] == pytest.approx(
        1.5 * scenario.legs.force_limit_n / scenario.legs.stiffness_n_per_m)
    assert reference.summary["max_spring_deflection_m"] < 0.2 * reference.health_limits["max_spring_deflection_m"]


def test_bushing_deflection_stops_at_the_first_check_above_the_limit(scenario, reference):
    d = np.linalg.norm(reference.logs["bushing_deflection_m"], axis=-1).max(axis=1)  # (T,)
    t = reference.logs["time_s"]
    # The slew loads the joints more than the static load: a limit crossed mid-run, halfway between
    # the deflection of the first 10 ms and the largest one.
    limit = 0.5 * (d[t <= 0.01].max() + d.max())
    k = int(np.argmax(d > limit))
    assert 0.05 < t[k] < REF_DURATION_S
    err = _fail(scenario, SimulationConfig(duration_s=REF_DURATION_S,
                                           health=HealthLimits(max_bushing_deflection_m=limit)))
    f, r = _assert_partial(err, "bushing_deflection", reference)
    # the monitor checks every check_period_s: the first check at or after the first sample above the limit
    period = HealthLimits().check_period_s
    assert t[k - 1] < f.time_s <= t[k] + period + 1e-12
    assert abs(f.time_s / period - round(f.time_s / period)) < 1e-9
    checks = np.isclose((t / period) - np.round(t / period), 0.0, atol=1e-9)
    assert np.all(d[checks & (t < f.time_s - 1e-12)] <= limit)  # no earlier check saw it
    assert f.limit == limit and f.value > limit
    assert f"max_bushing_deflection_m = {limit:.4g} m" in str(err)


def test_saturation_beyond_the_allowed_time_stops_the_run(scenario):
    # A force limit far below each leg's share of the 2.2 t payload (about 5 kN at rest): saturated from t = 0.
    weak = dataclasses.replace(scenario, legs=dataclasses.replace(scenario.legs, force_limit_n=1000.0))
    loose = dict(max_spring_deflection_m=0.1, max_bushing_deflection_m=0.1, max_actuator_speed_factor=100.0,
                 check_forward_kinematics=False)
    err = _fail(weak, SimulationConfig(duration_s=0.2, health=HealthLimits(max_saturation_time_s=0.02, **loose)))
    f, r = _assert_partial(err, "actuator_saturation")
    period = HealthLimits().check_period_s  # saturation is measured at the checks
    assert 0.02 < f.time_s <= 0.02 + period + 1e-12 and f.limit == 0.02 and f.value > 0.02
    assert "max_saturation_time_s = 0.02 s" in str(err)
    assert np.all(r.logs["saturated"] == 1.0)
    # Once their force loop (0.5 ms lag) has followed the clipped command, the drives deliver at most the
    # limit (plus the Coulomb friction of the moving nuts).
    late = r.logs["time_s"] >= 0.005
    assert np.all(np.abs(r.logs["actuator_forces_n"][late]) <= (1000.0 + 300.0) * 1.001)  # e^-10 of the lag left
    # The clipped legs cannot hold the platform: it sinks.
    z = r.logs["platform_pose"][:, 2]
    assert z[-1] < z[0] - 1e-6
    # Without the saturation limit the same run goes on (so the limit, not something else, stopped it).
    ok = simulate_closed_loop(weak, "paper", SimulationConfig(duration_s=0.03, health=HealthLimits(
        max_saturation_time_s=None, **loose)))
    assert ok.complete and ok.summary["saturated_fraction"] == 1.0


def test_forward_kinematics_mismatch_stops_the_run(scenario, reference):
    # Forward kinematics of the joint-to-joint lengths (axial bushing deflection included) equals the
    # platform pose up to the lateral bushing deflections' second-order effect: none at rest at home
    # (axial loads only), some once the slew loads the joints sideways; a 1e-15 m tolerance catches
    # that within the first checks, 1e-4 m (the default) never does.
    lim = HealthLimits(fk_position_tolerance_m=1e-15, fk_rotation_tolerance_rad=1.0, fk_check_period_s=0.01)
    err = _fail(scenario, SimulationConfig(duration_s=REF_DURATION_S, health=lim))
    f, r = _assert_partial(err, "forward_kinematics")
    assert f.time_s <= 0.05
    assert 1e-15 < f.value < 1e-6
    assert "fk_position_tolerance_m = 1e-15 m" in str(err)


class _NaNAfter:
    """The controller's model, returning NaN forces from the ``n``-th call on (a model bug)."""

    def __init__(self, model, n):
        self._m, self._n, self.calls = model, n, 0
        self.geometry = model.geometry
        self.task_space_terms = model.task_space_terms

    def actuator_forces_single(self, X, V, Vdot, wrench_W=None):
        self.calls += 1
        f = self._m.actuator_forces_single(X, V, Vdot, wrench_W)
        return f * np.nan if self.calls > self._n else f

    def actuator_forces(self, X, V, Vdot, wrench_W=None):  # batched: samples n, n + 1, ... are NaN
        f = self._m.actuator_forces(X, V, Vdot, wrench_W)
        f[self._n:] = np.nan
        return f


def test_non_finite_values_stop_the_run(scenario, reference):
    from antenna_drake.closed_form import ClosedFormModel

    # The cascade tabulates its feed-forward on the control grid (one call per period, from t = 0).
    err = _fail(scenario, SimulationConfig(duration_s=REF_DURATION_S),
                controller_model=_NaNAfter(ClosedFormModel(scenario), 30))
    f, r = _assert_partial(err, "non_finite_state")
    assert 0.025 <= f.time_s <= 0.035 and "finite" in str(err)
    assert np.all(np.isfinite(r.logs["platform_pose"]))
    # Before the bad terms the run is the healthy one, bit for bit.
    n = r.logs["time_s"].size
    np.testing.assert_array_equal(r.logs["platform_pose"][: n - 2], reference.logs["platform_pose"][: n - 2])


def test_stop_request_interrupts_with_partial_log(scenario, reference):
    stop = StopRequest()

    def progress(t, duration):
        if t >= 0.1:
            stop.request(signal.SIGTERM)

    with pytest.raises(SimulationInterrupted) as e:
        simulate_closed_loop(scenario, "paper", SimulationConfig(duration_s=REF_DURATION_S), stop=stop,
                             progress=progress)
    f, r = _assert_partial(e.value, "interrupted", reference)
    assert 0.1 <= f.time_s < 0.11 and "SIGTERM" in str(e.value)


@pytest.mark.parametrize("field, value", [("max_bushing_deflection_m", -1.0), ("max_saturation_time_s", np.inf),
                                          ("fk_position_tolerance_m", 0.0), ("fk_check_period_s", 100.0)])
def test_bad_health_limits_name_the_field(scenario, field, value):
    cfg = SimulationConfig(duration_s=0.01, health=HealthLimits(**{field: value}))
    with pytest.raises(ValueError, match=f"health.{field} = .* allowed range"):
        simulate_closed_loop(scenario, "paper", cfg)


# ----------------------------------------------------------------------
# CLI: exit codes, marked files, staged output, kill, determinism
# ----------------------------------------------------------------------
def _files(d: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


def test_cli_health_failure_exits_3_and_marks_every_file(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "run"
    rc = main(["simulate", "--scenario", "paper_calibrated", "--duration", "0.05", "--max-bushing-deflection-m",
               "1e-8", "--out", str(out), "--json", "--no-plots"])
    cap = capsys.readouterr()
    assert rc == 3
    assert "bushing_deflection" in cap.err and "max_bushing_deflection_m = 1e-08 m" in cap.err
    d = json.loads(cap.out)
    assert d["complete"] is False and d["failure"]["condition"] == "bushing_deflection"
    assert d["output_dir"] == str(out)  # a new folder: the partial results go there
    summary = json.loads((out / "summary.json").read_text())
    meta = json.loads((out / "metadata.json").read_text())
    for s in (summary, meta):
        assert s["complete"] is False and s["failure"]["time_s"] == d["failure"]["time_s"]
    assert meta["health_limits"]["max_bushing_deflection_m"] == 1e-8
    assert (out / "closed_loop.csv").read_text().startswith("# INCOMPLETE: bushing_deflection")
    assert "INCOMPLETE" in (out / "INCOMPLETE.txt").read_text()
    npz = np.load(out / "closed_loop.npz")
    assert not bool(npz["complete"]) and npz["time_s"][-1] <= d["failure"]["time_s"]


@pytest.mark.parametrize("argv, msg", [(["--max-saturation-time-s", "-1"], "--max-saturation-time-s"),
                                       (["--max-bushing-deflection-m", "0"], "--max-bushing-deflection-m"),
                                       (["--fk-tolerance-m", "nan"], "--fk-tolerance-m")])
def test_cli_bad_health_options_name_the_option(argv, msg, tmp_path, capsys):
    from antenna_drake.cli import main

    with pytest.raises(SystemExit) as e:
        main(["simulate", "--out", str(tmp_path / "x"), *argv])
    assert e.value.code == 2 and msg in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_cli_force_replaces_the_folder_as_a_whole(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "paper_calibrated", "--duration", "0.02", "--out", str(out)]) == 0
    first = (out / "closed_loop.csv").read_text()
    assert main(["simulate", "--scenario", "paper_calibrated", "--duration", "0.01", "--out", str(out), "--force"]) == 0
    assert (out / "closed_loop.csv").read_text() != first and (out / "summary.json").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging folder left
    # a folder antenna-drake did not write is never replaced, even with --force
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("old")
    assert main(["simulate", "--scenario", "paper_calibrated", "--duration", "0.01", "--out", str(mine), "--force"]) == 2
    assert [p.name for p in mine.iterdir()] == ["notes.txt"] and (mine / "notes.txt").read_text() == "old"


@pytest.mark.slow
def test_killed_run_keeps_previous_results_and_saves_marked_partial_log(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "paper_calibrated", "--duration", "0.02", "--out", str(out)]) == 0
    capsys.readouterr()
    before = _files(out)
    cmd = [sys.executable, "-m", "antenna_drake.cli", "simulate", "--scenario", "paper_calibrated", "--out", str(out),
           "--force", "--progress", "--json", "--no-plots"]  # the full 2 s maneuver: several seconds of work
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        deadline = time.monotonic() + 60
        for line in proc.stderr:  # wait until the simulation is under way
            if line.startswith("simulate: t = 0.1"):
                break
            assert time.monotonic() < deadline
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    assert "interrupted: SIGTERM" in stderr
    assert _files(out) == before  # previous results intact, byte for byte
    partial = tmp_path / "run.incomplete"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "run.incomplete"]
    d = json.loads(stdout)
    assert d["complete"] is False and d["failure"]["condition"] == "interrupted"
    assert d["output_dir"] == str(partial)
    summary = json.loads((partial / "summary.json").read_text())
    assert summary["complete"] is False and summary["failure"]["condition"] == "interrupted"
    t_fail = summary["failure"]["time_s"]
    assert 0.1 <= t_fail < 2.0
    assert (partial / "closed_loop.csv").read_text().startswith("# INCOMPLETE: interrupted")
    logs = np.load(partial / "closed_loop.npz")
    assert not bool(logs["complete"])
    assert logs["time_s"][-1] <= t_fail and t_fail - logs["time_s"][-1] < 1.0e-3 + 1e-12
    assert np.all(np.diff(logs["time_s"]) > 0) and logs["time_s"][0] == 0.0


@pytest.mark.slow
def test_same_inputs_give_identical_numbers(tmp_path, capsys):
    from antenna_drake.cli import main

    runs = {}
    for name, seed in (("a", "5"), ("b", "5"), ("c", "6")):
        out = tmp_path / name
        assert main(["simulate", "--scenario", "paper_calibrated", "--duration", "0.1", "--wind", "--seed", seed,
                     "--sensor-seed", seed, "--out", str(out), "--no-plots"]) == 0
        runs[name] = out
    capsys.readouterr()
    a, b, c = (np.load(runs[k] / "closed_loop.npz") for k in "abc")
    assert sorted(a.files) == sorted(b.files)
    for k in a.files:
        np.testing.assert_array_equal(a[k], b[k])  # bit for bit
    assert (runs["a"] / "closed_loop.csv").read_bytes() == (runs["b"] / "closed_loop.csv").read_bytes()
    # The seeds matter (so the comparison above could fail), and they are recorded.
    assert not np.array_equal(a["wind_wrench"], c["wind_wrench"])
    assert not np.array_equal(a["encoder_leg_lengths_m"], c["encoder_leg_lengths_m"])
    ma, mb = (json.loads((runs[k] / "metadata.json").read_text()) for k in "ab")
    assert ma["seed"] == mb["seed"] == 5 and ma["scenario_yaml"] == mb["scenario_yaml"]
    assert ma["seeds"] == {"wind": 5, "sensors": 5}
    assert ma["versions"]["drake"] and ma["versions"]["antenna-drake"] and ma["scenario_name"] == "paper_calibrated"
    assert ma["options"]["seed"] == 5 and "seed: 5" in ma["run_config_yaml"]


def test_staged_output_dir_keeps_old_folder_on_error_and_can_divert(tmp_path):
    from antenna_drake import outputs as io

    out = tmp_path / "res"
    with io.staged_output_dir(out) as st:
        io.atomic_write_text(st.path / "a.txt", "first")
    with pytest.raises(io.OutputExistsError, match="--force"):
        with io.staged_output_dir(out):
            pass
    with pytest.raises(RuntimeError):
        with io.staged_output_dir(out, force=True) as st:
            io.atomic_write_text(st.path / "a.txt", "garbage")
            raise RuntimeError("boom")
    assert (out / "a.txt").read_text() == "first"
    with io.staged_output_dir(out, force=True) as st:
        st.target = io.free_sibling(out, ".incomplete")
        io.atomic_write_text(st.path / "a.txt", "partial")
    assert (out / "a.txt").read_text() == "first"
    assert (tmp_path / "res.incomplete" / "a.txt").read_text() == "partial"
    assert io.free_sibling(out, ".incomplete") == tmp_path / "res.incomplete.2"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res", "res.incomplete"]


def test_monitor_single_sample_deflection_matches_batched_formula(scenario, rng):
    from antenna_drake import kinematics as kin
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.control.diagram import build_closed_loop, bushing_deflections_from_state
    from antenna_drake.control.health import HealthMonitor
    from antenna_drake.control.trajectory import get_maneuver

    cl = build_closed_loop(scenario, get_maneuver("paper"), ClosedFormModel(scenario))
    mon = HealthMonitor(cl.plant, HealthLimits())
    ap = cl.plant
    for X in kin.sample_workspace_poses(ap.geometry, 5, rng):
        q = ap.assembled_positions(X) + rng.normal(size=ap.plant.num_positions()) * 1e-3
        np.testing.assert_allclose(mon.bushing_deflections(q), bushing_deflections_from_state(ap, q),
                                   rtol=0, atol=1e-15)
        assert np.linalg.norm(mon.bushing_deflections(q), axis=1).max() > 1e-5  # the perturbation shows


def test_monitor_fast_deflection_check_matches_the_arrays(scenario, rng):
    """The per-check path in floats gives the largest bushing deflection of bushing_deflections (to rounding)."""
    from antenna_drake import kinematics as kin
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.control.diagram import build_closed_loop
    from antenna_drake.control.health import HealthMonitor
    from antenna_drake.control.trajectory import get_maneuver

    cl = build_closed_loop(scenario, get_maneuver("paper"), ClosedFormModel(scenario))
    mon = HealthMonitor(cl.plant, HealthLimits())
    ap = cl.plant
    for X in kin.sample_workspace_poses(ap.geometry, 5, rng):
        q = ap.assembled_positions(X) + rng.normal(size=ap.plant.num_positions()) * 1e-3
        worst = np.linalg.norm(mon.bushing_deflections(q), axis=1).max()
        assert abs(mon._largest_bushing_deflection(q.tolist()) - worst) <= 1e-15 + 1e-12 * worst
        q[3] = np.nan
        assert np.isnan(mon._largest_bushing_deflection(q.tolist()))
