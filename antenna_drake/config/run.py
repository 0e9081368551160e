"""A closed-loop run: everything ``antenna-drake simulate`` needs, in one typed configuration.

Like Drake's ``hardware_sim`` scenarios, a run file holds the whole run::

    scenario: paper_calibrated           # shipped name or path (relative to the run file)
    scenario_overrides: ["legs.stiffness_n_per_m=3e7"]
    maneuver: paper                       # or custom_maneuver: {...}
    controller: !CascadeControllerConfig
      pointing_bandwidth_fraction: 0.05
    wind: {mean_speed_m_s: 20.0, turbulence_intensity: 0.15, direction_deg: 0.0}
    sensors: {noise: true, seed: 1}
    health: {max_saturation_time_s: 0.1}
    model_error: {leg_stiffness: -0.1, joint_position_m: 5.0e-5, payload_mass: 0.2}
    # simulator_config: {integration_scheme: radau3, max_step_size: 1.0e-3, use_error_control: false}

``simulate --config RUN.yaml`` loads it (strictly: unknown or duplicate keys,
wrong types and out-of-range values exit 2 naming the field); command-line
flags override it; ``metadata.json`` records the fully resolved run as YAML
that reruns it (:func:`run_to_yaml`).

:class:`SimulationConfig` is the part a simulation needs once the scenario
and maneuver are chosen (the Python API of
:func:`antenna_drake.control.simulate.simulate_closed_loop`).
"""

import dataclasses
import math
from dataclasses import field
from pathlib import Path

from pydrake.systems.analysis import SimulatorConfig

from antenna_drake.config import validation as v
from antenna_drake.config import yaml_io
from antenna_drake.config.controllers import (
    ControllerConfigUnion,
    WorkspaceControllerConfig,
    choose_controller,
    controller_config_class_by_tag,
    controller_name_of,
    controller_names,
    default_controller_config,
)
from antenna_drake.config.health import HealthLimits
from antenna_drake.config.maneuver import MANEUVERS, ManeuverConfig
from antenna_drake.config.model_error import ModelErrorConfig
from antenna_drake.config.plausibility import check_run
from antenna_drake.config.scenario import LEG_MODELS
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.config.validation import ConfigError
from antenna_drake.config.wind import WindConfig

#: How a run is integrated (antenna_drake.control.stepping): "reference" (the default) or "fast".
SIMULATION_MODES = ("reference", "fast")

#: Integration schemes accepted by Drake's SimulatorConfig (ResetIntegratorFromFlags names).
INTEGRATION_SCHEMES = ("bogacki_shampine3", "explicit_euler", "implicit_euler", "radau1", "radau3",
                       "runge_kutta2", "runge_kutta3", "runge_kutta5", "semi_explicit_euler",
                       "velocity_implicit_euler")


def default_simulator_config() -> SimulatorConfig:
    """radau3 (L-stable, third order) at fixed 1 ms steps: the base the legacy overrides apply to.

    Runs without a ``simulator_config`` use the step rule of
    :mod:`antenna_drake.control.stepping` (semi-explicit Euler at a step from
    the plant's fastest mode; radau3 at 1 ms for locked-actuator legs).
    """
    return SimulatorConfig(integration_scheme="radau3", max_step_size=1.0e-3, accuracy=1.0e-3,
                           use_error_control=False)


#: Slowest pacing accepted (simulation time per wall-clock time), besides 0 (no pacing).
MIN_REALTIME_RATE = 0.01


