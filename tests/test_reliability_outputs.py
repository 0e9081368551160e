"""Ownership of every command's outputs, one lock per --out, checks before work, one-line errors, strict JSON.

Each test runs the real command (in-process through ``antenna_drake.cli.main`` where it can, else as a
process) and makes the expensive step fail loudly where the refusal must come first, so a check that
moved after the work would fail here.
"""

import errno
import json
import os
import re
import signal
import stat
import subprocess
import sys

import pytest

from antenna_drake import outputs as io
from antenna_drake.cli import main

CLI = [sys.executable, "-m", "antenna_drake.cli"]


def _strict_loads(text):
    def reject(token):
        raise AssertionError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=reject)


def _run(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse
        code = e.code
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err
    return code, cap.out, cap.err


def _tree(d):
    return {str(p.relative_to(d)): (p.read_bytes() if p.is_file() and not p.is_symlink() else None)
            for p in sorted(d.rglob("*"))}


@pytest.fixture
def no_work(monkeypatch):
    """Every expensive step raises: a command that refuses its output first never reaches one."""
    import antenna_drake.analysis.modal as modal
    import antenna_drake.control.simulate as sim
    import antenna_drake.sdf_model as sdf

    def boom(*a, **k):
        raise AssertionError("the command did work before refusing its output")

    monkeypatch.setattr(sim, "simulate_closed_loop", boom)
    monkeypatch.setattr(modal.ModalAnalyser, "analyse", boom)
    monkeypatch.setattr(sdf, "generate_sdf", boom)


FILE_COMMANDS = {
    "modal": (["modal", "--method", "rigid_loop"], ".csv"),
    "frf": (["frf", "--direction", "x", "--method", "rigid_loop", "--num-frequencies", "5"], ".csv"),
    "loop": (["loop", "--num-frequencies", "4"], ".csv"),
    "export-sdf": (["export-sdf"], ".sdf"),
}


# ----------------------------------------------------------------------
# Folders: simulate (and reproduce, through the same io.staged_output_dir)
# ----------------------------------------------------------------------
@pytest.mark.parametrize("kind, message", [
    ("foreign", "was not written by antenna-drake"),
    ("fifo", "exists and is not a folder"),
    ("symlink", "is a symbolic link"),
    ("file", "exists and is not a folder"),
    ("under_file", "is not a folder"),
])
def test_simulate_refuses_its_out_before_any_work(tmp_path, capsys, no_work, kind, message):
    out = tmp_path / "run"
    if kind == "foreign":
        out.mkdir()
        (out / "thesis.tex").write_text("precious")
    elif kind == "fifo":
        os.mkfifo(out)
    elif kind == "symlink":
        (tmp_path / "elsewhere").mkdir()
        os.symlink(tmp_path / "elsewhere", out)
    elif kind == "file":
        out.write_text("precious")
    else:
        (tmp_path / "f").write_text("")
        out = tmp_path / "f" / "run"
    before = _tree(tmp_path)
    code, stdout, err = _run(["simulate", "--out", str(out), "--force", "--duration", "0.01", "--no-plots"], capsys)
    assert code == 2 and stdout == "" and message in err and err.count("\n") == 1, err
    assert _tree(tmp_path) == before  # nothing touched, not even a lock file


def test_reproduce_refuses_a_foreign_folder_even_with_force(tmp_path, capsys):
    out = tmp_path / "results"
    out.mkdir()
    (out / "paper.pdf").write_bytes(b"%PDF")
    code, _, err = _run(["reproduce", "--short", "--only", "kinematics", "--out", str(out), "--force"], capsys)
    assert code == 2 and "was not written by antenna-drake" in err
    assert _tree(tmp_path) == {"results": None, "results/paper.pdf": b"%PDF"}


@pytest.mark.slow
def test_second_run_on_one_out_is_refused_naming_the_first(tmp_path):
    """The issue's case: two simulate runs on one new --out. The first is paused while it holds the folder."""
    out = tmp_path / "run"
    first = subprocess.Popen([*CLI, "simulate", "--out", str(out), "--duration", "0.02", "--no-plots", "--progress",
                              "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        assert first.stderr.readline().startswith("simulate: t = 0.000")  # simulating: it holds --out
        first.send_signal(signal.SIGSTOP)
        second = subprocess.run([*CLI, "simulate", "--out", str(out), "--duration", "0.02", "--no-plots"],
                                capture_output=True, text=True, timeout=120)
        first.send_signal(signal.SIGCONT)
        stdout, _ = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert second.returncode == 2 and second.stdout == ""
    assert f"another antenna-drake run (pid {first.pid}) is writing it" in second.stderr
    assert second.stderr.count("\n") == 1 and "Traceback" not in second.stderr
    assert first.returncode == 0 and json.loads(stdout)["output_dir"] == str(out)
    assert {"closed_loop.npz", "closed_loop.csv", "metadata.json", "summary.json"} <= set(os.listdir(out))
    assert sorted(os.listdir(tmp_path)) == ["run"]


def test_simulate_force_replaces_its_own_output_and_respects_the_umask(tmp_path, capsys):
    out = tmp_path / "new" / "run"
    old = os.umask(0o027)
    try:
        assert main(["simulate", "--out", str(out), "--duration", "0.01", "--no-plots"]) == 0
        first = (out / "closed_loop.csv").read_bytes()
        assert main(["simulate", "--out", str(out), "--duration", "0.01", "--no-plots", "--force"]) == 0
    finally:
        os.umask(old)
    capsys.readouterr()
    assert (out / "closed_loop.csv").read_bytes() == first  # same run, same numbers
    for p in (tmp_path / "new", out):
        assert stat.S_IMODE(os.stat(p).st_mode) == 0o750
    assert stat.S_IMODE(os.stat(out / "summary.json").st_mode) == 0o640
    assert sorted(os.listdir(tmp_path / "new")) == ["run"]
    for name in ("metadata.json", "summary.json", io.MARKER):
        _strict_loads((out / name).read_text())


def test_a_full_disk_while_simulate_writes_is_one_line_and_nothing_replaced(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    assert main(["simulate", "--out", str(out), "--duration", "0.01", "--no-plots"]) == 0
    capsys.readouterr()
    before = _tree(tmp_path)
    from antenna_drake.outputs import files

    real = files.atomic_write_bytes

    def full(path, data, **kw):
        if str(path).endswith(".npz"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real(path, data, **kw)

    import antenna_drake.control.results as results

    monkeypatch.setattr(files, "atomic_write_bytes", full)
    monkeypatch.setattr(results, "atomic_write_bytes", full)  # the writer of the logs holds the name
    code, stdout, err = _run(["simulate", "--out", str(out), "--duration", "0.01", "--no-plots", "--force"], capsys)
    assert code == 2 and stdout == "" and err.count("\n") == 1
    assert "could not write" in err and "No space left on device" in err and "nothing was replaced" in err
    assert _tree(tmp_path) == before


# ----------------------------------------------------------------------
# Single files: modal, frf, loop --out FILE.csv, export-sdf --out FILE
# ----------------------------------------------------------------------
@pytest.mark.parametrize("command", list(FILE_COMMANDS))
def test_file_outputs_refused_before_any_work(tmp_path, capsys, no_work, command):
    argv, suffix = FILE_COMMANDS[command]
    (tmp_path / f"mine{suffix}").write_text("frequency_hz,mine\n" if suffix == ".csv" else "<sdf/>\n")
    os.mkfifo(tmp_path / f"fifo{suffix}")
    os.symlink(tmp_path / f"mine{suffix}", tmp_path / f"link{suffix}")
    (tmp_path / f"dir{suffix}").mkdir()
    (tmp_path / "f").write_text("")
    cases = {f"mine{suffix}": "was not written by this command", f"fifo{suffix}": "not a regular file",
             f"link{suffix}": "not a regular file", f"dir{suffix}": "is a folder",
             f"f/x{suffix}": "cannot create a file under"}
    before = _tree(tmp_path)
    for name, message in cases.items():
        code, stdout, err = _run([*argv, "--out", str(tmp_path / name), "--force"], capsys)
        assert code == 2 and stdout == "" and message in err and err.count("\n") == 1, (name, err)
    with io.OutputLock(tmp_path / f"new{suffix}"):  # another run holds the file
        code, _, err = _run([*argv, "--out", str(tmp_path / f"new{suffix}")], capsys)
        assert code == 2 and f"(pid {os.getpid()}) is writing it" in err
    assert _tree(tmp_path) == before


@pytest.mark.slow
@pytest.mark.parametrize("command", list(FILE_COMMANDS))
def test_file_outputs_force_replaces_only_their_own_file(tmp_path, capsys, command):
    argv, suffix = FILE_COMMANDS[command]
    out = tmp_path / "deep" / f"table{suffix}"
    code, _, _ = _run([*argv, "--out", str(out)], capsys)
    assert code == 0
    first = out.read_bytes()
    code, _, err = _run([*argv, "--out", str(out)], capsys)
    assert code == 2 and "--force" in err and out.read_bytes() == first
    code, _, _ = _run([*argv, "--out", str(out), "--force"], capsys)
    assert code == 0 and out.read_bytes() == first  # the same command again: the same table
    assert sorted(os.listdir(out.parent)) == [out.name]  # no lock or temporary file left


def test_failed_command_removes_the_folders_it_created_for_out(tmp_path, capsys):
    out = tmp_path / "a" / "b" / "modes.csv"
    code, _, err = _run(["modal", "--roll-deg", "80", "--out", str(out)], capsys)  # outside the workspace
    assert code == 2 and "outside the workspace" in err
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------
# One line for every error, --debug for the traceback, strict JSON
# ----------------------------------------------------------------------
def test_internal_error_is_one_line_pointing_to_debug(capsys, monkeypatch):
    import antenna_drake.cli.info as info

    def broken(scenario):
        raise RuntimeError("something inside\nbroke")

    monkeypatch.setattr(info, "model_info", broken)
    code, stdout, err = _run(["info"], capsys)
    assert code == 1 and stdout == ""
    assert err == ("antenna-drake info: internal error: RuntimeError: something inside broke; run again with "
                   "--debug for the traceback\n")
    for argv in (["--debug", "info"], ["info", "--debug"]):
        assert main(argv) == 1
        err = capsys.readouterr().err
        assert "Traceback (most recent call last)" in err and "in broken" in err
        assert err.rstrip().splitlines()[-1] == "antenna-drake info: internal error: RuntimeError: something inside broke"


def test_no_static_equilibrium_exits_3_with_one_line(capsys, monkeypatch):
    from antenna_drake.analysis import equilibrium

    def no_equilibrium(*a, **k):
        raise equilibrium.EquilibriumError("static equilibrium at pose [...]: residual force 610 N")

    import antenna_drake.analysis.modal as modal

    monkeypatch.setattr(modal.ModalAnalyser, "analyse", no_equilibrium)
    code, stdout, err = _run(["modal"], capsys)
    assert code == 3 and stdout == "" and err == "antenna-drake modal: error: static equilibrium at pose [...]: " \
                                                "residual force 610 N\n"


@pytest.mark.slow
def test_closed_stdout_is_not_a_traceback():
    p = subprocess.Popen([*CLI, "info", "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # the reader went away (like `| head -0`)
    err = p.stderr.read().decode()
    p.wait(timeout=60)
    assert p.returncode == 128 + signal.SIGPIPE and err == ""


def test_frf_json_of_the_issue_is_strict(capsys):
    code, stdout, _ = _run(["frf", "--direction", "x", "--f-max-hz", "1e6", "--num-frequencies", "5", "--json"], capsys)
    assert code == 0
    d = _strict_loads(stdout)
    assert all(v is None or v > 0 for v in d["amplitude_mm"])
    for key, reason in d["null_reasons"].items():
        assert reason and key.split("[")[0].split(".")[0] in d


def test_simulate_json_and_written_files_are_strict(tmp_path, capsys):
    out = tmp_path / "run"
    code, stdout, _ = _run(["simulate", "--out", str(out), "--duration", "0.01", "--no-plots", "--json",
                            "--leg-model", "ideal_force", "--exact-state"], capsys)
    assert code == 0
    d = _strict_loads(stdout)
    assert d["output_dir"] == str(out)
    for name in ("metadata.json", "summary.json"):
        _strict_loads((out / name).read_text())


def test_signals_during_an_in_process_call_restore_the_callers_handlers(capsys):
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    assert main(["info", "--json"]) == 0
    capsys.readouterr()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


@pytest.mark.parametrize("old,new,names", [
    ("antenna_drake.io", "antenna_drake.outputs.folders", ["staged_output_dir", "check_output_dir"]),
    ("antenna_drake.io", "antenna_drake.outputs.locks", ["OutputLock", "lock_path"]),
    ("antenna_drake.io", "antenna_drake.outputs.files", ["atomic_write_text", "atomic_write_bytes"]),
    ("antenna_drake.io", "antenna_drake.outputs.formats", ["to_json", "finite_data", "atomic_write_json"]),
    ("antenna_drake.output_folders", "antenna_drake.outputs.folders", ["MARKER", "foreign_entries", "make_parents"]),
    ("antenna_drake.signals", "antenna_drake.outputs.signals", ["signals_held", "HeldExtensionImports"]),
    ("antenna_drake.metadata", "antenna_drake.outputs.metadata", ["run_metadata", "package_versions"]),
])
def test_old_output_modules_warn_and_give_the_same_objects(old, new, names):
    import importlib

    o, n = importlib.import_module(old), importlib.import_module(new)
    for name in names:
        with pytest.warns(DeprecationWarning, match=rf"^{re.escape(old)}\.{name} is deprecated; use "
                                                    rf"{re.escape(new)}\.{name} "):
            got = getattr(o, name)
        assert got is getattr(n, name), name


def test_the_package_imports_no_old_output_module():
    """Only the shims themselves name the old paths; every package module imports antenna_drake.outputs."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "antenna_drake"
    shims = {root / "io.py", root / "output_folders.py", root / "signals.py", root / "metadata.py"}
    old = re.compile(r"^\s*(from antenna_drake(\.io|\.output_folders|\.signals|\.metadata) import|"
                     r"from antenna_drake import .*\b(io|output_folders|signals|metadata)\b|"
                     r"import antenna_drake\.(io|output_folders|signals|metadata)\b)", re.M)
    users = [str(p.relative_to(root)) for p in root.rglob("*.py") if p not in shims and old.search(p.read_text())]
    assert users == []


# ----------------------------------------------------------------------
# Outputs that belong together
# ----------------------------------------------------------------------
@pytest.mark.slow
def test_a_fit_without_full_rank_removes_the_previous_covariance_and_predict_reads_the_pair(tmp_path, capsys):
    """calibrate --force: the covariance is replaced or removed with its fit, never left from another fit."""
    from antenna_drake.calibration import CalibrationError, check_fit_pair, fit_id
    from antenna_drake.config.uncertainty import load_covariance
    from antenna_drake.paper.predictions import scenario_covariance

    out, cov = tmp_path / "Y.yaml", tmp_path / "Y.covariance.yaml"
    full = ["calibrate", "--target-hz", "60,60", "--param", "mass_scale=0.5:3", "--out", str(out)]
    code, _, err = _run(full, capsys)
    assert code == 0 and cov.exists() and fit_id(out) == fit_id(cov) is not None, err
    # a relative parameter reads 1 in the fitted scenario: the covariance records it so, and predict takes it
    assert load_covariance(cov).values == [1.0]
    config = type("C", (), {"calibration_covariance": ""})()
    got, where = scenario_covariance(str(out), config)
    assert got is not None and where == str(cov)
    # one target for two parameters: rank deficient, no covariance; the previous one goes with the old fit
    code, stdout, err = _run(["calibrate", "--target-hz", "60", "--param", "mass_scale=0.5:3", "--param",
                              "leg_stiffness_n_per_m=1e6:1e9", "--out", str(out), "--force"], capsys)
    assert code == 0 and "(no covariance: rank deficient)" in stdout, err
    assert out.exists() and not cov.exists()
    assert scenario_covariance(str(out), config)[0] is None
    # a pair torn by a kill between the two renames (a covariance of another fit) is refused, not mixed
    code, _, _ = _run([*full, "--force"], capsys)
    assert code == 0
    text = out.read_text()
    out.write_text(text.replace(fit_id(out), "0" * 16))
    with pytest.raises(CalibrationError, match="belongs to another fit"):
        check_fit_pair(out, cov)


def test_a_resume_needs_room_only_for_the_chunks_still_to_write(tmp_path, monkeypatch):
    """After a full disk, freeing the space the remaining chunks and the merged file need allows the resume."""
    from antenna_drake.sweep import store

    out = tmp_path / "s.csv"
    store.parts_dir(out).mkdir()
    (store.parts_dir(out) / "chunk-00000-0123456789ab.csv").write_bytes(b"x" * 30_000)  # already written
    merged = 1000 * 10 * store.BYTES_PER_CELL  # 80 kB: the merged file; the chunks estimate the same
    need = merged + (merged - 30_000)
    real = os.statvfs

    def free(n):
        class V:
            f_blocks, f_frsize, f_bavail = real(tmp_path).f_blocks, 1, n
        return lambda p: V()

    monkeypatch.setattr(os, "statvfs", free(need))
    store.check_free_space(out, 1000, 10)  # exactly enough
    monkeypatch.setattr(os, "statvfs", free(need - 1))
    with pytest.raises(store.SweepOutputError, match=r"needs at least 130000 bytes more .* and 129999 bytes are free"):
        store.check_free_space(out, 1000, 10)
    monkeypatch.setattr(os, "statvfs", free(50_000))
    with pytest.raises(store.SweepOutputError, match=r"needs at least 0\.13 MB more .* and 50 kB are free"):
        store.check_free_space(out, 1000, 10)
