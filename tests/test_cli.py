"""Command-line conventions: --json prints one object, usage errors exit 2 without traceback."""

import json
import subprocess
import sys

import numpy as np
import pytest

from antenna_drake.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "antenna_drake.cli", *args], capture_output=True, text=True)


def test_info_json_keys_and_values(capsys):
    assert main(["info", "--json"]) == 0
    out = capsys.readouterr().out
    d = json.loads(out)  # exactly one JSON object
    assert d["num_velocities"] == 24 and d["num_actuators"] == 6
    assert len(d["home_leg_lengths_m"]) == 6
    assert d["sdf_path"].endswith("antenna_6ups.sdf")
    from antenna_drake import kinematics as kin
    from antenna_drake.config.scenario import load_scenario

    g = load_scenario("paper_k1").geometry()
    np.testing.assert_allclose(d["home_leg_lengths_m"], kin.leg_lengths(g, g.home_pose), rtol=1e-14)
    assert d["reachable_roll_deg"][0] <= -20 and d["reachable_roll_deg"][1] >= 20


def test_info_text_and_scenario_path(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("name: custom\nbase_scenario: paper_k1\nhome_height_m: 1.3\nmodel: {sdf_url: ''}\n")
    assert main(["info", "--scenario", str(f)]) == 0
    out = capsys.readouterr().out
    assert "custom" in out and "generated from the scenario" in out


@pytest.mark.parametrize("args,message", [
    (["info", "--scenario", "no_such"], "neither a shipped scenario"),
    (["info", "--bogus"], "unrecognized arguments"),
    (["nocommand"], "invalid choice"),
])
@pytest.mark.slow
def test_usage_errors_exit_2_without_traceback(args, message):
    r = run_cli(*args)
    assert r.returncode == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr
    assert r.stdout == ""


@pytest.mark.slow
def test_bad_scenario_file_exit_2(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("base_scenario: paper_k1\nplatform: {mass_kg: -3}\n")
    r = run_cli("info", "--scenario", str(f), "--json")
    assert r.returncode == 2 and "platform.mass_kg = -3 kg must be > 0" in r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_standalone_scenario_file_must_give_every_mechanism_field(tmp_path):
    f = tmp_path / "strut.yaml"
    f.write_text("name: strut\nplatform: {mass_kg: 0.1, inertia_kg_m2: [1e-4, 1e-4, 1e-4, 0, 0, 0]}\n")
    r = run_cli("info", "--scenario", str(f), "--json")
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stdout == ""
    for name in ("layout", "home_height_m", "lower_link", "upper_link", "legs"):
        assert name in r.stderr
    assert "base_scenario" in r.stderr


@pytest.mark.slow
def test_export_sdf_force_replaces_only_its_own_model(tmp_path):
    from antenna_drake.cli.export_sdf import SDF_MARKER
    from antenna_drake.config.scenario import load_scenario
    from antenna_drake.sdf_model import default_sdf_path, generate_sdf

    assert generate_sdf(load_scenario("paper_k2")).startswith(SDF_MARKER)  # how --force recognises its files
    out = tmp_path / "m.sdf"
    out.write_text("keep me")
    r = run_cli("export-sdf", "--out", str(out))
    assert r.returncode == 2 and "--force" in r.stderr
    r = run_cli("export-sdf", "--out", str(out), "--force")
    assert r.returncode == 2 and "was not written by this command" in r.stderr and r.stderr.count("\n") == 1
    assert out.read_text() == "keep me"
    out.unlink()
    r = run_cli("export-sdf", "--out", str(out), "--scenario", "paper_k2", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["sdf_path"] == str(out)
    r = run_cli("export-sdf", "--out", str(out), "--force", "--json")  # its own earlier model: replaced
    assert r.returncode == 0 and json.loads(r.stdout)["sdf_path"] == str(out)
    assert out.read_text() == default_sdf_path().read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.sdf"]  # no lock or temporary file left
