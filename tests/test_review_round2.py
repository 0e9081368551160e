"""Regressions found by the second outside review (hostile use of the command line)."""

import csv
import subprocess
import sys

import pytest

from antenna_drake.cli import main


def run_cli(*args, cwd=None, **kw):
    return subprocess.run([sys.executable, "-m", "antenna_drake.cli", *args], capture_output=True, text=True,
                          cwd=cwd, **kw)


@pytest.mark.slow
def test_loop_csv_cells_are_plain_numbers(tmp_path, capsys):
    out = tmp_path / "bode.csv"
    assert main(["loop", "--num-frequencies", "3", "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0].startswith("# antenna-drake loop ")
    rows = list(csv.reader(lines[1:]))
    assert rows[0][0] == "frequency_hz" and len(rows) == 4
    for row in rows[1:]:
        assert "np." not in ",".join(row)
        assert [float(x) for x in row]  # every cell parses as a number
    assert float(rows[1][0]) == 0.01


@pytest.mark.slow
def test_linearize_controller_without_closed_loop_is_refused(tmp_path):
    out = tmp_path / "m.npz"
    r = run_cli("linearize", "--controller", "pd_legs", "--out", str(out))
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "--controller pd_legs applies to --closed-loop only" in r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_run_yaml_of_a_relative_scenario_reruns_bit_identically_from_another_folder(tmp_path):
    import json
    from pathlib import Path

    import numpy as np

    import antenna_drake

    src = Path(antenna_drake.__file__).parent / "scenarios" / "paper_k1.yaml"
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "mine.yaml").write_text(src.read_text().replace("name: paper_k1", "name: mine", 1))
    first = tmp_path / "first"
    r = run_cli("simulate", "--scenario", "mine.yaml", "--maneuver", "hold", "--duration", "0.02", "--no-sensor-noise",
                "--out", str(first), cwd=sub)
    assert r.returncode == 0, r.stderr
    run_yaml = json.loads((first / "metadata.json").read_text())["run_config_yaml"]
    assert f"scenario: {sub / 'mine.yaml'}" in run_yaml
    other = tmp_path / "other"
    other.mkdir()
    (other / "rerun.yaml").write_text(run_yaml)
    r = run_cli("simulate", "--config", "rerun.yaml", "--out", "again", cwd=other)
    assert r.returncode == 0, r.stderr
    a, b = np.load(first / "closed_loop.npz"), np.load(other / "again" / "closed_loop.npz")
    assert sorted(a.files) == sorted(b.files)
    for k in a.files:
        np.testing.assert_array_equal(a[k], b[k])


def test_run_yaml_keeps_a_shipped_scenario_name(tmp_path, capsys):
    import json

    out = tmp_path / "o"
    assert main(["simulate", "--config", "hold_wind20", "--duration", "0.01", "--out", str(out)]) == 0
    assert "\nscenario: paper_calibrated\n" in json.loads((out / "metadata.json").read_text())["run_config_yaml"]


@pytest.mark.slow
def test_set_controller_typo_names_the_key_as_given(tmp_path):
    out = tmp_path / "o"
    r = run_cli("simulate", "--config", "hold_wind20", "--duration", "0.01", "--out", str(out),
                "--set", "controller.pointing_bandwith_fraction=0.05")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "--set controller.pointing_bandwith_fraction=0.05: unknown key 'controller.pointing_bandwith_fraction'; " \
           "did you mean 'controller.pointing_bandwidth_fraction'? (section 'controller' accepts:" in r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_closed_stdout_is_a_usage_error_before_any_work(tmp_path):
    out = tmp_path / "o"
    r = subprocess.run(["sh", "-c", 'exec 1>&-; exec "$0" "$@"', sys.executable, "-m", "antenna_drake.cli",
                        "simulate", "--maneuver", "hold", "--duration", "0.01", "--out", str(out)],
                       stderr=subprocess.PIPE, text=True)
    assert r.returncode == 2
    assert r.stderr == ("antenna-drake simulate: error: standard output is closed; give the command somewhere to "
                        "write (e.g. >/dev/null)\n")
    assert not out.exists()


def test_fk_tolerance_with_the_check_off_is_refused(tmp_path, capsys):
    for flag, why in (("--no-fk-check", "--fk-tolerance-m 0.001 has no effect with --no-fk-check"),
                      ("--fast", "--fk-tolerance-m 0.001 has no effect with --fast (the fast mode has no "
                                 "forward-kinematics check)")):
        out = tmp_path / flag.strip("-")
        code = main(["simulate", "--maneuver", "hold", "--duration", "0.01", "--fk-tolerance-m", "1e-3", flag,
                     "--out", str(out)])
        err = capsys.readouterr().err
        assert code == 2 and why in err and err.count("\n") == 1
        assert not out.exists()


def test_controller_flag_naming_the_run_files_controller_keeps_its_settings(tmp_path, capsys):
    import json

    out = tmp_path / "o"
    assert main(["simulate", "--config", "hold_wind20_p_only", "--duration", "0.01", "--controller", "cascade",
                 "--out", str(out)]) == 0
    run_yaml = json.loads((out / "metadata.json").read_text())["run_config_yaml"]
    assert "  integral_action: false\n" in run_yaml and "# controller name: cascade" in run_yaml


@pytest.mark.slow
def test_untagged_controller_section_says_how_to_tag_it(tmp_path):
    run = tmp_path / "run.yaml"
    run.write_text("maneuver: hold\nduration_s: 0.01\ncontroller: {pointing_bandwidth_fraction: 0.05}\n")
    out = tmp_path / "o"
    r = run_cli("simulate", "--config", str(run), "--out", str(out))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "controller: an untagged section is the inverse_dynamics controller's; tag it to choose another " \
           "(!CascadeControllerConfig, !WorkspaceControllerConfig)" in r.stderr
    assert "unknown key 'controller.pointing_bandwidth_fraction'" in r.stderr
    assert not out.exists()


def test_exact_state_with_the_cascade_controller_is_refused(tmp_path, capsys):
    msg = ("exact_state_feedback runs the idealised workspace controller (inverse_dynamics or pd_legs); "
           "controller cascade cannot read the exact state")
    out = tmp_path / "flags"
    assert main(["simulate", "--exact-state", "--leg-model", "ideal_force", "--controller", "cascade",
                 "--maneuver", "hold", "--duration", "0.01", "--out", str(out)]) == 2
    assert msg in capsys.readouterr().err and not out.exists()
    run = tmp_path / "run.yaml"
    run.write_text("maneuver: hold\nduration_s: 0.01\nleg_model: ideal_force\nexact_state_feedback: true\n"
                   "controller: !CascadeControllerConfig {}\n")
    out = tmp_path / "file"
    assert main(["simulate", "--config", str(run), "--out", str(out)]) == 2
    assert msg in capsys.readouterr().err and not out.exists()


@pytest.mark.slow
def test_predict_samples_with_the_linearised_method_is_refused():
    r = run_cli("predict", "--study", "table3", "--method", "linearized", "--samples", "10")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1
    assert "--samples 10 applies to --method montecarlo or both only" in r.stderr


def test_a_flag_and_a_set_of_the_same_field_are_refused(tmp_path, capsys):
    cases = [(["--wind-speed-m-s", "5", "--set", "wind.mean_speed_m_s=15"],
              "--wind-speed-m-s and --set wind.mean_speed_m_s=15 both set wind.mean_speed_m_s; give one of them"),
             (["--duration", "0.01", "--set", "duration_s=0.03"],
              "--duration and --set duration_s=0.03 both set duration_s; give one of them"),
             (["--no-plots", "--set", "plots=true"], "--plots/--no-plots and --set plots=true both set plots"),
             (["--model-scale", "2", "--set", "model_scale=3"], "--model-scale and --set model_scale=3 both set")]
    for i, (argv, msg) in enumerate(cases):
        out = tmp_path / f"o{i}"
        assert main(["simulate", "--maneuver", "hold", *argv, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1
        assert not out.exists()
    out = tmp_path / "fine"  # different fields of one section still combine
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.01", "--wind-speed-m-s", "5", "--set",
                 "wind.turbulence_intensity=0.1", "--out", str(out)]) == 0


def test_seed_without_wind_is_refused_and_seeds_a_wind_made_by_set(tmp_path, capsys):
    import json

    out = tmp_path / "nowind"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.01", "--seed", "3", "--out", str(out)]) == 2
    assert "--seed 3 seeds the wind gusts and this run has no wind" in capsys.readouterr().err
    assert not out.exists()
    out = tmp_path / "setwind"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.01", "--seed", "3", "--set",
                 "wind.mean_speed_m_s=4", "--out", str(out)]) == 0
    assert json.loads((out / "metadata.json").read_text())["seeds"]["wind"] == 3


