"""Figures of an actuator sizing: leg force, nut speed, leg length and power against time, limits drawn."""

from __future__ import annotations

import numpy as np

from antenna_drake.plots.forces import LEG_STYLES


def plot_sizing(result):
    """Four panels for one :class:`antenna_drake.sizing.SizingResult`; returns the figure.

    Force (kN) with the drive's force limits (dashed; with a torque-speed envelope the tightest over the legs
    at each sample's speeds), nut speed (m/s) with +- the speed limit, leg length (m) with the stroke ends, and power ``F v`` (kW).
    Samples beyond a limit are marked on the time axis of the force panel.
    """
    import matplotlib.pyplot as plt

    r, lim = result, result.limits
    t = r.t_s
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 9.5), sharex=True)
    n = r.force_n.shape[1]
    for i in range(n):
        kw = {"ls": LEG_STYLES[i % len(LEG_STYLES)], "lw": 1.3, "label": f"leg {i + 1}"}
        axes[0].plot(t, r.force_n[:, i] / 1e3, **kw)
        axes[1].plot(t, r.speed_m_s[:, i], **kw)
        axes[2].plot(t, r.length_m[:, i], **kw)
        axes[3].plot(t, r.power_w[:, i] / 1e3, **kw)
    lo, hi = lim.force_range_at(r.speed_m_s)
    axes[0].plot(t, hi.min(axis=1) / 1e3, color="k", ls="--", lw=1.0, label="force limit")
    axes[0].plot(t, lo.max(axis=1) / 1e3, color="k", ls="--", lw=1.0)
    for sgn in (1.0, -1.0):
        axes[1].axhline(sgn * lim.speed_limit_m_s, color="k", ls="--", lw=1.0,
                        label="speed limit" if sgn > 0 else None)
    axes[0].axhline(0.0, color="0.5", lw=0.6)  # below zero: the leg pulls (tension)
    for L, name in ((lim.length_min_m, "shortest leg"), (lim.length_max_m, "longest leg")):
        axes[2].axhline(L, color="k", ls="--", lw=1.0, label=name)
    out = ~r.sample_within_limits()
    if np.any(out):
        axes[0].plot(t[out], np.full(int(out.sum()), 0.0), "rx", ms=4, label="beyond a limit")
    axes[0].set_ylabel("leg force (kN)\n(+ pushes)")
    axes[1].set_ylabel("nut speed (m/s)")
    axes[2].set_ylabel("leg length (m)")
    axes[3].set_ylabel("power F v (kW)")
    axes[3].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=4, loc="best")
    axes[2].legend(fontsize=7, ncol=4, loc="best")
    fig.suptitle(f"{r.source.replace('_', ' ')} sizing: {r.what} ({r.scenario_name}, payload "
                 f"{r.load.payload_mass_kg:g} kg, {r.load.semantics})", fontsize=10)
    fig.tight_layout()
    return fig


__all__ = ["plot_sizing"]
