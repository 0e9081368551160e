"""The flags of ``simulate`` as overrides of the run: one table, and the one call that resolves a run from them.

Every flag that changes the run is one row of :data:`FLAGS`: the option, the run fields it sets, and the
``KEY=VALUE`` items it stands for (the same items ``--set`` takes). :func:`resolve_from_args` turns the command
line into ``run_overrides`` (the flags' items in table order, then the ``--set`` items of run fields) and
``scenario_overrides`` (the ``--set`` items of scenario fields) and hands them, with ``--config``, to
:func:`antenna_drake.control.resolved.resolve_run`: the precedence (scenario < run file < flags < ``--set``) is
written there once. A ``--set`` of a field that a given flag also sets exits 2 (give one of them).

A new flag is one ``parser.add_argument`` in :func:`antenna_drake.cli.simulate.add_arguments` and one row here::

    Flag("frequency_ghz", "--frequency-ghz", ("antenna.frequency_ghz",),
         lambda v, args: [f"antenna.frequency_ghz={v!r}"], scenario=True)
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from typing import Any

from antenna_drake.cli.common import UsageError
from antenna_drake.config.model_error import FIELDS as MODEL_ERROR_FIELDS
from antenna_drake.config.model_error import ModelErrorConfig
from antenna_drake.config.run import RunConfig
from antenna_drake.control.resolved import ResolvedRun, resolve_run

#: A run override: a ``KEY=VALUE`` item, or a function ``run -> run`` for a flag whose effect depends on the
#: rest of the run (``--seed`` needs a wind section).
Override = str | Callable[[RunConfig], RunConfig]


def _yaml(value: Any) -> str:
    """``value`` as a YAML scalar that loads back exactly (floats by repr, strings quoted)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    return json.dumps(str(value))


def _set(*fields: str) -> Callable[[Any, Any], list[Override]]:
    """The items ``FIELD=value`` for each field."""
    return lambda v, args: [f"{f}={_yaml(v)}" for f in fields]


def _const(*items: str) -> Callable[[Any, Any], list[Override]]:
    return lambda v, args: list(items)


@dataclasses.dataclass(frozen=True)
class Flag:
    """One flag of ``simulate`` as overrides of the run."""

    #: argparse ``dest`` of the flag.
    dest: str
    #: The option as the user types it (messages).
    option: str
    #: The fields it sets: a ``--set`` of one of them (or of its section) beside the flag exits 2.
    fields: tuple[str, ...]
    #: ``items(value, args)``: the overrides the flag stands for.
    items: Callable[[Any, Any], list[Override]]
    #: Its items are scenario fields (else run fields).
    scenario: bool = False
    #: Applied after the ``--set`` items (a flag that completes a section ``--set`` may have made).
    late: bool = False

    def given(self, args) -> bool:
        value = getattr(args, self.dest, None)
        return value is not None and value is not False if self.dest != "plots" else value is not None


#: The Python type of each model-error field (float, int or list), to name a wrong value by the flag given.
_MODEL_ERROR_TYPES = {f.name: (f.type if isinstance(f.type, type) else
                               {"float": float, "int": int}.get(str(f.type), list))
                      for f in dataclasses.fields(ModelErrorConfig)}


def _model_error_items(given: list[str], args) -> list[Override]:
    """``--model-error KEY=VALUE`` (repeatable): ``model_error.KEY=VALUE``; a key twice, or a ``--set`` of it, exits 2."""
    seen: dict[str, str] = {}
    out: list[Override] = []
    for item in given:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not value.strip():
            raise UsageError(f"--model-error {item}: give KEY=VALUE, e.g. leg_stiffness=-0.1")
        if key not in MODEL_ERROR_FIELDS:
            raise UsageError(f"--model-error {item}: unknown key {key!r}; allowed: {', '.join(MODEL_ERROR_FIELDS)}")
        if key in seen:
            raise UsageError(f"--model-error {seen[key]} and --model-error {item} both set model_error.{key}; "
                             "give one of them")
        seen[key] = item
        kind = _MODEL_ERROR_TYPES[key]
        if kind in (float, int):
            try:
                number = float(value)
                if kind is int and (not number.is_integer() or "." in value or "e" in value.lower()):
                    raise ValueError
            except ValueError:
                what = "a whole number" if kind is int else "a number"
                raise UsageError(f"--model-error {item}: {key} takes {what}, got {value.strip()!r}") from None
        for other in getattr(args, "overrides", []) or []:
            if _key(other) in ("model_error", f"model_error.{key}"):
                raise UsageError(f"--model-error {item} and --set {other} both set model_error.{key}; give one of them")
        out.append(f"model_error.{key}={value.strip()}")
    return out


def _seed_wind(seed: int, args) -> list[Override]:
    def apply(run: RunConfig) -> RunConfig:  # the wind of the run file, of the wind flags or of --set wind.KEY=...
        if run.wind is None:
            raise UsageError(f"--seed {seed} seeds the wind gusts and this run has no wind: add --wind (or "
                             "--wind-speed-m-s), or use --sensor-seed for the sensor noise")
        return dataclasses.replace(run, wind=dataclasses.replace(run.wind, seed=seed))
    return [apply]


def _fk_tolerance(tol: float, args) -> list[Override]:
    def check(run: RunConfig) -> RunConfig:
        if not run.health.check_forward_kinematics or run.mode == "fast":
            why = ("--fast (the fast mode has no forward-kinematics check)" if run.mode == "fast" else
                   "--no-fk-check" if args.no_fk_check else "the run file's health.check_forward_kinematics: false")
            raise UsageError(f"--fk-tolerance-m {tol:g} has no effect with {why}; give one of them")
        return run
    return [f"health.fk_position_tolerance_m={tol!r}", f"health.fk_rotation_tolerance_rad={tol!r}", check]


