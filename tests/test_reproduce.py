"""antenna-drake reproduce: writes every file, refuses a non-empty folder, never loses old results."""

import json

import pytest

from antenna_drake import reproduce
from antenna_drake.io import OutputExistsError


def test_kinematics_study_writes_tables_figures_report(tmp_path):
    out = tmp_path / "res"
    summary = reproduce.run(reproduce.ReproduceOptions(out=out, short=True, only=("kinematics",)))
    files = {p.name for p in out.iterdir()}
    assert {"report.md", "summary.json", "fig05_motion_forms.png", "kinematics_leg_lengths.csv",
            "kinematics_leg_lengths.md"} <= files
    assert set(summary["files"]) == files
    s = json.loads((out / "summary.json").read_text())
    assert s["studies"]["kinematics"]["reachable_roll_deg"][1] >= 20
    assert "versions" in s["metadata"] and s["metadata"]["versions"]["drake"]
    report = (out / "report.md").read_text()
    assert "fig05_motion_forms.png" in report and "assumed" in report


def test_refuses_non_empty_folder_without_force(tmp_path):
    out = tmp_path / "res"
    out.mkdir()
    (out / "mine.txt").write_text("precious")
    with pytest.raises(OutputExistsError, match="--force"):
        reproduce.run(reproduce.ReproduceOptions(out=out, short=True, only=("kinematics",)))
    assert (out / "mine.txt").read_text() == "precious"
    assert [p.name for p in tmp_path.iterdir()] == ["res"]  # no temporary folder left behind


def test_failed_run_leaves_previous_results_intact(tmp_path, monkeypatch):
    out = tmp_path / "res"
    reproduce.run(reproduce.ReproduceOptions(out=out, short=True, only=("kinematics",)))
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def boom(opt):
        raise RuntimeError("study failed")

    monkeypatch.setitem(reproduce.STUDIES, "boom", boom)
    with pytest.raises(RuntimeError, match="study failed"):
        reproduce.run(reproduce.ReproduceOptions(out=out, force=True, short=True, only=("kinematics", "boom")))
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]