@dataclasses.dataclass
class SimulationConfig:
    """How a closed-loop run is simulated (the scenario and maneuver chosen elsewhere)."""

    # Simulated time, s (None: the maneuver's move duration).
    duration_s: float | None = None
    # "reference" or "fast" (antenna_drake.control.stepping: the step closer to the stability bound, the
    # health checks every 20 ms without the forward-kinematics check). Refused beside a simulator_config.
    mode: str = "reference"
    # Period of every logger, s.
    log_period_s: float = 1.0e-3
    # Drake's integrator settings, applied with ApplySimulatorConfig (None: chosen from the plant by the
    # step rule of antenna_drake.control.stepping, recorded in the results' metadata).
    simulator_config: SimulatorConfig | None = None
    # Legacy overrides of simulator_config (None: keep it; any given: applied to simulator_config, or to
    # radau3 at fixed 1 ms steps when there is none): scheme name, accuracy (1), largest step (s).
    integration_scheme: str | None = None
    accuracy: float | None = None
    max_step_s: float | None = None
    # Bushing stiffness of the simulated plant, N/m (None: chosen from the model, see
    # antenna_drake.control.diagram.closed_loop_bushing_stiffness).
    bushing_stiffness_n_per_m: float | None = None
    # Leg model: "series_elastic" or "ideal_force" ("": the scenario's leg_model).
    leg_model: str = ""
    # ideal_force legs only: add the legs' springs in parallel with the force source (an option of the idealised model).
    leg_springs: bool = False
    # Controller (None: the scenario's controller section, else the default cascade controller).
    controller: ControllerConfigUnion | None = None
    # Sensors between plant and controller.
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    # The idealisation: the Fig. 11 law reads the exact plant pose and twist
    # (ideal_force legs only; for comparison, not for sizing).
    exact_state_feedback: bool = False
    # Coulomb friction of the actuators (always off in linear analyses).
    coulomb_friction: bool = True
    # Structural damping ratio of the mechanism (the paper's 0.02, given): where the scenario's legs
    # have no damping, dampers c = 2 zeta k / w_max are added to the simulated leg springs (w_max: the
    # highest locked-actuator mode; every mode then has at most this ratio), 1. 0: none. Series-elastic
    # legs only (ideal_force legs have no spring).
    structural_damping_ratio: float = 0.02
    # Wind load (None: no wind).
    wind: WindConfig | None = None
    # Limits checked during the run.
    health: HealthLimits = field(default_factory=HealthLimits)
    # What the controller is told wrong (antenna_drake.config.model_error); the plant keeps the scenario's values.
    model_error: ModelErrorConfig = field(default_factory=ModelErrorConfig)

    def resolved_simulator_config(self) -> SimulatorConfig | None:
        """``simulator_config`` with the legacy overrides applied (None: the step rule chooses)."""
        c = self.simulator_config
        if c is None:
            if self.integration_scheme is None and self.accuracy is None and self.max_step_s is None:
                return None
            c = default_simulator_config()
        return SimulatorConfig(
            integration_scheme=self.integration_scheme or c.integration_scheme,
            max_step_size=self.max_step_s if self.max_step_s is not None else c.max_step_size,
            accuracy=self.accuracy if self.accuracy is not None else c.accuracy,
            use_error_control=c.use_error_control, start_time=c.start_time,
            target_realtime_rate=c.target_realtime_rate, publish_every_time_step=c.publish_every_time_step)

    def validate(self) -> None:
        """Raise ConfigError naming the first field outside its allowed range."""
        self.health.validate()
        self.sensors.validate()
        self.model_error.validate()
        v.choice(self.mode, "mode", SIMULATION_MODES)
        if self.duration_s is not None:
            v.in_range(self.duration_s, "duration_s", 0.0, 3600.0, "s", lo_open=True)
        v.in_range(self.log_period_s, "log_period_s", 1e-5, 1.0, "s")
        c = self.resolved_simulator_config()
        if c is not None and self.mode == "fast":
            raise ConfigError("mode fast (--fast) chooses the integrator step itself and would be ignored beside "
                              "simulator_config (or integration_scheme, accuracy, max_step_s): give one of them")
        if c is not None:
            v.choice(c.integration_scheme, "simulator_config.integration_scheme", INTEGRATION_SCHEMES)
            v.in_range(c.accuracy, "simulator_config.accuracy", 1e-10, 0.1)
            v.in_range(c.max_step_size, "simulator_config.max_step_size", 1e-7, 0.1, "s")
            v.boolean(c.use_error_control, "simulator_config.use_error_control")
            if not (math.isfinite(c.start_time) and c.start_time == 0.0):
                raise ConfigError(f"simulator_config.start_time = {c.start_time!r} must be 0 (runs start at rest)")
            rate = v.in_range(c.target_realtime_rate, "simulator_config.target_realtime_rate", 0.0, 1e6)
            if 0.0 < rate < MIN_REALTIME_RATE:  # Drake sleeps in C++ between steps: no signal ends such a run
                raise ConfigError(f"simulator_config.target_realtime_rate = {rate:g} is outside the allowed values "
                                  f"0 (as fast as possible) or [{MIN_REALTIME_RATE:g}, 1e+06] (a pace slower than "
                                  f"{MIN_REALTIME_RATE:g} x real time would sleep too long between steps to be "
                                  f"interrupted)")
        if self.bushing_stiffness_n_per_m is not None:
            v.in_range(self.bushing_stiffness_n_per_m, "bushing_stiffness_n_per_m", 1e6, 1e13, "N/m")
        if self.leg_model:
            v.choice(self.leg_model, "leg_model", LEG_MODELS)
        for name in ("leg_springs", "exact_state_feedback", "coulomb_friction"):
            v.boolean(getattr(self, name), name)
        v.in_range(self.structural_damping_ratio, "structural_damping_ratio", 0.0, 0.5)
        if self.controller is not None:
            self.controller.validate()
        check_exact_state_controller(self)
        if self.wind is not None:
            self.wind.validate()


