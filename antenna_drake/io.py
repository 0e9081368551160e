"""Old import path of the output helpers: they live in :mod:`antenna_drake.outputs` (deprecated, removed in the
next release)."""

from antenna_drake.deprecation import moved, same_names

_NAMES = {
    "antenna_drake.outputs.errors": ["OutputBusyError", "OutputExistsError", "OutputWriteError"],
    "antenna_drake.outputs.files": ["atomic_write_bytes", "atomic_write_text"],
    "antenna_drake.outputs.formats": ["atomic_write_json", "finite_data", "to_json"],
    "antenna_drake.outputs.folders": ["MARKER", "MARKER_FORMAT", "MIN_FREE_BYTES", "StagedOutput", "check_output_dir",
                                      "check_output_parent", "dir_has_content", "foreign_entries", "free_sibling",
                                      "make_parents", "remove_empty_folders", "remove_leftovers",
                                      "staged_output_dir"],
    "antenna_drake.outputs.locks": ["OutputLock", "lock_path"],
    "antenna_drake.outputs.signals": ["signals_held"],
}
__getattr__ = moved(__name__, {k: v for mod, names in _NAMES.items() for k, v in same_names(mod, names).items()})
__all__ = [n for names in _NAMES.values() for n in names]  # noqa: PLE0605 - served by __getattr__, with the warning
