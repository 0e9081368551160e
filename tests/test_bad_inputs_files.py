"""The bad-input corpus, files and flags: outputs that are not the tool's, store and model files that are not
regular, waits without a bound, flags that cannot apply together, values that name the wrong field.

Each case exits with status 2 before any work, prints nothing on stdout and ONE line on stderr naming the
option or field, and leaves every file under the test folder as it was (links, FIFOs and hard links
included). Counted with tests/test_bad_inputs.py (test_corpus_size).
"""

import hashlib
import os
import re
import stat
from pathlib import Path

import pytest

from antenna_drake.cli import main

SWEEP = ["sweep", "--grid", "roll_deg=0:1:2", "--metrics", "kinematics", "--no-progress"]
MAPS = ["sweep", "--grid", "roll_deg=-1:1:2", "--grid", "pitch_deg=-1:1:2", "--metrics", "static_forces",
        "--no-progress", "--out", "{tmp}/maps.csv"]
SIM = ["simulate", "--maneuver", "hold", "--duration", "0.01", "--no-plots"]
FRF = ["frf", "--direction", "x", "--num-frequencies", "5"]
CAL = ["calibrate", "--target-hz", "60", "--param", "mass_scale=0.5:3"]
CHUNK = "chunk-00000-0123456789ab.csv"

