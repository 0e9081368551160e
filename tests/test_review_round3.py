"""Regressions found by the third outside review (hostile use of size, simulate --model linear, run folders)."""

import json
import os
import shutil
import threading

import numpy as np
import pytest

from antenna_drake import sizing
from antenna_drake.cli import main
from antenna_drake.config.scenario import load_scenario


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A short simulate output folder (logs, metadata.json, summary.json)."""
    out = tmp_path_factory.mktemp("runs") / "run"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.02", "--no-progress", "--out", str(out),
                 "--json"]) == 0
    return out


def _copy(run_folder, dest, names=("closed_loop.npz", "metadata.json", "summary.json")):
    dest.mkdir()
    for n in names:
        shutil.copy(run_folder / n, dest / n)
    return dest


def _one_line_exit_2(capsys, argv, *words):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own refusals
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, (code, err)
    assert len(err.strip().splitlines()) == 1 and "internal error" not in err, err
    assert all(w in err for w in words), err


def _damage_npz_truncated(d):
    data = (d / "closed_loop.npz").read_bytes()
    (d / "closed_loop.npz").write_bytes(data[: len(data) // 3])


def _damage_npz_missing_array(d):
    with np.load(d / "closed_loop.npz") as z:
        logs = {k: z[k] for k in z.files if k != "leg_lengths_m"}
    np.savez(d / "closed_loop.npz", **logs)


def _damage_npz_nan(d):
    with np.load(d / "closed_loop.npz") as z:
        logs = {k: z[k] for k in z.files}
    logs["actuator_forces_n"] = logs["actuator_forces_n"].copy()
    logs["actuator_forces_n"][3, 2] = np.nan
    np.savez(d / "closed_loop.npz", **logs)


def _damage_npz_wrong_shape(d):
    with np.load(d / "closed_loop.npz") as z:
        logs = {k: z[k] for k in z.files}
    logs["actuator_forces_n"] = logs["actuator_forces_n"][:, :4]
    np.savez(d / "closed_loop.npz", **logs)


def _csv_only(d, text):
    (d / "closed_loop.npz").unlink()
    (d / "closed_loop.csv").write_text(text)


@pytest.mark.parametrize("damage, words", [
    (_damage_npz_truncated, ["closed_loop.npz", "cannot be read"]),
    (_damage_npz_missing_array, ["leg_lengths_m"]),
    (_damage_npz_nan, ["actuator_forces_n", "finite"]),
    (_damage_npz_wrong_shape, ["actuator_forces_n", "shape"]),
    (lambda d: _csv_only(d, ""), ["closed_loop.csv", "empty"]),
    (lambda d: _csv_only(d, "time_s,leg1_force_n\n0,1\n1,2,3\n"), ["closed_loop.csv", "cannot be read"]),
    (lambda d: _csv_only(d, "time_s,x\n0,abc\n"), ["closed_loop.csv", "cannot be read"]),
    (lambda d: (d / "metadata.json").write_text("{"), ["metadata.json", "cannot be read"]),
    (lambda d: (d / "metadata.json").write_text("[1, 2]"), ["metadata.json", "scenario_yaml"]),
], ids=["npz_truncated", "npz_missing_array", "npz_nan", "npz_wrong_shape", "csv_empty", "csv_ragged",
        "csv_text_cell", "metadata_truncated", "metadata_not_a_mapping"])
def test_size_run_dir_with_damaged_files_is_one_line_exit_2(run_folder, tmp_path, capsys, damage, words):
    d = _copy(run_folder, tmp_path / "damaged")
    damage(d)
    _one_line_exit_2(capsys, ["size", "--run-dir", str(d)], *words)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_size_run_dir_with_a_fifo_for_its_summary_does_not_wait(run_folder, tmp_path):
    d = _copy(run_folder, tmp_path / "fifo", names=("closed_loop.npz", "metadata.json"))
    os.mkfifo(d / "summary.json")
    done = []
    t = threading.Thread(target=lambda: done.append(sizing.load_run_folder(d)), daemon=True)
    t.start()
    t.join(30.0)
    if t.is_alive():  # release the blocked reader, then fail
        os.close(os.open(d / "summary.json", os.O_RDWR))  # a writer that closes at once: the reader sees the end
        t.join(5.0)
        pytest.fail("reading a run folder waited on a FIFO named summary.json")
    assert done and done[0].t_s.size >= 2


def test_size_run_dir_refuses_samples(run_folder, capsys):
    _one_line_exit_2(capsys, ["size", "--run-dir", str(run_folder), "--samples", "5"], "--run-dir", "--samples")


@pytest.mark.parametrize("command", [["size"], ["simulate", "--maneuver", "hold", "--duration", "0.01"]])
def test_an_empty_config_is_refused_not_read_as_no_run_file(tmp_path, capsys, command):
    out = tmp_path / "out"
    _one_line_exit_2(capsys, [*command, "--config", "", "--out", str(out)], "--config")
    assert not out.exists()


@pytest.mark.parametrize("flags, words", [
    (["--model-error", "leg_stiffness=-0.5"], ["model_error", "--model linear"]),
    (["--plots"], ["--plots", "--model linear"]),
    (["--fast"], ["--fast", "--model linear"]),
    (["--max-saturation-time-s", "0.5"], ["--max-saturation-time-s", "--model linear"]),
    (["--no-fk-check"], ["--no-fk-check", "--model linear"]),
])
def test_linear_mode_refuses_what_it_would_silently_ignore(tmp_path, capsys, flags, words):
    out = tmp_path / "lin"
    _one_line_exit_2(capsys, ["simulate", "--model", "linear", "--maneuver", "hold", "--duration", "0.01", *flags,
                              "--out", str(out)], *words)
    assert not out.exists()


def test_closed_loop_tension_is_the_leg_springs_not_the_nuts_braking_force():
    """The nut force of a closed-loop log carries the rotor's reflected inertia: decelerating a 2961 kg rotor makes
    it negative while the leg spring stays compressed. Tension (the leg pulls) is judged on the spring force
    -k d - c d', the same force the closed form computes."""
    s = load_scenario("paper_k1")
    k = float(s.legs.stiffness_n_per_m)
    t = np.linspace(0.0, 1.0, 101)
    spring = -150.0 / k * np.ones((t.size, 6))  # 150 N of compression in every leg throughout
    nut = 150.0 + 600.0 * np.sin(2 * np.pi * t)[:, None] * np.ones(6)  # rotor braking: the nut force dips to -450 N
    logs = {"time_s": t, "actuator_forces_n": nut, "leg_lengths_m": np.full((t.size, 6), 1.3),
            "actuator_speed_m_s": np.zeros((t.size, 6)), "spring_deflection_m": spring}
    r = sizing.size_logs(s, logs).to_dict()
    assert r["tension_legs"] == [] and not any(row["tension"] for row in r["legs"])
    assert all(row["min_force_n"] == pytest.approx(-450.0, rel=1e-3) for row in r["legs"])  # the nut force stays
    logs["spring_deflection_m"] = spring * np.where(t > 0.5, -1.0, 1.0)[:, None]  # the spring pulls after 0.5 s
    assert sizing.size_logs(s, logs).to_dict()["tension_legs"] == [1, 2, 3, 4, 5, 6]
    del logs["spring_deflection_m"]  # a log without the spring: the nut force, as before
    assert sizing.size_logs(s, logs).to_dict()["tension_legs"] == [1, 2, 3, 4, 5, 6]


