"""Safe outputs (antenna_drake.outputs): atomic writes, folders antenna-drake owns, one lock per output, strict JSON."""

import errno
import json
import os
import signal
import stat
import subprocess
import sys

import numpy as np
import pytest

from antenna_drake import outputs as io
from antenna_drake.outputs import folders as output_folders
from antenna_drake.outputs.locks import LOCK_HEADER


def _strict_loads(text):
    def reject(token):
        raise AssertionError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=reject)


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _owned_folder(path, files=("a.txt",)):
    with io.staged_output_dir(path, force=True) as st:
        for name in files:
            io.atomic_write_text(st.path / name, name)
    return path


# ----------------------------------------------------------------------
# Files
# ----------------------------------------------------------------------
def test_atomic_write_replaces_and_keeps_permissions(tmp_path):
    p = tmp_path / "a.txt"
    io.atomic_write_text(p, "one")
    io.atomic_write_text(p, "two")
    assert p.read_text() == "two"
    mask = os.umask(0)
    os.umask(mask)
    assert (os.stat(p).st_mode & 0o777) == (0o666 & ~mask)
    assert [x.name for x in tmp_path.iterdir()] == ["a.txt"]


def test_failed_write_keeps_old_content(tmp_path, monkeypatch):
    p = tmp_path / "a.txt"
    io.atomic_write_text(p, "precious")

    def fail(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        io.atomic_write_text(p, "garbage")
    assert p.read_text() == "precious"
    assert [x.name for x in tmp_path.iterdir()] == ["a.txt"]  # temporary file removed


# ----------------------------------------------------------------------
# Strict JSON
# ----------------------------------------------------------------------
def test_to_json_never_writes_nan_or_infinity_and_says_why():
    data = {"a": np.array([1.0, np.nan]), "b": {"c": np.float64(-np.inf)}, "d": (1, 2.5), "e": np.int64(7),
            "f": float("inf")}
    text = io.to_json(data, reasons={"f": "no crossover"})
    assert "NaN" not in text and "Infinity" not in text
    d = _strict_loads(text)
    assert d["a"] == [1.0, None] and d["b"] == {"c": None} and d["d"] == [1, 2.5] and d["e"] == 7 and d["f"] is None
    assert d["null_reasons"] == {"a[1]": "not a finite number (nan)", "b.c": "not a finite number (-inf)",
                                 "f": "no crossover"}
    assert "null_reasons" not in _strict_loads(io.to_json({"x": 1.0}))  # nothing replaced, nothing added
    assert _strict_loads(io.to_json([np.nan, 1])) == [None, 1]  # a list has nowhere to put reasons


def test_atomic_write_json_is_strict(tmp_path):
    p = io.atomic_write_json(tmp_path / "s.json", {"peak_hz": float("nan")})
    assert _strict_loads(p.read_text()) == {"peak_hz": None, "null_reasons": {"peak_hz": "not a finite number (nan)"}}


# ----------------------------------------------------------------------
# Checks before any work
# ----------------------------------------------------------------------
def test_check_output_dir_refuses_without_touching_anything(tmp_path):
    d = tmp_path / "out"
    assert io.check_output_dir(d) == d and not d.exists()
    d.mkdir()
    assert io.check_output_dir(d) == d  # an empty folder
    (d / "x").write_text("1")
    with pytest.raises(io.OutputExistsError, match="not empty.*--force"):
        io.check_output_dir(d)
    with pytest.raises(io.OutputExistsError, match="was not written by antenna-drake"):
        io.check_output_dir(d, force=True)  # --force never deletes a folder antenna-drake did not write
    assert (d / "x").read_text() == "1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("kind, message", [
    ("file", "exists and is not a folder"),
    ("fifo", "exists and is not a folder"),
    ("symlink", "is a symbolic link"),
    ("dangling", "is a symbolic link"),
    ("under_file", "is not a folder"),
    ("empty", "must name a folder"),
])
def test_check_output_dir_refuses_what_it_cannot_own(tmp_path, kind, message):
    target = tmp_path / "t"
    if kind == "file":
        target.write_text("mine")
    elif kind == "fifo":
        os.mkfifo(target)
    elif kind == "symlink":
        (tmp_path / "real").mkdir()
        os.symlink(tmp_path / "real", target)
    elif kind == "dangling":
        os.symlink(tmp_path / "nowhere", target)
    elif kind == "under_file":
        (tmp_path / "f").write_text("")
        target = tmp_path / "f" / "sub" / "run"
    elif kind == "empty":
        target = ""
    for force in (False, True):
        with pytest.raises(io.OutputExistsError, match=message):
            io.check_output_dir(target, force=force)
    with pytest.raises(io.OutputExistsError, match=message):
        with io.staged_output_dir(target, force=True):
            raise AssertionError("never reached")
    assert not (tmp_path / "nowhere").exists()


