"""Fuzzing the command line and the scenario files (hypothesis; 560 examples, in-process through ``main``).

Commands that are cheap at any input: ``info``, ``modal --method rigid_loop``, ``frf --method rigid_loop``,
``export-sdf`` and ``simulate`` with at least one invalid argument (it must refuse before simulating). Every
example asserts:

* the exit status is 0, 2 or 3 (never 1, an internal error) and stderr holds no traceback;
* a refusal (2) prints nothing on stdout and exactly one line on stderr naming what is wrong;
* ``--json`` with status 0 prints one strict JSON object (no NaN/Infinity tokens);
* nothing is written outside ``--out``, and the earlier outputs in the sandbox (antenna-drake's own and a
  user's file, folder, FIFO and symbolic link) stay byte-identical unless the example replaced one of
  antenna-drake's own with ``--force`` and succeeded.
"""

import contextlib
import io as stdio
import json
import os
import shutil
import uuid
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from antenna_drake import outputs as io
from antenna_drake.cli import main
from antenna_drake.config.scenario import scenario_dir

EXAMPLES_COMMAND_LINE = 360
EXAMPLES_SCENARIO = 200

JUNK = ["nan", "inf", "-inf", "1e308", "-1e308", "1e-300", "-1e-300", "0", "-0", "", " ", "abc", "1e400", "0x10",
        "1_0", "1:30", "017", "--json", "-1", "2^63", "9223372036854775808", "1e3", "5.5", "[1, 2]", "~", "{a: 1}",
        "!!binary aGk=", "&a [*a]", "'quoted'", "\u00e9", "\x00", "a\nb"]


def numbers(lo: float, hi: float):
    """Option values: half in range, the rest out of it or not numbers at all."""
    valid = st.floats(lo, hi).map(repr)
    return st.one_of(valid, valid, valid, st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.integers(-10**20, 10**20).map(str), st.sampled_from(JUNK))


#: --set keys with the values of a plausible mechanism (the fuzz mixes in others).
SCENARIO_KEYS = {
    "legs.stiffness_n_per_m": numbers(5e6, 1e8), "legs.damping_n_s_per_m": numbers(0, 1e4),
    "legs.force_limit_n": numbers(1e4, 1e5), "platform.mass_kg": numbers(30, 200),
    "payload.mass_kg": st.just("0"), "payload.com_m": st.just("[0, 0, 0.1]"),
    "upper_link.com_offset_m": numbers(0, 0.5), "lower_link.mass_kg": numbers(1, 10),
    "home_height_m": numbers(1.2, 1.3), "gravity_m_s2": st.sampled_from(["[0, 0, -9.81]", "[0, 0, 0]", "[0, 0]"]),
    "bushing.force_stiffness_n_per_m": numbers(1e9, 1e11), "limits.max_jacobian_condition": numbers(10, 1e3),
    "limits.universal_angle_limit_deg": numbers(40, 89), "layout.platform_radius_m": numbers(0.5, 0.6),
    "layout.base_pair_separation_deg": numbers(20, 30), "actuator.screw_lead_m": numbers(0.01, 0.03),
    "actuator.coulomb_friction_n": numbers(0, 1e3), "platform.inertia_kg_m2": st.sampled_from(
        ["[17, 10, 10, 0, 0, 0]", "[1e9, 1e9, 1e9, 0, 0, 0]", "[1, 1, 10, 0, 0, 0]", "[0, 0]", "[1e-300, 1, 1, 0, 0, 0]"]),
    "name": st.sampled_from(["fuzzed", "", "a--b", "x" * 300, "tab\there"]),
    "description": st.sampled_from(["fuzzed", "a -- b"]),
    "model.sdf_url": st.sampled_from(["", "/dev/zero", "/no/such.sdf", "package://nope/x.sdf", "/tmp"]),
    "leg_model": st.sampled_from(["series_elastic", "ideal_force", "nosuch"]),
    "controller": st.sampled_from(["!CascadeControllerConfig {}", "!Nope {}", "~"]),
    "platform": st.sampled_from(["~", "{}", "1"]), "legs.nosuch": st.just("1"), "nosuch": st.just("1"),
    "base_scenario": st.just("paper_k2"), "layout.": st.just("1"),
}


