"""Predicted values with their 95 % bands beside the paper's values (Tables 2 and 3)."""

from __future__ import annotations

import numpy as np


def plot_bands(prediction, groups, *, relative: bool = False, unit_scale: float = 1.0, ylabel: str = "",
               title: str = "", ncols: int = 2):
    """One panel per group: each entry's 95 % band (bar), nominal value (dot) and the paper's value (cross).

    Parameters
    ----------
    prediction : :class:`antenna_drake.uncertainty.propagation.Prediction`.
    groups : list of (panel title, [(tick label, entry name), ...]).
    relative : plot ``100 (value / paper - 1)`` (%), entries without a paper value left out.
    unit_scale : multiply values by this (e.g. 1e-3 for kN) when not ``relative``.
    """
    import matplotlib.pyplot as plt

    n = len(groups)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.2 * ncols, 3.3 * nrows + 0.5), squeeze=False,
                             layout="constrained")
    for ax, (panel, items) in zip(axes.ravel(), groups):
        xs: list[int] = []
        labels: list[str] = []
        for x, (label, name) in enumerate(items):
            r = prediction.entry(name)
            b = r.band
            paper = r.entry.paper
            if b is None or (relative and paper is None):
                continue

            def tr(v, paper=paper):
                return 100.0 * (v / paper - 1.0) if relative else v * unit_scale

            ax.plot([x, x], [tr(b.p2_5), tr(b.p97_5)], color="tab:blue", lw=6, alpha=0.45, solid_capstyle="butt",
                    label="95 % band" if not xs else None)
            ax.plot(x, tr(r.nominal), "o", color="tab:blue", ms=4, label="ours, nominal" if not xs else None)
            if paper is not None:
                ax.plot(x, tr(paper), "x", color="tab:red", ms=7, mew=2, label="paper" if not xs else None)
            xs.append(x)
            labels.append(label)
        ax.set_xticks(xs, labels, fontsize=8)
        ax.set_title(panel, fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.set_ylabel(ylabel)
        if relative:
            ax.axhline(0.0, color="k", lw=0.6)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    handles, names = axes.ravel()[0].get_legend_handles_labels()
    fig.legend(handles, names, fontsize=8, loc="outside lower center", ncol=len(names), frameon=False)
    return fig