def check_exact_state_controller(config: SimulationConfig) -> None:
    """exact_state_feedback runs the idealised workspace controller: refuse any other controller config
    (the simulation would silently replace it by the workspace controller's defaults)."""
    c = config.controller
    if config.exact_state_feedback and c is not None and not isinstance(c, WorkspaceControllerConfig):
        raise ConfigError(f"exact_state_feedback runs the idealised workspace controller (inverse_dynamics or "
                          f"pd_legs); controller {controller_name_of(c)} cannot read the exact state: choose one of "
                          f"those or drop exact_state_feedback")


@dataclasses.dataclass
class RunConfig(SimulationConfig):
    """A whole closed-loop run (``simulate --config RUN.yaml``), see the module docstring."""

    # Shipped scenario name or YAML path (a relative path is relative to the run file).
    scenario: str = "paper_k1"
    # Dotted KEY=VALUE overrides of the scenario, like --set.
    scenario_overrides: list[str] = field(default_factory=list)
    # Shipped maneuver name (ignored when custom_maneuver is given).
    maneuver: str = "paper"
    # A maneuver of this run's own.
    custom_maneuver: ManeuverConfig | None = None
    # The controller's model: platform and payload mass and inertia times this (model error), 1 (the same as
    # model_error.payload_mass = model_scale - 1; give one of them).
    model_scale: float = 1.0
    # Write the PNG plots of the run (tracking error, actuator forces): matplotlib, the slowest part of writing,
    # so only when asked (simulate --plots).
    plots: bool = False

    def validate(self) -> None:
        super().validate()
        if not isinstance(self.scenario, str) or not self.scenario:
            raise ConfigError("scenario must be a shipped scenario name or a YAML path")
        if self.custom_maneuver is None:
            v.choice(self.maneuver, "maneuver", list(MANEUVERS))
            move_s = MANEUVERS[self.maneuver].move_duration_s
        else:
            move_s = self.custom_maneuver.to_maneuver().move_duration_s
        v.in_range(self.model_scale, "model_scale", 0.1, 10.0)
        if self.model_scale != 1.0 and self.model_error.payload_mass != 0.0:
            raise ConfigError(f"model_scale = {self.model_scale:g} and model_error.payload_mass = "
                              f"{self.model_error.payload_mass:g} both set the model's mass; give one of them "
                              f"(model_scale = 1 + payload_mass)")
        v.boolean(self.plots, "plots")

        check_run(self, move_s)  # the run logs at least one sample and not more than memory holds


_TAGS = {"controller": controller_config_class_by_tag}


def _split_controller(data: dict, source: str):
    """Pop the controller section and load it with its registered class (plug-ins included)."""
    node = data.pop("controller", None)
    if node is None:
        return None
    tag = getattr(node, "tag", "")
    cls = controller_config_class_by_tag(tag) if tag else None
    if tag and cls is None:
        raise ConfigError(f"{source}: controller: the tag !{tag} names no registered controller "
                          f"(registered: {', '.join(controller_names())})")
    if cls is None:
        from antenna_drake.config.controllers import WorkspaceControllerConfig

        cls = WorkspaceControllerConfig
    yaml_io.check_keys(dict(node), cls, "controller.")
    import yaml

    text = yaml.safe_dump(dict(node), default_flow_style=False) if node else "{}"
    return yaml_io.load_typed(cls, text, f"{source} (controller)")


def _check_untagged_controller(node: object) -> None:
    """An untagged controller section is the workspace controller's: say how to choose another one."""
    tag: object = getattr(node, "tag", None)
    if node is None or tag:
        return

    try:
        if not isinstance(node, dict):
            raise ConfigError(f"controller must be a mapping; got {type(node).__name__} {node!r}")
        yaml_io.check_keys(dict(node), WorkspaceControllerConfig, "controller.")
    except ConfigError as e:
        tags = ", ".join(sorted({f"!{type(default_controller_config(n)).__name__}" for n in controller_names()}))
        raise ConfigError(f"controller: an untagged section is the {controller_name_of(WorkspaceControllerConfig())} "
                          f"controller's; tag it to choose another ({tags}), e.g. controller: "
                          f"!CascadeControllerConfig {{integral_action: false}}; {e}") from None


_RUNS_DIR = Path(__file__).resolve().parents[1] / "runs"