@st.composite
def overrides(draw):
    out = []
    for _ in range(draw(st.integers(0, 2))):
        key = draw(st.sampled_from(sorted(SCENARIO_KEYS)))
        value = draw(st.one_of(SCENARIO_KEYS[key], SCENARIO_KEYS[key], st.sampled_from(JUNK)))
        out += ["--set", f"{key}={value}"]
    return out


def out_choice(sandbox: Path, suffix: str):
    return st.sampled_from(["new", "new_deep", "earlier_own", "earlier_foreign", "fifo", "link", "folder",
                            "under_file"]).map(lambda kind: (kind, suffix))


def _out_path(sandbox: Path, kind: str, suffix: str) -> Path:
    fresh = sandbox / "new" / uuid.uuid4().hex
    return {"new": fresh.with_suffix(suffix), "new_deep": fresh / "a" / ("b" + suffix),
            "earlier_own": sandbox / "earlier" / ("own" + (suffix or "_run")),
            "earlier_foreign": sandbox / "earlier" / ("foreign" + (suffix or "_run")),
            "fifo": sandbox / "earlier" / ("fifo" + suffix), "link": sandbox / "earlier" / ("link" + suffix),
            "folder": sandbox / "earlier" / "folder", "under_file": sandbox / "earlier" / "plain" / ("x" + suffix)}[kind]


@st.composite
def command_lines(draw, sandbox: Path):
    """(argv, --out path or None, True when the command must refuse)."""
    cmd = draw(st.sampled_from(["info", "modal", "frf", "export-sdf", "simulate"]))
    argv, out, must_refuse = [cmd], None, False
    if draw(st.booleans()):
        argv += ["--scenario", draw(st.sampled_from(["paper_k1", "paper_k2", "paper_10t", "nosuch",
                                                     str(sandbox / "earlier" / "s.yaml"), "/dev/null", ""]))]
    argv += draw(overrides())
    pose = [("--roll-deg", numbers(-30, 30)), ("--pitch-deg", numbers(-30, 30)),
            ("--leg-stiffness", numbers(1e5, 1e9))]
    options = {
        "info": [],
        "modal": pose,
        "frf": pose + [("--direction", st.sampled_from(["x", "y", "z", "w", ""])),
                       ("--amplitude-n", numbers(1, 1e4)), ("--damping-ratio", numbers(0, 0.99)),
                       ("--f-min-hz", numbers(0, 50)), ("--f-max-hz", numbers(1, 500)),
                       ("--num-frequencies", st.one_of(st.integers(2, 300).map(str), numbers(-5, 1e6)))],
        "export-sdf": [],
        "simulate": [("--duration", numbers(0.001, 1)), ("--seed", numbers(0, 1e6)),
                     ("--model-scale", numbers(0.1, 10)), ("--bushing-stiffness", numbers(1e6, 1e13)),
                     ("--maneuver", st.sampled_from(["paper", "hold", "loop", ""])),
                     ("--controller", st.sampled_from(["cascade", "pd_legs", "nosuch"])),
                     ("--wind-speed-m-s", numbers(0, 60)), ("--max-saturation-time-s", numbers(0, 10))],
    }[cmd]
    for name, values in draw(st.lists(st.sampled_from(options), max_size=4, unique_by=lambda o: o[0])
                             if options else st.just([])):
        argv += [name, draw(values)]
    if cmd == "frf" and "--direction" not in argv:
        argv += ["--direction", "x"]
    if cmd in ("modal", "frf"):
        argv += ["--method", "rigid_loop"]
    if cmd in ("modal", "frf", "export-sdf", "simulate") and (cmd in ("export-sdf", "simulate") or draw(st.booleans())):
        suffix = {"modal": ".csv", "frf": ".csv", "export-sdf": ".sdf", "simulate": ""}[cmd]
        kind, suffix = draw(out_choice(sandbox, suffix))
        out = _out_path(sandbox, kind, suffix)
        argv += ["--out", str(out)]
        if draw(st.booleans()):
            argv.append("--force")
    if cmd == "simulate":  # one argument that must stop it before it simulates
        argv += draw(st.sampled_from([["--duration", "-1"], ["--seed", "x"], ["--model-scale", "0"],
                                      ["--set", "legs.stiffness_n_per_m=-1"], ["--set", "platform.mass_kg=1e-300"],
                                      ["--config", str(sandbox / "earlier" / "bad_run.yaml")],
                                      ["--law", "pd_legs", "--controller", "cascade"],
                                      ["--set", "duration_s=1e-9"], ["--maneuver", "nosuch"]]))
        must_refuse = True
    if draw(st.integers(0, 19)) == 0:
        argv.insert(draw(st.integers(1, len(argv))), draw(st.sampled_from(JUNK + ["--bogus", "--json"])))
    if draw(st.booleans()):
        argv.append("--json")
    return argv, out, must_refuse