@pytest.mark.slow
def test_loop_and_linearize_use_the_scenarios_controller_section(tmp_path, capsys):
    import json

    import numpy as np

    scen = tmp_path / "scc.yaml"
    scen.write_text("name: scc\nbase_scenario: paper_k1\n"
                    "controller: !CascadeControllerConfig {pointing_bandwidth_fraction: 0.02, integral_action: false}\n")
    assert main(["loop", "--scenario", str(scen), "--num-frequencies", "3", "--json"]) == 0
    own = json.loads(capsys.readouterr().out)
    assert main(["loop", "--num-frequencies", "3", "--json"]) == 0
    default = json.loads(capsys.readouterr().out)
    assert own["controller"] == "cascade" and own["derived_gains"]["integral_gain_1_per_s"] == 0.0
    assert default["derived_gains"]["integral_gain_1_per_s"] > 0.0
    a, b = tmp_path / "own.npz", tmp_path / "default.npz"
    assert main(["linearize", "--closed-loop", "--scenario", str(scen), "--out", str(a)]) == 0
    assert main(["linearize", "--closed-loop", "--scenario", str(scen), "--controller", "cascade", "--out",
                 str(b)]) == 0
    np.testing.assert_array_equal(np.load(a)["A"], np.load(b)["A"])  # naming the same controller keeps its settings
    c = tmp_path / "k1.npz"
    assert main(["linearize", "--closed-loop", "--out", str(c)]) == 0
    assert not np.array_equal(np.load(a)["A"], np.load(c)["A"])


