"""antenna-drake track: bad input exits 2 naming the field before any work; a pass outside the workspace is an answer."""

import json

import pytest

from antenna_drake.cli import main
from antenna_drake.orbits.tle import load_tle_file

ISS = load_tle_file("iss")[0]
HIGH_PASS = ["--tle", "iss", "--site", "35.0,139.0,200", "--start", "2023-09-05T20:40:00Z"]


def _run(capsys, *argv):
    try:
        code = main(["track", *argv])
    except SystemExit as e:
        code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("argv,match", [
    (["--site", "95,0,0"], "--site: site latitude = 95.0 is outside the allowed range [-90, 90] deg"),
    (["--site", "35,139"], "--site '35,139' must be LAT,LON,HEIGHT_M"),
    (["--site", "35,139,-9000"], "height = -9000.0 is outside the allowed range [-500, 10000] m"),
    (["--start", "2023-13-05T00:00:00Z"], "--start '2023-13-05T00:00:00Z' is not an ISO 8601 time"),
    (["--start", "2023-09-05T00:00:00"], "has no time zone"),
    (["--start", "2023-12-25T00:00:00Z"], "beyond the limit of 60 days for a near-earth orbit"),
    (["--duration-s", "0"], "--duration-s"),
    (["--base-tilt-deg", "95"], "--base-tilt-deg"),
])
def test_bad_input_exits_2_naming_the_field(capsys, tmp_path, argv, match):
    base = {"--tle": "iss", "--site": "35.0,139.0,200", "--start": "2023-09-05T20:40:00Z"}
    args = []
    for k, v in base.items():
        if k not in argv:
            args += [k, v]
    code, out, err = _run(capsys, *args, *argv, "--out", str(tmp_path / "o"))
    assert code == 2
    assert match in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_malformed_tle_names_line_and_column(capsys, tmp_path):
    f = tmp_path / "bad.tle"
    line2 = ISS.line2[:68] + str((int(ISS.line2[68]) + 3) % 10)
    f.write_text(f"ISS\n{ISS.line1}\n{line2}\n")
    code, _, err = _run(capsys, "--tle", str(f), *HIGH_PASS[2:], "--out", str(tmp_path / "o"))
    assert code == 2 and f"{f} line 3, column 69: checksum" in err


def test_old_element_set_is_used_with_a_warning_that_says_how_old(capsys, tmp_path):
    code, out, err = _run(capsys, "--tle", "iss", "--site", "0,0,0", "--start", "2023-09-25T00:00:00Z",
                          "--duration-s", "60", "--out", str(tmp_path / "o"), "--json")
    assert code == 0
    assert "warning: the element set of ISS (ZARYA) is 20.1 days from --start (more than 14 days)" in err
    d = json.loads(out)
    assert d["tle_epoch_status"] == "old" and d["tle_epoch_age_days"] == pytest.approx(20.13, abs=0.01)


def test_a_pass_that_never_enters_the_workspace_is_a_clear_answer(capsys, tmp_path):
    # a low pass (max elevation below 70 deg) never comes within 20 deg of a level base's axis
    code, out, err = _run(capsys, "--tle", "iss", "--site", "48.2,16.4,200", "--start", "2023-09-05T05:00:00Z",
                          "--out", str(tmp_path / "o"), "--json")
    assert code == 0, err
    d = json.loads(out)
    (p,) = d["passes"]
    assert p["max_elevation_deg"] < 65.0
    assert p["enters_workspace"] is False and p["trackable_fraction"] == 0.0 and p["tracked_start_utc"] is None
    assert d["any_pass_trackable"] is False and d["max_boresight_error_deg"] is None
    assert d["meets_requirement"] is None and "no pass enters the workspace" in d["note"]
    assert (tmp_path / "o" / "track.json").exists()


def test_tilting_the_base_towards_the_pass_makes_it_trackable(capsys, tmp_path):
    code, out, _ = _run(capsys, "--tle", "iss", "--site", "48.2,16.4,200", "--start", "2023-09-05T05:00:00Z",
                        "--out", str(tmp_path / "level"), "--json")
    level = json.loads(out)["passes"][0]
    az = 0.0  # aim the base at the culmination: find its azimuth from the pass CSV of the level run
    import numpy as np

    rows = np.genfromtxt(tmp_path / "level" / "pass_1.csv", delimiter=",", names=True)
    k = int(np.argmax(rows["elevation_deg"]))
    az, el = rows["azimuth_deg"][k], rows["elevation_deg"][k]
    code, out, _ = _run(capsys, "--tle", "iss", "--site", "48.2,16.4,200", "--start", "2023-09-05T05:00:00Z",
                        "--base-tilt-deg", f"{90 - el:.3f}", "--base-tilt-azimuth-deg", f"{az:.3f}",
                        "--max-flown-s", "0.2", "--model", "full", "--scenario", "paper_calibrated",
                        "--out", str(tmp_path / "tilted"), "--json")
    d = json.loads(out)
    p = d["passes"][0]
    assert code == 0 and level["enters_workspace"] is False and p["enters_workspace"] is True
    assert 0.02 < p["trackable_fraction"] < 1.0
    # on the tilted base the pass culminates at the base axis: the pedestal on that base meets the keyhole
    assert p["pedestal_peak_azimuth_rate_deg_s"] > 5 * level["pedestal_peak_azimuth_rate_deg_s"]
    for key in ("beamwidth_deg", "pointing_requirement_deg", "max_boresight_error_deg", "max_leg_speed_m_s",
                "max_actuator_force_n", "meets_requirement", "azel_peak_azimuth_rate_deg_s"):
        assert key in d
    assert d["pointing_requirement_deg"] == 0.05 and d["beamwidth_deg"] is None
    assert d["max_boresight_error_deg"] > 0 and d["max_actuator_force_n"] > 0


def test_frequency_sets_the_requirement_from_the_beamwidth(capsys, tmp_path):
    code, out, _ = _run(capsys, *HIGH_PASS, "--frequency-ghz", "12", "--set", "antenna.dish_diameter_m=1.8",
                        "--duration-s", "20", "--out", str(tmp_path / "o"), "--json")
    d = json.loads(out)
    bw = 70.0 * 299_792_458.0 / 12e9 / 1.8
    assert code == 0 and d["beamwidth_deg"] == pytest.approx(bw) and d["pointing_requirement_deg"] == pytest.approx(0.1 * bw)
    assert d["passes"] == [] and "no pass above the horizon" in d["note"]


def test_a_flown_pass_is_a_run_folder_that_sizing_reads(capsys, tmp_path):
    """The first flown pass is written as closed_loop.npz + metadata.json: size --run-dir finds the same peaks."""
    from antenna_drake.sizing import load_run_folder

    out = tmp_path / "o"
    code, stdout, err = _run(capsys, *HIGH_PASS, "--max-flown-s", "0.2", "--scenario", "paper_calibrated",
                             "--model", "linear", "--out", str(out), "--json")
    assert code == 0, err
    d = json.loads(stdout)
    r = load_run_folder(out)
    legs = r.legs()
    assert len(legs) == 6
    assert max(row["peak_force_n"] for row in legs) == pytest.approx(d["max_actuator_force_n"], rel=1e-9)
    assert max(row["peak_speed_m_s"] for row in legs) == pytest.approx(d["max_leg_speed_m_s"], rel=1e-9)
    assert d["model"] == "linear" and d["passes"][0]["flown"]["model"] == "linear"