def test_check_output_dir_refuses_the_root_and_a_device():
    with pytest.raises(io.OutputExistsError, match="root folder"):
        io.check_output_dir("/", force=True)
    with pytest.raises(io.OutputExistsError, match="not a folder"):
        io.check_output_dir("/dev/null", force=True)
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_unwritable_folder_and_full_disk_are_refused_before_any_work(tmp_path, monkeypatch):
    real_access, real_statvfs = os.access, os.statvfs
    monkeypatch.setattr(os, "access", lambda p, mode: False if str(p) == str(tmp_path) else real_access(p, mode))
    with pytest.raises(io.OutputExistsError, match=f"cannot create anything in {tmp_path}"):
        io.check_output_dir(tmp_path / "new" / "run")
    monkeypatch.setattr(os, "access", real_access)

    class Full:
        f_bavail, f_frsize, f_blocks = 3, 4096, 1000

    monkeypatch.setattr(os, "statvfs", lambda p: Full() if str(p) == str(tmp_path) else real_statvfs(p))
    with pytest.raises(io.OutputExistsError, match=r"only 0\.01 MB free .* at least 1\.05 MB"):
        io.check_output_dir(tmp_path / "run")
    assert list(tmp_path.iterdir()) == []


def test_force_replaces_only_what_antenna_drake_wrote(tmp_path):
    out = _owned_folder(tmp_path / "run", files=("a.txt", "b.txt"))
    marker = json.loads((out / io.MARKER).read_text())
    assert marker["format"] == io.MARKER_FORMAT and marker["files"] == ["a.txt", "b.txt"] and marker["complete"]
    assert io.check_output_dir(out, force=True) == out
    (out / "notes.txt").write_text("my own notes")  # a user's file put into an output folder
    with pytest.raises(io.OutputExistsError, match=r"holds files antenna-drake did not write \(notes\.txt\)"):
        with io.staged_output_dir(out, force=True):
            raise AssertionError("never reached")
    assert (out / "notes.txt").read_text() == "my own notes" and (out / "a.txt").read_text() == "a.txt"
    (out / "notes.txt").unlink()
    (out / io.MARKER).write_text("{not json")  # a damaged marker is no marker
    with pytest.raises(io.OutputExistsError, match="was not written by antenna-drake"):
        io.check_output_dir(out, force=True)


def test_a_copied_metadata_json_or_marker_does_not_make_a_folder_antenna_drakes(tmp_path):
    """The old "legacy" rule let --force delete a folder holding a copied metadata.json with the user's files."""
    run = _owned_folder(tmp_path / "run", files=("metadata.json", "a.txt"))
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "report.md").write_text("notes")
    (mine / "metadata.json").write_bytes((run / "metadata.json").read_bytes())
    with pytest.raises(io.OutputExistsError, match="was not written by antenna-drake"):
        io.check_output_dir(mine, force=True)
    (mine / io.MARKER).write_bytes((run / io.MARKER).read_bytes())  # the marker copied too: another folder
    with pytest.raises(io.OutputExistsError, match="was not written by antenna-drake"):
        io.check_output_dir(mine, force=True)
    copy = tmp_path / "copy"  # a whole copy of a run (cp -a keeps sizes and times, not inodes)
    subprocess.run(["cp", "-a", str(run), str(copy)], check=True)
    with pytest.raises(io.OutputExistsError, match="was not written by antenna-drake"):
        io.check_output_dir(copy, force=True)
    (run / "a.txt").write_text("edited by hand")  # a file of a real run changed since antenna-drake wrote it
    with pytest.raises(io.OutputExistsError, match=r"a\.txt \(changed since\)"):
        io.check_output_dir(run, force=True)
    assert (mine / "report.md").read_text() == "notes" and (run / "a.txt").read_text() == "edited by hand"


