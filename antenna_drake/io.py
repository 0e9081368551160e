"""Deprecated: use :mod:`antenna_drake.outputs` (this module re-exports its names for one release)."""

from __future__ import annotations

import warnings

from antenna_drake.outputs.errors import OutputBusyError, OutputExistsError, OutputWriteError
from antenna_drake.outputs.files import atomic_write_bytes, atomic_write_text
from antenna_drake.outputs.files import tmp_name as _tmp_name
from antenna_drake.outputs.folders import (
    MARKER,
    MARKER_FORMAT,
    MIN_FREE_BYTES,
    OutputLock,
    StagedOutput,
    check_output_dir,
    check_output_parent,
    dir_has_content,
    foreign_entries,
    free_sibling,
    lock_path,
    make_parents,
    remove_empty_folders,
    remove_leftovers,
    staged_output_dir,
)
from antenna_drake.outputs.formats import atomic_write_json, finite_data, to_json
from antenna_drake.outputs.signals import signals_held

__all__ = ["MARKER", "MARKER_FORMAT", "MIN_FREE_BYTES", "OutputBusyError", "OutputExistsError", "OutputLock",
           "OutputWriteError", "StagedOutput", "_tmp_name", "atomic_write_bytes", "atomic_write_json",
           "atomic_write_text", "check_output_dir", "check_output_parent", "dir_has_content", "finite_data",
           "foreign_entries", "free_sibling", "lock_path", "make_parents", "remove_empty_folders",
           "remove_leftovers", "signals_held", "staged_output_dir", "to_json"]

warnings.warn("antenna_drake.io is deprecated. Use antenna_drake.outputs instead (the same names).",
              DeprecationWarning, stacklevel=2)
