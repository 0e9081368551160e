"""Writing figures: PNG bytes, written atomically, the figure closed afterwards."""

from __future__ import annotations

import io
from pathlib import Path


def png_bytes(fig, dpi: int = 110) -> bytes:
    """The figure as PNG bytes (the figure stays open), marked as antenna-drake's (its ``Software`` chunk)."""
    from antenna_drake.outputs.formats import png_metadata

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata=png_metadata())
    return buf.getvalue()


def save_png(fig, path: str | Path, dpi: int = 110, close: bool = True, replace: bool = True) -> Path:
    """Write ``fig`` to ``path`` as PNG atomically (never half-written); close it unless ``close=False``.

    ``replace=False``: ``path`` must not exist when the file is put in place (FileExistsError otherwise).
    """
    from antenna_drake.outputs.files import atomic_write_bytes

    data = png_bytes(fig, dpi)
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return atomic_write_bytes(Path(path), data, replace=replace)
