"""Old import path of the signal helpers: they live in :mod:`antenna_drake.outputs.signals` (deprecated, removed
in the next release)."""

from antenna_drake.deprecation import moved, same_names

_NAMES = ["HELD_SIGNALS", "HeldExtensionImports", "signals_held"]
__getattr__ = moved(__name__, same_names("antenna_drake.outputs.signals", _NAMES))
__all__ = list(_NAMES)
