"""Progress on stderr: a bar with counts, rate and time left on a terminal, silent on a pipe or with --json."""

import io
import os
import pty
import select
import subprocess
import sys
import time

import pytest

from antenna_drake import progress as pg
from antenna_drake.cli import make_parser


class _Terminal(io.StringIO):
    def isatty(self):
        return True


class _Clock:
    """A settable time.perf_counter for the progress module."""

    def __init__(self, monkeypatch):
        self.t = 0.0
        monkeypatch.setattr(pg.time, "perf_counter", lambda: self.t)


def test_bar_on_a_terminal_has_count_rate_and_time_left(monkeypatch):
    clock = _Clock(monkeypatch)
    term = _Terminal()
    with pg.progress(10, "predict table3", None, stream=term, unit="draws") as p:
        clock.t = 2.0
        p.update(4)   # 4 draws in 2 s: 2 draws/s, 6 left -> 3 s
        assert "4/10 draws" in p.line() and "2 draws/s" in p.line() and "ETA 3.0 s" in p.line()
        clock.t = 4.0
        p.update(6)
    text = term.getvalue()
    assert text.count("\r") >= 2 and text.endswith("\n")  # redrawn in place, the line ended at the close
    assert "predict table3 [" in text and "10/10 draws" in text
    assert "ETA" not in text.rsplit("\r", 1)[-1]  # finished: no time left shown


def test_automatic_progress_is_silent_on_a_pipe_and_forced_progress_writes_lines():
    pipe = io.StringIO()
    with pg.progress(3, "x", None, stream=pipe) as p:
        p.update(3)
    assert pipe.getvalue() == ""
    forced = io.StringIO()
    with pg.progress(3, "x", True, stream=forced, line_interval_s=0.0) as p:
        p.update(1)
        p.update(2)
    lines = forced.getvalue().splitlines()
    assert "\r" not in forced.getvalue() and lines[0].startswith("x [") and lines[-1].startswith("x [")
    assert "3/3" in lines[-1] and len(lines) == 3  # the start, one per update, no repeated final line
    off = _Terminal()
    with pg.progress(3, "x", False, stream=off) as p:
        p.update(3)
    assert off.getvalue() == ""


def test_notes_are_shown_when_the_bar_is_off_and_do_not_break_a_bar():
    off = io.StringIO()
    p = pg.Progress(5, "sweep", enabled=False, stream=off)
    p.note("sweep: resuming")
    assert off.getvalue() == "sweep: resuming\n"
    term = _Terminal()
    with pg.progress(5, "sweep", None, stream=term) as p:
        p.update(1)
        p.note("a worker was lost")
        p.update(4)
    text = term.getvalue()
    assert "\r\x1b[Ka worker was lost\n" in text  # the bar cleared before the note, redrawn after it


def test_no_stderr_at_all_is_no_error(monkeypatch):
    monkeypatch.setattr(pg.sys, "stderr", None)  # a process started with 2>&-
    with pg.progress(2, "x", True) as p:
        p.update(2)
        p.note("a note nobody can read")
    assert not p.enabled


def test_stages_move_by_weight_and_name_the_running_stage(monkeypatch):
    clock = _Clock(monkeypatch)
    term = _Terminal()
    with pg.stages(["model", "analysis"], "loop", None, stream=term, weights=(1, 3)) as st:
        with st.stage("model"):
            clock.t = 1.0
        assert st.bar.done == pytest.approx(1.0)
        with st.stage("analysis", total=6) as s:
            s.update(3)
            assert st.bar.done == pytest.approx(1.0 + 1.5)  # half of the analysis' weight
            assert "stage 2/2 analysis 3/6" in st.bar.line()
    assert st.bar.done == pytest.approx(4.0)
    assert "stage 1/2 model done in" in term.getvalue()
    with pytest.raises(ValueError, match="unknown stage"):
        with st.stage("nope"):
            pass
    with pytest.raises(ValueError, match="weight"):
        pg.stages(["a"], "x", weights=(1, 2))