CASES = [
    # folders without a marker of their own are never replaced
    ([*SIM, "--out", "{tmp}/copied_meta", "--force"], r"--out .*copied_meta: was not written by antenna-drake"),
    (["reproduce", "--only", "kinematics", "--out", "{tmp}/copied_meta", "--force"],
     r"--out .*copied_meta: was not written by antenna-drake"),
    ([*SIM, "--out", "{tmp}/copied_marker", "--force"], r"--out .*copied_marker: was not written by antenna-drake"),
    (["reproduce", "--only", "kinematics", "--out", "{tmp}/copied_marker", "--force"], r"was not written by antenna"),
    ([*SIM, "--out", "{tmp}/edited_run", "--force"], r"--out .*edited_run: holds files .*notes\.md \(changed since\)"),
    ([*SIM, "--out", "{tmp}/added_run", "--force"], r"--out .*added_run: holds files antenna-drake did not write "
                                                    r"\(mine\.txt\)"),
    (["reproduce", "--only", "kinematics", "--out", "{tmp}/edited_run", "--force"], r"notes\.md \(changed since\)"),
    # a lock file's name taken by something else
    ([*SIM, "--out", "{tmp}/ulock"], r"--out .*ulock: .*\.ulock\.lock has the name of its lock file but antenna-drake"),
    ([*SWEEP, "--out", "{tmp}/ulock.csv"], r"--out .*ulock\.csv: .*has the name of its lock file"),
    ([*FRF, "--out", "{tmp}/ulock.csv"], r"--out .*ulock\.csv: .*has the name of its lock file"),
    ([*CAL, "--out", "{tmp}/ulock.yaml"], r"--out .*ulock\.yaml: .*has the name of its lock file"),
    ([*CAL, "--out", "{tmp}/ucov.yaml"], r"--out .*ucov\.covariance\.yaml: .*has the name of its lock file"),
    ([*SWEEP, "--out", "{tmp}/llock.csv"], r"--out .*llock\.csv: its lock file .* is a symbolic link"),
    ([*SIM, "--out", "{tmp}/llock"], r"--out .*llock: its lock file .* is a symbolic link"),
    ([*FRF, "--out", "{tmp}/llock.csv"], r"--out .*llock\.csv: its lock file .* is a symbolic link"),
    ([*SWEEP, "--out", "{tmp}/dlock.csv"], r"--out .*dlock\.csv: its lock file .* is a symbolic link"),
    ([*SWEEP, "--out", "{tmp}/flock.csv"], r"--out .*flock\.csv: .*\.flock\.csv\.lock .* is a FIFO"),
    ([*SIM, "--out", "{tmp}/flock"], r"--out .*flock: .*\.flock\.lock .* is a FIFO"),
    ([*SWEEP, "--out", "{tmp}/hlock.csv"], r"--out .*hlock\.csv: .*is a file with another name too"),
    ([*SIM, "--out", "{tmp}/hlock"], r"--out .*hlock: .*is a file with another name too"),
    ([*SWEEP, "--out", "{tmp}/block.csv"], r"--out .*block\.csv: .*\.block\.csv\.lock .* is a folder"),
    ([*SWEEP, "--out", "{tmp}/elock.csv"], r"--out .*elock\.csv: .*has the name of its lock file"),
    # the sweep's store: names taken by what is not a regular file of the store
    ([*SWEEP, "--out", "{tmp}/mfifo.csv"], r"--out .*mfifo\.csv: .*manifest\.jsonl is a FIFO"),
    ([*SWEEP, "--out", "{tmp}/mdir.csv"], r"--out .*mdir\.csv: .*manifest\.jsonl is a folder"),
    ([*SWEEP, "--out", "{tmp}/mlink.csv"], r"--out .*mlink\.csv: .*manifest\.jsonl is a symbolic link"),
    ([*SWEEP, "--out", "{tmp}/cfifo.csv"], rf"--out .*cfifo\.csv: .*{CHUNK} is a FIFO"),
    ([*SWEEP, "--out", "{tmp}/cdir.csv"], rf"--out .*cdir\.csv: .*{CHUNK} is a folder"),
    ([*SWEEP, "--out", "{tmp}/clink.csv"], rf"--out .*clink\.csv: .*{CHUNK} is a symbolic link"),
    ([*SWEEP, "--out", "{tmp}/mbad.csv"], r"--out .*mbad\.csv: .*has a damaged manifest.*manifest\.jsonl"),
    ([*SWEEP, "--out", "{tmp}/mbad.csv", "--force"], r"--out .*mbad\.csv: .*has a damaged manifest.*never removed"),
    ([*SWEEP, "--out", "{tmp}/notes.csv", "--force"], r"--out .*notes\.csv: .*not written by antenna-drake sweep"),
    # sweep --maps
    ([*MAPS, "--maps", "{tmp}/umaps"], r"--maps .*umaps: .*workspace_maps\.png exists; pass --force"),
    ([*MAPS, "--maps", "{tmp}/umaps", "--force"], r"--maps .*umaps: .*was not written by antenna-drake"),
    ([*MAPS, "--maps", "{tmp}/fmaps", "--force"], r"--maps .*fmaps: .*workspace_maps\.png exists and is not a "
                                                  r"regular file"),
    ([*MAPS, "--maps", "{tmp}/lmaps", "--force"], r"--maps .*lmaps: .*is not a regular file"),
    ([*MAPS, "--maps", "{tmp}/plain"], r"--maps .*plain: exists and is not a folder"),
    ([*MAPS, "--maps", ""], r"--maps: must name a folder"),
    (["sweep", "--grid", "roll_deg=-1:1:2", "--grid", "pitch_deg=-1:1:2", "--metrics", "kinematics", "--out",
      "{tmp}/k.csv", "--maps", "{tmp}/kmaps"], r"--maps draws the actuator forces: give --metrics with static_forces"),
    (["sweep", "--grid", "roll_deg=-1:1:2", "--grid", "pitch_deg=-1:1:2", "--metrics", "modal", "--out",
      "{tmp}/k.csv", "--maps", "{tmp}/kmaps"], r"--maps draws the actuator forces: .*\(this sweep has kinematics, modal\)"),
    # model files and what they refer to
    (["modal", "--set", "model.sdf_url={tmp}/inc_fifo.sdf"], r"model\.sdf_url = .*inc_fifo\.sdf.*refers to part"
                                                              r"\.sdf: is not a regular file"),
    (["modal", "--set", "model.sdf_url={tmp}/inc_deep.sdf"], r"model\.sdf_url = .*inc_deep\.sdf.*level2\.sdf refers "
                                                              r"to \.\./part\.sdf: is not a regular file"),
    (["modal", "--set", "model.sdf_url={tmp}/inc_missing.sdf"], r"model\.sdf_url = .*refers to gone\.sdf: no such"),
    (["modal", "--set", "model.sdf_url={tmp}/inc_dir.sdf"], r"model\.sdf_url = .*refers to models/empty: no such"),
    (["modal", "--set", "model.sdf_url={tmp}/mesh_fifo.urdf"], r"model\.sdf_url = .*refers to mesh\.obj: is not a "
                                                                r"regular file"),
    (["modal", "--set", "model.sdf_url={tmp}/inc_file_url.sdf"], r"model\.sdf_url = .*refers to file://.*part\.sdf"),
    (["modal", "--set", "model.sdf_url={tmp}/not_xml.sdf"], r"model\.sdf_url = .*not_xml\.sdf cannot be parsed as an "
                                                             r"XML model"),
    (["simulate", "--set", "model.sdf_url={tmp}/inc_fifo.sdf", "--out", "{tmp}/never"], r"model\.sdf_url = .*refers"),
    # flags that cannot apply together, and empty values that would mean "none"
    ([*FRF, "--physical-damping", "--damping-ratio", "0.05"], r"--damping-ratio 0\.05 applies to modal damping; "
                                                                r"--physical-damping"),
    ([*FRF, "--physical-damping", "--damping-ratio", "0"], r"--damping-ratio 0 applies to modal damping"),
    (["simulate", "--config", "", "--out", "{tmp}/never"], r"--config must name a run file; got an empty string"),
    (["simulate", "--config", "  ", "--out", "{tmp}/never"], r"--config must name a run file"),
    (["predict", "--study", "table3", "--timeout-s", "5"], r"--timeout-s 5 applies to --scheduler only"),
    (["predict", "--study", "table3", "--timeout-s", "0", "--scheduler", "tcp://127.0.0.1:9"],
     r"--timeout-s = 0 is outside the allowed range \(0, 86400\]"),
    (["predict", "--study", "table3", "--timeout-s", "1e9", "--scheduler", "tcp://127.0.0.1:9"],
     r"--timeout-s = 1e9 is outside the allowed range"),
    (["predict", "--study", "table3", "--scheduler", "ftp://127.0.0.1:9"], r"--scheduler 'ftp://127\.0\.0\.1:9': "
                                                                           r"the scheme 'ftp' is not supported"),
    (["predict", "--study", "table3", "--scheduler", "tcp://127.0.0.1:99999"], r"--scheduler 'tcp://127\.0\.0\.1:"
                                                                               r"99999' is not a scheduler address"),
    (["predict", "--study", "table3", "--scheduler", "tcp://127.0.0.1:9", "--workers", "2"],
     r"--workers applies to local runs"),
    (["predict", "--study", "table3", "--scheduler", "tls://127.0.0.1:9"], r"--scheduler tls://127\.0\.0\.1:9: a "
                                                                           r"tls:// scheduler needs a security file"),
    # values inside a field's type that name the right field and range
    (["simulate", "--config", "{tmp}/run_rate.yaml", "--out", "{tmp}/never"],
     r"simulator_config\.target_realtime_rate = 1e-06 is outside the allowed values 0 .* or \[0\.01, 1e\+06\]"),
    (["simulate", "--config", "{tmp}/run_rate2.yaml", "--out", "{tmp}/never"],
     r"simulator_config\.target_realtime_rate = 0\.005 is outside the allowed values"),
    ([*CAL[:3], "--param", "payload_mass_kg=1:1e300"], r"--param payload_mass_kg=1:1e300: HI = 1e\+300 is outside "
                                                        r"the allowed range of payload_mass_kg \[0, 100000\]"),
    ([*CAL[:3], "--param", "mass_scale=0.5:1000"], r"--param mass_scale=0\.5:1000: HI = 1000 is outside the "
                                                    r"allowed range of mass_scale"),
    ([*CAL[:3], "--param", "leg_stiffness_n_per_m=1e6:1e20"], r"HI = 1e\+20 is outside the allowed range of "
                                                               r"leg_stiffness_n_per_m"),
    (["modal", "--set", "legs.stiffness_n_per_m=1e15"], r"legs\.stiffness_n_per_m = 1e\+15 N/m is stiffer than the "
                                                         r"bushing .* allowed in \[1, 1e\+10\] N/m"),
    (["modal", "--set", "legs.stiffness_n_per_m=1e12"], r"legs\.stiffness_n_per_m = 1e\+12 N/m is stiffer than"),
    (["modal", "--set", "controller=!CascadeControllerConfig"], r"--set controller=!CascadeControllerConfig: wrong "
                                                                 r"type: .*!CascadeControllerConfig \{\}"),
    (["loop", "--set", "controller=!CascadeControllerConfig"], r"--set controller=!CascadeControllerConfig: wrong"),
]