def shipped_run_names() -> list[str]:
    """Names of the run files shipped in :mod:`antenna_drake.runs` (``simulate --config NAME``)."""
    return sorted(q.stem for q in _RUNS_DIR.glob("*.yaml"))


def resolve_run_file(path: str | Path) -> Path:
    """``path`` itself, or the shipped run file of that name when ``path`` is a bare name that is not a file."""
    p = Path(path)
    text = str(path)
    if not text.strip():
        raise ConfigError(f"run file {text!r} (--config): give a run file or a shipped run's name "
                          f"({', '.join(shipped_run_names())})")
    if p.suffix or "/" in text or p.exists():
        return p
    if text in shipped_run_names():
        return _RUNS_DIR / f"{text}.yaml"
    raise ConfigError(f"run file {text!r}: no such file and no shipped run of that name "
                      f"(shipped: {', '.join(shipped_run_names())})")


def load_run_config(path: str | Path, overrides=(), validate: bool = True) -> RunConfig:
    """Load and validate a run file (a path, or a shipped run's name); a relative ``scenario`` path is taken
    relative to the file. ``validate=False``: the caller validates the run once it is complete
    (:func:`antenna_drake.control.resolved.resolve_run`)."""
    p = resolve_run_file(path)
    source = f"run file {p}"
    text = yaml_io.read_config_text(p, "run file")
    data = yaml_io.parse_mapping(text, source)
    _check_untagged_controller(data.get("controller"))
    yaml_io.check_keys(data, RunConfig, tag_resolvers=_TAGS)
    controller = _split_controller(data, source)
    import yaml

    rest = yaml.safe_dump(data, default_flow_style=False) if data else "{}"
    run = yaml_io.load_typed(RunConfig, rest, source)
    run.controller = controller
    for item in overrides or ():
        run = apply_run_override(run, item)
    if run.scenario and ("/" in run.scenario or run.scenario.endswith((".yaml", ".yml"))):
        cand = p.parent / run.scenario
        if not Path(run.scenario).is_absolute() and cand.exists():
            run.scenario = str(cand)
    if validate:
        run.validate()
    return run


def apply_run_override(run: RunConfig, item: str) -> RunConfig:
    """``run`` with one dotted ``KEY=VALUE`` applied (controller keys into its own section)."""
    parts, value = yaml_io.split_override(item)
    if parts == ["controller"] and value.strip() in controller_names():  # a controller by name (--controller)
        name = value.strip()
        keep = run.controller is not None and controller_name_of(run.controller) == name  # keeps its settings
        return dataclasses.replace(run, controller=run.controller if keep else default_controller_config(name))
    if parts == ["controller"]:  # the whole section, tagged like the file: controller=!CascadeControllerConfig {...}
        source = f"--set {item}"
        data = yaml_io.parse_mapping(f"controller: {value}" if value else "controller: null", source)
        try:
            _check_untagged_controller(data.get("controller"))
            yaml_io.check_keys(data, RunConfig, tag_resolvers=_TAGS)
            return dataclasses.replace(run, controller=_split_controller(data, source))
        except ConfigError as e:
            raise ConfigError(str(e) if str(e).startswith(source) else f"{source}: {e}") from None
    if parts[0] == "controller" and len(parts) > 1:
        ctrl = choose_controller(None, run.controller)
        text = yaml_io.override_text(".".join(parts[1:]) + "=" + value, type(ctrl), section="controller")
        return dataclasses.replace(run, controller=yaml_io.load_typed(type(ctrl), text, f"--set {item}",
                                                                       defaults=ctrl))
    ctrl = run.controller
    text = yaml_io.override_text(item, RunConfig)
    tmp = dataclasses.replace(run, controller=None)
    out = yaml_io.load_typed(RunConfig, text, f"--set {item}", defaults=tmp)
    out.controller = ctrl
    return out


def run_to_yaml(run: RunConfig) -> str:
    """The run as YAML (every field, the controller with its tag), loadable by :func:`load_run_config`."""
    from pydrake.common.yaml import yaml_dump_typed

    rest = yaml_dump_typed(dataclasses.replace(run, controller=None))
    lines = [ln for ln in rest.splitlines() if not ln.startswith("controller:")]
    if run.controller is not None:
        body = yaml_dump_typed(run.controller).rstrip().splitlines()
        lines.append(f"controller: !{type(run.controller).__name__}")
        lines += ["  " + ln for ln in body if ln.strip() and ln.strip() != "{}"]
        lines.append(f"# controller name: {controller_name_of(run.controller)}")
    return "\n".join(lines) + "\n"
