"""Run metadata: package versions, machine, scenario, seed (for the metadata.json of an output)."""

from __future__ import annotations

import datetime
import platform
import subprocess
from importlib import metadata as _md
from pathlib import Path

from antenna_drake.config.scenario import scenario_to_yaml


def package_versions() -> dict:
    out = {"python": platform.python_version()}
    for name in ("antenna-drake", "drake", "numpy", "scipy", "matplotlib", "dask", "distributed"):
        try:
            out[name] = _md.version(name)
        except _md.PackageNotFoundError:
            pass
    return out


def git_revision() -> str | None:
    """The checkout's commit (with '+dirty' when modified), or None outside git.

    Only a git work tree whose top level holds this package counts: an
    installed copy inside some other repository (a virtual environment kept
    in a user's project) has no revision of its own and gives None.
    """
    here = Path(__file__).resolve().parents[1]  # the antenna_drake package folder
    try:
        top = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=here, capture_output=True, text=True,
                             timeout=5, stdin=subprocess.DEVNULL)
        if top.returncode != 0 or Path(top.stdout.strip()).resolve() != here.parent:
            return None
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5,
                             stdin=subprocess.DEVNULL)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=5, stdin=subprocess.DEVNULL).stdout.strip()
        return rev.stdout.strip() + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


def run_metadata(scenario=None, seed: int | None = None, extra: dict | None = None) -> dict:
    """A JSON-ready record of what produced a result."""
    d = {
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "versions": package_versions(),
        "git_revision": git_revision(),
        "machine": {"platform": platform.platform(), "processor": platform.processor() or platform.machine()},
        "seed": seed,
    }
    if scenario is not None:
        d["scenario_name"] = scenario.name
        d["scenario_yaml"] = scenario_to_yaml(scenario)
    if extra:
        d.update(extra)
    return d
