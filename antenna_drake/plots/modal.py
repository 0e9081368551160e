"""Figures of the modal and harmonic analyses: mode shapes and the harmonic response (paper Figs. 9-10)."""

from __future__ import annotations

import numpy as np


def plot_frf(rows, position: str = "initial", load: str = ""):
    """Figs. 9/10 analogue: displacement amplitude (mm) vs frequency for x, y, z, one curve per row.

    ``rows`` are the dicts of :func:`antenna_drake.paper.tables.table4` (keys
    ``position``, ``stiffness`` and ``frf``, an :class:`~antenna_drake.analysis.frf.FrfResult`);
    those of ``position`` are drawn, exact peaks marked; ``load`` (what the platform carries) joins the title.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharex=True)
    sel = [r for r in rows if r["position"] == position]
    for r in sel:
        frf = r["frf"]
        for i, ax in enumerate(axes):
            line, = ax.semilogy(frf.frequencies_hz, frf.amplitude_mm[i], label=r["stiffness"])
            for p in frf.peaks[i]:
                ax.plot(p["frequency_hz"], p["amplitude_mm"], "o", color=line.get_color(), ms=4)
    for ax, d in zip(axes, "xyz"):
        ax.set_title(f"force and response along {d}")
        ax.set_xlabel("frequency (Hz)")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes:
        ax.set_ylabel("displacement amplitude (mm)")
    axes[0].legend()
    f0 = sel[0]["frf"] if sel else None
    force = (f"{f0.amplitude_n:g} N at the platform centre, damping ratio {f0.damping_ratio:g} ({f0.damping})"
             if f0 is not None else "")
    fig.suptitle(f"Harmonic response, {position}{', ' + load if load else ''}: {force} (exact peaks marked)")
    fig.tight_layout()
    return fig


def plot_mode_shapes(result, length_m: float, title: str = ""):
    """Bar chart of each mechanism mode's platform motion (rotations scaled by ``length_m``, m).

    ``result`` is a :class:`~antenna_drake.analysis.modal.ModalResult`.
    """
    import matplotlib.pyplot as plt

    n = result.frequencies_hz.size
    fig, axes = plt.subplots(1, n, figsize=(2.2 * n, 3.2), sharey=True, layout="constrained")
    w = np.array([1, 1, 1] + [length_m] * 3)
    names = ["x", "y", "z", "r*rx", "r*ry", "r*rz"]
    for j, ax in enumerate(np.atleast_1d(axes)):
        ax.bar(names, result.mode_shapes[:, j] * w)
        ax.set_title(f"{result.frequencies_hz[j]:.2f} Hz\n{result.labels[j]}", fontsize=9)
        ax.tick_params(axis="x", labelsize=7)
        ax.axhline(0, color="k", lw=0.5)
    np.atleast_1d(axes)[0].set_ylabel("normalised platform motion (1)")
    fig.suptitle((title + ": " if title else "") + f"mode shapes at C; x, y, z translations and rotations "
                 f"r*rx, r*ry, r*rz (rad times r = {length_m:.3g} m, the platform joint radius), unit norm",
                 fontsize=9)
    return fig
