"""A closed-loop run resolved once: run file, overrides and scenario into one frozen, validated :class:`ResolvedRun`.

:func:`resolve_run` is the one place where the sources of a run meet, in this order of precedence (a later source
overrides an earlier one)::

    scenario file (its controller section)  <  run file  <  run overrides (flags, then --set)

1. the run file (``simulate --config``; none: every default of :class:`~antenna_drake.config.run.RunConfig`);
2. ``run_overrides``, dotted ``KEY=VALUE`` items of run fields applied in order (the command line turns each flag
   into such items through one table, then adds its ``--set`` items that name run fields);
3. ``scenario_overrides`` after the run file's own ``scenario_overrides`` (``--set`` items of scenario fields);
4. one validation of the whole run (every field, and its plausibility for the maneuver's duration);
5. the scenario, loaded with its overrides (:func:`~antenna_drake.config.scenario.load_scenario` checks every
   field and the plausibility of the mechanism), and the maneuver, checked inside the workspace;
6. the controller: the run's controller section, else the scenario's, else the default
   (:func:`~antenna_drake.config.controllers.choose_controller`);
7. the controller's model scenario: the plant's with ``model_scale`` and ``model_error``
   (:func:`~antenna_drake.control.model_error.controller_scenario`).

Everything below (:func:`antenna_drake.control.simulate.simulate_run` and what it calls) trusts a ResolvedRun:
it neither loads nor validates again.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from antenna_drake.config.controllers import choose_controller
from antenna_drake.config.maneuver import Maneuver, get_maneuver
from antenna_drake.config.run import RunConfig, apply_run_override, check_exact_state_controller, load_run_config
from antenna_drake.config.scenario import Scenario, ScenarioError, load_scenario, resolve_scenario_path, scenario_dir
from antenna_drake.control.model_error import controller_scenario
from antenna_drake.control.trajectory import check_maneuver_in_workspace
from antenna_drake.parameters import scale_body_masses


@dataclasses.dataclass(frozen=True)
class ResolvedRun:
    """Everything a closed-loop run needs, resolved and validated once (see the module docstring).

    Attributes
    ----------
    run : the run's settings (validated; ``scenario`` a shipped name or an absolute path, ``controller`` the one
        the run uses): ``run_to_yaml(run)`` reruns it.
    scenario : the simulated mechanism (the truth).
    maneuver : the pointing maneuver.
    model_scenario : the mechanism the controller is designed for (None: the plant's own scenario).
    """

    run: RunConfig
    scenario: Scenario
    maneuver: Maneuver
    model_scenario: Scenario | None

    @property
    def controller(self) -> Any:
        """The controller configuration the run uses (``run.controller``)."""
        return self.run.controller


def base_scenario_refused(item: str) -> None:
    """``base_scenario`` is read before the overrides: a ``--set`` of it could never take effect."""
    if str(item).split("=", 1)[0].strip() == "base_scenario":
        raise ScenarioError(f"--set {item}: base_scenario cannot be overridden (the base is read before the "
                            f"overrides); give the scenario with --scenario instead")


def resolve_run(run_file: str | Path | None = None, run_overrides=(), scenario_overrides=(), *,
                run: RunConfig | None = None) -> ResolvedRun:
    """The :class:`ResolvedRun` of a run file (or ``run``, or the defaults) with overrides; ConfigError (exit 2
    on the command line) naming the field when anything is out of range.

    Parameters
    ----------
    run_file : a run file's path or a shipped run's name (``simulate --config``); None: ``run`` or the defaults.
    run_overrides : ``KEY=VALUE`` items of run fields, applied in order (``duration_s=1.5``,
        ``controller.integral_action=false``, ``controller=pd_legs``), or functions ``run -> run`` (a flag whose
        effect depends on the rest of the run).
    scenario_overrides : ``KEY=VALUE`` items of scenario fields, after the run's own ``scenario_overrides``.
    run : a RunConfig to start from instead of a file (copied; never changed).
    """
    if run_file is not None:
        cfg = load_run_config(run_file, validate=False)
    else:
        cfg = dataclasses.replace(run) if run is not None else RunConfig()
    for item in run_overrides:
        cfg = item(cfg) if callable(item) else apply_run_override(cfg, item)
    cfg.scenario_overrides = [*cfg.scenario_overrides, *scenario_overrides]
    for item in cfg.scenario_overrides:
        base_scenario_refused(item)
    cfg.validate()
    return resolved_with(cfg, load_scenario(cfg.scenario, cfg.scenario_overrides))


def resolved_with(run: RunConfig, scenario: Scenario, maneuver: Maneuver | None = None) -> ResolvedRun:
    """Steps 5-7 of :func:`resolve_run` for a validated ``run`` whose scenario (and maneuver) the caller loaded."""
    cfg = dataclasses.replace(run)
    if maneuver is None:
        maneuver = cfg.custom_maneuver.to_maneuver() if cfg.custom_maneuver is not None else get_maneuver(cfg.maneuver)
    check_maneuver_in_workspace(scenario.geometry(), maneuver)
    k_b, k_leg = cfg.bushing_stiffness_n_per_m, float(scenario.legs.stiffness_n_per_m)
    if k_b is not None and k_b < k_leg:  # named as given (the run's field, --bushing-stiffness), not the scenario's
        raise ScenarioError(f"bushing_stiffness_n_per_m (--bushing-stiffness) = {k_b:g} N/m is softer than the legs "
                            f"it closes (legs.stiffness_n_per_m = {k_leg:g} N/m); allowed range [{k_leg:g}, 1e+13] N/m")
    cfg.scenario = _absolute_scenario_path(cfg.scenario)  # the recorded run reruns from any folder
    cfg.controller = choose_controller(None, cfg.controller, scenario.controller, exact_state=cfg.exact_state_feedback)
    check_exact_state_controller(cfg)
    model = scale_body_masses(scenario, cfg.model_scale) if cfg.model_scale != 1.0 else None
    erroneous = controller_scenario(model if model is not None else scenario, cfg.model_error)
    return ResolvedRun(cfg, scenario, maneuver, erroneous if erroneous is not None else model)


def _absolute_scenario_path(name_or_path: str) -> str:
    """A shipped scenario's name unchanged; a scenario file as an absolute path (metadata.json's run YAML)."""
    path = resolve_scenario_path(name_or_path)
    if path.stem == name_or_path and path.parent == scenario_dir():
        return name_or_path
    return str(path.absolute())


__all__ = ["ResolvedRun", "resolve_run", "resolved_with"]