def _snapshot(root: Path) -> dict:
    snap = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = str(p.relative_to(root))
            if p.is_symlink():
                snap[rel] = ("link", os.readlink(p))
            elif p.is_file():
                snap[rel] = ("file", p.read_bytes())
            else:
                snap[rel] = ("other", None)
    return snap


def _run(argv):
    out, err = stdio.StringIO(), stdio.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as e:  # argparse
            code = e.code
    return code, out.getvalue(), err.getvalue()


def _strict_loads(text):
    def reject(token):
        raise AssertionError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=reject)


def _check(argv, code, stdout, err, must_refuse=False):
    what = f"{argv}: exit {code}\nstdout {stdout[:300]!r}\nstderr {err[:600]!r}"
    assert code in (0, 2, 3), what
    assert "Traceback" not in err and "internal error" not in err, what
    if must_refuse:
        assert code == 2, what
    if code == 2:
        lines = [ln for ln in err.splitlines() if not ln.startswith("antenna-drake: note:")]
        assert stdout == "" and len(lines) == 1 and "error:" in lines[0] and lines[0].startswith("antenna-drake"), what
    if code == 0 and "--json" in argv and "--help" not in argv:
        assert isinstance(_strict_loads(stdout), dict), what


def _make_sandbox(root: Path) -> Path:
    earlier = root / "earlier"
    earlier.mkdir(parents=True)
    (root / "new").mkdir()
    assert main(["modal", "--method", "rigid_loop", "--out", str(earlier / "own.csv")]) == 0
    assert main(["export-sdf", "--out", str(earlier / "own.sdf")]) == 0
    with io.staged_output_dir(earlier / "own_run", command="simulate") as st_:
        io.atomic_write_text(st_.path / "summary.json", "{}\n")
    for suffix in (".csv", ".sdf"):
        (earlier / f"foreign{suffix}").write_text("a user's file\n")
        os.mkfifo(earlier / f"fifo{suffix}")
        os.symlink(earlier / f"foreign{suffix}", earlier / f"link{suffix}")
    (earlier / "foreign_run").mkdir()
    (earlier / "foreign_run" / "thesis.tex").write_text("precious")
    os.mkfifo(earlier / "fifo")
    os.symlink(earlier / "foreign_run", earlier / "link")
    (earlier / "folder").mkdir()
    (earlier / "folder" / "keep.txt").write_text("keep")
    (earlier / "plain").write_text("a file, not a folder")
    (earlier / "s.yaml").write_text("base_scenario: paper_k1\nname: fuzz_base\nhome_height_m: 1.3\n")
    (earlier / "bad_run.yaml").write_text("maneuver: paper\nmaneuver: hold\n")
    return root


def _allowed_changes(before: dict, after: dict, sandbox: Path, out: Path | None, code: int) -> None:
    changed = {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)}
    if out is None or code != 0:
        assert not changed, f"written without success: {sorted(changed)[:5]}"
        return
    rel = out.relative_to(sandbox)
    inside = [str(p) for p in [rel, *rel.parents] if str(p) != "."]
    for k in changed:
        assert k in inside or any(k.startswith(i + "/") for i in inside[:1]), f"{k} written outside --out {rel}"
    assert not any(k.startswith(("earlier/foreign", "earlier/fifo", "earlier/link", "earlier/folder",
                                 "earlier/plain")) for k in changed), sorted(changed)


