"""Controller configurations: one dataclass per controller, combined in a typed union.

A run file chooses a controller with a YAML tag, as Drake's ``hardware_sim``
chooses model drivers::

    controller: !CascadeControllerConfig
      pointing_bandwidth_fraction: 0.1

An untagged ``controller:`` mapping is the first alternative,
:class:`WorkspaceControllerConfig` (the paper's Fig. 11 law, and the only
controller section scenario files had before run files existed).

Each class has a ``NAME`` (what ``simulate --controller NAME`` takes) and a
``validate()`` that raises :class:`ConfigError` naming the field and its
allowed range. Builders (the Drake systems) live in
:mod:`antenna_drake.control.controllers`; a new controller registers its
config class and builder there with ``register_controller`` (one place).

Gains
-----
Gains of 0 (the default) mean "derive from the plant": the builders compute
them from the plant's locked-actuator modes, as documented per field. Any
positive value overrides the derived one.
"""


import dataclasses
import math
from typing import Any, ClassVar

from antenna_drake.config import validation as v
from antenna_drake.config.plugins import load_entry_point_group
from antenna_drake.config.validation import ConfigError

#: Largest control rate accepted, Hz (the period's lower bound is its inverse).
MAX_CONTROL_RATE_HZ = 1.0e5


def _period(value, field: str) -> float:
    return v.in_range(value, field, 1.0 / MAX_CONTROL_RATE_HZ, 0.1, "s")


def _gain(value, field: str, unit: str) -> float:
    return v.nonnegative(value, field, unit, hi=1e12)


@dataclasses.dataclass
class WorkspaceControllerConfig:
    """The paper's workspace inverse-dynamics law (Fig. 11), or the same gains as a leg PD law.

    ``e'' + K_d e' + K_p e = 0`` with both error dynamics at 25 Hz,
    critically damped, by default (the idealised law, kept as the
    reference and to show what it does on a compliant plant).
    """

    NAME: ClassVar[str] = "inverse_dynamics"

    # Position gain K_p of the translational error, 1/s^2.
    kp_translation_1_per_s2: float = (2 * math.pi * 25.0) ** 2
    # Velocity gain K_d of the translational error, 1/s.
    kd_translation_1_per_s: float = 2 * (2 * math.pi * 25.0)
    # Position gain K_p of the rotational error, 1/s^2.
    kp_rotation_1_per_s2: float = (2 * math.pi * 25.0) ** 2
    # Velocity gain K_d of the rotational error, 1/s.
    kd_rotation_1_per_s: float = 2 * (2 * math.pi * 25.0)
    # Control period (zero-order hold), s (1e-3 = 1 kHz).
    control_period_s: float = 1.0e-3
    # "inverse_dynamics" (Fig. 11) or "pd_legs" (the same gains as a plain leg PD law).
    law: str = "inverse_dynamics"
    # Feed the disturbance wrench (input port disturbance_wrench) forward.
    disturbance_feedforward: bool = False

    def validate(self) -> None:
        p = "controller"
        for name, unit in (("kp_translation_1_per_s2", "1/s^2"), ("kd_translation_1_per_s", "1/s"),
                           ("kp_rotation_1_per_s2", "1/s^2"), ("kd_rotation_1_per_s", "1/s")):
            _gain(getattr(self, name), f"{p}.{name}", unit)
        _period(self.control_period_s, f"{p}.control_period_s")
        v.choice(self.law, f"{p}.law", WORKSPACE_LAWS)
        v.boolean(self.disturbance_feedforward, f"{p}.disturbance_feedforward")

    @property
    def controller_name(self) -> str:
        return self.law

    @property
    def kp(self):
        import numpy as np

        return np.r_[[self.kp_translation_1_per_s2] * 3, [self.kp_rotation_1_per_s2] * 3]

    @property
    def kd(self):
        import numpy as np

        return np.r_[[self.kd_translation_1_per_s] * 3, [self.kd_rotation_1_per_s] * 3]


#: The two laws of :class:`WorkspaceControllerConfig`.
WORKSPACE_LAWS = ("inverse_dynamics", "pd_legs")


