"""The sweep store verifies itself, and the sweep writes only what it owns.

Each case damages or replaces what a real user or a crash could leave, then
checks that the next run never merges a bad chunk, recomputes exactly the
damaged ones, and writes a file byte-identical to an undisturbed run, or
refuses (exit 2, one line, nothing touched).
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from antenna_drake import sweep as sw
from antenna_drake.sweep import store

SPEC = ["roll_deg=-10:10:11", "pitch_deg=-5:5:3"]  # 33 samples, 7 chunks of 5


class CountingMetric(sw.Metric):
    """Records the roll angles (deg) it evaluated in this process."""

    name, columns = "counting_store", ("roll_again_rad",)
    seen: list = []

    def evaluate(self, ctx, X):
        CountingMetric.seen.extend(np.round(np.degrees(X[:, 3]), 9).tolist())
        return {"roll_again_rad": X[:, 3]}


def _run(scenario, out, **kw):
    kw.setdefault("metrics", [sw.KinematicsMetric(), CountingMetric()])
    return sw.run_sweep(sw.make_spec(SPEC), scenario, out, chunk_size=5, progress=False, **kw)


@pytest.fixture
def reference(tmp_path, scenario_k1):
    return _run(scenario_k1, tmp_path / "ref.csv").output_path.read_bytes()


def _interrupted(scenario, out, after: int):
    """A run stopped (KeyboardInterrupt) after ``after`` chunks: its parts folder stays."""
    done = []

    def stop(r):
        done.append(r)
        if len(done) == after:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(scenario, out, on_chunk_done=stop)
    return sorted(sw.parts_dir(out).glob("chunk-*.csv"))


def _damage_garbage_byte(p):
    b = bytearray(p.read_bytes())
    b[len(b) // 2] = ord("7") if b[len(b) // 2] != ord("7") else ord("8")
    p.write_bytes(bytes(b))


@pytest.mark.parametrize("damage", [
    ("truncated", lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])),
    ("garbage byte", _damage_garbage_byte),
    ("emptied", lambda p: p.write_bytes(b"")),
], ids=lambda d: d[0])
def test_a_damaged_chunk_is_recomputed_never_merged(tmp_path, scenario_k1, reference, damage):
    out = tmp_path / "a.csv"
    parts = _interrupted(scenario_k1, out, after=4)
    assert len(parts) == 4
    damage[1](parts[1])
    CountingMetric.seen = []
    res = _run(scenario_k1, out)
    assert out.read_bytes() == reference
    # the three intact chunks were reused; the damaged one and the three never finished were computed
    assert (res.chunks_reused, res.chunks_computed) == (3, 4)
    assert sorted(CountingMetric.seen) == sorted(np.round(sw.make_spec(SPEC).table()[[*range(5, 10), *range(20, 33)], 0],
                                                          9).tolist())
    assert res.num_samples == 33 == len(out.read_text().splitlines()) - 1
    assert not sw.parts_dir(out).exists()


@pytest.mark.parametrize("plant", ["file", "notes", "link", "fifo", "folder"])
def test_something_at_a_chunk_name_the_manifest_does_not_record_is_refused_and_kept(tmp_path, scenario_k1, plant):
    _run(scenario_k1, tmp_path / "ref" / "b.csv", keep_parts=True)
    name5 = next(sw.parts_dir(tmp_path / "ref" / "b.csv").glob("chunk-00005-*.csv")).name
    out = tmp_path / "b.csv"
    _interrupted(scenario_k1, out, after=3)
    pdir = sw.parts_dir(out)
    recorded = sorted(pdir.glob("chunk-*.csv"))
    stranger = pdir / name5  # chunk 5 was never finished
    victim = tmp_path / "victim.txt"
    victim.write_text("mine")
    {"file": lambda: stranger.write_text(recorded[0].read_text()), "notes": lambda: stranger.write_text("notes\n"),
     "link": lambda: stranger.symlink_to(victim),
     "fifo": lambda: os.mkfifo(stranger), "folder": lambda: stranger.mkdir()}[plant]()
    before = os.lstat(stranger)
    with pytest.raises(sw.SweepOutputError, match="chunk-00005"):
        _run(scenario_k1, out)
    after = os.lstat(stranger)
    assert (after.st_ino, after.st_mode, after.st_mtime_ns) == (before.st_ino, before.st_mode, before.st_mtime_ns)
    assert victim.read_text() == "mine" and not out.exists()


def test_a_torn_manifest_line_is_never_merged(tmp_path, scenario_k1, reference):
    out = tmp_path / "b.csv"
    _interrupted(scenario_k1, out, after=3)
    pdir = sw.parts_dir(out)
    # the last manifest line torn in half (a crash while appending)
    m = (pdir / store.MANIFEST).read_bytes()
    (pdir / store.MANIFEST).write_bytes(m[: len(m) - 40])
    res = _run(scenario_k1, out)
    assert out.read_bytes() == reference
    assert (res.chunks_reused, res.chunks_computed) == (2, 5)  # the torn line's chunk is recomputed


def test_a_damaged_or_missing_manifest_header_is_refused_and_recovered_with_force(tmp_path, scenario_k1, reference,
                                                                                 capsys):
    from antenna_drake.cli import main

    out = tmp_path / "c.csv"
    _interrupted(scenario_k1, out, after=2)
    mpath = sw.parts_dir(out) / store.MANIFEST
    for damaged in (mpath.read_bytes()[:25], b"\x00\xff garbage", b""):
        mpath.write_bytes(damaged)
        with pytest.raises(sw.SweepOutputError, match="damaged manifest|pass --force"):
            _run(scenario_k1, out)
        code = main(["sweep", *[a for g in SPEC for a in ("--grid", g)], "--chunk-size", "5", "--out", str(out),
                     "--metrics", "static_forces", "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and "--out" in err and "Traceback" not in err
    mpath.unlink()
    with pytest.raises(sw.SweepOutputError, match="has no manifest"):
        _run(scenario_k1, out)
    res = _run(scenario_k1, out, force=True)
    assert out.read_bytes() == reference and res.chunks_computed == 7


def test_parts_of_another_sweep_are_refused_and_a_folder_with_foreign_files_is_never_removed(tmp_path,
                                                                                            scenario_k1):
    out = tmp_path / "d.csv"
    _interrupted(scenario_k1, out, after=2)
    other = sw.make_spec(["roll_deg=-10:10:5"])
    with pytest.raises(sw.SweepOutputError, match="different sweep"):
        sw.run_sweep(other, scenario_k1, out, chunk_size=5, progress=False)
    with pytest.raises(sw.SweepOutputError, match="different sweep"):
        _run(scenario_k1, out, metrics=["static_forces"])
    (sw.parts_dir(out) / "my_notes.txt").write_text("mine")
    with pytest.raises(sw.SweepOutputError, match="did not write"):
        sw.run_sweep(other, scenario_k1, out, chunk_size=5, progress=False, force=True)
    assert (sw.parts_dir(out) / "my_notes.txt").read_text() == "mine"
    (sw.parts_dir(out) / "my_notes.txt").unlink()
    res = sw.run_sweep(other, scenario_k1, out, chunk_size=5, progress=False, force=True)
    assert res.num_samples == 5 and res.chunks_computed == 1


def test_a_rerun_after_a_kill_between_merge_and_cleanup_finishes(tmp_path, scenario_k1, reference):
    """The merged file is in place but the parts folder is still there: the same command completes."""
    out = tmp_path / "e.csv"
    _run(scenario_k1, out, keep_parts=True)
    assert out.exists() and sw.parts_dir(out).is_dir()
    res = _run(scenario_k1, out)  # no --force needed: out is this very sweep's own result
    assert res.chunks_reused == 7 and out.read_bytes() == reference and not sw.parts_dir(out).exists()
    with pytest.raises(sw.SweepOutputError, match="exists; pass --force"):
        _run(scenario_k1, out)


# ----------------------------------------------------------------------
# Ownership of --out
# ----------------------------------------------------------------------
def _cli(args, **kw):
    return subprocess.run([sys.executable, "-m", "antenna_drake.cli", "sweep", "--grid", "roll_deg=0:1:3",
                           "--metrics", "static_forces", "--no-progress", *args],
                          capture_output=True, text=True, timeout=120, **kw)


def test_force_replaces_only_a_sweep_file_and_refuses_fifos_devices_links_folders_and_foreign_files(
        tmp_path, scenario_k1, capsys):
    from antenna_drake.cli import main

    own = tmp_path / "own.csv"
    sw.run_sweep(sw.make_spec(["roll_deg=0:1:2"]), scenario_k1, own, progress=False)
    own_bytes = own.read_bytes()
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    dev = tmp_path / "null.csv"
    try:
        os.mknod(dev, stat.S_IFCHR | 0o600, os.makedev(1, 3))  # a null device of our own, never the system's
    except (PermissionError, OSError):
        dev = fifo
    link = tmp_path / "link.csv"
    link.symlink_to(own)
    folder = tmp_path / "folder.csv"
    folder.mkdir()
    foreign = tmp_path / "foreign.csv"
    foreign.write_text("sample_index;mine\n")
    cases = [(fifo, "not a regular file"), (dev, "not a regular file"), (link, "symbolic link"),
             (folder, "is a folder"), (foreign, "not written by antenna-drake")]
    for path, fragment in cases:
        before = os.lstat(path)
        code = main(["sweep", "--grid", "roll_deg=0:1:3", "--out", str(path), "--force", "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2 and fragment in err and err.count("\n") == 1, (path, err)
        after = os.lstat(path)
        assert (after.st_mode, after.st_ino, after.st_mtime_ns) == (before.st_mode, before.st_ino, before.st_mtime_ns)
        assert not sw.parts_dir(path).exists() and not store.lock_path(path).exists()
    assert own.read_bytes() == own_bytes and foreign.read_text() == "sample_index;mine\n"
    assert main(["sweep", "--grid", "roll_deg=0:1:3", "--out", str(own), "--force", "--no-progress"]) == 0
    assert len(own.read_text().splitlines()) == 4


@pytest.mark.slow
def test_unwritable_paths_are_refused_before_any_work_and_a_full_disk_mid_run_keeps_the_chunks(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out, fragment in ((blocker / "s.csv", "is not a folder"), ("/proc/antenna_drake_s.csv", "cannot create its lock file"),
                          ("/proc/no/such/s.csv", "cannot create the folder")):
        r = _cli(["--out", str(out)])
        assert r.returncode == 2 and fragment in r.stderr and r.stderr.count("\n") == 1, r.stderr
    # files may not grow beyond a limit (RLIMIT_FSIZE, like a full disk: writes fail with an OSError)
    import resource

    def limit(n):
        return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))

    out = tmp_path / "full.csv"
    r = _cli(["--out", str(out)], preexec_fn=limit(100))  # even the manifest does not fit: refused before work
    assert r.returncode == 2 and "cannot" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    args = ["--grid", "pitch_deg=-20:20:41", "--chunk-size", "20", "--out", str(out)]
    r = _cli(args, preexec_fn=limit(6000))  # chunks (about 2.6 kB each) fit, the merged 16 kB file does not
    assert r.returncode == 1 and "cannot write" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert len(list(sw.parts_dir(out).glob("chunk-*.csv"))) == 7 and not out.exists()
    assert not list(tmp_path.glob(".full.csv.*.tmp"))  # no temporary file left behind
    r = _cli(args + ["--json"])
    assert r.returncode == 0 and json.loads(r.stdout)["chunks_reused"] == 7


def test_a_disk_without_room_for_the_sweep_is_refused_before_any_work(tmp_path, scenario_k1, monkeypatch):
    real = os.statvfs

    class Full:
        def __init__(self, v):
            self.f_blocks, self.f_frsize, self.f_bavail = v.f_blocks, v.f_frsize, 10  # 10 free blocks

    monkeypatch.setattr(os, "statvfs", lambda p: Full(real(p)))
    with pytest.raises(sw.SweepOutputError, match="needs at least .* are free"):
        sw.run_sweep(sw.make_spec(["roll_deg=-10:10:1001"]), scenario_k1, tmp_path / "f.csv", progress=False)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_second_sweep_on_the_same_out_is_refused_naming_the_holder(tmp_path, scenario_k1):
    out = tmp_path / "locked.csv"
    holder = store.OutputLock(out)  # what a running sweep holds
    try:
        r = _cli(["--out", str(out)])
        assert r.returncode == 2 and f"another sweep (pid {os.getpid()})" in r.stderr, r.stderr
        assert r.stderr.count("\n") == 1 and not out.exists()
        with pytest.raises(sw.SweepOutputError, match=f"pid {os.getpid()}"):
            sw.run_sweep(sw.make_spec(["roll_deg=0:1:2"]), scenario_k1, out, progress=False)
    finally:
        holder.release()
    sw.run_sweep(sw.make_spec(["roll_deg=0:1:2"]), scenario_k1, out, progress=False)
    assert not store.lock_path(out).exists()


def test_leftovers_of_a_killed_run_are_reported_and_cleaned_and_the_umask_is_respected(tmp_path, scenario_k1,
                                                                                       capsys):
    from antenna_drake.outputs.locks import LOCK_HEADER

    out = tmp_path / "left.csv"
    _interrupted(scenario_k1, out, after=2)
    tmp1 = tmp_path / ".left.csv.4242-abcdef01.tmp"
    tmp2 = sw.parts_dir(out) / ".chunk-00003-0123456789ab.csv.4242-abcdef01.tmp"
    tmp1.write_text("half")
    tmp2.write_text("half")
    # the lock of a run that was SIGKILLed: its ledger names the two temporaries it created
    store.lock_path(out).write_text(f"{LOCK_HEADER}\n" + "".join(json.dumps(d) + "\n" for d in (
        {"pid": 999999999}, {"tmp": str(tmp1)}, {"tmp": str(tmp2)})))
    # files merely named like temporaries of this output (a user's): never removed
    lookalikes = [tmp_path / ".left.csv.4242-00000000.tmp", sw.parts_dir(out) / ".chunk-00004-0123456789ab.csv.1-2.tmp"]
    for p in lookalikes:
        p.write_text("mine")
    capsys.readouterr()
    old = os.umask(0o027)
    try:
        _run(scenario_k1, out, keep_parts=True)
    finally:
        os.umask(old)
    err = capsys.readouterr().err
    assert "previous sweep (pid 999999999)" in err and "removed 2 temporary file(s)" in err
    assert not tmp1.exists() and not tmp2.exists() and not store.lock_path(out).exists()
    assert all(p.read_text() == "mine" for p in lookalikes)
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    newest = max(sw.parts_dir(out).glob("chunk-*.csv"), key=lambda p: p.stat().st_mtime_ns)
    assert stat.S_IMODE(newest.stat().st_mode) == 0o640


@pytest.mark.slow
def test_num_samples_in_json_is_the_number_of_rows_written(tmp_path):
    out = tmp_path / "n.csv"
    r = _cli(["--grid", "pitch_deg=-5:5:7", "--chunk-size", "4", "--out", str(out), "--json"])
    d = json.loads(r.stdout)
    assert r.returncode == 0 and d["num_samples"] == 21 == len(out.read_text().splitlines()) - 1
    assert sum(d["status_counts"].values()) == 21


def test_chunks_of_another_scenario_with_the_same_shape_are_never_reused(tmp_path, scenario_k1):
    """Same samples, metrics and chunk size but another mechanism: the fingerprint refuses the saved chunks."""
    from antenna_drake.config.scenario import load_scenario

    out = tmp_path / "s.csv"
    _interrupted(scenario_k1, out, after=2)
    with pytest.raises(sw.SweepOutputError, match="different sweep"):
        _run(load_scenario("paper_calibrated"), out)
    res = _run(scenario_k1, out)  # the same sweep resumes and reuses what it saved
    assert res.chunks_computed == 7 - 2