def test_simulated_time_line_has_speed_and_time_left(monkeypatch):
    clock = _Clock(monkeypatch)
    out = io.StringIO()
    p = pg.SimulatedTimeProgress(None, enabled=True, stream=out)
    clock.t = 10.0
    p.update_time(0.0, 2.0)   # the clock starts at the first call (model building is not simulation)
    clock.t = 12.0
    p.update_time(0.5, 2.0)   # 0.5 s simulated in 2 s: 0.25x real time, 1.5 s left -> 6 s
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("simulate: t = 0.000 s of 2.000 s")
    assert lines[1].startswith("simulate: t = 0.500 s of 2.000 s") and "0.25x real time" in lines[1]
    assert "ETA 6.0 s" in lines[1]


def test_every_command_takes_progress_and_no_progress():
    parser = make_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert len(sub.choices) >= 12
    for name, p in sub.choices.items():
        assert {"--progress", "--no-progress"} <= set(p._option_string_actions), name
        assert p._option_string_actions["--no-progress"].dest == "progress", name


@pytest.mark.parametrize("argv,expected", [([], None), (["--json"], False), (["--no-progress"], False),
                                           (["--progress"], True), (["--json", "--progress"], True)])
def test_progress_setting_from_the_options(argv, expected):
    args = make_parser().parse_args(["info", *argv])
    assert pg.progress_enabled(args) is expected


CLI = [sys.executable, "-m", "antenna_drake.cli"]
SWEEP = ["sweep", "--grid", "roll_deg=0:10:6", "--chunk-size", "2", "--metrics", "static_forces"]


def _run_with_stderr_on_a_terminal(argv, timeout_s=120):
    """(exit status, stdout, what reached stderr) with stderr on a pseudo-terminal and stdout on a pipe."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL)
    os.close(slave)
    got = b""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # the child closed its end
                break
            if not chunk:
                break
            got += chunk
        elif proc.poll() is not None:
            break
    os.close(master)
    out = proc.communicate(timeout=30)[0]
    return proc.returncode, out.decode(), got.decode(errors="replace")


@pytest.mark.slow
def test_sweep_bar_on_a_terminal_silent_on_a_pipe_and_with_json(tmp_path, capsys):
    code, out, err = _run_with_stderr_on_a_terminal([*CLI, *SWEEP, "--out", str(tmp_path / "a.csv")])
    assert code == 0, err
    assert "\r" in err and "sweep [" in err and "6/6 samples" in err and "samples/s" in err
    assert "sweep [" not in out  # never on stdout
    code, out, err = _run_with_stderr_on_a_terminal([*CLI, *SWEEP, "--out", str(tmp_path / "b.csv"), "--json"])
    assert code == 0 and err == "" and out.startswith("{")
    code, out, err = _run_with_stderr_on_a_terminal([*CLI, *SWEEP, "--out", str(tmp_path / "c.csv"),
                                                     "--no-progress"])
    assert code == 0 and err == ""
    from antenna_drake.cli import main

    assert main([*SWEEP, "--out", str(tmp_path / "d.csv")]) == 0
    assert capsys.readouterr().err == ""  # stderr not a terminal: nothing
    assert main([*SWEEP, "--out", str(tmp_path / "e.csv"), "--progress"]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err and "6/6 samples" in err.splitlines()[-1]  # forced: plain lines


def test_info_accepts_no_progress(capsys):
    from antenna_drake.cli import main

    assert main(["info", "--no-progress", "--json"]) == 0
    assert capsys.readouterr().out.startswith("{")


@pytest.mark.slow
def test_predict_counts_its_evaluations_on_a_terminal():
    code, out, err = _run_with_stderr_on_a_terminal([*CLI, "predict", "--study", "table3", "--method", "montecarlo",
                                                     "--samples", "4"])
    assert code == 0, err
    # the nominal + 4 draws, each draw evaluated twice (refitted calibration, then the study)
    assert "predict table3 [" in err and "/9 evaluations" in err and "evaluations/s" in err
    assert "predict table3 [" not in out