@dataclasses.dataclass
class CascadeControllerConfig:
    """Per-leg motor servo + Fig. 11 inverse dynamics as feed-forward + task-space integral action.

    Structure (see :mod:`antenna_drake.control.controllers.cascade`)::

        X_est = FK(l_enc - f_lc / k)                                  pose from the sensors only
        eta   = K_i * integral of (X_d - X_est)                       pointing loop (task space)
        x_cmd = IK(X_d) + J eta + f_ff / k - iff                      motor-side length command
        u     = f_ff + m_a lddot_d + b ldot_d + F_c sat(ldot_d / v_s)
                + K_p (x_cmd - l_enc) + K_v (ldot_d - ldot_enc)        motor servo (collocated)
        iff'  = g HP(f_lc - f_ff) - w_c iff                            integral force feedback (HP: high-pass)

    ``f_ff``: the workspace inverse dynamics of the desired motion (Fig. 11).
    Gains left at 0 are derived from the plant, as documented per field.
    """

    NAME: ClassVar[str] = "cascade"

    # Control period (zero-order hold), s.
    control_period_s: float = 1.0e-3
    # Motor servo stiffness as a multiple of the leg stiffness, K_p = ratio * k, 1. The reflected
    # motor mass anchors the legs at the structural frequencies, so a soft servo keeps its crossover
    # below the structure. The defaults of the servo and the IFF are chosen for the margins of all six
    # drives at once over the workspace (docs/loop_margins.md; antenna-drake loop --workspace-grid, and
    # --set controller.KEY=... gives the margins of each choice).
    servo_stiffness_ratio: float = 0.3
    # Damping ratio of the reflected mass on K_p + k: K_v = 2 zeta sqrt((K_p + k) m_a) - b, 1
    # (0: 0.9 where the IFF acts, 0.7 where it does not).
    servo_damping_ratio: float = 0.0
    # Pointing (task-space integral) bandwidth as a fraction of the first locked-actuator mode f_1:
    # K_i = 2 pi f_1 * fraction, 1.
    pointing_bandwidth_fraction: float = 0.1
    # Motor servo position gain, N/m (0: servo_stiffness_ratio * k).
    servo_kp_n_per_m: float = 0.0
    # Motor servo velocity gain, N s/m (0: from servo_damping_ratio).
    servo_kv_n_s_per_m: float = 0.0
    # Task-space integral gain, 1/s (0: from pointing_bandwidth_fraction).
    integral_gain_1_per_s: float = 0.0
    # Integral force feedback (active damping of the structural modes from the load cells), used when
    # the first locked-actuator mode is at most 1/40 of the control rate (a 1 kHz loop, 2 ms of delay,
    # cannot damp higher modes; there it would cost stability margin).
    active_damping: bool = True
    # IFF gain g as a multiple of 2 pi f_1 / k (g = 1 / c of a damper in series with the leg spring
    # whose corner k / c is at f_1 times this), 1.
    iff_tuning: float = 0.15
    # IFF leak corner w_c as a fraction of 2 pi f_1 (a leaky integrator: no drift on static force errors), 1.
    iff_leak_fraction: float = 0.1
    # Corner of a first-order high-pass on the force error the IFF integrates, as a fraction of 2 pi f_1
    # (0: none). It keeps the IFF from yielding to steady and slow force errors (a model that is too heavy,
    # the statics of a slew), which the pointing integral would otherwise have to take back, 1.
    iff_highpass_fraction: float = 0.1
    # Feed the inverse dynamics of the desired motion forward (Fig. 11 as feed-forward); False: statics only.
    inverse_dynamics_feedforward: bool = True
    # Integral action on the estimated pose (False: P-only pointing, for comparison).
    integral_action: bool = True

    def validate(self) -> None:
        p = "controller"
        _period(self.control_period_s, f"{p}.control_period_s")
        v.in_range(self.servo_stiffness_ratio, f"{p}.servo_stiffness_ratio", 0.0, 1e4, lo_open=True)
        v.in_range(self.servo_damping_ratio, f"{p}.servo_damping_ratio", 0.0, 10.0)
        v.in_range(self.pointing_bandwidth_fraction, f"{p}.pointing_bandwidth_fraction", 0.0, 1.0, lo_open=True)
        _gain(self.servo_kp_n_per_m, f"{p}.servo_kp_n_per_m", "N/m")
        _gain(self.servo_kv_n_s_per_m, f"{p}.servo_kv_n_s_per_m", "N s/m")
        _gain(self.integral_gain_1_per_s, f"{p}.integral_gain_1_per_s", "1/s")
        v.in_range(self.iff_tuning, f"{p}.iff_tuning", 0.0, 100.0)
        v.in_range(self.iff_leak_fraction, f"{p}.iff_leak_fraction", 0.0, 10.0, lo_open=True)
        v.in_range(self.iff_highpass_fraction, f"{p}.iff_highpass_fraction", 0.0, 10.0)
        for name in ("active_damping", "inverse_dynamics_feedforward", "integral_action"):
            v.boolean(getattr(self, name), f"{p}.{name}")

    @property
    def controller_name(self) -> str:
        return self.NAME


#: The built-in controller configurations. Untagged YAML is the first one.
ControllerConfigUnion = WorkspaceControllerConfig | CascadeControllerConfig

@dataclasses.dataclass(frozen=True)
class ControllerPlugin:
    """One controller of the registry: its name, configuration, builder and description.

    ``build(config, context) -> System`` keeps the port contract of
    :mod:`antenna_drake.control.controllers.base`; the YAML tag of a run file's ``controller:`` section is the
    config class's name (``!CascadeControllerConfig``); ``defaults`` are the keyword arguments of the default
    configuration (``pd_legs`` is the workspace configuration with ``law="pd_legs"``).
    """

    name: str
    config_class: type
    build: Any
    description: str
    defaults: tuple = ()  # (key, value) pairs

    @property
    def tag(self) -> str:
        return self.config_class.__name__


