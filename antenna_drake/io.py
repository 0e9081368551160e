"""Safe file output: atomic writes and output folders that are never clobbered."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np


class OutputExistsError(FileExistsError):
    """An output folder already holds files and ``force`` was not given."""


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual permissions
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def to_json(obj, indent: int | None = 2) -> str:
    """JSON text of ``obj`` with numpy arrays and scalars converted."""
    return json.dumps(obj, default=_json_default, indent=indent, allow_nan=True)


def atomic_write_json(path: str | Path, obj) -> Path:
    return atomic_write_text(path, to_json(obj) + "\n")


def prepare_output_dir(path: str | Path, force: bool = False) -> Path:
    """Create ``path`` if needed; refuse a non-empty folder unless ``force``.

    Raises :class:`OutputExistsError` before anything is written, so a failed
    or refused run never touches earlier results.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputExistsError(f"--out {path}: exists and is not a folder")
    if path.is_dir() and any(path.iterdir()) and not force:
        raise OutputExistsError(
            f"--out {path}: folder is not empty; choose another folder or pass --force to overwrite"
        )
    path.mkdir(parents=True, exist_ok=True)
    return path
