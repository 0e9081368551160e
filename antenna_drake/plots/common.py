"""Writing figures: PNG bytes, written atomically, the figure closed afterwards."""

from __future__ import annotations

import io
from pathlib import Path

from antenna_drake.outputs.files import atomic_write_bytes
from antenna_drake.outputs.formats import png_metadata


def png_bytes(fig, dpi: int = 110) -> bytes:
    """The figure as PNG bytes (the figure stays open), marked as antenna-drake's (its ``Software`` chunk)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata=png_metadata())
    return buf.getvalue()


def save_png(fig, path: str | Path, dpi: int = 110, close: bool = True, replace: bool = True) -> Path:
    """Write ``fig`` to ``path`` as PNG atomically (never half-written); close it unless ``close=False``.

    ``replace=False``: ``path`` must not exist when the file is put in place (FileExistsError otherwise).
    """
    data = png_bytes(fig, dpi)
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return atomic_write_bytes(Path(path), data, replace=replace)


def load_text(scenario) -> str:
    """What the platform carries, for a title: ``payload 12.25 t`` or ``empty platform (no payload)``."""
    m = float(scenario.payload.mass_kg)
    return "empty platform (no payload)" if m <= 0 else f"payload {m / 1e3:.4g} t"


def legend_right(ax, **kwargs):
    """A legend outside the axes, to the right of its top (it never covers the data)."""
    kwargs.setdefault("fontsize", 7)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)


def legend_below(ax, ncol: int = 3, offset: float = -0.14, **kwargs):
    """A legend outside the axes, centred under it (below its x label)."""
    kwargs.setdefault("fontsize", 7)
    return ax.legend(loc="upper center", bbox_to_anchor=(0.5, offset), ncol=ncol, frameon=False, **kwargs)


def phase_referenced_at_minus_180(phase_deg, at: int = 0):
    """``phase_deg`` shifted by a whole number of turns so that its value at index ``at`` lies in (-360, 0] deg:
    a loop's phase then crosses -180 deg where it crosses any odd multiple of 180 deg."""
    import numpy as np

    p = np.asarray(phase_deg, float)
    ref = p[at] if np.isfinite(p[at]) else 0.0
    return p - 360.0 * np.ceil(ref / 360.0)
