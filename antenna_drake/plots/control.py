"""Figures of the closed loop: pointing errors, actuator forces, loop Bode, disturbance response, budget, envelope."""

from __future__ import annotations

import numpy as np


def plot_tracking_error(result, ax=None):
    """Roll, pitch and yaw tracking errors (deg) and position error (mm) against time. Returns the figure.

    ``result`` is a :class:`~antenna_drake.control.simulate.SimulationResult`
    (``logs`` with ``time_s``, ``rpy_error_rad``, ``position_error_m``);
    ``ax`` optionally two axes (rotation, position).
    """
    import matplotlib.pyplot as plt

    logs = result.logs
    t = logs["time_s"]
    if ax is None:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    else:
        a1, a2 = ax
        fig = a1.figure
    e = np.degrees(logs["rpy_error_rad"])
    for i, lab in enumerate(("roll", "pitch", "yaw (azimuth)")):
        a1.plot(t, e[:, i], label=lab)
    a1.set_ylabel("rotation error, deg")
    a1.set_title(f"{result.scenario_name} / {result.maneuver.name}: tracking error (E(rpy_d)^-1 log(R_d R^T))")
    a1.legend(loc="best", fontsize=8)
    a1.grid(True, alpha=0.3)
    p = 1e3 * logs["position_error_m"]
    for i, lab in enumerate("xyz"):
        a2.plot(t, p[:, i], label=lab)
    a2.set_ylabel("position error, mm")
    a2.set_xlabel("time, s")
    a2.legend(loc="best", fontsize=8)
    a2.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def plot_actuator_forces(result, ax=None):
    """The six leg forces (N) against time, the title saying whether any leg saturated. Returns the figure."""
    import matplotlib.pyplot as plt

    logs = result.logs
    t = logs["time_s"]
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 3.5))
    else:
        fig = ax.figure
    f = logs["actuator_forces_n"]
    for i in range(f.shape[1]):
        ax.plot(t, f[:, i], label=f"leg {i + 1}")
    ax.set_xlabel("time, s")
    ax.set_ylabel("actuator force, N")
    sat = " (saturated)" if result.summary.get("saturated") else ""
    ax.set_title(f"{result.scenario_name} / {result.maneuver.name}: actuator forces{sat}")
    ax.legend(loc="best", fontsize=7, ncol=3)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def plot_tracking_errors_side_by_side(results, titles):
    """Tracking errors of several runs in columns (rotation above, position below), each titled. Returns the figure."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(results), figsize=(6.5 * len(results), 6.5), sharex=True, squeeze=False)
    for j, (r, title) in enumerate(zip(results, titles)):
        plot_tracking_error(r, axes[:, j])
        axes[0, j].set_title(title)
    return fig


def plot_pointing_errors(signals, titles, bound_deg: float | None = None):
    """Roll, pitch and yaw pointing errors (deg) of several runs in columns. Returns the figure.

    ``signals``: objects with ``time_s`` (N,) and ``rpy_error_rad`` (N, 3)
    (:class:`~antenna_drake.loop_analysis.runs.RunSignals`); ``bound_deg`` draws +- the requirement.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(signals), figsize=(6.0 * len(signals), 3.6), squeeze=False)
    for ax, r, title in zip(axes[0], signals, titles):
        e = np.degrees(r.rpy_error_rad)
        for i, lab in enumerate(("roll", "pitch", "yaw (azimuth)")):
            ax.plot(r.time_s, e[:, i], label=lab, lw=1.0)
        if bound_deg is not None and np.abs(e).max() > 0.2 * bound_deg:
            for s in (-1, 1):
                ax.axhline(s * bound_deg, color="k", ls="--", lw=0.8)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time, s")
        ax.set_ylabel("pointing error (true pose), deg")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    return fig


