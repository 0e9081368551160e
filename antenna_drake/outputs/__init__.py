"""What antenna-drake writes, and how: one layer for every output file and folder.

Modules (each imports only the standard library, numpy for :mod:`formats`, except :mod:`metadata`):

* :mod:`~antenna_drake.outputs.errors`: the errors (refused before any work, failed while writing).
* :mod:`~antenna_drake.outputs.files`: inputs read only when they are regular files (a FIFO never blocks);
  atomic writes through a new temporary (``O_EXCL | O_NOFOLLOW``), never through a link.
* :mod:`~antenna_drake.outputs.locks`: one lock per output, whose ledger records the temporaries of its
  holder, so that a later run removes exactly those after a crash.
* :mod:`~antenna_drake.outputs.folders`: output folders with an ownership marker, staged and swapped in whole.
* :mod:`~antenna_drake.outputs.formats`: strict JSON (NaN and infinity as ``null`` with their reasons).
* :mod:`~antenna_drake.outputs.metadata`: what produced a result (versions, machine, scenario, seed); it
  reads the scenario's YAML, so it sits a layer up (import it by its own name).
* :mod:`~antenna_drake.outputs.signals`: SIGINT/SIGTERM held back where an interruption would do harm.

The sweep's store (:mod:`antenna_drake.sweep.store`) and the single ``--out`` files of the commands
(:mod:`antenna_drake.cli.outputs`) use the same lock and the same atomic writer. ``docs/file_safety.md``
says what the tool will and will not touch. The names below are importable from this package too
(loaded on first use, so that importing it stays free of numpy).
"""

from __future__ import annotations

import importlib

_WHERE = {
    "errors": ("OutputExistsError", "OutputBusyError", "OutputWriteError", "InputFileError"),
    "files": ("AtomicFile", "atomic_write_bytes", "atomic_write_text", "check_input", "open_input",
              "read_input_bytes", "tmp_name"),
    "locks": ("OutputLock", "lock_path"),
    "folders": ("MARKER", "MARKER_FORMAT", "MIN_FREE_BYTES", "StagedOutput", "check_output_dir",
                "check_output_parent", "dir_has_content", "foreign_entries", "free_sibling", "make_parents",
                "remove_empty_folders", "remove_leftovers", "staged_output_dir"),
    "formats": ("atomic_write_json", "finite_data", "to_json"),
    "signals": ("HeldExtensionImports", "signals_held"),
}
_MODULE_OF = {name: mod for mod, names in _WHERE.items() for name in names}
__all__ = sorted(_MODULE_OF)


def __getattr__(name: str):
    mod = _MODULE_OF.get(name)
    if mod is None:
        raise AttributeError(f"module 'antenna_drake.outputs' has no attribute '{name}'")
    return getattr(importlib.import_module(f"antenna_drake.outputs.{mod}"), name)
