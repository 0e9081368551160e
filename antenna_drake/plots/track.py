"""Figures of a tracked satellite pass: the keyhole comparison (pedestal azimuth rate against hexapod leg speeds)."""

from __future__ import annotations

import numpy as np


def plot_keyhole(track, ax=None):
    """Azimuth rate an az-el pedestal needs over the pass (deg/s, log scale) against the hexapod's largest leg
    speed (mm/s) over its tracked part; ``track`` a :class:`~antenna_drake.orbits.tracking.PassTrack`.

    Time is from the culmination (TCA). Returns the figure.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 4.5))
    else:
        fig = ax.figure
    t = track.t_s - track.pass_.tca_s
    az = np.abs(track.attitude.pedestal_azimuth_rate_deg_s)
    ax.semilogy(t, np.maximum(az, 1e-6), color="C0", label="az-el pedestal: |azimuth rate|")
    ax.set_xlabel("time from culmination (s)")
    ax.set_ylabel("pedestal azimuth rate (deg/s)", color="C0")
    ax.grid(True, which="both", alpha=0.3)
    ax2 = ax.twinx()
    speeds = np.abs(track.hexapod_leg_speed_m_s)
    ok = ~np.all(np.isnan(speeds), axis=1)
    if ok.any():
        ax2.plot(t[ok], 1e3 * np.nanmax(speeds[ok], axis=1), color="C3", label="hexapod: largest leg speed")
        ax.axvspan(t[ok][0], t[ok][-1], color="C2", alpha=0.12, label="inside the hexapod's workspace")
    ax2.set_ylabel("hexapod leg speed (mm/s)", color="C3")
    ax2.set_ylim(bottom=0.0)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=8)
    ax.set_title(f"max elevation {track.pass_.max_elevation_deg:.2f} deg: the keyhole against the hexapod")
    fig.tight_layout()
    return fig


def plot_flown_boresight(flown: dict, requirement_deg: float | None = None, ax=None):
    """Boresight error (deg) of a flown pass (``PassTrack.flown``) against time, with the requirement."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3.5))
    else:
        fig = ax.figure
    ax.plot(flown["time_s"], flown["boresight_error_deg"], lw=0.8, label=f"{flown['model']} model")
    if requirement_deg is not None:
        ax.axhline(requirement_deg, color="C3", ls="--", label="requirement")
    ax.set_xlabel("time from the tracked start (s)")
    ax.set_ylabel("boresight error (deg)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
