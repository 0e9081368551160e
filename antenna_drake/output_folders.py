"""Deprecated: use :mod:`antenna_drake.outputs.folders` (this module re-exports its names for one release)."""

from __future__ import annotations

import warnings

from antenna_drake.outputs.folders import *  # noqa: F401,F403
from antenna_drake.outputs.folders import __all__  # noqa: F401

warnings.warn("antenna_drake.output_folders is deprecated. Use antenna_drake.outputs.folders instead.",
              DeprecationWarning, stacklevel=2)
