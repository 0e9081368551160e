"""Deprecated: use :mod:`antenna_drake.outputs.signals` (this module re-exports its names for one release)."""

from __future__ import annotations

import warnings

from antenna_drake.outputs.signals import HELD_SIGNALS, HeldExtensionImports, signals_held

__all__ = ["HELD_SIGNALS", "HeldExtensionImports", "signals_held"]

warnings.warn("antenna_drake.signals is deprecated. Use antenna_drake.outputs.signals instead.",
              DeprecationWarning, stacklevel=2)
