"""Safe file output: atomic writes and strict JSON; output folders and locks re-exported.

Files
    :func:`atomic_write_bytes` writes through ``.NAME.<pid>-<hex>.tmp`` beside
    the file and renames it into place: a reader sees the old file or the new
    one, never half of one. Files get mode 0666 minus the umask.

Strict JSON
    :func:`to_json` writes ``null`` for every NaN or infinity (never the bare
    ``NaN``/``Infinity`` tokens strict parsers reject) and records why under
    ``null_reasons`` of a top-level object.

Output folders and locks
    :func:`staged_output_dir`, :func:`check_output_dir`, :class:`OutputLock`
    and the rest of :mod:`antenna_drake.output_folders` (ownership marker,
    one lock per output, leftovers of killed runs) are available from here
    too, so ``antenna_drake.io.staged_output_dir`` stays the one mechanism
    every command uses.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from pathlib import Path

import numpy as np

from antenna_drake.signals import signals_held  # noqa: F401 - part of this module's API


class OutputExistsError(FileExistsError):
    """An output path that must not or cannot be written; refused before any work (exit status 2)."""


class OutputBusyError(OutputExistsError):
    """Another antenna-drake run holds the lock of the output."""


class OutputWriteError(OSError):
    """Writing an output failed part-way (a full disk, an I/O error); nothing was put in place.

    ``str()`` is the one-line message; ``errno`` is the error of the failed write.
    """

    def __init__(self, message: str, errno_: int | None = None):
        super().__init__(message)
        self.errno = errno_


# ----------------------------------------------------------------------
# Files
# ----------------------------------------------------------------------
def _tmp_name(path: Path, suffix: str) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}-{os.urandom(4).hex()}{suffix}")


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_name(path, ".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask applies
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


# ----------------------------------------------------------------------
# Strict JSON
# ----------------------------------------------------------------------
def finite_data(obj, reasons: dict[str, str] | None = None) -> tuple[object, dict[str, str]]:
    """(``obj`` as plain JSON data with every non-finite number replaced by None, {key path: reason}).

    numpy arrays and scalars become lists and Python numbers, tuples lists,
    paths strings. ``reasons`` gives the reason of known key paths (``key``,
    ``key.sub``, ``key[i]``; the reason of a key covers its elements); others
    get "not a finite number (nan)". A None already there is listed when
    ``reasons`` names its path.
    """
    reasons = reasons or {}
    found: dict[str, str] = {}

    def clean(v, where: str, top: str):
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, np.generic):
            v = v.item()
        elif isinstance(v, Path):
            return str(v)
        if isinstance(v, dict):
            return {k: clean(x, f"{where}.{k}" if where else str(k), top or str(k)) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x, f"{where}[{i}]", top) for i, x in enumerate(v)]
        if isinstance(v, float) and not math.isfinite(v):
            found[where] = reasons.get(where) or reasons.get(top) or f"not a finite number ({v})"
            return None
        if v is None and where in reasons:
            found[where] = reasons[where]
        return v

    return clean(obj, "", ""), found


def _json_default(o):
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def to_json(obj, indent: int | None = 2, reasons: dict[str, str] | None = None) -> str:
    """Strict JSON text of ``obj``: numpy converted, NaN/inf as ``null`` with ``null_reasons``.

    When a top-level object had a number replaced, its ``null_reasons``
    (created if absent) maps each key path to the reason.

    Examples
    --------
    >>> print(to_json({"peak_hz": float("nan"), "modes": [1.5, float("inf")]}, indent=None))
    {"peak_hz": null, "modes": [1.5, null], "null_reasons": {"peak_hz": "not a finite number (nan)", "modes[1]": "not a finite number (inf)"}}
    """
    data, found = finite_data(obj, reasons)
    if found and isinstance(data, dict):
        old = data.get("null_reasons")
        if old is None or isinstance(old, dict):
            data["null_reasons"] = {**(old or {}), **found}
    return json.dumps(data, default=_json_default, indent=indent, allow_nan=False)


def atomic_write_json(path: str | Path, obj) -> Path:
    return atomic_write_text(path, to_json(obj) + "\n")


# ----------------------------------------------------------------------
# Staged output folders
# ----------------------------------------------------------------------
#: Names of :mod:`antenna_drake.output_folders` available as ``antenna_drake.io.NAME``.
_FOLDER_NAMES = {"MARKER", "MARKER_FORMAT", "MIN_FREE_BYTES", "OutputLock", "StagedOutput", "check_output_dir",
                 "check_output_parent", "dir_has_content", "foreign_entries", "free_sibling", "lock_path",
                 "make_parents", "remove_empty_folders", "remove_leftovers", "staged_output_dir"}


def __getattr__(name: str):
    if name in _FOLDER_NAMES:
        from antenna_drake import output_folders

        return getattr(output_folders, name)
    raise AttributeError(f"module 'antenna_drake.io' has no attribute '{name}'")
