"""Fault injection: SIGKILL, SIGTERM and SIGINT at seeded random moments (start-up included), then reruns.

``simulate`` and ``reproduce --short --only kinematics`` run as processes on an ``--out`` that already holds
an earlier result. Each run is sent one signal (SIGKILL, SIGTERM, SIGINT in turn) after a delay drawn from
[0, 1.1 x the uninterrupted wall time] (the first of each kind from [0, 0.7 x]). SIGKILL and SIGTERM count
from the start of the process; SIGINT from the moment ``main()`` has installed its handlers (seen in
``/proc/PID/status``), since before that the interpreter has run no antenna-drake code yet (about the first
40 ms on an idle machine, longer under load) and Python answers a SIGINT there with a traceback of its own
(SIGTERM and SIGKILL then end the process silently, which this test accepts). The pydrake import and every
other start-up step come after. After every run:

* the exit status is the signal's (128 + N from antenna-drake's handler, -N for death by the signal itself)
  or 0 (the run had finished), never 1, and stderr holds no traceback and at most one line besides notes;
* ``--out`` holds a complete result equal to the uninterrupted run's (the earlier result, or the new one when
  the run finished or the signal came after the folder was in place); partial results appear only as a
  ``.incomplete`` sibling marked INCOMPLETE.

A last uninterrupted rerun must clean every leftover of the killed runs (staging folders, lock files) and
give the uninterrupted result again.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from antenna_drake.outputs.folders import MARKER

CLI = [sys.executable, "-m", "antenna_drake.cli"]
SIGNALS = (signal.SIGKILL, signal.SIGTERM, signal.SIGINT)

SIMULATE = ["simulate", "--duration", "0.04", "--no-plots", "--scenario", "paper_calibrated"]
REPRODUCE = ["reproduce", "--short", "--only", "kinematics"]


def _handlers_installed(pid: int) -> bool:
    """True once the process catches SIGTERM (antenna-drake's main() installs that handler first)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True  # the process has ended
    caught = int(next(ln.split()[1] for ln in status.splitlines() if ln.startswith("SigCgt:")), 16)
    return bool(caught >> (signal.SIGTERM - 1) & 1)


def _run(argv, out, delay=None, sig=None):
    t0 = time.monotonic()
    p = subprocess.Popen([*CLI, *argv, "--out", str(out), "--force"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        if delay is not None:
            while sig == signal.SIGINT and not _handlers_installed(p.pid) and time.monotonic() - t0 < 60:
                time.sleep(0.002)
            time.sleep(delay)
            if p.poll() is None:
                p.send_signal(sig)
        stdout, stderr = p.communicate(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    return p.returncode, stdout, stderr, time.monotonic() - t0


def _simulate_result(d: Path) -> dict:
    logs = np.load(d / "closed_loop.npz")
    return {"csv": (d / "closed_loop.csv").read_bytes(), **{k: logs[k] for k in logs.files}}


def _reproduce_result(d: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.suffix in (".csv", ".md", ".png")}


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) if isinstance(a[k], np.ndarray) else a[k] == b[k]
                                        for k in a)


def _check_incomplete(parent: Path, name: str) -> None:
    for p in sorted(parent.glob(f"{name}.incomplete*")):
        assert "INCOMPLETE" in (p / "INCOMPLETE.txt").read_text()
        assert (p / "closed_loop.csv").read_text().startswith("# INCOMPLETE: interrupted")
        for f in p.iterdir():
            f.unlink()
        p.rmdir()


@pytest.mark.parametrize("argv, result, kills", [(SIMULATE, _simulate_result, 8), (REPRODUCE, _reproduce_result, 6)],
                         ids=["simulate", "reproduce"])
@pytest.mark.slow
def test_signals_at_random_moments_never_lose_or_corrupt_results(tmp_path, argv, result, kills):
    rng = np.random.default_rng(16)
    ref = tmp_path / "ref"
    rc, _, err, wall = _run(argv, ref)
    assert rc == 0, err
    expected = result(ref)
    out = tmp_path / "work" / "out"
    assert _run(argv, out)[0] == 0
    seen = set()
    for k in range(kills):
        sig = SIGNALS[k % len(SIGNALS)]
        hi = (0.7 if k < len(SIGNALS) else 1.1) * wall  # the first of each kind surely before the end
        delay = float(rng.uniform(0.0, hi))
        rc, stdout, stderr, _ = _run(argv, out, delay, sig)
        what = f"{sig.name} after {delay:.3f} s: exit {rc}, stderr {stderr!r}"
        assert rc in (0, 128 + sig, -sig) and not (sig == signal.SIGKILL and rc > 0), what
        assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, what
        lines = [ln for ln in stderr.splitlines() if not ln.startswith(("antenna-drake: note:", "[1/1] kinematics"))]
        if rc == 128 + sig:
            assert len(lines) == 1 and "interrupted" in lines[0] and sig.name in lines[0], what
        if rc == -sig:
            assert sig != signal.SIGINT and lines == [], what  # SIGKILL, or SIGTERM before main() ran
        if rc == 0:
            assert lines == [], what
        assert _same(result(out), expected), what  # the earlier result or the new one: complete and equal
        assert (out / MARKER).is_file()
        _check_incomplete(out.parent, out.name)
        seen.add("finished" if rc == 0 else "handled" if rc > 0 else "killed")
    rc, _, err, _ = _run(argv, out)  # an uninterrupted rerun cleans every leftover
    assert rc == 0 and "Traceback" not in err
    assert sorted(os.listdir(out.parent)) == ["out"]
    assert _same(result(out), expected)
    assert {"handled", "killed"} <= seen  # the seeded moments reached both kinds of ending


# ----------------------------------------------------------------------
# Deterministic moments: a SIGTERM delivered inside chosen steps of an in-process simulate
# ----------------------------------------------------------------------
def _signal_inside(monkeypatch, module, name):
    import importlib

    mod = importlib.import_module(module)
    original = getattr(mod, name)

    def wrapped(*a, **k):
        os.kill(os.getpid(), signal.SIGTERM)  # delivered at once: the step runs with a pending interruption
        return original(*a, **k)

    monkeypatch.setattr(mod, name, wrapped)


@pytest.mark.parametrize("module, name, replaced", [
    ("antenna_drake.control.resolved", "load_scenario", False),  # while the run is resolved
    ("antenna_drake.cli.simulate", "stop_on_signals", False),  # after the lock, before the handler of the run
    ("antenna_drake.cli.simulate", "write_results", False),  # while the results are written
    ("antenna_drake.outputs.folders", "_replace_dir", True),  # while the folder is put in place: held till done
])
def test_sigterm_inside_each_step_is_one_line_and_exit_143(tmp_path, capsys, monkeypatch, module, name, replaced):
    from antenna_drake.cli import main

    out = tmp_path / "run"
    argv = ["simulate", "--out", str(out), "--duration", "0.01", "--no-plots", "--force"]
    assert main(argv) == 0
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    _signal_inside(monkeypatch, module, name)
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 128 + signal.SIGTERM and err.count("\n") == 1 and "SIGTERM" in err and "Traceback" not in err, err
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    if replaced:
        assert "written to" in err and after["closed_loop.csv"] == before["closed_loop.csv"] and after != before
    else:
        assert after == before  # not even the marker changed
    assert sorted(os.listdir(tmp_path)) == ["run"]
