"""Heat maps of sweep results over a roll/pitch grid (data from :mod:`antenna_drake.workspace_maps`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from antenna_drake.plots.common import save_png
from antenna_drake.sweep import load_sweep_csv
from antenna_drake.workspace_maps import LABELS, force_column, grid_values


def plot_workspace_map(data, value: str, x: str = "roll_deg", y: str = "pitch_deg", where=None,
                       ax=None, cmap: str = "viridis", title: str | None = None):
    """Heat map of one sweep column over the (x, y) grid (see :func:`~antenna_drake.workspace_maps.grid_values`); returns the axes."""
    import matplotlib.pyplot as plt

    xs, ys, Z = grid_values(data, value, x, y, where)
    if ax is None:
        _, ax = plt.subplots(figsize=(5.2, 4.2))
    im = ax.pcolormesh(xs, ys, np.ma.masked_invalid(Z), shading="nearest", cmap=cmap)
    ax.figure.colorbar(im, ax=ax, label=LABELS.get(value, value))
    ax.set_xlabel(x.replace("_deg", " (deg)"))
    ax.set_ylabel(y.replace("_deg", " (deg)"))
    ax.set_title(title if title is not None else value)
    ax.set_aspect("auto")
    return ax


def plot_workspace_maps(data, out_dir: str | Path | None = None, x: str = "roll_deg", y: str = "pitch_deg",
                        where=None, replace: bool = True) -> dict:
    """First natural frequency and maximum actuator force maps side by side.

    Returns ``{"figure": fig, "files": [...]}``; with ``out_dir`` the figure is
    also written there as ``workspace_maps.png`` (atomically; the figure stays open; with ``replace=False``
    only when no file of that name is there).
    """
    import matplotlib.pyplot as plt


    d = data if isinstance(data, dict) else load_sweep_csv(data)
    cols = [c for c in ("freq_1_hz",) if c in d] + [force_column(d)]
    fig, axes = plt.subplots(1, len(cols), figsize=(5.4 * len(cols), 4.3), squeeze=False)
    for ax, c in zip(axes[0], cols):
        plot_workspace_map(d, c, x, y, where, ax=ax, cmap="viridis" if c.startswith("freq") else "magma",
                           title=LABELS.get(c, c))
    fig.tight_layout()
    files = []
    if out_dir is not None:
        files.append(str(save_png(fig, Path(out_dir) / "workspace_maps.png", dpi=120, close=False, replace=replace)))
    return {"figure": fig, "files": files}