#: Every flag that changes the run, in the order its items are applied.
FLAGS: tuple[Flag, ...] = (
    Flag("scenario", "--scenario", ("scenario",), _set("scenario")),
    Flag("maneuver", "--maneuver", ("maneuver",), lambda v, args: [f"maneuver={_yaml(v)}", "custom_maneuver=null"]),
    Flag("duration", "--duration", ("duration_s",), _set("duration_s")),
    # a controller by name: the run file's section when it is that controller (its settings kept), else its defaults
    Flag("controller", "--controller", ("controller",), lambda v, args: [f"controller={v}"]),
    Flag("law", "--law", ("controller",), lambda v, args: [f"controller={v}"]),
    Flag("leg_model", "--leg-model", ("leg_model",), _set("leg_model")),
    Flag("exact_state", "--exact-state", ("exact_state_feedback",), _const("exact_state_feedback=true")),
    Flag("wind", "--wind", (), _const("wind={}")),  # the run file's wind, else the default wind
    Flag("wind_speed_m_s", "--wind-speed-m-s", ("wind.mean_speed_m_s",), _set("wind.mean_speed_m_s")),
    Flag("wind_direction_deg", "--wind-direction-deg", ("wind.direction_deg",), _set("wind.direction_deg")),
    Flag("turbulence_intensity", "--turbulence-intensity", ("wind.turbulence_intensity",),
         _set("wind.turbulence_intensity")),
    Flag("sensor_seed", "--sensor-seed", ("sensors.seed",), _set("sensors.seed")),
    Flag("no_sensor_noise", "--no-sensor-noise", ("sensors.noise",), _const("sensors.noise=false")),
    Flag("model_scale", "--model-scale", ("model_scale",), _set("model_scale")),
    Flag("model_error", "--model-error", (), _model_error_items),  # (its own --set check: per key)
    Flag("bushing_stiffness", "--bushing-stiffness", ("bushing_stiffness_n_per_m",), _set("bushing_stiffness_n_per_m")),
    Flag("max_saturation_time_s", "--max-saturation-time-s", ("health.max_saturation_time_s",),
         _set("health.max_saturation_time_s")),
    Flag("max_bushing_deflection_m", "--max-bushing-deflection-m", ("health.max_bushing_deflection_m",),
         _set("health.max_bushing_deflection_m")),
    Flag("no_fk_check", "--no-fk-check", ("health.check_forward_kinematics",),
         _const("health.check_forward_kinematics=false")),
    Flag("plots", "--plots/--no-plots", ("plots",), _set("plots")),
    Flag("fast", "--fast", ("mode",), _const("mode=fast")),
    Flag("fk_tolerance_m", "--fk-tolerance-m", ("health.fk_position_tolerance_m", "health.fk_rotation_tolerance_rad"),
         _fk_tolerance),
    Flag("frequency_ghz", "--frequency-ghz", ("antenna.frequency_ghz",), _set("antenna.frequency_ghz"),
         scenario=True, late=True),
    Flag("seed", "--seed", ("wind.seed",), _seed_wind, late=True),
)

#: RunConfig fields that --set addresses (every other key is a scenario field).
RUN_KEYS = frozenset(f.name for f in dataclasses.fields(RunConfig)) - {"scenario"}


def _key(item: str) -> str:
    return ".".join(p.strip() for p in item.split("=", 1)[0].strip().split("."))


def check_set_against_flags(args, item: str) -> None:
    """A --set naming a field (or its section) that a given flag also sets exits 2: give one of them."""
    key = _key(item)
    if key.split(".")[0] == "custom_maneuver" and getattr(args, "maneuver", None) is not None:
        raise UsageError(f"--maneuver {args.maneuver} and --set {item} both choose the maneuver; give one")
    for flag in FLAGS:
        if flag.dest == "scenario" or not flag.given(args):
            continue
        for f in flag.fields:
            if key == f or f.startswith(key + "."):
                raise UsageError(f"{flag.option} and --set {item} both set {f}; give one of them")


def overrides_from_args(args) -> tuple[list[Override], list[str]]:
    """(run overrides, scenario overrides) of the command line: the flags' items, then ``--set``, then late flags."""
    if args.controller is not None and args.law is not None and args.controller != args.law:
        raise UsageError(f"--controller {args.controller} and --law {args.law} name different controllers; give one")
    run: list[Override] = []
    scenario: list[str] = []
    late = [f for f in FLAGS if f.late]

    def add(flag: Flag) -> None:
        items = flag.items(getattr(args, flag.dest), args)
        if flag.scenario:
            scenario.extend(str(i) for i in items)
        else:
            run.extend(items)

    for flag in FLAGS:
        if not flag.late and flag.given(args):
            add(flag)
    for item in getattr(args, "overrides", []) or []:
        check_set_against_flags(args, item)
        (run if _key(item).split(".")[0] in RUN_KEYS else scenario).append(item)
    for flag in late:
        if flag.given(args):
            add(flag)
    return run, scenario


def resolve_from_args(args) -> ResolvedRun:
    """The run of ``simulate``'s command line, resolved once (:func:`antenna_drake.control.resolved.resolve_run`)."""
    run, scenario = overrides_from_args(args)
    return resolve_run(args.config, run, scenario)


__all__ = ["FLAGS", "Flag", "RUN_KEYS", "check_set_against_flags", "overrides_from_args", "resolve_from_args"]
