"""Deprecated: use :mod:`antenna_drake.outputs.metadata` (this module re-exports its names for one release)."""

from __future__ import annotations

import warnings

from antenna_drake.outputs.metadata import git_revision, package_versions, run_metadata

__all__ = ["git_revision", "package_versions", "run_metadata"]

warnings.warn("antenna_drake.metadata is deprecated. Use antenna_drake.outputs.metadata instead.",
              DeprecationWarning, stacklevel=2)
