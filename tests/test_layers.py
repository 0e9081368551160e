"""Layers: every module of the package has a layer and imports only from its own layer or below; old paths warn.

An import is any ``import``/``from`` statement, at module top or inside a function (a lazy import is still a
dependency), and any string constant that names a module of the package (what ``importlib.import_module`` or a
deprecation shim loads). A call of ``import_module``/``__import__`` whose argument is not such a string is
refused outside the two places that load by name on purpose (the command-line parser, the shim helper).
"""

import ast
import re
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "antenna_drake"

# The layers from the bottom up (docs/architecture.md draws them). A module belongs to the first entry that names
# it or a package holding it: an exact module name beats its package (``antenna_drake.control.plots`` is an old
# path of a figure module, so it sits in the plots layer).
LAYERS = [
    ("foundation", ["antenna_drake", "antenna_drake.rotations", "antenna_drake.signals", "antenna_drake.deprecation",
                    "antenna_drake.progress", "antenna_drake.pointing", "antenna_drake.data", "antenna_drake.outputs"]),
    ("kinematics", ["antenna_drake.kinematics", "antenna_drake.io", "antenna_drake.output_folders"]),
    ("config", ["antenna_drake.config", "antenna_drake.scenario", "antenna_drake.runs", "antenna_drake.scenarios"]),
    ("models", ["antenna_drake.closed_form", "antenna_drake.loads", "antenna_drake.parameters", "antenna_drake.motion",
                "antenna_drake.sdf_model", "antenna_drake.sdf", "antenna_drake.plant", "antenna_drake.drake_dynamics",
                "antenna_drake.metadata", "antenna_drake.outputs.metadata"]),
    ("analysis", ["antenna_drake.analysis", "antenna_drake.calibration"]),
    ("control", ["antenna_drake.control", "antenna_drake.drive_envelope"]),
    ("sweep", ["antenna_drake.sweep", "antenna_drake.workspace_maps"]),
    ("loop_analysis", ["antenna_drake.loop_analysis", "antenna_drake.sizing", "antenna_drake.orbits"]),
    ("uncertainty", ["antenna_drake.uncertainty"]),
    ("plots", ["antenna_drake.plots", "antenna_drake.plots_kinematics", "antenna_drake.plots_dynamics",
               "antenna_drake.control.plots"]),
    ("paper", ["antenna_drake.paper", "antenna_drake.report", "antenna_drake.paper_values", "antenna_drake.reproduce",
               "antenna_drake.analysis.tables"]),
    ("cli", ["antenna_drake.cli"]),
]
RANK = {name: i for i, (name, _) in enumerate(LAYERS)}

# Imports that break the layers today, each with what removes it. The test fails on any other break, and on an
# entry here that no longer breaks anything (then delete it).
KNOWN_BREAKS: set[tuple[str, str]] = set()

# Modules that load other modules by a name computed at run time (checked otherwise: COMMAND_MODULES are the
# command modules; the shims' targets are string constants found here like any other).
DYNAMIC_LOADERS = {"antenna_drake.cli", "antenna_drake.deprecation", "antenna_drake.outputs"}

_MODULE_STRING = re.compile(r"^antenna_drake(\.\w+)+$")


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = f.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


MODULES = _modules()


def layer_of(module: str) -> str | None:
    for name, members in LAYERS:
        if module in members:
            return name
    best = None
    for name, members in LAYERS:
        for m in members:
            if module.startswith(m + ".") and m != "antenna_drake" and (best is None or len(m) > len(best[1])):
                best = (name, m)
    return best[0] if best else None


