"""Old import path of the run metadata: it lives in :mod:`antenna_drake.outputs.metadata` (deprecated, removed in
the next release)."""

from antenna_drake.deprecation import moved, same_names

_NAMES = ["git_revision", "package_versions", "run_metadata"]
__getattr__ = moved(__name__, same_names("antenna_drake.outputs.metadata", _NAMES))
__all__ = list(_NAMES)
