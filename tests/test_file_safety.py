"""Nothing of the user's is destroyed: links, FIFOs, hard links, user files with the tool's names and copied
markers planted at every path a command touches are left exactly as they were.

The first tests replay each kind of data loss found by an outside review (a copied metadata.json, a lock
that is a link, an existing figure, a user's file named like the lock, files named like temporaries); the
property test then plants every kind of thing at every path of every writing command.
"""

import hashlib
import os
import shutil
import stat
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from antenna_drake import outputs
from antenna_drake.cli import main
from antenna_drake.outputs.formats import is_antenna_drake_png

VICTIM_TEXT = "the user's own text\n"


def _run(argv, capsys):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as e:  # argparse
        code = e.code
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err, cap.err
    return code, cap.out, cap.err


def _snapshot(root: Path) -> dict:
    """Every entry under ``root`` (links not followed): kind, inode, and bytes or link target."""
    snap = {}
    for dirpath, dirs, names in os.walk(root):
        for n in dirs + names:
            p = Path(dirpath) / n
            s = os.lstat(p)
            if stat.S_ISLNK(s.st_mode):
                snap[str(p)] = ("link", s.st_ino, os.readlink(p))
            elif stat.S_ISREG(s.st_mode):
                snap[str(p)] = ("file", s.st_ino, hashlib.sha256(p.read_bytes()).hexdigest())
            else:
                snap[str(p)] = (stat.S_IFMT(s.st_mode), s.st_ino, None)
    return snap


def _under(snap: dict, path: Path) -> dict:
    return {k: v for k, v in snap.items() if k == str(path) or k.startswith(str(path) + os.sep)}


# ----------------------------------------------------------------------
# The five kinds, replayed
# ----------------------------------------------------------------------
SIMULATE = ["simulate", "--maneuver", "hold", "--duration", "0.01", "--no-plots"]


@pytest.mark.parametrize("command", [SIMULATE, ["reproduce", "--only", "kinematics"]], ids=["simulate", "reproduce"])
def test_force_never_deletes_a_folder_holding_a_copied_metadata_json(tmp_path, capsys, command):
    run = tmp_path / "run"
    assert _run([*SIMULATE, "--out", run], capsys)[0] == 0
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "report.md").write_text("notes\n")
    shutil.copy(run / "metadata.json", mine / "metadata.json")
    before = _snapshot(tmp_path)
    code, out, err = _run([*command, "--out", mine, "--force"], capsys)
    assert code == 2 and "was not written by antenna-drake" in err and out == ""
    shutil.copy(run / outputs.MARKER, mine / outputs.MARKER)  # the marker copied too names another folder
    before = _snapshot(tmp_path)
    code, out, err = _run([*command, "--out", mine, "--force"], capsys)
    assert code == 2 and "was not written by antenna-drake" in err
    assert _snapshot(tmp_path) == before