# ----------------------------------------------------------------------
# Staged folders: umask, lock, failure, leftovers
# ----------------------------------------------------------------------
@pytest.mark.parametrize("mask", [0o022, 0o027, 0o077])
def test_output_folders_respect_the_umask(tmp_path, mask):
    old = os.umask(mask)
    try:
        _owned_folder(tmp_path / "new" / "run")
    finally:
        os.umask(old)
    for p in (tmp_path / "new", tmp_path / "new" / "run"):
        assert stat.S_IMODE(os.stat(p).st_mode) == 0o777 & ~mask, p
    assert stat.S_IMODE(os.stat(tmp_path / "new" / "run" / "a.txt").st_mode) == 0o666 & ~mask


def test_second_writer_is_refused_naming_the_holder(tmp_path):
    out = tmp_path / "run"
    with io.staged_output_dir(out) as st:
        assert (tmp_path / ".run.lock").read_text().startswith(f"{LOCK_HEADER}\n{{\"pid\": {os.getpid()}}}\n")
        with pytest.raises(io.OutputBusyError, match=rf"another antenna-drake run \(pid {os.getpid()}\) is writing"):
            with io.staged_output_dir(out, force=True):
                raise AssertionError("never reached")
        io.atomic_write_text(st.path / "a.txt", "first")
    assert (out / "a.txt").read_text() == "first"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # the lock file is gone


def test_lock_of_a_killed_holder_is_taken_over(tmp_path):
    dead = _dead_pid()
    for text in (f"{dead}\n", f"{LOCK_HEADER}\n{{\"pid\": {dead}}}\n"):  # a lock of the previous version, and ours
        (tmp_path / ".run.lock").write_text(text)  # the flock died with its holder; the file stays
        lock = io.OutputLock(tmp_path / "run")
        assert lock.stale_pid == dead
        assert (tmp_path / ".run.lock").read_text() == f"{LOCK_HEADER}\n{{\"pid\": {os.getpid()}}}\n"
        lock.release()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("error", [KeyboardInterrupt, RuntimeError])
def test_failure_inside_leaves_nothing_behind(tmp_path, error):
    previous = _owned_folder(tmp_path / "run")
    before = {p.name: p.read_bytes() for p in previous.iterdir()}
    with pytest.raises(error):
        with io.staged_output_dir(previous, force=True) as st:
            io.atomic_write_text(st.path / "a.txt", "garbage")
            raise error()
    assert {p.name: p.read_bytes() for p in previous.iterdir()} == before
    with pytest.raises(error):
        with io.staged_output_dir(tmp_path / "x" / "y" / "new"):
            raise error()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # nor the parents it created


def test_a_full_disk_while_writing_is_one_error_and_nothing_replaced(tmp_path):
    previous = _owned_folder(tmp_path / "run")
    with pytest.raises(io.OutputWriteError, match=r"--out .*run: could not write .*big\.bin \(No space left"):
        with io.staged_output_dir(previous, force=True) as st:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(st.path / "big.bin"))
    assert (previous / "a.txt").read_text() == "a.txt" and sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize("exchange", [True, False])
