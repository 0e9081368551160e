"""File formats of the outputs: strict JSON (NaN and infinity as ``null``, with the reasons).

:func:`to_json` writes ``null`` for every NaN or infinity (never the bare
``NaN``/``Infinity`` tokens strict parsers reject) and records why under
``null_reasons`` of a top-level object.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from antenna_drake import __version__
from antenna_drake.outputs.files import atomic_write_text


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
# Figures
# ----------------------------------------------------------------------
#: Text of the PNG ``Software`` chunk of every figure antenna-drake writes (how a later run recognises it).
PNG_SOFTWARE_PREFIX = "antenna-drake"
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_software(data: bytes) -> str | None:
    """The ``Software`` text of PNG bytes (a ``tEXt`` chunk before the image data), None when there is none."""
    import struct

    if not data.startswith(_PNG_SIGNATURE):
        return None
    pos = len(_PNG_SIGNATURE)
    while pos + 8 <= len(data):
        (length,), kind = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if kind == b"tEXt" and b"\x00" in body:
            key, _, text = body.partition(b"\x00")
            if key == b"Software":
                return text.decode("latin-1")
        if kind in (b"IDAT", b"IEND"):
            return None
        pos += 12 + length
    return None


def is_antenna_drake_png(data: bytes | None) -> bool:
    """True when PNG bytes carry antenna-drake's ``Software`` chunk (the figures :func:`png_metadata` marks)."""
    text = png_software(data or b"")
    return text is not None and text.startswith(PNG_SOFTWARE_PREFIX)


def png_metadata() -> dict:
    """``metadata=`` of ``Figure.savefig`` that marks a PNG as antenna-drake's."""
    return {"Software": f"{PNG_SOFTWARE_PREFIX} {__version__}"}