def test_the_sweep_lock_never_writes_through_a_link(tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text(VICTIM_TEXT)
    (tmp_path / ".s.csv.lock").symlink_to(victim)
    code, _, err = _run(["sweep", "--grid", "roll_deg=0:1:2", "--metrics", "kinematics", "--no-progress",
                         "--out", tmp_path / "s.csv"], capsys)
    assert code == 2 and "is a symbolic link" in err and "--out" in err
    assert victim.read_text() == VICTIM_TEXT and not (tmp_path / "s.csv").exists()


@pytest.mark.slow
def test_sweep_maps_never_overwrites_a_figure_without_force_nor_one_it_did_not_write(tmp_path, capsys):
    base = ["sweep", "--grid", "roll_deg=-2:2:2", "--grid", "pitch_deg=-2:2:2", "--metrics", "static_forces",
            "--no-progress", "--maps", tmp_path / "maps"]
    assert _run([*base, "--out", tmp_path / "a.csv"], capsys)[0] == 0
    png = tmp_path / "maps" / "workspace_maps.png"
    assert is_antenna_drake_png(png.read_bytes())
    first = png.read_bytes()
    code, _, err = _run([*base, "--out", tmp_path / "b.csv"], capsys)  # refused before the sweep runs
    assert code == 2 and "pass --force" in err and not (tmp_path / "b.csv").exists() and png.read_bytes() == first
    assert _run([*base, "--out", tmp_path / "a.csv", "--force"], capsys)[0] == 0  # its own figure: replaced
    png.write_bytes(b"\x89PNG\r\n\x1a\n a figure of the user's")
    code, _, err = _run([*base, "--out", tmp_path / "a.csv", "--force"], capsys)
    assert code == 2 and "was not written by antenna-drake" in err
    assert png.read_bytes() == b"\x89PNG\r\n\x1a\n a figure of the user's"


@pytest.mark.parametrize("argv,out", [
    (SIMULATE, "run"),
    (["sweep", "--grid", "roll_deg=0:1:2", "--metrics", "kinematics", "--no-progress"], "s.csv"),
    (["frf", "--direction", "x", "--num-frequencies", "5"], "f.csv"),
    (["calibrate", "--target-hz", "60", "--param", "mass_scale=0.5:3"], "c.yaml"),
], ids=["simulate", "sweep", "frf", "calibrate"])
def test_a_users_file_named_like_the_lock_is_never_truncated_or_deleted(tmp_path, capsys, argv, out):
    lock = tmp_path / f".{out}.lock"
    lock.write_text("my notes, in a hidden file\n")
    before = _snapshot(tmp_path)
    code, _, err = _run([*argv, "--out", tmp_path / out], capsys)
    assert code == 2 and "has the name of its lock file" in err
    assert _snapshot(tmp_path) == before


def test_files_named_like_temporaries_beside_the_output_are_kept(tmp_path, capsys):
    planted = [tmp_path / f".s.csv.{os.getpid()}-0123abcd.tmp", tmp_path / ".s.csv.1_abcdef.tmp",
               tmp_path / f".s.csv.{os.getpid()}_abcdef.tmp"]
    for p in planted:
        p.write_text("mine\n")
    code, _, _ = _run(["sweep", "--grid", "roll_deg=0:1:2", "--metrics", "kinematics", "--no-progress",
                       "--out", tmp_path / "s.csv"], capsys)
    assert code == 0 and all(p.read_text() == "mine\n" for p in planted)


# ----------------------------------------------------------------------
# Every kind of thing at every path of every command
# ----------------------------------------------------------------------
def _chunk_name() -> str:
    from antenna_drake import sweep as sw
    from antenna_drake.config.scenario import load_scenario

    d = Path(tempfile.mkdtemp())
    try:
        sw.run_sweep(sw.make_spec(["roll_deg=0:1:2"]), load_scenario("paper_k1"), d / "r.csv", metrics=["kinematics"],
                     chunk_size=1, progress=False, keep_parts=True)
        return sorted(p.name for p in (d / "r.csv.parts").glob("chunk-*.csv"))[0]
    finally:
        shutil.rmtree(d)


SWEEP = ["sweep", "--grid", "roll_deg=0:1:2", "--metrics", "kinematics", "--chunk-size", "1", "--no-progress"]
PID = os.getpid()
#: (command line with {d} for the folder, the paths it touches relative to {d}).
COMMANDS = {
    "simulate": ([*SIMULATE, "--out", "{d}/run"],
                 ["run", ".run.lock", f".run.{PID}-0123abcd.staging", f".run.old.{PID}-0123abcd",
                  f".run.{PID}-0123abcd.tmp"]),
    "sweep": ([*SWEEP, "--out", "{d}/s.csv"],
              ["s.csv", ".s.csv.lock", "s.csv.parts", "s.csv.parts/manifest.jsonl", "s.csv.parts/{chunk}",
               f".s.csv.{PID}-0123abcd.tmp", f"s.csv.parts/.{{chunk}}.{PID}-0123abcd.tmp"]),
    "frf": (["frf", "--direction", "x", "--num-frequencies", "5", "--out", "{d}/f.csv"],
            ["f.csv", ".f.csv.lock", f".f.csv.{PID}-0123abcd.tmp"]),
    "calibrate": (["calibrate", "--target-hz", "60", "--param", "mass_scale=0.5:3", "--out", "{d}/c.yaml"],
                  ["c.yaml", "c.covariance.yaml", ".c.yaml.lock", ".c.covariance.yaml.lock"]),
    "maps": (["sweep", "--grid", "roll_deg=-2:2:2", "--grid", "pitch_deg=-2:2:2", "--metrics", "static_forces",
              "--no-progress", "--out", "{d}/m.csv", "--maps", "{d}/maps"],
             ["maps", "maps/workspace_maps.png", ".m.csv.lock"]),
}
PLANTS = ["link", "dangling_link", "fifo", "user_file", "hard_link", "user_folder", "copied_marker"]


def _plant(path: Path, kind: str, victim: Path, marker: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "link":
        path.symlink_to(victim)
    elif kind == "dangling_link":
        path.symlink_to(path.parent / "nowhere")
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "user_file":
        path.write_text("a file of the user's that has one of the tool's names\n")
    elif kind == "hard_link":
        os.link(victim, path)
    else:  # a folder of the user's, with (copied_marker) or without antenna-drake's marker copied into it
        path.mkdir()
        (path / "thesis.md").write_text("precious\n")
        if kind == "copied_marker":
            (path / outputs.MARKER).write_bytes(marker)


@pytest.fixture(scope="module")
def tool_files(tmp_path_factory):
    """A real output folder's marker (to copy) and the sweep's first chunk name."""
    d = tmp_path_factory.mktemp("ref")
    with outputs.staged_output_dir(d / "run") as stage:
        outputs.atomic_write_text(stage.path / "thesis.md", "precious\n")
    return {"marker": (d / "run" / outputs.MARKER).read_bytes(), "chunk": _chunk_name()}


def _check_plant(command, rel, kind, force, tool_files, capsys):
    argv, _ = COMMANDS[command]
    d = Path(tempfile.mkdtemp(prefix="plant-"))
    try:
        victim = d / "victim.txt"
        victim.write_text(VICTIM_TEXT)
        target = d / rel.format(chunk=tool_files["chunk"])
        if "parts/" in rel:
            (d / "s.csv.parts").mkdir(exist_ok=True)
        _plant(target, kind, victim, tool_files["marker"])
        planted = _under(_snapshot(d), target)
        code, out, err = _run([a.format(d=d) for a in argv] + (["--force"] if force else []), capsys)
        assert code in (0, 2), (command, rel, kind, force, code, err)
        assert victim.read_text() == VICTIM_TEXT, (command, rel, kind)
        after = _snapshot(d)
        assert {k: after.get(k) for k in planted} == planted, (command, rel, kind, force, err)
        if rel != "maps":  # --maps FOLDER names a folder to write a new figure into; no other planted folder grows
            assert _under(after, target) == planted, (command, rel, kind, force, err)
        assert victim.stat().st_nlink == (2 if kind == "hard_link" else 1)
    finally:
        shutil.rmtree(d, ignore_errors=True)


@pytest.mark.slow
def test_every_kind_of_thing_at_the_lock_and_temporary_paths_of_the_sweep(tool_files, capsys):
    """Exhaustive for the cheapest command: each plant at each path it touches, with and without --force."""
    for rel in COMMANDS["sweep"][1]:
        for kind in PLANTS:
            for force in (False, True):
                _check_plant("sweep", rel, kind, force, tool_files, capsys)


CASES = [(c, rel) for c, (_, rels) in COMMANDS.items() for rel in rels]


@pytest.mark.slow
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=st.sampled_from(CASES), kind=st.sampled_from(PLANTS), force=st.booleans())
def test_nothing_planted_at_any_path_of_any_command_is_changed(tool_files, capsys, case, kind, force):
    _check_plant(case[0], case[1], kind, force, tool_files, capsys)