def test_replacement_with_and_without_an_atomic_exchange(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr(output_folders, "_rename_exchange", lambda a, b: False)
    out = _owned_folder(tmp_path / "run")
    with io.staged_output_dir(out, force=True) as st:
        io.atomic_write_text(st.path / "b.txt", "second")
    assert sorted(p.name for p in out.iterdir()) == [io.MARKER, "b.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def _killed_writer(tmp_path, body: str) -> int:
    """Run ``body`` in a child that writes ``tmp_path/run`` and ends by SIGKILL; return the child's pid."""
    code = ("import os, signal, sys\nfrom pathlib import Path\nfrom antenna_drake.outputs import folders, files\n"
            f"out = Path({str(tmp_path / 'run')!r})\n" + body)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == -signal.SIGKILL, r.stderr
    return int(json.loads((tmp_path / ".run.lock").read_text().split("\n")[1])["pid"])


def test_leftovers_of_a_killed_run_are_cleaned_and_reported_and_lookalikes_kept(tmp_path):
    out = _owned_folder(tmp_path / "run")
    pid = _killed_writer(tmp_path, "with folders.staged_output_dir(out, force=True) as st:\n"
                                   "    files.atomic_write_text(st.path / 'a.txt', 'half')\n"
                                   "    f = files.AtomicFile(out.parent / 'other.txt')\n"
                                   "    f.write(b'half')\n"
                                   "    os.kill(os.getpid(), signal.SIGKILL)\n")
    staging = [p for p in tmp_path.iterdir() if p.name.endswith(".staging")]
    tmps = [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    assert len(staging) == 1 and len(tmps) == 1
    # a user's folder and file named exactly like leftovers of that run: never touched
    foreign = tmp_path / f".run.{pid}-00000000.staging"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("keep")
    (foreign / io.MARKER).write_bytes((out / io.MARKER).read_bytes())  # even with a copied marker
    user_tmp = tmp_path / f".run.{pid}-89abcdef.tmp"
    user_tmp.write_text("mine")
    notes = []
    with io.staged_output_dir(out, force=True, notify=notes.append) as st:
        io.atomic_write_text(st.path / "a.txt", "new")
    assert not staging[0].exists() and not tmps[0].exists()
    assert (foreign / "keep.txt").read_text() == "keep" and user_tmp.read_text() == "mine"
    assert any(f"removed {staging[0]}" in n for n in notes) and any(f"removed {tmps[0]}" in n for n in notes)
    assert (out / "a.txt").read_text() == "new"


def test_previous_results_caught_between_two_renames_are_restored(tmp_path):
    """A SIGKILL between 'run -> .run.old.*' and '.staging -> run' (no atomic exchange) loses nothing."""
    out = _owned_folder(tmp_path / "run")
    _killed_writer(tmp_path, "folders._rename_exchange = lambda a, b: False\n"
                             "real = os.rename\n"
                             "def rename(a, b):\n"
                             "    real(a, b)\n"
                             "    if '.old.' in str(b):\n"
                             "        os.kill(os.getpid(), signal.SIGKILL)\n"
                             "os.rename = rename\n"
                             "with folders.staged_output_dir(out, force=True) as st:\n"
                             "    files.atomic_write_text(st.path / 'b.txt', 'new')\n")
    old = [p for p in tmp_path.iterdir() if ".old." in p.name]
    assert not out.exists() and len(old) == 1
    notes = []
    with pytest.raises(io.OutputExistsError, match="not empty"):  # restored, so a run without --force is refused
        with io.staged_output_dir(out, notify=notes.append):
            raise AssertionError("never reached")
    assert (out / "a.txt").read_text() == "a.txt" and not old[0].exists()
    assert f"restored the previous {out} from {old[0]} (a run was killed while replacing it)" in notes


def test_a_live_holder_keeps_its_leftovers_and_its_output(tmp_path):
    code = ("import sys, time\nfrom antenna_drake.outputs import folders\n"
            f"with folders.staged_output_dir({str(tmp_path / 'run')!r}) as st:\n"
            "    print(st.path, flush=True)\n    time.sleep(60)\n")
    live = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        staging = live.stdout.readline().strip()
        with pytest.raises(io.OutputBusyError, match=rf"pid {live.pid}"):
            with io.staged_output_dir(tmp_path / "run"):
                raise AssertionError("never reached")
        assert os.path.isdir(staging)
    finally:
        live.send_signal(signal.SIGKILL)
        live.wait()
