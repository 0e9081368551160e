"""Figures of the actuator-force study (counterparts of the paper's Figs. 7-8)."""

from __future__ import annotations

import numpy as np


def plot_leg_forces(result, ax=None):
    """Six leg forces (kN) against time for one :class:`motion.ForceStudyResult`; returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    styles = ["-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1))]
    for i in range(6):  # distinct dashes: legs that are mirror images of each other carry equal forces
        ax.plot(result.t_s, result.tau_n[:, i] / 1e3, ls=styles[i], lw=1.6, label=f"leg {i + 1}")
    p = result.profile
    ax.set_xlabel("time (s)")
    ax.set_ylabel("actuator force (kN)")
    ax.set_title(f"{p.motion} {p.amplitude_deg:g} deg, T = {p.period_s:g} s, load {result.load_kg / 1e3:g} t")
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=6, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), frameon=False)
    return ax


def plot_figures_7_8(results):
    """A 2 x 2 figure: rows roll / pitch, columns no load / with load (like Figs. 7 and 8)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), constrained_layout=True)
    for ax, r in zip(np.ravel(axes), results):
        plot_leg_forces(r, ax)
    return fig
