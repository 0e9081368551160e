"""Figures of the actuator-force study (counterparts of the paper's Figs. 7-8)."""

from __future__ import annotations

import numpy as np

from antenna_drake.kinematics import NUM_LEGS

# Distinct dashes: legs that are mirror images of each other carry equal forces and would hide each other.
LEG_STYLES = ["-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1))]


def load_title(result) -> str:
    """The load of a force study for a title: ``load 10 t (12.25 t on the platform)`` when the load case is not
    all the platform carries."""
    case = f"load {result.load_kg / 1e3:g} t"
    carried = getattr(result, "payload_kg", None)
    if carried is None or abs(carried - result.load_kg) < 0.5:
        return case
    return f"{case} ({carried / 1e3:.4g} t on the platform)"


def _limit(ax, force_limit_n: float | None, data_kn) -> str:
    """Draw +-the force limit when it is within twice the data's range; else return a title note."""
    if force_limit_n is None or not np.isfinite(force_limit_n):
        return ""
    lim = force_limit_n / 1e3
    if lim <= 2.0 * float(np.nanmax(np.abs(data_kn))):
        ax.axhline(lim, color="k", ls="--", lw=0.8, label=f"force limit {lim:g} kN")
        if float(np.nanmin(data_kn)) < 0:
            ax.axhline(-lim, color="k", ls="--", lw=0.8)
        return ""
    return f"; force limit {lim:g} kN off scale"


def plot_leg_forces(result, ax=None, leg_labels=None, force_limit_n: float | None = None):
    """Six leg forces (kN) against time for one :class:`antenna_drake.motion.ForceStudyResult`; returns the axes.

    ``leg_labels`` (6 strings) names the legs (default ``leg 1`` ... ``leg 6``); ``force_limit_n`` the actuator
    force limit (drawn when within twice the plotted range, named in the title otherwise).
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    labels = leg_labels or [f"leg {i + 1}" for i in range(NUM_LEGS)]
    for i in range(NUM_LEGS):
        ax.plot(result.t_s, result.tau_n[:, i] / 1e3, ls=LEG_STYLES[i], lw=1.6, label=labels[i])
    p = result.profile
    shape = "" if getattr(p, "shape", "sine") == "sine" else f" {p.shape}"
    ax.set_xlabel("time (s)")
    ax.set_ylabel("actuator force (kN)")
    note = _limit(ax, force_limit_n, result.tau_n / 1e3)
    ax.set_title(f"{p.motion}{shape} {p.amplitude_deg:g} deg, T = {p.period_s:g} s, {load_title(result)}{note}",
                 fontsize=9)
    ax.grid(True, alpha=0.3)
    ncol = 7 if max(len(x) for x in labels) <= 8 else 3
    ax.legend(ncol=ncol, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), frameon=False)
    return ax


def plot_figures_7_8(results, titles=None, leg_labels=None, force_limit_n: float | None = None):
    """A 2 x 2 figure: rows roll / pitch, columns no load / with load (like Figs. 7 and 8).

    ``titles`` (one per result) replace the panel titles; ``force_limit_n`` as :func:`plot_leg_forces`.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7 if leg_labels is None else 8), constrained_layout=True)
    for k, (ax, r) in enumerate(zip(np.ravel(axes), results)):
        plot_leg_forces(r, ax, leg_labels, force_limit_n)
        if titles:
            ax.set_title(titles[k], fontsize=9)
    return fig
