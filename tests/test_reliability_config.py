"""The configuration layer without holes: plausibility, YAML traps, merge keys, run checks, provenance."""

import dataclasses
import importlib.util
import shutil
import subprocess
from pathlib import Path

import pytest

from antenna_drake.config import plausibility, yaml_io
from antenna_drake.config.scenario import load_scenario, shipped_scenarios
from antenna_drake.config.validation import ConfigError

DATA = Path(__file__).resolve().parent / "data"


@pytest.mark.parametrize("name", [*shipped_scenarios(), str(DATA / "small_stiff_hexapod.yaml")])
def test_every_scenario_the_project_ships_is_plausible(name):
    plausibility.check_scenario(load_scenario(name))


def _with(s, section, **fields):
    return dataclasses.replace(s, **{section: dataclasses.replace(getattr(s, section), **fields)})


@pytest.mark.parametrize("section, bad, good, message", [
    ("platform", {"mass_kg": 0.99e-6, "inertia_kg_m2": [1e-12] * 3 + [0] * 3},
     {"mass_kg": 1.0e-6, "inertia_kg_m2": [1e-12] * 3 + [0] * 3}, "lighter than any real body"),
    ("upper_link", {"inertia_kg_m2": [0.99e-13, 1e-3, 1e-3, 0, 0, 0]}, {"inertia_kg_m2": [1e-13, 1e-3, 1e-3, 0, 0, 0]},
     "smallest principal moment 9.9e-14"),
    ("legs", {"stiffness_n_per_m": 0.99}, {"stiffness_n_per_m": 1.0}, r"legs\.stiffness_n_per_m = 0\.99 N/m is outside"),
    ("bushing", {"force_stiffness_n_per_m": 1.99e7}, {"force_stiffness_n_per_m": 2.0e7}, "softer than the legs it closes"),
    ("actuator", {"coulomb_friction_n": 60000.0}, {"coulomb_friction_n": 59999.0}, "could never move"),
])
def test_each_plausibility_bound_is_where_it_says(scenario_k1, section, bad, good, message):
    """Just beyond each bound is refused, on it accepted: the bound is the one the message states."""
    with pytest.raises(ConfigError, match=message):
        plausibility.check_scenario(_with(scenario_k1, section, **bad))
    plausibility.check_scenario(_with(scenario_k1, section, **good))


def test_radius_of_gyration_joins_mass_and_inertia(scenario_k1):
    """I = m r^2: r = 100 m is accepted, r = 101 m refused, whatever the absolute size."""
    m = 2.0
    for r, ok in ((100.0, True), (101.0, False)):
        s = _with(scenario_k1, "platform", mass_kg=m, inertia_kg_m2=[m * r**2] * 3 + [0, 0, 0])
        if ok:
            plausibility.check_scenario(s)
        else:
            with pytest.raises(ConfigError, match=r"radius of gyration sqrt\(I / m\) = 101 m"):
                plausibility.check_scenario(s)


def test_yaml_merge_keys_may_be_overridden_but_not_repeated():
    d = yaml_io.parse_mapping("base: &b {x: 1, y: 2}\nc:\n  <<: *b\n  x: 3\n", "t")
    assert d["c"] == {"x": 3, "y": 2}
    with pytest.raises(ConfigError, match="duplicate key 'x'"):
        yaml_io.parse_mapping("c:\n  x: 1\n  x: 2\n", "t")


@pytest.mark.parametrize("text, ok", [("a: 1:30", False), ("a: '1:30'", True), ("a: 017", False), ("a: 17", True),
                                      ("a: 0x11", True), ("a: 0", True), ("a: 0.17", True), ("a: 12:30:00", False)])
def test_yaml_1_1_numbers_that_surprise_are_refused(text, ok):
    if ok:
        yaml_io.parse_mapping(text, "t")
    else:
        with pytest.raises(ConfigError, match="is a YAML 1.1 (base-60|octal) number"):
            yaml_io.parse_mapping(text, "t")


def test_depth_is_checked_without_recursion():
    deep = "a: " + "[" * 100_000 + "]" * 100_000
    with pytest.raises(ConfigError, match="t: nested deeper than 32 levels"):
        yaml_io.parse_mapping(deep, "t")
    yaml_io.parse_mapping("a: " + "[" * 31 + "]" * 31, "t")  # 32 levels with the top mapping


def _load_metadata_module(path: Path):
    spec = importlib.util.spec_from_file_location("metadata_copy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_git_revision_is_only_the_packages_own_checkout(tmp_path):
    """A copy installed inside someone else's repository must not report that repository's commit."""
    src = Path(__file__).resolve().parent.parent / "antenna_drake" / "outputs" / "metadata.py"

    def repo(root: Path, package_dir: Path) -> str:
        root.mkdir(parents=True)
        (package_dir / "outputs").mkdir(parents=True, exist_ok=True)
        shutil.copy(src, package_dir / "outputs" / "metadata.py")
        git = ["git", "-C", str(root), "-c", "user.name=t", "-c", "user.email=t@t"]
        subprocess.run(["git", "init", "-q", str(root)], check=True)
        subprocess.run([*git, "add", "-A"], check=True)
        subprocess.run([*git, "commit", "-qm", "x"], check=True)
        return subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()

    own = tmp_path / "own"
    head = repo(own, own / "antenna_drake")
    assert _load_metadata_module(own / "antenna_drake" / "outputs" / "metadata.py").git_revision() == head
    other = tmp_path / "project"
    repo(other, other / "venv" / "site-packages" / "antenna_drake")
    assert _load_metadata_module(other / "venv" / "site-packages" / "antenna_drake" / "outputs" /
                                 "metadata.py").git_revision() \
        is None