def plot_loop_bode(bodes: dict, margins: dict | None = None):
    """Magnitude and phase of the broken leg loops L (one curve per label). Returns the figure.

    ``bodes``: label -> :func:`antenna_drake.loop_analysis.loop.bode_table` dict;
    ``margins``: label -> ``{"gain_margin_hz", "phase_margin_hz"}`` marks the crossovers.
    """
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    for label, b in bodes.items():
        (line,) = a1.semilogx(b["frequency_hz"], b["magnitude_db"], label=label, lw=1.0)
        a2.semilogx(b["frequency_hz"], b["phase_deg"], color=line.get_color(), lw=1.0)
        m = (margins or {}).get(label, {})
        for key, ax, data in (("phase_margin_hz", a1, "magnitude_db"), ("gain_margin_hz", a2, "phase_deg")):
            f = m.get(key)
            if f is not None and np.isfinite(f):
                ax.plot(f, np.interp(np.log(f), np.log(b["frequency_hz"]), b[data]), "o", color=line.get_color(),
                        ms=4)
    a1.axhline(0.0, color="k", lw=0.7)
    for p in (-180.0, 180.0):
        a2.axhline(p, color="k", lw=0.5, ls=":")
    a1.set_ylabel("|L|, dB")
    a2.set_ylabel("angle L, deg")
    a2.set_xlabel("frequency, Hz")
    a1.set_title("Leg loop broken at the drive command (worst leg), cascade; dots: crossovers", fontsize=9)
    a1.legend(fontsize=7)
    for ax in (a1, a2):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def plot_disturbance_response(responses: dict):
    """Pointing error per newton of horizontal force at the centre of pressure against frequency. Returns the figure.

    ``responses``: label -> :func:`antenna_drake.loop_analysis.loop.disturbance_response` dict.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    for label, d in responses.items():
        ax.loglog(d["frequencies_hz"], d["max_rotation_error_deg_per_n"], label=label, lw=1.0)
    ax.set_xlabel("frequency, Hz")
    ax.set_ylabel("pointing error / wind force, deg/N")
    ax.set_title("Wind disturbance response at the initial position (closed loop)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_pointing_budget(budgets, bound_deg: float | None = None):
    """The budget lines (maximum and RMS, deg, log scale) of each :class:`PointingBudget`, side by side.

    Returns the figure.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(budgets), figsize=(6.5 * len(budgets), 4.2), squeeze=False)
    for ax, b in zip(axes[0], budgets):
        lines = [(c.label.strip(), c.max_deg if np.isfinite(c.max_deg) else c.linear_max_deg,
                  c.rms_deg if np.isfinite(c.rms_deg) else c.linear_rms_deg) for c in b.contributions]
        lines += [("sum of maxima", b.sum_of_max_deg, np.nan), ("RSS of maxima", b.rss_of_max_deg, np.nan),
                  ("measured total", b.measured_max_deg, b.measured_rms_deg)]
        y = np.arange(len(lines))[::-1]
        ax.barh(y + 0.2, [max(v[1], 1e-9) for v in lines], 0.4, label="maximum")
        ax.barh(y - 0.2, [max(v[2], 1e-9) if np.isfinite(v[2]) else 0.0 for v in lines], 0.4, label="RMS")
        ax.set_yticks(y, [v[0][:48] for v in lines], fontsize=7)
        ax.set_xscale("log")
        if bound_deg is not None:
            ax.axvline(bound_deg, color="k", ls="--", lw=0.8, label="requirement")
        ax.set_xlabel("pointing error, deg")
        ax.set_title(f"{b.scenario_name}: pointing error budget", fontsize=9)
        ax.grid(True, axis="x", which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def plot_envelope(envelopes, bound_deg: float | None = None):
    """Maximum pointing error against mean wind speed per payload and controller; dots: simulations.

    ``envelopes``: :class:`~antenna_drake.loop_analysis.envelope.Envelope` objects. Returns the figure.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for env in envelopes:
        beam = env.max_boresight_error_deg is not None  # the boresight error where known (the requirement's)
        (line,) = ax.semilogy(env.speeds_m_s, env.max_boresight_error_deg if beam else env.max_error_deg, lw=1.2,
                              label=f"{env.scenario_name}, {env.controller}")
        for v in env.validation:
            ax.semilogy(v["speed_m_s"], v["simulated_boresight_max_deg" if beam else "simulated_max_deg"], "o",
                        color=line.get_color(), ms=5)
    if bound_deg is not None:
        ax.axhline(bound_deg, color="k", ls="--", lw=0.8, label=f"requirement {bound_deg:g} deg")
    ax.set_xlabel("mean wind speed, m/s")
    ax.set_ylabel("maximum boresight error over the maneuver, deg")
    ax.set_title("Operating envelope (lines: linear superposition; dots: time simulations)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