def _clean_new(sandbox: Path) -> None:
    for p in (sandbox / "new").iterdir():
        shutil.rmtree(p) if p.is_dir() else p.unlink()


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory):
    return _make_sandbox(tmp_path_factory.mktemp("fuzz"))


@settings(max_examples=EXAMPLES_COMMAND_LINE, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@pytest.mark.slow
@given(data=st.data())
def test_fuzz_command_lines(sandbox, data):
    argv, out, must_refuse = data.draw(command_lines(sandbox))
    before = _snapshot(sandbox)
    code, stdout, err = _run(argv)
    _check(argv, code, stdout, err, must_refuse)
    _allowed_changes(before, _snapshot(sandbox), sandbox, out, code)
    _clean_new(sandbox)


# ----------------------------------------------------------------------
# Scenario files
# ----------------------------------------------------------------------
SHIPPED = yaml.safe_load((scenario_dir() / "paper_k1.yaml").read_text())
LEAVES = []


def _leaves(d, path=()):
    for k, v in d.items():
        LEAVES.append(path + (k,))
        if isinstance(v, dict):
            _leaves(v, path + (k,))


_leaves(SHIPPED)
VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30),
                   st.sampled_from([None, True, "", "x", [], {}, [1, 2], [[1, 2, 3]] * 6, {"a": 1}, 1e308, -1e308,
                                    1e-300, 0, [0.0] * 6, [1e308] * 6, [1e-300] * 6, "series_elastic"]),
                   st.lists(st.floats(-1e9, 1e9), min_size=0, max_size=7))


@st.composite
def scenario_texts(draw):
    data = json.loads(json.dumps(SHIPPED))  # a deep copy
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(LEAVES))
        node = data
        for k in path[:-1]:
            if not isinstance(node.get(k), dict):
                break
            node = node[k]
        else:
            action = draw(st.sampled_from(["scale"] * 5 + ["set"] * 3 + ["delete", "unknown"]))
            value = node.get(path[-1])
            if action == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
                node[path[-1]] = value * draw(st.floats(0.95, 1.05))
            elif action == "scale" and isinstance(value, list) and all(isinstance(x, float) for x in value):
                node[path[-1]] = [x * draw(st.floats(0.95, 1.05)) for x in value]
            elif action in ("set", "scale"):
                node[path[-1]] = draw(VALUES)
            elif action == "delete":
                node.pop(path[-1], None)
            else:
                node[path[-1] + "x"] = 1
    if draw(st.integers(0, 3)) == 0:
        data["base_scenario"] = draw(st.sampled_from(["paper_k1", "paper_10t", "nosuch", "", "/dev/null"]))
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    tweak = draw(st.sampled_from(["none"] * 6 + ["duplicate", "truncate", "bom", "tabs", "binary"]))
    if tweak == "duplicate":
        text += "home_height_m: 1.2\n"
    elif tweak == "truncate":
        text = text[: draw(st.integers(0, len(text)))]
    elif tweak == "bom":
        text = "\ufeff" + text
    elif tweak == "tabs":
        text = text.replace("  ", "\t", 1)
    elif tweak == "binary":
        text = text[:40] + "\x00" + text[40:]
    return text


@settings(max_examples=EXAMPLES_SCENARIO, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@pytest.mark.slow
@given(text=scenario_texts(), command=st.sampled_from([["info", "--json"], ["modal", "--method", "rigid_loop"]]))
def test_fuzz_scenario_files(sandbox, text, command):
    path = sandbox / "new" / "scenario.yaml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    before = _snapshot(sandbox)
    argv = [*command, "--scenario", str(path)]
    code, stdout, err = _run(argv)
    _check(argv, code, stdout, err)
    _allowed_changes(before, _snapshot(sandbox), sandbox, None, code)
    _clean_new(sandbox)


def test_fuzz_examples_total():
    assert EXAMPLES_COMMAND_LINE + EXAMPLES_SCENARIO >= 500
