"""What commands write besides their text: single output files (``--out FILE``) and strict JSON.

Output files
    :func:`check_output_file` refuses a path before any work starts (exit 2):
    an extension the command does not write, a folder, anything that is not
    a regular file (a FIFO, a device, a symbolic link), an existing file
    without ``--force``, and with ``--force`` a file that antenna-drake did
    not write (recognised by ``marker`` at its start), or a place where no
    file can be created (a parent that is a file, an unwritable folder, a
    full disk). :func:`claim_output_file` does the same and then holds the
    output's lock (:class:`antenna_drake.outputs.locks.OutputLock`) until the command
    ends (:func:`release_output_claims`, called by ``main``): a second run
    on the same file is refused naming the first one's PID, and temporary
    files a killed run left beside it are removed. :func:`write_output_file`
    writes atomically.

Tables
    :func:`csv_text`: one header row of column names that carry their unit
    (``frequency_hz``, ``amplitude_x_mm``), then one row per record, floats
    in full precision.

Strict JSON
    :func:`strict_json` replaces every non-finite number (NaN, +-inf, which
    strict parsers reject) by ``null`` and records why under ``null_reasons``.
"""

from __future__ import annotations

import csv
import io
import math
import os
import stat
import sys
from pathlib import Path

import numpy as np

from antenna_drake.cli.common import UsageError
from antenna_drake.outputs.files import atomic_write_text, read_regular_prefix
from antenna_drake.outputs.folders import make_parents, remove_empty_folders
from antenna_drake.outputs.formats import finite_data
from antenna_drake.outputs.locks import OutputLock


def add_output_file_arguments(parser, metavar: str, help_text: str) -> None:
    """``--out FILE`` (optional) and ``--force``."""
    parser.add_argument("--out", default=None, metavar=metavar, help=help_text)
    parser.add_argument("--force", action="store_true",
                        help="replace an existing --out file that antenna-drake wrote (never any other file)")


def check_output_file(path_text: str, *, force: bool, suffixes: tuple[str, ...] | None, marker: str | None) -> Path:
    """The ``--out`` path, or :class:`UsageError` naming why it cannot be written (nothing is touched).

    Parameters
    ----------
    path_text : the ``--out`` value.
    force : replace an existing file antenna-drake wrote.
    suffixes : allowed extensions, lower case with the dot (``(".csv",)``); None allows any.
    marker : text an earlier output of this command starts with; None lets ``force``
        replace any regular file.
    """
    if path_text == "":
        raise UsageError("--out: must name a file (got an empty string)")
    path = Path(path_text)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise UsageError(f"--out {path}: unknown extension '{path.suffix}'; allowed: {', '.join(suffixes)}")
    try:
        st = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    except OSError as e:
        raise UsageError(f"--out {path}: cannot be examined ({e.strerror})") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise UsageError(f"--out {path}: is a folder; give a file name")
        if not stat.S_ISREG(st.st_mode):
            raise UsageError(f"--out {path}: exists and is not a regular file (never replaced, even with --force)")
        if not force:
            raise UsageError(f"--out {path}: file exists; pass --force to replace it")
        if marker is None:
            return _checked_folder(path)
        head = read_regular_prefix(path, len(marker.encode()))
        if head is None:
            raise UsageError(f"--out {path}: cannot be read as a regular file (never replaced)")
        if head != marker.encode():
            raise UsageError(f"--out {path}: exists and was not written by this command (it does not start with "
                             f"'{marker[:40]}'); --force replaces only such files: remove it yourself")
    return _checked_folder(path)


#: Free space a single output file needs at least before the command starts, bytes.
MIN_FREE_BYTES = 64 * 1024


def _checked_folder(path: Path) -> Path:
    folder = Path(os.path.abspath(path)).parent
    while not os.path.lexists(folder) and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"--out {path}: cannot create a file under {folder} (not a writable folder)")
    try:
        v = os.statvfs(folder)
    except OSError:
        return path
    if v.f_blocks and v.f_bavail * v.f_frsize < MIN_FREE_BYTES:
        raise UsageError(f"--out {path}: the disk of {folder} is full ({v.f_bavail * v.f_frsize} bytes free)")
    return path


_CLAIMS: list[tuple] = []


def claim_output_file(path_text: str, *, force: bool, suffixes: tuple[str, ...] | None,
                      marker: str | None) -> Path:
    """:func:`check_output_file`, then the output's lock held until :func:`release_output_claims`.

    Creates the missing parent folders (removed again when the command
    fails) and removes temporary files a killed run left beside the path.
    """
    path = check_output_file(path_text, force=force, suffixes=suffixes, marker=marker)
    created = make_parents(Path(os.path.abspath(path)).parent, "--out", path)
    lock = None
    try:
        lock = OutputLock(path)
        for msg in lock.remove_stale():
            print(f"antenna-drake: note: {msg}", file=sys.stderr, flush=True)
        check_output_file(path_text, force=force, suffixes=suffixes, marker=marker)  # again, under the lock
    except BaseException:
        if lock is not None:
            lock.release()
        remove_empty_folders(created)
        raise
    _CLAIMS.append((lock, created, path))
    return path


def release_output_claims(failed: bool) -> None:
    """Release every lock of :func:`claim_output_file`; after a failure also remove the folders it created."""
    while _CLAIMS:
        lock, created, _ = _CLAIMS.pop()
        lock.release()
        if failed:
            remove_empty_folders(created)


def write_output_file(path: Path, text: str) -> Path:
    """Write ``text`` atomically (temporary file beside it, then rename); OSError becomes a UsageError."""
    try:
        return atomic_write_text(path, text)
    except OSError as e:
        raise UsageError(f"--out {path}: could not be written ({e.strerror or e}); nothing was replaced") from None


def csv_text(columns: list[str], rows) -> str:
    """CSV with one header row; floats written in full precision (``repr``), NaN as an empty field."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        w.writerow(["" if isinstance(v, float) and not math.isfinite(v) else (repr(v) if isinstance(v, float) else v)
                    for v in (x.item() if isinstance(x, np.generic) else x for x in row)])
    return buf.getvalue()


def strict_json(data: dict, reasons: dict[str, str] | None = None) -> dict:
    """``data`` with every non-finite number replaced by None, and ``null_reasons`` {key path: reason}.

    ``reasons`` gives the reason for known key paths (a top-level key, or
    ``key[i]`` for an element); others get "not a finite number (nan)". A
    value that already is None is listed when ``reasons`` names its path. The
    key ``null_reasons`` is always present (empty when no value is null).

    Examples
    --------
    >>> strict_json({"a": float("nan"), "b": [1.0, float("inf")], "c": None}, {"a": "no grid point"})
    {'a': None, 'b': [1.0, None], 'c': None, 'null_reasons': {'a': 'no grid point', 'b[1]': 'not a finite number (inf)'}}
    """
    out, found = finite_data(dict(data), reasons)
    assert isinstance(out, dict)
    out["null_reasons"] = found
    return out