#: The one registry of controllers: name -> plugin (built-in first). Read by --controller, run-file tags,
#: scenario files and the closed loop; filled by :func:`register_controller` and the entry points of the group
#: ``antenna_drake.controllers`` (loaded at the first look-up).
CONTROLLERS: dict[str, ControllerPlugin] = {}

#: Entry-point group of controllers outside the package.
ENTRY_POINT_GROUP = "antenna_drake.controllers"

_BUILT_IN = ("cascade", "inverse_dynamics", "pd_legs")


def register_controller(name: str, config_class: type, build, description: str, **defaults) -> ControllerPlugin:
    """Register a controller once: its name (``--controller NAME``), config class (a dataclass with ``NAME`` and
    ``validate()``; its class name is the run file's tag), builder ``build(config, context) -> System`` and a
    one-line description.

    A name or a tag that is registered already is refused (ValueError), so a plug-in can neither replace a
    built-in controller nor shadow another plug-in; registering the same controller again changes nothing.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"controller name {name!r} must be an identifier (letters, digits, _)")
    if not dataclasses.is_dataclass(config_class) or not hasattr(config_class, "validate"):
        raise TypeError(f"controller '{name}': the config class must be a dataclass with validate()")
    plugin = ControllerPlugin(name, config_class, build, description, tuple(sorted(defaults.items())))
    old = CONTROLLERS.get(name)
    if old is not None:
        if old == plugin:
            return old
        if name in _BUILT_IN and old.build is None and old.config_class is config_class and build is not None:
            CONTROLLERS[name] = dataclasses.replace(old, build=build)  # the control layer adds a built-in's builder
            return CONTROLLERS[name]
        raise ValueError(f"controller '{name}' is registered already ({old.config_class.__module__}."
                         f"{old.tag}): choose another name")
    clash = [p for p in CONTROLLERS.values() if p.tag == plugin.tag and p.config_class is not config_class]
    if clash:
        raise ValueError(f"controller '{name}': the YAML tag !{plugin.tag} is controller '{clash[0].name}''s "
                         f"already ({clash[0].config_class.__module__}): rename the config class")
    CONTROLLERS[name] = plugin
    return plugin


def register_controller_config(name: str, config_class: type, **defaults) -> None:
    """Old form of :func:`register_controller` without a builder (the control layer adds the built-ins')."""
    register_controller(name, config_class, None, "", **defaults)


# The built-in controllers' configurations (their builders live in the control layer, which adds them:
# antenna_drake.control.controllers registers the same names with the builder).
register_controller("cascade", CascadeControllerConfig, None,
                    "motor servos + inverse-dynamics feed-forward + pointing integral + IFF damping (default)")
register_controller("inverse_dynamics", WorkspaceControllerConfig, None,
                    "the paper's workspace inverse-dynamics law (Fig. 11) on the estimated pose", law="inverse_dynamics")
register_controller("pd_legs", WorkspaceControllerConfig, None, "the same gains as a plain leg PD law (no model)",
                    law="pd_legs")


def load_entry_points() -> None:
    """Import the controllers of installed packages (entry-point group ``antenna_drake.controllers``), once.

    An entry point names a module whose import registers its controller(s) with :func:`register_controller`,
    or a function that does when called. A plug-in that fails to load is a ConfigError naming it.
    """
    load_entry_point_group(ENTRY_POINT_GROUP, "controller")


def registered_controllers() -> dict[str, ControllerPlugin]:
    """The registry, plug-ins of installed packages included."""
    load_entry_points()
    return CONTROLLERS


def controller_names() -> list[str]:
    """Every registered controller name (default first)."""
    return list(registered_controllers())


def default_controller_config(name: str):
    """The default configuration of controller ``name`` (ConfigError listing the names otherwise)."""
    v.choice(name, "controller", controller_names())
    plugin = CONTROLLERS[name]
    return plugin.config_class(**dict(plugin.defaults))


def controller_config_class_by_tag(tag: str):
    """The registered config class whose class name is ``tag`` (YAML ``!Tag``), or None."""
    for plugin in registered_controllers().values():
        if plugin.tag == tag:
            return plugin.config_class
    return None


def controller_name_of(config) -> str:
    """The registered name of a controller configuration instance."""
    name = getattr(config, "controller_name", None) or getattr(type(config), "NAME", None)
    if not name:
        raise ConfigError(f"controller: {type(config).__name__} has no NAME; register it first")
    return str(name)


DEFAULT_CONTROLLER = "cascade"


def choose_controller(name: str | None = None, *sections, exact_state: bool = False):
    """The controller a run or an analysis uses: the precedence of the places that may give one, written once.

    ``sections``: the controller sections that may hold one, highest precedence first (a run file's, then the
    scenario's; None where absent). The first section given is the controller, unless ``name``
    (``--controller NAME``) names another controller: then ``name``'s defaults. With no section: ``name``'s
    defaults, else the default controller (``cascade``; ``inverse_dynamics`` for ``exact_state`` runs, the only
    law that reads the exact state).
    """
    own = next((s for s in sections if s is not None), None)
    if own is not None and (name is None or controller_name_of(own) == name):
        return own
    return default_controller_config(name or ("inverse_dynamics" if exact_state else DEFAULT_CONTROLLER))
