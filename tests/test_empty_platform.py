"""The closed-loop commands say so when the platform they analyse carries no payload (the default paper_k1)."""

import json

import pytest

from antenna_drake.cli import main
from antenna_drake.cli.common import empty_platform_note
from antenna_drake.config.scenario import load_scenario


@pytest.mark.parametrize("name,empty", [("paper_k1", True), ("paper_calibrated", False), ("paper_10t", False)])
def test_note_only_for_an_empty_platform(name, empty):
    note = empty_platform_note("simulate", load_scenario(name))
    assert (note is not None) == empty
    if empty:
        assert note.startswith("NOTE:") and "no payload" in note and "paper_calibrated" in note


@pytest.mark.slow
def test_linearize_closed_loop_of_the_default_scenario_says_the_platform_is_empty(tmp_path, capsys):
    assert main(["linearize", "--closed-loop", "--out", str(tmp_path / "a.json")]) == 0
    text = capsys.readouterr().out.rstrip("\n").splitlines()
    assert text[-1].startswith("NOTE: scenario paper_k1 carries no payload")
    assert main(["linearize", "--closed-loop", "--scenario", "paper_calibrated", "--json",
                 "--out", str(tmp_path / "b.json")]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["empty_platform"] is False and d["payload_kg"] == pytest.approx(
        load_scenario("paper_calibrated").payload.mass_kg)
    # the open-loop plant is no closed-loop analysis: no note
    assert main(["linearize", "--actuators", "locked", "--out", str(tmp_path / "c.json")]) == 0
    assert "NOTE" not in capsys.readouterr().out