def _make(root: Path) -> None:
    """The things the cases refer to as {tmp}/NAME."""
    from antenna_drake.outputs.files import atomic_write_text
    from antenna_drake.outputs.folders import MARKER, staged_output_dir

    victim = root / "victim.txt"
    victim.write_text("the user's own text\n")
    with staged_output_dir(root / "run_ref") as st:
        atomic_write_text(st.path / "metadata.json", '{"versions": {"antenna-drake": "0.1.0"}}\n')
    for name in ("edited_run", "added_run"):
        with staged_output_dir(root / name) as st:
            atomic_write_text(st.path / "notes.md", "as written\n")
    (root / "edited_run" / "notes.md").write_text("edited by hand afterwards\n")
    (root / "added_run" / "mine.txt").write_text("mine\n")
    for name, files in (("copied_meta", ("metadata.json",)), ("copied_marker", ("metadata.json", MARKER))):
        (root / name).mkdir()
        (root / name / "report.md").write_text("notes\n")
        for f in files:
            (root / name / f).write_bytes((root / "run_ref" / f).read_bytes())
    for name in ("ulock", "ulock.csv", "ulock.yaml", "ucov.covariance.yaml"):
        (root / f".{name}.lock").write_text("my hidden notes\n")
    for name in ("llock.csv", "llock"):
        (root / f".{name}.lock").symlink_to(victim)
    (root / ".dlock.csv.lock").symlink_to(root / "nowhere")
    for name in ("flock.csv", "flock"):
        os.mkfifo(root / f".{name}.lock")
    for name in ("hlock.csv", "hlock"):
        os.link(victim, root / f".{name}.lock")
    (root / ".block.csv.lock").mkdir()
    (root / ".elock.csv.lock").write_text("")
    for name, kind, entry in (("mfifo", "fifo", "manifest.jsonl"), ("mdir", "dir", "manifest.jsonl"),
                              ("mlink", "link", "manifest.jsonl"), ("cfifo", "fifo", CHUNK), ("cdir", "dir", CHUNK),
                              ("clink", "link", CHUNK), ("mbad", "text", "manifest.jsonl")):
        parts = root / f"{name}.csv.parts"
        parts.mkdir()
        p = parts / entry
        {"fifo": lambda p=p: os.mkfifo(p), "dir": lambda p=p: p.mkdir(), "link": lambda p=p: p.symlink_to(victim),
         "text": lambda p=p: p.write_text("my list of things\n")}[kind]()
        if kind == "text":
            (parts / "todo.txt").write_text("mine\n")
    (root / "notes.csv").write_text("a table of the user's\n")
    (root / "umaps").mkdir()
    (root / "umaps" / "workspace_maps.png").write_bytes(b"\x89PNG\r\n\x1a\n a figure of the user's")
    (root / "fmaps").mkdir()
    os.mkfifo(root / "fmaps" / "workspace_maps.png")
    (root / "lmaps").mkdir()
    (root / "lmaps" / "workspace_maps.png").symlink_to(victim)
    (root / "plain").write_text("a file, not a folder\n")
    os.mkfifo(root / "part.sdf")
    (root / "sub").mkdir()
    (root / "models" / "empty").mkdir(parents=True)
    model = '<?xml version="1.0"?>\n<sdf version="1.9"><model name="m">{}</model></sdf>\n'
    (root / "inc_fifo.sdf").write_text(model.format("<include><uri>part.sdf</uri></include>"))
    (root / "sub" / "level2.sdf").write_text(model.format("<include><uri>../part.sdf</uri></include>"))
    (root / "inc_deep.sdf").write_text(model.format("<include><uri>sub/level2.sdf</uri></include>"))
    (root / "inc_missing.sdf").write_text(model.format("<include><uri>gone.sdf</uri></include>"))
    (root / "inc_dir.sdf").write_text(model.format("<include><uri>models/empty</uri></include>"))
    (root / "inc_file_url.sdf").write_text(model.format(f"<include><uri>file://{root}/part.sdf</uri></include>"))
    os.mkfifo(root / "mesh.obj")
    (root / "mesh_fifo.urdf").write_text('<robot name="r"><link name="a"><visual><geometry><mesh filename="mesh.obj"/>'
                                         '</geometry></visual></link></robot>\n')
    (root / "not_xml.sdf").write_text("this is not <xml\n")
    (root / "run_rate.yaml").write_text("duration_s: 0.01\nsimulator_config: {target_realtime_rate: 1.0e-6}\n")
    (root / "run_rate2.yaml").write_text("duration_s: 0.01\nsimulator_config: {target_realtime_rate: 0.005}\n")


