"""Plug-ins of installed packages: the entry points of one group, imported once (controllers, sensors).

An entry point names a module whose import registers its plug-in(s), or a function that does when called.
A plug-in that fails to load is a :class:`~antenna_drake.config.validation.ConfigError` naming it, its entry
point and its group.
"""

from __future__ import annotations

import importlib.metadata

from antenna_drake.config.validation import ConfigError

_LOADED: set[str] = set()


def load_entry_point_group(group: str, kind: str) -> None:
    """Load every entry point of ``group`` (once per process); ``kind`` names the plug-ins in errors."""
    if group in _LOADED:
        return
    _LOADED.add(group)
    for ep in importlib.metadata.entry_points(group=group):
        try:
            obj = ep.load()
            if callable(obj) and not isinstance(obj, type):
                obj()
        except Exception as e:  # noqa: BLE001 - any failure of a plug-in is reported as one line
            raise ConfigError(f"{kind} plug-in {ep.name} ({ep.value}, entry point group {group}) "
                              f"failed to load: {type(e).__name__}: {e}") from None
