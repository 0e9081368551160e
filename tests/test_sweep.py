"""Design-space sweeps: specs, parameters, physics of the recorded metrics, resume, dask."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from antenna_drake import sweep as sw
from antenna_drake.outputs.errors import OutputExistsError


# ----------------------------------------------------------------------
# Sample specifications
# ----------------------------------------------------------------------
def test_grid_table_is_the_cartesian_product_with_scenario_parameters_outermost():
    spec = sw.make_spec(["roll_deg=-20:20:5", "payload_mass_kg=0:1000:3", "pitch_deg=-10:10:2"])
    assert spec.names == ["payload_mass_kg", "roll_deg", "pitch_deg"]
    T = spec.table()
    assert T.shape == (30, 3) and spec.num_samples == 30
    # every combination exactly once
    combos = {tuple(r) for r in T}
    assert combos == {(m, r, p) for m in (0.0, 500.0, 1000.0) for r in np.linspace(-20, 20, 5) for p in (-10.0, 10.0)}
    # the payload (a scenario parameter) changes only twice along the table
    assert np.count_nonzero(np.diff(T[:, 0])) == 2


def test_random_samples_are_seeded_and_inside_their_ranges():
    a = sw.make_spec(randoms=["payload_mass_kg=100:2000", "yaw_deg=-5:5"], samples=500, seed=7).table()
    b = sw.make_spec(randoms=["payload_mass_kg=100:2000", "yaw_deg=-5:5"], samples=500, seed=7).table()
    c = sw.make_spec(randoms=["payload_mass_kg=100:2000", "yaw_deg=-5:5"], samples=500, seed=8).table()
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert a.min(axis=0)[0] >= 100 and a.max(axis=0)[0] <= 2000
    assert a.min(axis=0)[1] >= -5 and a.max(axis=0)[1] <= 5
    # roughly uniform: the mean of 500 draws within 4 standard errors of the centre
    assert abs(a[:, 1].mean()) < 4 * 10 / math.sqrt(12 * 500)
    # grid x random: every grid point gets all draws
    g = sw.make_spec(["roll_deg=0:10:2"], ["pitch_deg=-1:1"], samples=3, seed=1).table()
    assert g.shape == (6, 2)
    np.testing.assert_array_equal(g[:3, 1], g[3:, 1])


@pytest.mark.parametrize("grids, randoms, samples, fragment, flag", [
    (["rol_deg=-1:1:3"], [], 0, "grid axis: unknown parameter 'rol_deg'; did you mean 'roll_deg'?", "--grid"),
    (["roll_deg=-100:1:3"], [], 0, "grid axis roll_deg start = -100 is outside the allowed range [-80, 80]",
     "--grid"),
    (["leg_stiffness_n_per_m=0:1e7:3"], [], 0, "allowed range (0, 1e+12]", "--grid"),
    (["roll_deg=-1:1:0"], [], 0, "grid axis roll_deg: COUNT = 0 must be >= 1", "--grid"),
    (["roll_deg=-1:1:2.5"], [], 0, "COUNT must be a whole number", "--grid"),
    (["roll_deg=-1:1:1"], [], 0, "COUNT = 1 needs START == STOP", "--grid"),
    (["roll_deg=-1:x:3"], [], 0, "stop must be a finite number", "--grid"),
    (["roll_deg=-1:1"], [], 0, "expected NAME=START:STOP:COUNT", "--grid"),
    ([], ["payload_mass_kg=5:1"], 10, "random axis payload_mass_kg: LO = 5 must be < HI = 1", "--random"),
    ([], ["payload_mass_kg=-5:1"], 10, "random axis payload_mass_kg lo = -5 is outside the allowed range [0, 100000]",
     "--random"),
    ([], ["payload_mass_kg=0:1"], 0, "samples = 0 must be >= 1", "--samples"),
    (["roll_deg=-1:1:3"], [], 5, "samples is only meaningful with a random axis", "--samples"),
    (["roll_deg=-1:1:3"], ["roll_deg=0:1"], 2, "'roll_deg' is given more than once", "--grid/--random"),
    ([], [], 0, "give at least one parameter", "--grid/--random"),
])
def test_bad_specs_name_the_field_and_the_allowed_range_and_the_cli_names_the_flag(grids, randoms, samples,
                                                                                    fragment, flag):
    from antenna_drake.cli.sweep import FLAGS

    with pytest.raises(sw.SweepSpecError) as e:
        sw.make_spec(grids, randoms, samples)
    assert fragment in str(e.value) and not str(e.value).startswith("--")  # the library speaks of fields
    assert e.value.message_for(FLAGS).startswith(flag)  # the command line of flags


# ----------------------------------------------------------------------
# Parameters applied to a scenario
# ----------------------------------------------------------------------
def test_apply_parameters(scenario_k1):
    s = sw.apply_parameters(scenario_k1, {"leg_stiffness_n_per_m": 3e7, "payload_mass_kg": 500.0,
                                          "payload_com_z_m": 0.2, "roll_deg": 10.0})
    assert s.legs.stiffness_n_per_m == 3e7 and scenario_k1.legs.stiffness_n_per_m == 2e7
    assert s.payload.mass_kg == 500.0 and s.payload.com_m == [0.0, 0.0, 0.2]
    g = sw.apply_parameters(scenario_k1, {"platform_radius_m": 0.5, "home_height_m": 1.3})
    assert g.layout.platform_radius_m == 0.5 and g.home_height_m == 1.3
    # a payload with inertia keeps its radii of gyration when its mass is scaled
    heavy = dataclasses.replace(scenario_k1, payload=dataclasses.replace(
        scenario_k1.payload, mass_kg=100.0, inertia_kg_m2=[10.0, 20.0, 25.0, 0.0, 0.0, 0.0]))
    h = sw.apply_parameters(heavy, {"payload_mass_kg": 300.0})
    np.testing.assert_allclose(h.payload.inertia_kg_m2, [30.0, 60.0, 75.0, 0, 0, 0])


def test_sample_poses_are_offsets_from_home(scenario_k1):
    X = sw.sample_poses(scenario_k1, ["z_offset_m", "roll_deg", "yaw_deg"], np.array([[0.01, 10.0, -5.0]]))
    np.testing.assert_allclose(X[0], [0, 0, scenario_k1.home_height_m + 0.01, math.radians(10), 0, math.radians(-5)])


# ----------------------------------------------------------------------
# Running: physics of what is recorded, bad samples recorded, not raised
# ----------------------------------------------------------------------
def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_sweep_records_leg_lengths_and_static_forces_that_match_hand_computations(tmp_path, scenario_k1):
    spec = sw.make_spec(["payload_mass_kg=0:2000:2", "roll_deg=0:12:3"])
    res = sw.run_sweep(spec, scenario_k1, tmp_path / "a.csv", metrics=["static_forces"], chunk_size=2,
                       progress=False)
    assert res.num_samples == 6 and res.status_counts["ok"] == 6 and res.num_chunks == 3
    d = sw.load_sweep_csv(res.output_path)
    np.testing.assert_array_equal(d["sample_index"], np.arange(6))
    g = scenario_k1.geometry()
    for i in range(6):
        # leg lengths from the joint positions, rotated here with Rx (yaw = pitch = 0)
        R = _rx(math.radians(d["roll_deg"][i]))
        p = np.array([0, 0, scenario_k1.home_height_m])
        L = np.linalg.norm(p + g.p_PB @ R.T - g.p_WA, axis=1)
        assert d["leg_length_max_m"][i] == pytest.approx(L.max(), abs=1e-12)
        assert d["leg_length_min_m"][i] == pytest.approx(L.min(), abs=1e-12)
    # At home, by symmetry each leg carries 1/6 of a payload's weight along its axis:
    # an extra 2000 kg at C adds m g / (6 s_z) to every leg force.
    s = (np.array([0, 0, scenario_k1.home_height_m]) + g.p_PB - g.p_WA)
    s_z = s[0, 2] / np.linalg.norm(s[0])
    home0, home2000 = (d["roll_deg"] == 0) & (d["payload_mass_kg"] == 0), (d["roll_deg"] == 0) & (d["payload_mass_kg"] == 2000)
    extra = d["static_force_max_n"][home2000][0] - d["static_force_max_n"][home0][0]
    assert extra == pytest.approx(2000 * 9.81 / (6 * s_z), rel=1e-9)
    assert d["static_force_min_n"][home2000][0] - d["static_force_min_n"][home0][0] == pytest.approx(extra, rel=1e-9)


def test_infeasible_invalid_and_failing_samples_are_recorded_with_a_reason(tmp_path, scenario_k1):
    res = sw.run_sweep(sw.make_spec(["roll_deg=0:75:2"]), scenario_k1, tmp_path / "a.csv", progress=False,
                       metrics=["static_forces"])
    d = sw.load_sweep_csv(res.output_path)
    assert list(d["status"]) == ["ok", "infeasible"]
    assert "outside the stroke" in d["reason"][1] or "exceeds the limit" in d["reason"][1]
    assert np.isnan(d["static_force_max_abs_n"][1]) and np.isfinite(d["static_force_max_abs_n"][0])
    assert np.isfinite(d["jacobian_condition"][1])  # kinematics is recorded for infeasible poses too

    # explicit joint coordinates: a base radius cannot be applied -> 'invalid', the sweep goes on
    g = scenario_k1.geometry()
    explicit = dataclasses.replace(scenario_k1, layout=dataclasses.replace(
        scenario_k1.layout, base_joints_m=g.p_WA.tolist()))
    res = sw.run_sweep(sw.make_spec(["base_radius_m=0.8:0.9:2", "roll_deg=0:5:2"]), explicit, tmp_path / "b.csv",
                       progress=False)
    d = sw.load_sweep_csv(res.output_path)
    assert set(d["status"]) == {"invalid"} and "explicit joint coordinates" in d["reason"][0]

    class FailsAbove(sw.Metric):
        name, columns = "fails_above", ("roll_rad_twice",)

        def evaluate(self, ctx, X):
            if np.any(X[:, 3] > 0.1):
                raise RuntimeError("boom")
            return {"roll_rad_twice": 2 * X[:, 3]}

    res = sw.run_sweep(sw.make_spec(["roll_deg=0:10:3"]), scenario_k1, tmp_path / "c.csv", progress=False,
                       metrics=[sw.KinematicsMetric(), FailsAbove()], chunk_size=2)
    d = sw.load_sweep_csv(res.output_path)
    assert list(d["status"]) == ["ok", "ok", "error"] and "fails_above: RuntimeError: boom" in d["reason"][2]
    np.testing.assert_allclose(d["roll_rad_twice"][:2], [0.0, 2 * math.radians(5)])
    assert res.status_counts == {"ok": 2, "infeasible": 0, "invalid": 0, "error": 1}


def test_existing_output_is_refused_unless_forced_and_a_foreign_file_even_then(tmp_path, scenario_k1):
    out = tmp_path / "a.csv"
    out.write_text("keep me")
    with pytest.raises(OutputExistsError, match="--force"):
        sw.run_sweep(sw.make_spec(["roll_deg=0:1:2"]), scenario_k1, out, progress=False)
    # a file antenna-drake did not write is never replaced (changed: it used to be, with force)
    with pytest.raises(OutputExistsError, match="not written by antenna-drake sweep"):
        sw.run_sweep(sw.make_spec(["roll_deg=0:1:2"]), scenario_k1, out, progress=False, force=True)
    assert out.read_text() == "keep me"
    out.unlink()
    sw.run_sweep(sw.make_spec(["roll_deg=0:1:2"]), scenario_k1, out, progress=False)
    first = out.read_text()
    sw.run_sweep(sw.make_spec(["roll_deg=0:1:3"]), scenario_k1, out, progress=False, force=True)  # its own file
    assert first.startswith("sample_index,roll_deg,status") and len(out.read_text().splitlines()) == 4


# ----------------------------------------------------------------------
# Resume
# ----------------------------------------------------------------------
class CountingMetric(sw.Metric):
    """Records which sample poses it evaluated (in this process)."""

    name, columns = "counting", ("roll_rad",)
    seen: list = []

    def evaluate(self, ctx, X):
        CountingMetric.seen.extend(np.round(np.degrees(X[:, 3]), 9).tolist())
        return {"roll_rad": X[:, 3]}


def test_interrupted_sweep_resumes_and_recomputes_only_unfinished_chunks(tmp_path, scenario_k1):
    spec = sw.make_spec(["roll_deg=-10:10:21", "pitch_deg=-5:5:3"])  # 63 samples, chunks of 10 -> 7 chunks
    metrics = [sw.KinematicsMetric(), CountingMetric()]
    reference = sw.run_sweep(spec, scenario_k1, tmp_path / "ref.csv", metrics=metrics, chunk_size=10,
                             progress=False)

    out = tmp_path / "b.csv"
    done = []

    def interrupt_after_three(result):
        done.append(result.index)
        if len(done) == 3:
            raise KeyboardInterrupt

    CountingMetric.seen = []
    with pytest.raises(KeyboardInterrupt):
        sw.run_sweep(spec, scenario_k1, out, metrics=metrics, chunk_size=10, progress=False,
                     on_chunk_done=interrupt_after_three)
    assert not out.exists()
    parts = sorted(p.name for p in sw.parts_dir(out).glob("chunk-*.csv"))
    assert len(parts) == 3 and len(CountingMetric.seen) == 30
    mtimes = {p: (sw.parts_dir(out) / p).stat().st_mtime_ns for p in parts}

    CountingMetric.seen = []
    res = sw.run_sweep(spec, scenario_k1, out, metrics=metrics, chunk_size=10, progress=False, keep_parts=True)
    assert (res.chunks_reused, res.chunks_computed, res.num_chunks) == (3, 4, 7)
    # only the 33 samples of the four unfinished chunks were evaluated again
    assert len(CountingMetric.seen) == 33
    table = spec.table()
    assert sorted(CountingMetric.seen) == sorted(np.round(table[30:, 0], 9).tolist())
    assert {p: (sw.parts_dir(out) / p).stat().st_mtime_ns for p in parts} == mtimes
    assert out.read_bytes() == reference.output_path.read_bytes()

    # the parts folder of one sweep is never mixed with another sweep's chunks
    out2 = tmp_path / "c.csv"
    with pytest.raises(KeyboardInterrupt):
        sw.run_sweep(spec, scenario_k1, out2, chunk_size=10, progress=False,
                     on_chunk_done=lambda r: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(OutputExistsError, match="different sweep"):
        sw.run_sweep(sw.make_spec(["roll_deg=-10:10:5"]), scenario_k1, out2, chunk_size=10, progress=False)
    with pytest.raises(OutputExistsError, match="different sweep"):
        sw.run_sweep(spec, scenario_k1, out2, chunk_size=7, progress=False)


# ----------------------------------------------------------------------
# Parallel execution: local processes and a dask.distributed LocalCluster
# ----------------------------------------------------------------------
@pytest.mark.slow
def test_process_pool_and_dask_local_cluster_give_results_identical_to_the_local_run(tmp_path, scenario_k1):
    from distributed import Client, LocalCluster

    spec = sw.make_spec(["payload_mass_kg=0:1500:2", "roll_deg=-20:20:9", "pitch_deg=-20:20:5"])
    metrics = ["static_forces", "dynamic_forces"]
    local = sw.run_sweep(spec, scenario_k1, tmp_path / "local.csv", metrics=metrics, chunk_size=8, progress=False)
    assert local.status_counts["ok"] > 0
    pool = sw.run_sweep(spec, scenario_k1, tmp_path / "pool.csv", metrics=metrics, chunk_size=8, workers=2,
                        progress=False)
    assert pool.output_path.read_bytes() == local.output_path.read_bytes()

    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                      processes=True) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        res = sw.run_sweep(spec, scenario_k1, tmp_path / "dask.csv", metrics=metrics, chunk_size=8,
                           scheduler=cluster.scheduler_address, progress=False)
        with Client(cluster) as client:
            builds = client.run(lambda: __import__("antenna_drake.sweep").sweep.GROUP_BUILDS["count"])
    assert res.output_path.read_bytes() == local.output_path.read_bytes()
    assert res.chunks_computed == res.num_chunks == 12 and res.scheduler == cluster.scheduler_address
    # each worker built each of the 2 scenarios at most once, not once per chunk
    assert len(builds) == 2 and 2 <= sum(builds.values()) <= 4


# ----------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------
def test_cli_json_prints_one_object_and_errors_exit_2(tmp_path, capsys):
    from antenna_drake.cli import main

    out = tmp_path / "s.csv"
    assert main(["sweep", "--grid", "roll_deg=-20:20:9", "--grid", "pitch_deg=-20:20:9", "--out", str(out),
                 "--metrics", "static_forces", "--json"]) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["num_samples"] == 81 and d["output_path"] == str(out) and d["wall_time_s"] > 0
    assert cap.err == ""  # --json: one object on stdout and no progress on stderr (tests/test_progress.py)
    rows = out.read_text().splitlines()
    assert len(rows) == 82 and rows[0].startswith("sample_index,roll_deg,pitch_deg,status,reason")

    assert main(["sweep", "--grid", "roll_deg=-20:20:9", "--out", str(out)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert main(["sweep", "--random", "payload_mass_kg=0:10", "--out", str(tmp_path / "x.csv")]) == 2
    assert "--samples = 0 must be >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--grid", "roll_deg=0:1:2", "--workers", "0", "--out", str(tmp_path / "x.csv")])
    assert e.value.code == 2 and "--workers = 0 is outside the allowed range [1, 256]" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()


def test_modal_metric_frequencies_scale_with_sqrt_of_leg_stiffness_without_gravity(tmp_path, scenario_k1):
    # Rigid loops, no gravity: K = k J^T J, so every frequency scales with sqrt(k) exactly.
    s0 = dataclasses.replace(scenario_k1, gravity_m_s2=[0.0, 0.0, 0.0])
    spec = sw.make_spec(["leg_stiffness_n_per_m=2e7:3e7:2", "roll_deg=-15:15:3", "pitch_deg=0:10:2"])
    res = sw.run_sweep(spec, s0, tmp_path / "m.csv", metrics=["modal"], chunk_size=4, progress=False)
    assert res.status_counts["ok"] == 12, sw.load_sweep_csv(res.output_path)["reason"][:2]
    d = sw.load_sweep_csv(res.output_path)
    f = np.stack([d[f"freq_{i}_hz"] for i in range(1, 7)], axis=1)
    k1, k2 = d["leg_stiffness_n_per_m"] == 2e7, d["leg_stiffness_n_per_m"] == 3e7
    np.testing.assert_array_equal(d["roll_deg"][k1], d["roll_deg"][k2])
    np.testing.assert_allclose(f[k2] / f[k1], math.sqrt(1.5), rtol=1e-9)
    assert np.all(np.diff(f, axis=1) >= 0)  # ascending
    # the modes change with the pose (a pose grid that gave one answer would be a bug)
    assert np.ptp(f[k1][:, 0]) > 0.01 * f[k1][0, 0]


# ----------------------------------------------------------------------
# Workspace maps
# ----------------------------------------------------------------------
@pytest.mark.slow
def test_workspace_maps_place_values_on_the_grid_and_show_the_mirror_symmetry(tmp_path, scenario_k1):
    from antenna_drake import workspace_maps as wm

    spec = sw.make_spec(["roll_deg=-30:30:7", "pitch_deg=-20:30:6"])
    res = sw.run_sweep(spec, scenario_k1, tmp_path / "w.csv", metrics=["static_forces", "modal"], progress=False)
    d = sw.load_sweep_csv(res.output_path)
    xs, ys, F = wm.grid_values(res.output_path, "freq_1_hz")
    np.testing.assert_array_equal(xs, np.linspace(-30, 30, 7))
    np.testing.assert_array_equal(ys, np.linspace(-20, 30, 6))
    for i in range(d["status"].size):
        v = F[np.searchsorted(ys, d["pitch_deg"][i]), np.searchsorted(xs, d["roll_deg"][i])]
        if d["status"][i] == "ok":
            assert v == d["freq_1_hz"][i]
        else:
            assert np.isnan(v)
    assert np.any(d["status"] != "ok") and np.any(np.isnan(F))  # the corners leave the workspace
    # The layout is symmetric under the mirror y -> -y, which maps roll to -roll and keeps pitch:
    # both maps must be symmetric in roll (an independent property of the mechanism).
    _, _, T = wm.grid_values(d, "static_force_max_abs_n")
    ok = np.isfinite(F) & np.isfinite(F[:, ::-1])
    np.testing.assert_allclose(F[ok], F[:, ::-1][ok], rtol=1e-6)
    np.testing.assert_allclose(T[ok], T[:, ::-1][ok], rtol=1e-9)
    assert not np.allclose(F, F[::-1, :], equal_nan=True)  # ... but not in pitch
    from antenna_drake.plots.workspace_maps import plot_workspace_maps

    out = plot_workspace_maps(d, tmp_path / "maps")
    assert len(out["figure"].axes) == 4 and (tmp_path / "maps" / "workspace_maps.png").stat().st_size > 10_000


def test_workspace_map_needs_a_slice_when_more_parameters_vary(tmp_path, scenario_k1):
    from antenna_drake import workspace_maps as wm

    spec = sw.make_spec(["payload_mass_kg=0:500:2", "roll_deg=-10:10:3", "pitch_deg=-10:10:3"])
    res = sw.run_sweep(spec, scenario_k1, tmp_path / "w.csv", metrics=["static_forces"], progress=False)
    with pytest.raises(ValueError, match="also varies payload_mass_kg"):
        wm.grid_values(res.output_path, "static_force_max_abs_n")
    _, _, light = wm.grid_values(res.output_path, "static_force_max_abs_n", where={"payload_mass_kg": 0})
    _, _, heavy = wm.grid_values(res.output_path, "static_force_max_abs_n", where={"payload_mass_kg": 500})
    assert np.all(heavy > light)
    with pytest.raises(ValueError, match="not a column"):
        wm.grid_values(res.output_path, "freq_1_hz")


def test_harmonic_metric_peaks_sit_at_the_damped_resonance_and_scale_with_one_over_zeta(tmp_path, scenario_k1):
    spec = sw.make_spec(["roll_deg=-10:10:3", "pitch_deg=0:10:2"])
    cols = {}
    for zeta in (0.02, 0.01):
        m = sw.make_metrics(["modal", "harmonic"], {"harmonic": {"damping_ratio": zeta}})
        res = sw.run_sweep(spec, scenario_k1, tmp_path / f"h{zeta}.csv", metrics=m, progress=False)
        assert res.status_counts["ok"] == 6
        cols[zeta] = sw.load_sweep_csv(res.output_path)
    d = cols[0.02]
    f = np.stack([d[f"freq_{i}_hz"] for i in range(1, 7)], axis=1)
    # A lightly damped displacement peak sits near f_n sqrt(1 - 2 zeta^2) of one of the modes below 100 Hz
    # (within 1 %: the neighbouring mode, 10 % away, shifts it slightly; a wrong mode is >= 8 % off).
    for i in range(6):
        fp = d["peak_response_frequency_hz"][i]
        assert np.min(np.abs(f[i] * math.sqrt(1 - 2 * 0.02**2) - fp)) < 1e-2 * fp
        assert d["peak_response_max_mm"][i] == max(d[f"peak_response_{a}_mm"][i] for a in "xyz")
    # Near resonance the amplitude is ~ F / (2 zeta k_modal): halving zeta doubles the peak.
    ratio = cols[0.01]["peak_response_max_mm"] / d["peak_response_max_mm"]
    np.testing.assert_allclose(ratio, 2.0, rtol=0.03)
    with pytest.raises(sw.SweepSpecError, match=r"harmonic.damping_ratio = 1.5 is outside the allowed range \[0, 1\)"):
        sw.make_metrics(["harmonic"], {"harmonic": {"damping_ratio": 1.5}})


def test_tracking_metric_runs_one_closed_loop_per_scenario(tmp_path, scenario_k1):
    m = sw.make_metrics(["tracking"], {"tracking": {"duration_s": 0.05}})
    spec = sw.make_spec(["payload_mass_kg=0:300:2", "roll_deg=0:5:2"])
    res = sw.run_sweep(spec, scenario_k1, tmp_path / "t.csv", metrics=m, progress=False)
    assert res.status_counts["ok"] == 4
    d = sw.load_sweep_csv(res.output_path)
    light, heavy = d["payload_mass_kg"] == 0, d["payload_mass_kg"] == 300
    for col in ("max_tracking_error_deg", "closed_loop_max_force_n"):
        assert np.all(np.isfinite(d[col]))
        assert np.unique(d[col][light]).size == 1 and np.unique(d[col][heavy]).size == 1
    # holding 300 kg more needs more force: at least its weight shared by six legs
    assert d["closed_loop_max_force_n"][heavy][0] - d["closed_loop_max_force_n"][light][0] > 300 * 9.81 / 6


@pytest.mark.slow
def test_cli_sweep_interrupted_by_ctrl_c_resumes_from_its_finished_chunks(tmp_path, scenario_k1):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "si.csv"
    grid = ["--grid", "roll_deg=-20:20:21", "--grid", "pitch_deg=-20:20:21"]  # 441 samples, 111 chunks of 4
    cmd = [sys.executable, "-m", "antenna_drake.cli", "sweep", *grid, "--out", str(out), "--workers", "2",
           "--chunk-size", "4", "--metrics", "modal"]
    # SIGINT at its default disposition in the child, as for a terminal's foreground job: a test runner started
    # in the background by a non-interactive shell has SIGINT ignored, the child inherits that, and a signal
    # ignored at start stays ignored (antenna_drake.cli.guard), so the sweep then ran to its end with exit 0
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.monotonic()
    while len(list(sw.parts_dir(out).glob("chunk-*.csv"))) < 3 and time.monotonic() - t0 < 60:
        time.sleep(0.005)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130 and stdout == ""
    assert "interrupted; finished chunks are kept" in stderr and "Traceback" not in stderr
    finished = len(list(sw.parts_dir(out).glob("chunk-*.csv")))
    assert 3 <= finished < 111 and not out.exists()

    r = subprocess.run(cmd + ["--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert (d["chunks_reused"], d["chunks_computed"]) == (finished, 111 - finished)
    assert "resuming" in r.stderr
    ref = sw.run_sweep(sw.make_spec(["roll_deg=-20:20:21", "pitch_deg=-20:20:21"]), scenario_k1,
                       tmp_path / "ref.csv", metrics=["modal"], chunk_size=4, progress=False)
    assert out.read_bytes() == ref.output_path.read_bytes()


def test_evaluate_samples_in_memory_equals_the_csv_sweep(scenario_k1, tmp_path):
    """An explicit table through the engine gives, row by row, what a grid sweep writes to its CSV."""
    spec = sw.make_spec(["leg_stiffness_n_per_m=2e7:3e7:2", "roll_deg=-10:10:3"])
    res = sw.run_sweep(spec, scenario_k1, tmp_path / "g.csv", metrics=["static_forces"], progress=False)
    ref = sw.load_sweep_csv(res.output_path)
    got = sw.evaluate_samples(scenario_k1, spec.names, spec.table()[::-1], metrics=["static_forces"], chunk_size=4)
    for c in ("static_force_max_abs_n", "leg_length_max_m", "leg_stiffness_n_per_m", "roll_deg"):
        np.testing.assert_array_equal(got[c], ref[c][::-1])
    assert list(got["status"]) == ["ok"] * 6


# ----------------------------------------------------------------------
# A new metric is one class plus one registration
# ----------------------------------------------------------------------
class LegSpread(sw.Metric):
    """Longest minus shortest leg (mm), from the joint positions directly."""

    name, columns = "leg_spread", ("leg_spread_mm",)

    def evaluate(self, ctx, X):
        from antenna_drake import kinematics as kin

        L = kin.leg_lengths(ctx.geometry, X)
        return {"leg_spread_mm": 1e3 * (L.max(axis=1) - L.min(axis=1))}


def test_a_metric_defined_here_runs_through_the_public_api_once_registered(tmp_path, scenario_k1, capsys,
                                                                           monkeypatch):
    from antenna_drake.cli import main

    monkeypatch.setattr(sw.metrics, "METRICS", dict(sw.METRICS))  # the registration ends with the test
    monkeypatch.setattr(sw, "METRICS", sw.metrics.METRICS)
    with pytest.raises(sw.SweepSpecError, match="unknown metric 'leg_spread'"):
        sw.make_metrics(["leg_spread"])
    assert sw.register_metric("leg_spread", LegSpread) is LegSpread
    res = sw.run_sweep(sw.make_spec(["roll_deg=0:12:3"]), scenario_k1, tmp_path / "m.csv", metrics=["leg_spread"],
                       progress=False)
    d = sw.load_sweep_csv(res.output_path)
    g = scenario_k1.geometry()
    for i in range(3):  # by hand: joints rotated with Rx (pitch = yaw = 0)
        R = _rx(math.radians(d["roll_deg"][i]))
        L = np.linalg.norm(np.array([0, 0, scenario_k1.home_height_m]) + g.p_PB @ R.T - g.p_WA, axis=1)
        assert d["leg_spread_mm"][i] == pytest.approx(1e3 * (L.max() - L.min()), abs=1e-9)
    assert d["leg_spread_mm"][0] == pytest.approx(0.0, abs=1e-9) and d["leg_spread_mm"][2] > 1.0  # symmetric home
    # the command line knows it too: --metrics and --help
    out = tmp_path / "cli.csv"
    assert main(["sweep", "--grid", "roll_deg=0:12:3", "--metrics", "leg_spread", "--out", str(out),
                 "--no-progress"]) == 0
    assert out.read_text().splitlines()[0].endswith(",leg_spread_mm,within_limits")  # the limit column stays last
    from antenna_drake.cli import make_parser

    with pytest.raises(SystemExit):
        make_parser().parse_args(["sweep", "--help"])
    assert "leg_spread      Longest minus shortest leg (mm)" in capsys.readouterr().out
    # what a registration refuses
    for name, cls, fragment in (("Bad Name", LegSpread, "lower-case"), ("other", LegSpread, "name attribute"),
                                ("leg_spread", type("X", (), {}), "not a subclass")):
        with pytest.raises(sw.SweepSpecError, match=fragment):
            sw.register_metric(name, cls)
    clash = type("Clash", (sw.Metric,), {"name": "clash", "columns": ("freq_1_hz",)})
    with pytest.raises(sw.SweepSpecError, match="column 'freq_1_hz' is already used by modal"):
        sw.register_metric("clash", clash)
