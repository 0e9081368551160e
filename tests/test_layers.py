"""Layers: computation modules load no matplotlib, general modules load no paper layer, old paths still work."""

import subprocess
import sys

import pytest

GENERAL = ["antenna_drake.motion", "antenna_drake.calibration", "antenna_drake.loads", "antenna_drake.analysis.modal",
           "antenna_drake.analysis.frf", "antenna_drake.analysis.workspace", "antenna_drake.analysis.defaults",
           "antenna_drake.closed_form", "antenna_drake.kinematics", "antenna_drake.scenario",
           "antenna_drake.uncertainty.inputs", "antenna_drake.uncertainty.metrics", "antenna_drake.uncertainty.engine",
           "antenna_drake.uncertainty.propagation", "antenna_drake.config.uncertainty"]
COMPUTATION = GENERAL + ["antenna_drake.paper.tables", "antenna_drake.paper.forces", "antenna_drake.paper.calibration",
                         "antenna_drake.paper.hypotheses", "antenna_drake.paper.predictions",
                         "antenna_drake.paper.band_studies", "antenna_drake.workspace_maps"]


def _loaded_after_import(modules):
    code = ("import sys\n" + "".join(f"import {m}\n" for m in modules) +
            "print(','.join(sorted(k for k in sys.modules if k.startswith(('matplotlib', 'antenna_drake.paper')))))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(filter(None, r.stdout.strip().split(",")))


def test_computation_modules_import_no_matplotlib():
    loaded = _loaded_after_import(COMPUTATION)
    assert not {m for m in loaded if m.startswith("matplotlib")}


def test_general_modules_import_no_paper_layer():
    loaded = _loaded_after_import(GENERAL)
    assert not {m for m in loaded if m.startswith("antenna_drake.paper")}


@pytest.mark.parametrize("old,new,names", [
    ("antenna_drake.plots_kinematics", "antenna_drake.plots.kinematics", ["plot_motion_forms", "plot_workspace"]),
    ("antenna_drake.plots_dynamics", "antenna_drake.plots.forces", ["plot_figures_7_8", "plot_leg_forces"]),
    ("antenna_drake.control.plots", "antenna_drake.plots.control", ["plot_tracking_error", "plot_actuator_forces"]),
    ("antenna_drake.workspace_maps", "antenna_drake.plots.workspace_maps", ["plot_workspace_maps"]),
    ("antenna_drake.analysis.tables", "antenna_drake.plots.modal", ["plot_frf", "plot_mode_shapes"]),
    ("antenna_drake.analysis.tables", "antenna_drake.paper.tables", ["table3", "table4", "format_table3"]),
    ("antenna_drake.paper_values", "antenna_drake.paper.values", ["TABLE2_MAX_FORCE_N", "TABLE4", "HARMONIC_FORCE_N"]),
    ("antenna_drake.calibration", "antenna_drake.paper.calibration", ["calibrate_paper", "calibrated_scenario_yaml"]),
    ("antenna_drake.motion", "antenna_drake.paper.forces", ["table2_study"]),
    ("antenna_drake.reproduce", "antenna_drake.paper.reproduce", ["run", "STUDIES", "ReproduceOptions"]),
])
def test_old_import_paths_give_the_same_objects(old, new, names):
    import importlib

    o, n = importlib.import_module(old), importlib.import_module(new)
    for name in names:
        assert getattr(o, name) is getattr(n, name), name
    with pytest.raises(AttributeError):
        _ = o.no_such_name


def test_numpy_layers_load_no_drake_systems():
    """Issue 11: kinematics, the closed form and the scenario configuration are numpy-only."""
    code = ("import sys\nimport antenna_drake.kinematics, antenna_drake.closed_form, antenna_drake.scenario\n"
            "print(','.join(sorted(k for k in sys.modules if k.startswith(('pydrake.systems', 'matplotlib')))))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == ""


# Each package and the packages it must never import (directly or inside a function): the layer diagram of the
# README from the bottom up. A lower layer importing an upper one would be a cycle in the making.
FORBIDDEN_IMPORTS = {
    "config": ("analysis", "control", "loop_analysis", "sweep", "uncertainty", "paper", "plots", "cli", "orbits"),
    "analysis": ("control", "loop_analysis", "sweep", "uncertainty", "paper", "plots", "cli", "orbits"),
    "control": ("loop_analysis", "sweep", "uncertainty", "paper", "plots", "cli", "orbits"),
    "loop_analysis": ("uncertainty", "paper", "plots", "cli", "orbits"),
    "orbits": ("sweep", "uncertainty", "paper", "plots", "cli"),
    "sweep": ("paper", "plots", "cli"),
    "uncertainty": ("paper", "plots", "cli"),
    "paper": ("cli",),
    "plots": ("paper", "cli"),
}


# Old import paths kept for users' scripts: re-exports only (checked below), exempt from the layer rule.
SHIMS = ("antenna_drake/analysis/tables.py", "antenna_drake/control/plots.py")


def test_old_import_path_shims_only_re_export():
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    for shim in SHIMS:
        body = ast.parse((root / shim).read_text()).body
        kinds = {type(n).__name__ for n in body[1:]}  # after the docstring
        assert kinds <= {"ImportFrom", "Import", "Assign"}, (shim, kinds)
        assert all(n.targets[0].id == "__all__" for n in body[1:] if isinstance(n, ast.Assign)), shim


def _imported_antenna_modules(path):
    import ast

    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "antenna_drake":
                yield from (f"antenna_drake.{a.name}" for a in node.names)
            else:
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names)


@pytest.mark.parametrize("package", sorted(FORBIDDEN_IMPORTS))
def test_no_package_imports_a_layer_above_it(package):
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "antenna_drake" / package
    bad = []
    for f in sorted(root.rglob("*.py")):
        if str(f.relative_to(root.parents[1])) in SHIMS:
            continue
        for mod in _imported_antenna_modules(f):
            parts = mod.split(".")
            if parts[0] == "antenna_drake" and len(parts) > 1 and parts[1] in FORBIDDEN_IMPORTS[package]:
                bad.append(f"{f.relative_to(root.parents[1])} imports {mod}")
    assert not bad, bad


def test_no_module_over_600_lines():
    """Issue 11: one concept per module; none of the package's modules is longer than 600 lines."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "antenna_drake"
    long = {str(f.relative_to(root)): n for f in root.rglob("*.py") if (n := len(f.read_text().splitlines())) > 600}
    assert not long, long
