"""Old import path of the output folders: they live in :mod:`antenna_drake.outputs.folders` (deprecated, removed
in the next release)."""

from antenna_drake.deprecation import moved, same_names

_NAMES = ["MARKER", "MARKER_FORMAT", "MIN_FREE_BYTES", "OutputLock", "StagedOutput", "check_output_dir",
          "check_output_parent", "dir_has_content", "foreign_entries", "free_sibling", "lock_path", "make_parents",
          "remove_empty_folders", "remove_leftovers", "staged_output_dir"]
__getattr__ = moved(__name__, same_names("antenna_drake.outputs.folders", _NAMES))
__all__ = list(_NAMES)
