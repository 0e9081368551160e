"""antenna-drake predict: JSON keys, the paper's values and whether they are inside, one-line usage errors."""

import json
import subprocess
import sys

import pytest

import antenna_drake.cli as cli

# Registers the command the way antenna_drake/cli/__init__.py lists its commands (the lead adds "predict" there).
REGISTER = "import antenna_drake.cli as c\nif 'predict' not in c.COMMAND_MODULES: c.COMMAND_MODULES.append('predict')\n"


@pytest.fixture
def main(monkeypatch):
    if "predict" not in cli.COMMAND_MODULES:
        monkeypatch.setattr(cli, "COMMAND_MODULES", [*cli.COMMAND_MODULES, "predict"])
    return cli.main


@pytest.mark.slow
def test_predict_json_keys(main, capsys):
    assert main(["predict", "--study", "table2", "--method", "linearized", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["study"] == "table2" and d["scenario"] == "paper_calibrated" and d["method"] == "linearized"
    assert len(d["entries"]) == 28
    for e in d["entries"]:
        assert {"name", "mean", "std", "p2_5", "p97_5", "paper", "inside_95"} <= set(e)
        assert e["p2_5"] <= e["mean"] <= e["p97_5"] and e["std"] > 0
        r = e["paper_rounding"]
        assert r == 0.05  # Table 2 prints 0.1 N
        assert e["inside_95"] == (e["p2_5"] - r <= e["paper"] <= e["p97_5"] + r)
    # Sensitivities: per entry, ranked by the share of the variance, shares summing to one.
    shares = [c["variance_share"] for c in d["sensitivities"]["table2.roll.10t.max"]]
    assert shares == sorted(shares, key=abs, reverse=True) and sum(shares) == pytest.approx(1.0, abs=1e-9)
    assert {r["kind"] for r in d["ranking"]} == {"assumed", "calibrated", "study"}


@pytest.mark.slow
def test_predict_montecarlo_on_workers(main, capsys):
    assert main(["predict", "--study", "workspace", "--samples", "12", "--seed", "4", "--workers", "2",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["samples"] == 12 and d["num_ok"] + sum(d["failures"].values()) == 12 and d["engine"] == "sweep"
    e = d["entries"][0]
    assert e["paper"] is None and e["inside_95"] is None and "linearized" in e
    assert main(["predict", "--study", "workspace", "--samples", "12", "--seed", "4"]) == 0
    assert "workspace.roll_min_deg" in capsys.readouterr().out


@pytest.mark.parametrize("args,message", [
    (["--study", "table5"], "argument --study: invalid choice: 'table5'"),
    (["--study", "table2", "--samples", "1"], "--samples = 1 is outside the allowed range [2, 100000]"),
    (["--study", "table2", "--workers", "0"], "--workers = 0 is outside the allowed range [1, 256]"),
    (["--study", "table2", "--frequency-uncertainty", "1.5"], "--frequency-uncertainty = 1.5 is outside"),
    (["--study", "table2", "--covariance", "/no/such.yaml"], "covariance file /no/such.yaml"),
    (["--study", "table2", "--set", "legs.stifness_n_per_m=3e7"], "did you mean 'legs.stiffness_n_per_m'"),
    (["--study", "table2", "--uncertainty", "{bad}"], "unknown quantity 'base_radius'; did you mean 'base_radius_m'"),
])
@pytest.mark.slow
def test_predict_usage_errors_exit_2_with_one_line(args, message, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("quantities: [{parameter: base_radius, lower: 1, upper: 2, source: test}]\n")
    args = [str(bad) if a == "{bad}" else a for a in args]
    code = REGISTER + "import sys\nsys.exit(c.main(sys.argv[1:]))\n"
    r = subprocess.run([sys.executable, "-c", code, "predict", *args], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1