def test_set_the_whole_controller_section_with_a_tag(tmp_path, capsys):
    import json

    out = tmp_path / "o"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.01", "--set",
                 "controller=!CascadeControllerConfig {integral_action: false}", "--out", str(out)]) == 0
    run_yaml = json.loads((out / "metadata.json").read_text())["run_config_yaml"]
    assert "  integral_action: false\n" in run_yaml  # it was silently dropped
    bad = tmp_path / "bad"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.01", "--set",
                 "controller=!CascadeControllerConfig {integral_acton: false}", "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "--set controller=!CascadeControllerConfig {integral_acton: false}: unknown key " \
           "'controller.integral_acton'; did you mean 'controller.integral_action'?" in err
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.01", "--controller", "pd_legs", "--set",
                 "controller=!CascadeControllerConfig {}", "--out", str(bad)]) == 2
    assert "--controller and --set controller=!CascadeControllerConfig {} both set controller" in capsys.readouterr().err
    assert not bad.exists()


@pytest.mark.slow
def test_loop_set_controller_field_tunes_the_default_cascade_controller(capsys):
    import json

    assert main(["loop", "--num-frequencies", "3", "--set", "controller.integral_action=false", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["controller"] == "cascade" and d["derived_gains"]["integral_gain_1_per_s"] == 0.0
    assert main(["loop", "--num-frequencies", "3", "--set", "controller.integral_acton=false"]) == 2
    assert "unknown key 'controller.integral_acton'; did you mean 'controller.integral_action'? (section " \
           "'controller' accepts: control_period_s," in capsys.readouterr().err


def test_out_the_current_folder_is_refused(tmp_path):
    here = tmp_path / "here"
    here.mkdir()
    r = run_cli("simulate", "--maneuver", "hold", "--duration", "0.01", "--out", ".", cwd=here)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "--out .: is the current folder or holds it" in r.stderr
    assert list(here.iterdir()) == []


def test_fast_beside_a_simulator_config_is_refused(tmp_path, capsys):
    run = tmp_path / "run.yaml"
    run.write_text("maneuver: hold\nduration_s: 0.01\nsimulator_config: {integration_scheme: radau3, "
                   "max_step_size: 1.0e-3, use_error_control: false}\n")
    out = tmp_path / "o"
    assert main(["simulate", "--config", str(run), "--fast", "--out", str(out)]) == 2
    assert "mode fast (--fast) chooses the integrator step itself and would be ignored beside simulator_config" \
        in capsys.readouterr().err
    assert not out.exists()
