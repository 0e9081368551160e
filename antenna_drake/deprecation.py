"""Old import paths that speak: a name that moved is still found at its old path for one release, with a
:class:`DeprecationWarning` naming the new path, and is then removed.

A module whose names moved ends with::

    __getattr__ = moved(__name__, {"old_name": "antenna_drake.new.module.new_name", ...})
    __all__ = [...]  # the old names, so that ``from old import *`` warns too

Python calls a module's ``__getattr__`` only for a name the module does not define, so an old name costs
nothing until it is used, and its first use says where it went::

    DeprecationWarning: antenna_drake.scenario.load_scenario is deprecated; use
    antenna_drake.config.scenario.load_scenario (the old path goes in the next release)

Every warning's text starts with ``antenna_drake.``: the test suite turns exactly these into errors
(``filterwarnings`` in ``pyproject.toml``), so the package itself never uses an old path, and a test of an old
path says so with ``pytest.warns(DeprecationWarning)``.

Standard library only (any layer may use it).
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Iterable


def moved(old_module: str, targets: dict[str, str]) -> Callable[[str], object]:
    """A module ``__getattr__`` serving the old names of ``old_module``.

    Parameters
    ----------
    old_module : the old module's dotted name (``__name__``).
    targets : old name -> ``"package.module.new_name"`` (the new module and the name in it).

    Returns
    -------
    ``__getattr__(name)``: the object at the new path, after a :class:`DeprecationWarning` naming it;
    ``AttributeError`` for any other name.
    """
    targets = dict(targets)

    def __getattr__(name: str) -> object:
        target = targets.get(name)
        if target is None:
            raise AttributeError(f"module {old_module!r} has no attribute {name!r}")
        module, _, attr = target.rpartition(".")
        warnings.warn(f"{old_module}.{name} is deprecated; use {target} (the old path goes in the next release)",
                      DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(module), attr)

    return __getattr__


def same_names(new_module: str, names: Iterable[str]) -> dict[str, str]:
    """``{name: "new_module.name"}`` for names that kept their name when their module moved."""
    return {n: f"{new_module}.{n}" for n in names}


__all__ = ["moved", "same_names"]