@pytest.mark.slow
def test_closed_loop_and_closed_form_agree_on_tension_of_the_paper_slew(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--maneuver", "paper", "--no-progress", "--out", str(out), "--json"]) == 0
    capsys.readouterr()
    assert main(["size", "--run-dir", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    logs = np.load(out / "closed_loop.npz")
    assert logs["actuator_forces_n"].min() < 0 < logs["load_cell_forces_n"].min()  # nut brakes, legs compressed
    assert d["closed_form"]["tension_legs"] == d["closed_loop"]["tension_legs"] == []


def test_range_errors_show_the_value_given_not_a_rounded_one(capsys):
    _one_line_exit_2(capsys, ["size", "--set", "antenna.beamwidth_fraction=1.0000001"],
                     "antenna.beamwidth_fraction = 1.0000001")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_track_tle_that_is_a_fifo_or_a_device_is_refused_without_reading(tmp_path, capsys):
    from antenna_drake.orbits.tle import TleError, load_tle_file

    fifo = tmp_path / "pass.tle"
    os.mkfifo(fifo)
    got = []

    def read():
        try:
            load_tle_file(fifo)
        except TleError as e:
            got.append(str(e))

    t = threading.Thread(target=read, daemon=True)
    t.start()
    t.join(30.0)
    if t.is_alive():
        os.close(os.open(fifo, os.O_RDWR))  # a writer that closes at once: the blocked reader sees the end
        t.join(5.0)
        pytest.fail("--tle waited on a FIFO")
    assert got and "regular file" in got[0]
    with pytest.raises(TleError, match="regular file"):
        load_tle_file("/dev/null")
    _one_line_exit_2(capsys, ["track", "--tle", str(fifo), "--site", "0,0,0", "--start", "2023-09-05T20:40:00Z",
                              "--out", str(tmp_path / "tr")], "regular file")


def test_loop_num_poses_without_a_maneuver_is_refused(capsys):
    _one_line_exit_2(capsys, ["loop", "--num-poses", "7"], "--num-poses", "--maneuver")
    _one_line_exit_2(capsys, ["loop", "--workspace-grid", "2", "--num-poses", "7"], "--num-poses")


@pytest.mark.parametrize("command", [["size"], ["forces"], ["modal"], ["loop"]])
def test_force_without_out_is_refused(capsys, command):
    _one_line_exit_2(capsys, [*command, "--force"], "--force", "--out")


@pytest.mark.parametrize("k", ["1", "1000"])
def test_legs_too_soft_for_their_load_are_refused_by_modal_and_simulate(tmp_path, capsys, k):
    """Soft legs under compression: the geometric softening -F/L beats k, K has negative eigenvalues (the mount
    buckles sideways). Independent check: the rigid-loop stiffness matrix's eigenvalues; modal must not print
    those modes as 0 Hz, and simulate must not fail with an internal error."""
    import scipy.linalg

    from antenna_drake.analysis.modal import ModalAnalyser

    s = load_scenario("paper_k1", [f"legs.stiffness_n_per_m={k}"])
    M_r, K_r, *_ = ModalAnalyser(s).rigid_loop_matrices(s.home_pose)
    assert scipy.linalg.eigh(K_r, M_r, eigvals_only=True).min() < 0  # negative stiffness, computed directly
    for argv in (["modal", "--set", f"legs.stiffness_n_per_m={k}"],
                 ["modal", "--method", "rigid_loop", "--set", f"legs.stiffness_n_per_m={k}"],
                 ["simulate", "--maneuver", "hold", "--duration", "0.01", "--set", f"legs.stiffness_n_per_m={k}",
                  "--out", str(tmp_path / f"sim{k}")]):
        _one_line_exit_2(capsys, argv, "legs.stiffness_n_per_m", "statically unstable")
    assert not (tmp_path / f"sim{k}").exists()


def test_legs_stiff_enough_for_their_load_are_analysed(capsys):
    assert main(["modal", "--set", "legs.stiffness_n_per_m=1e4", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert min(d["frequencies_hz"]) > 1.0


def test_sweep_marks_a_statically_unstable_sample_instead_of_reporting_0_hz(tmp_path, capsys):
    import csv

    out = tmp_path / "s.csv"
    assert main(["sweep", "--grid", "leg_stiffness_n_per_m=1000:1e4:2", "--metrics", "modal,harmonic", "--out",
                 str(out), "--no-progress"]) == 0
    capsys.readouterr()
    rows = list(csv.DictReader(ln for ln in out.read_text().splitlines() if not ln.startswith("#")))
    soft, stiff = rows
    assert soft["status"] != "ok" and "statically unstable" in soft["reason"] and soft["freq_1_hz"] in ("", "nan")
    assert stiff["status"] == "ok" and float(stiff["freq_1_hz"]) > 1.0


def test_size_of_a_run_that_stopped_at_its_first_sample_is_one_line_exit_2(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.05", "--set", "payload.mass_kg=1e6",
                 "--no-progress", "--out", str(run)]) == 3  # stops at t = 0 (spring deflection), partial results
    capsys.readouterr()
    _one_line_exit_2(capsys, ["size", "--run-dir", str(run)], "sample", "at least 2")


def test_size_of_a_run_file_with_wind_says_the_closed_form_has_no_wind(capsys):
    assert main(["size", "--config", "hold_wind20", "--samples", "11", "--json"]) == 0
    note = json.loads(capsys.readouterr().out)["closed_form"]["note"]
    assert "no wind" in note and "20 m/s wind is NOT in it" in note


def test_track_linear_flown_pass_has_no_force_spike_at_its_end(tmp_path, capsys):
    """The linear mode logs the samples k T <= duration, as the simulation does: one more sample lay past a sampled
    path's end, where its rates are zero, and the friction band there read the nut speed as a 2 kN force."""
    out = tmp_path / "track"
    assert main(["track", "--tle", "iss", "--site", "35,139,0", "--start", "2023-09-05T20:40:00Z", "--duration-s",
                 "900", "--model", "linear", "--max-flown-s", "5", "--no-progress", "--out", str(out)]) == 0
    capsys.readouterr()
    with np.load(out / "closed_loop.npz") as z:
        F = np.abs(z["actuator_forces_n"])
        step = np.diff(z["desired_pose"][-3:, 3:], axis=0)
    assert F[-10:].max() <= 1.5 * F[-500:-10].max()  # the pass goes on smoothly: no reason for the force to jump
    np.testing.assert_allclose(step[-1], step[-2], rtol=1e-2)  # the last sample still lies on the path


@pytest.mark.parametrize("item", ["antenna.frequency_ghz=12", "antenna={frequency_ghz: 12}"])
def test_track_frequency_flag_and_set_of_the_same_field_are_refused(tmp_path, capsys, item):
    out = tmp_path / "tr"
    _one_line_exit_2(capsys, ["track", "--tle", "iss", "--site", "0,0,0", "--start", "2023-09-05T20:40:00Z",
                              "--duration-s", "60", "--model", "linear", "--frequency-ghz", "14", "--set", item,
                              "--out", str(out)], "--frequency-ghz", "antenna.frequency_ghz")
    assert not out.exists()


@pytest.mark.parametrize("model", ["full", "linear"])
def test_a_bushing_softer_than_the_legs_is_refused_by_the_flag_the_user_gave(tmp_path, capsys, model):
    _one_line_exit_2(capsys, ["simulate", "--model", model, "--maneuver", "hold", "--duration", "0.01",
                              "--bushing-stiffness", "1e7", "--out", str(tmp_path / "b")],
                     "--bushing-stiffness", "= 1e+07 N/m", "[2e+07, 1e+13]")


def test_closed_loop_sizing_of_a_saturated_run_is_not_ok():
    """The applied nut force of a saturating drive is clamped to its envelope, so margins from it stay >= 1; the
    logged saturation flag (the command beyond the envelope) must make the sizing not ok."""
    s = load_scenario("paper_k1")
    t = np.linspace(0.0, 1.0, 101)
    logs = {"time_s": t, "actuator_forces_n": np.full((t.size, 6), 150.0), "leg_lengths_m": np.full((t.size, 6), 1.3),
            "actuator_speed_m_s": np.zeros((t.size, 6)), "saturated": (t > 0.8).astype(float)}
    d = sizing.size_logs(s, logs).to_dict()
    assert all(row["ok"] for row in d["legs"])  # every margin from the clamped force is fine ...
    assert not d["ok"] and d["saturated_samples"] == 20 == d["samples_beyond_limits"]  # ... but the drive saturated
    logs["saturated"] = np.zeros(t.size)
    d = sizing.size_logs(s, logs).to_dict()
    assert d["ok"] and d["saturated_samples"] == 0 == d["samples_beyond_limits"]


@pytest.mark.slow
def test_size_closed_loop_of_a_drive_too_slow_for_the_slew_is_not_ok(capsys):
    assert main(["size", "--closed-loop", "--no-progress", "--json", "--samples", "201",
                 "--set", "actuator.drive_envelope=torque_speed", "--set", "actuator.motor_corner_speed_rpm=200",
                 "--set", "actuator.motor_no_load_speed_rpm=300"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert not d["closed_form"]["ok"]  # the slew needs 0.12 m/s, the drive gives no force beyond 0.1 m/s
    assert not d["closed_loop"]["ok"] and d["closed_loop"]["saturated_samples"] > 0 and not d["ok"]


def test_linear_mode_summary_has_every_pointing_key_and_boresight_within_the_rotation(tmp_path, capsys):
    from antenna_drake.cli.pointing_args import POINTING_KEYS

    out = tmp_path / "lin"
    assert main(["simulate", "--model", "linear", "--maneuver", "paper", "--duration", "0.3", "--no-progress",
                 "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [k for k in POINTING_KEYS if k not in d] == []
    assert 0 < d["max_boresight_error_deg"] <= d["max_rotation_angle_deg"] * (1 + 1e-12)


def test_size_never_replaces_the_run_folder_it_reads(run_folder, tmp_path, capsys):
    parent = tmp_path / "parent"
    parent.mkdir()
    d = _copy(run_folder, parent / "run")
    before = sorted(p.name for p in d.iterdir())
    for out in (d, parent):
        _one_line_exit_2(capsys, ["size", "--run-dir", str(d), "--out", str(out), "--force"], "--run-dir", "--out")
    assert sorted(p.name for p in d.iterdir()) == before
    assert main(["size", "--run-dir", str(d), "--out", str(d / "sizing")]) == 0  # beside the logs is fine