def _resolve(dotted: str) -> str | None:
    """The package module that ``dotted`` (a module, or a name in one) lives in."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in MODULES:
            return ".".join(parts[:k])
    return None


def imports_of(module: str) -> tuple[set[str], list[str]]:
    """(package modules ``module`` imports, anywhere in it; dynamic loads that cannot be checked)."""
    path = MODULES[module]
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found, dynamic = [], []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            found += [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        elif isinstance(node, ast.Import):
            found += [a.name for a in node.names]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and _MODULE_STRING.match(node.value):
            found.append(node.value)
        elif isinstance(node, ast.Call):
            fn = node.func
            called = fn.attr if isinstance(fn, ast.Attribute) else fn.id if isinstance(fn, ast.Name) else ""
            if called in ("import_module", "__import__") and not (
                    node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
                dynamic.append(f"{path.name}:{node.lineno}" if not path.is_relative_to(ROOT) else f"{path.relative_to(ROOT)}:{node.lineno}")
    resolved = {r for f in found if f.startswith("antenna_drake") and (r := _resolve(f)) and r != module}
    return resolved, dynamic


def test_every_module_has_a_layer():
    assert not [m for m in MODULES if layer_of(m) is None], "add these modules to LAYERS in tests/test_layers.py"


def test_no_module_imports_a_layer_above_it():
    breaks, dynamic = set(), []
    for module in MODULES:
        found, dyn = imports_of(module)
        if module not in DYNAMIC_LOADERS:
            dynamic += dyn
        for target in found:
            if RANK[layer_of(target)] > RANK[layer_of(module)]:
                breaks.add((module, target))
    assert not dynamic, f"imports by a computed name cannot be checked: {dynamic}"
    new = {f"{a} ({layer_of(a)}) imports {b} ({layer_of(b)})" for a, b in breaks - KNOWN_BREAKS}
    assert not new, sorted(new)
    assert not KNOWN_BREAKS - breaks, f"fixed, remove from KNOWN_BREAKS: {sorted(KNOWN_BREAKS - breaks)}"


def test_the_checker_finds_lazy_and_string_imports(tmp_path, monkeypatch):
    """The walker sees an import inside a function, a relative import and an importlib string."""
    f = tmp_path / "probe.py"
    f.write_text("import importlib\n\ndef f():\n    from antenna_drake.paper import values\n"
                 "    return importlib.import_module('antenna_drake.plots.control')\n"
                 "from .common import emit\n\ndef g(name):\n    return importlib.import_module(name)\n")
    monkeypatch.setitem(MODULES, "antenna_drake.cli.probe", f)
    found, dynamic = imports_of("antenna_drake.cli.probe")
    assert {"antenna_drake.paper.values", "antenna_drake.plots.control", "antenna_drake.cli.common"} <= found
    assert len(dynamic) == 1 and dynamic[0].endswith(":9")


def test_command_modules_are_command_modules():
    import antenna_drake.cli as cli

    for m in cli.COMMAND_MODULES:
        assert f"antenna_drake.cli.{m}" in MODULES, m


def _loaded_after(code: str, prefixes: tuple[str, ...]) -> set[str]:
    code = ("import sys\n" + code + f"\nprint(','.join(sorted(k for k in sys.modules if k.startswith({prefixes!r}))))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(filter(None, r.stdout.strip().split(",")))


def _below(layer: str) -> list[str]:
    return [m for m in MODULES if "." in m and layer_of(m) is not None and RANK[layer_of(m)] < RANK[layer]]


def test_computation_modules_import_no_matplotlib():
    computation = _below("plots")
    loaded = _loaded_after("".join(f"import {m}\n" for m in computation), ("matplotlib",))
    assert not loaded


def test_general_modules_import_no_paper_layer():
    general = [m for m in _below("paper") if layer_of(m) != "plots"]
    assert not _loaded_after("".join(f"import {m}\n" for m in general), ("antenna_drake.paper",))


def test_numpy_layers_load_no_drake_systems():
    """Kinematics, the closed form and the scenario configuration are numpy-only."""
    code = "import antenna_drake.kinematics, antenna_drake.closed_form, antenna_drake.config.scenario"
    assert not _loaded_after(code, ("pydrake.systems", "matplotlib"))


def test_a_command_imports_only_its_own_module():
    """``antenna-drake simulate`` builds its parser without importing the other commands (sweep/ among them)."""
    code = ("from antenna_drake.cli import make_parser, command_in\n"
            "make_parser(command_in(['simulate', '--out', 'x'])).parse_args(['simulate', '--out', 'x'])")
    loaded = _loaded_after(code, ("antenna_drake.cli.", "antenna_drake.sweep", "antenna_drake.paper"))
    assert "antenna_drake.cli.simulate" in loaded
    assert not {m for m in loaded if m.startswith(("antenna_drake.sweep", "antenna_drake.paper"))}, loaded
    assert not loaded & {f"antenna_drake.cli.{m}" for m in ("sweep", "reproduce", "predict", "modal", "frf")}


# Old import paths: (old module, new module, names). Each name is the same object, after a DeprecationWarning
# that names the new path.
OLD_PATHS = [
    ("antenna_drake.scenario", "antenna_drake.config.scenario", ["load_scenario", "Scenario", "ScenarioError"]),
    ("antenna_drake.plots_kinematics", "antenna_drake.plots.kinematics", ["plot_motion_forms", "plot_workspace"]),
    ("antenna_drake.plots_kinematics", "antenna_drake.analysis.workspace", ["workspace_grid"]),
    ("antenna_drake.plots_dynamics", "antenna_drake.plots.forces", ["plot_figures_7_8", "plot_leg_forces"]),
    ("antenna_drake.control.plots", "antenna_drake.plots.control", ["plot_tracking_error", "plot_actuator_forces"]),
    ("antenna_drake.analysis.tables", "antenna_drake.plots.modal", ["plot_frf", "plot_mode_shapes"]),
    ("antenna_drake.analysis.tables", "antenna_drake.paper.tables", ["table3", "table4", "format_table3"]),
    ("antenna_drake.paper_values", "antenna_drake.paper.values", ["TABLE2_MAX_FORCE_N", "TABLE4", "HARMONIC_FORCE_N"]),
    ("antenna_drake.reproduce", "antenna_drake.paper.reproduce", ["run", "STUDIES", "ReproduceOptions"]),
    ("antenna_drake.reproduce", "antenna_drake.paper.studies", ["study_modal"]),
    ("antenna_drake.control.controller", "antenna_drake.rotations", ["rotation_vector", "rpy_equivalent_error"]),
]


@pytest.mark.parametrize("old,new,names", OLD_PATHS)
def test_old_import_paths_warn_naming_the_new_path(old, new, names):
    import importlib

    o, n = importlib.import_module(old), importlib.import_module(new)
    for name in names:
        with pytest.warns(DeprecationWarning, match=re.escape(f"{old}.{name} is deprecated; use {new}.{name}")):
            obj = getattr(o, name)
        assert obj is getattr(n, name), name
    with pytest.raises(AttributeError):
        _ = o.no_such_name


def test_star_import_of_an_old_path_warns():
    names: dict = {}
    with pytest.warns(DeprecationWarning) as record:
        exec("from antenna_drake.paper_values import *", names)
    from antenna_drake.paper import values

    assert names["TABLE4"] is values.TABLE4
    assert {str(w.message).split(" ")[0] for w in record} == {f"antenna_drake.paper_values.{n}" for n in values.__all__}


def test_renamed_old_name_warns():
    from antenna_drake.config.controllers import WorkspaceControllerConfig
    from antenna_drake.control import controller

    with pytest.warns(DeprecationWarning, match="use antenna_drake.config.controllers.WorkspaceControllerConfig"):
        assert controller.ControllerConfig is WorkspaceControllerConfig


@pytest.mark.parametrize("old,name", [("antenna_drake.calibration", "calibrate_paper"),
                                      ("antenna_drake.motion", "table2_study"),
                                      ("antenna_drake.workspace_maps", "plot_workspace_maps")])
def test_names_that_pointed_up_a_layer_are_removed(old, name):
    """A general module served a paper or figure name lazily (an import cycle): these old names are gone."""
    import importlib

    with pytest.raises(AttributeError):
        getattr(importlib.import_module(old), name)


def test_the_package_itself_uses_no_old_path():
    """Importing every module warns nothing (an old path used inside the package would)."""
    code = ("import warnings\nwarnings.filterwarnings('error', 'antenna_drake', DeprecationWarning)\n"
            + "".join(f"import {m}\n" for m in _below("cli")))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]


def test_deprecation_messages_start_with_the_package_name():
    """pyproject's filterwarnings turns exactly these into errors in the test suite."""
    from antenna_drake.deprecation import moved

    getter = moved("antenna_drake.x", {"y": "antenna_drake.rotations.rotation_vector"})
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        getter("y")
    assert str(w[0].message).startswith("antenna_drake.x.y is deprecated")


def test_no_module_over_600_lines():
    """One concept per module; none of the package's modules is longer than 600 lines."""
    long = {str(f.relative_to(PACKAGE)): n for f in PACKAGE.rglob("*.py") if (n := len(f.read_text().splitlines())) > 600}
    assert not long, long
