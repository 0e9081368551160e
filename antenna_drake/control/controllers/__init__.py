"""Controllers as plug-ins: one config class and one builder per controller, registered in one place.

The port contract and the build context are in :mod:`.base`. The registry
maps a name (``simulate --controller NAME``, a run file's tagged
``controller:`` section) to a config class and a builder
``build(config, context) -> System``. Adding a controller is one new module
(its config dataclass with ``NAME`` and ``validate()``, and its builder) plus
one call::

    register_controller("my_law", MyLawConfig, my_module.build, "what it does")

Shipped controllers:

==================  ==========================================================================
``cascade``         motor servos + Fig. 11 inverse dynamics as feed-forward + task-space integral
                    action + integral force feedback (the default)
``inverse_dynamics``  the paper's workspace inverse-dynamics law (Fig. 11) on estimated pose/twist
``pd_legs``         the same gains as a plain leg-space PD law (no model)
==================  ==========================================================================
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from antenna_drake.config import controllers as cfg
from antenna_drake.config.validation import ConfigError
from antenna_drake.control.controllers import cascade, workspace
from antenna_drake.control.controllers.base import (  # noqa: F401  (the contract)
    COMMAND_PORT,
    INPUT_PORTS,
    ControllerContext,
    SampledController,
    make_context,
)

#: The one registry (:data:`antenna_drake.config.controllers.CONTROLLERS`) and its entries.
CONTROLLERS = cfg.CONTROLLERS
ControllerPlugin = cfg.ControllerPlugin


def register_controller(name: str, config_class: type, build: Callable, description: str, **config_defaults):
    """Register a controller: ``build(config, context) -> System`` keeping the port contract (one call: the
    name is then known to ``--controller``, run-file tags and scenario files; see
    :func:`antenna_drake.config.controllers.register_controller`)."""
    return cfg.register_controller(name, config_class, build, description, **config_defaults)


# The built-in controllers' builders (their names, configurations and descriptions are registered in
# antenna_drake.config.controllers).
register_controller("cascade", cfg.CascadeControllerConfig, cascade.build, "")
register_controller("inverse_dynamics", cfg.WorkspaceControllerConfig, workspace.build, "", law="inverse_dynamics")
register_controller("pd_legs", cfg.WorkspaceControllerConfig, workspace.build, "", law="pd_legs")


def controller_help() -> str:
    """One line per registered controller."""
    plugins = cfg.registered_controllers()
    w = max(len(n) for n in plugins)
    return "\n".join(f"  {p.name:<{w}}  {p.description}" for p in plugins.values())


def build_controller(config: Any, context: ControllerContext):
    """The Drake system of controller ``config`` (a registered config instance)."""
    name = cfg.controller_name_of(config)
    plugins = cfg.registered_controllers()
    if name not in plugins or plugins[name].build is None:
        raise ConfigError(f"controller '{name}' is not registered (registered: {', '.join(plugins)})")
    plugin = plugins[name]
    if not isinstance(config, plugin.config_class):
        raise ConfigError(f"controller '{name}': expected a {plugin.config_class.__name__}, got "
                          f"{type(config).__name__}")
    validate = getattr(config, "validate", None)
    if validate is not None:
        validate()
    return plugin.build(config, context)