def _snapshot(root: Path) -> dict:
    snap = {}
    for dirpath, dirs, names in os.walk(root):
        for n in dirs + names:
            p = Path(dirpath) / n
            s = os.lstat(p)
            body = (os.readlink(p) if stat.S_ISLNK(s.st_mode) else
                    hashlib.sha256(p.read_bytes()).hexdigest() if stat.S_ISREG(s.st_mode) else None)
            snap[str(p.relative_to(root))] = (stat.S_IFMT(s.st_mode), s.st_ino, s.st_nlink, body)
    return snap


@pytest.mark.parametrize("argv,message", CASES, ids=[f"files{i}-{c[0][0]}" for i, c in enumerate(CASES)])
def test_bad_file_or_flag(argv, message, tmp_path, capsys):
    """Exit 2, nothing on stdout, ONE line on stderr that matches, and nothing changed anywhere."""
    _make(tmp_path)
    before = _snapshot(tmp_path)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    try:
        code = main(argv)
    except SystemExit as e:  # argparse usage errors
        code = e.code
    cap = capsys.readouterr()
    assert code == 2, cap.err
    assert cap.out == ""
    assert "Traceback" not in cap.err and cap.err.count("\n") == 1, cap.err
    assert cap.err.startswith("antenna-drake") and "error:" in cap.err
    assert re.search(message, cap.err), cap.err
    assert _snapshot(tmp_path) == before


def _read_input(path):
    from antenna_drake.outputs.files import read_input_bytes

    read_input_bytes(path, "--scenario")


def _lock(path):
    from antenna_drake.outputs.locks import OutputLock

    OutputLock(path).release()


API_CASES = [
    (lambda d: (os.mkfifo(d / "f.yaml"), _read_input(d / "f.yaml")), r"--scenario: .*f\.yaml is a FIFO, not a "
                                                                       r"regular file"),
    (lambda d: ((d / "x").mkdir(), _read_input(d / "x")), r"--scenario: .*x is a folder, not a regular file"),
    (lambda d: _read_input(d / "none.yaml"), r"--scenario: no such file .*none\.yaml"),
    (lambda d: ((d / ".o.lock").write_text("mine"), _lock(d / "o")), r"--out .*o: .*has the name of its lock file"),
    (lambda d: ((d / ".o.lock").symlink_to(d / "v"), _lock(d / "o")), r"--out .*o: its lock file .* is a symbolic"),
]


@pytest.mark.parametrize("call,message", API_CASES, ids=[f"files-api{i}" for i in range(len(API_CASES))])
def test_bad_file_api_input(call, message, tmp_path):
    with pytest.raises(Exception, match=message):
        call(tmp_path)
