"""antenna-drake reproduce: writes every file, refuses a non-empty folder, never loses old results."""

import json

import pytest

from antenna_drake.outputs.errors import OutputExistsError
from antenna_drake.paper import reproduce


@pytest.mark.slow
def test_kinematics_study_writes_tables_figures_report(tmp_path):
    out = tmp_path / "res"
    summary = reproduce.run(reproduce.ReproduceOptions(out=out, short=True, only=("kinematics",)))
    from antenna_drake import outputs as io

    files = {p.name for p in out.iterdir() if p.name != io.MARKER}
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_full_reproduce_short_writes_every_artifact(tmp_path):
    """Every study runs; the tables and figures of Tables 2-4, the tracking error, Figs. 5 and 7-12 exist."""
    out = tmp_path / "all"
    summary = reproduce.run(reproduce.ReproduceOptions(out=out, short=True))
    files = {p.name for p in out.iterdir()}
    expected = {
        "report.md", "summary.json",
        "fig05_motion_forms.png", "fig07_08_actuator_forces.png", "fig09_harmonic_initial.png",
        "fig10_harmonic_roll20.png", "fig12_tracking_error.png", "mode_shapes_initial.png", "mode_shapes_roll20.png",
        "table2_bands.png", "table3_bands.png", "control_loop_bode.png", "control_disturbance_response.png",
        "pointing_budget.png", "operating_envelope.png",
    }
    for t in ("table2_actuator_forces", "table3_natural_frequencies", "table4_harmonic_response", "tracking_error",
              "calibration_fit", "hypotheses", "identifiability", "table2_bands", "table3_bands", "table4_bands",
              "workspace_bands", "control_margins", "pointing_budget", "operating_envelope", "envelope_validation"):
        expected |= {f"{t}.csv", f"{t}.md"}
    assert expected <= files
    report = (out / "report.md").read_text()
    for f in files - {"report.md", "summary.json"}:
        if f.endswith(".png") or f.endswith(".md"):
            assert f in report, f
    # The calibrated row matches within 1 %; the reported differences are computed from the two values.
    import csv

    rows = list(csv.reader((out / "table3_natural_frequencies.csv").open()))
    ours = [float(x) for x in rows[1][3:8]]
    paper = [float(x) for x in rows[2][3:8]]
    diff = [float(x) for x in rows[3][3:8]]
    for o, p, d in zip(ours, paper, diff):
        assert abs(o - p) / p < 0.01
        assert d == pytest.approx(100 * (o - p) / p, rel=1e-9)
    assert summary["studies"]["control"]["max_tracking_error_deg"]
    assert summary["studies"]["control"]["budget"]["paper_calibrated"]["measured_max_deg"] > 0
    # The paper's unstated assumptions are tested openly; the first reading's explanation of the no-load rows is gone.
    assert "## What the paper's numbers tell us" in report and "swing profile or preload" not in report
    assert {"H0", "H1", "H2", "H3", "H4"} <= set(summary["studies"]["hypotheses"])
    # Every band table says, for each entry with a paper value, whether it lies inside the band it reports.
    rows = list(csv.DictReader((out / "table3_bands.csv").open()))
    for r in rows:
        if r["paper"] and r["lin. 2.5 %"]:
            inside = float(r["lin. 2.5 %"]) - 5e-4 <= float(r["paper"]) <= float(r["lin. 97.5 %"]) + 5e-4
            assert r["paper in lin. 95 %"] == str(inside), r["entry"]
    counts = summary["studies"]["uncertainty"]["inside_95"]
    assert counts["table3"]["with_paper_value"] == 10 and counts["table2"]["with_paper_value"] == 28
