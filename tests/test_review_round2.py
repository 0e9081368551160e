"""Regressions found by the second outside review (hostile use of the command line)."""

import csv
import subprocess
import sys

from antenna_drake.cli import main


def run_cli(*args, cwd=None, **kw):
    return subprocess.run([sys.executable, "-m", "antenna_drake.cli", *args], capture_output=True, text=True,
                          cwd=cwd, **kw)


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


def test_linearize_controller_without_closed_loop_is_refused(tmp_path):
    out = tmp_path / "m.npz"
    r = run_cli("linearize", "--controller", "pd_legs", "--out", str(out))
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "--controller pd_legs applies to --closed-loop only" in r.stderr
    assert not out.exists()
