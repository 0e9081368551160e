"""Figures of the closed loop: pointing errors, actuator forces, loop Bode, disturbance response, budget, envelope."""

from __future__ import annotations

import numpy as np


def _wrap(text: str, width: int = 100) -> str:
    import textwrap

    return textwrap.fill(text, width)


def _load(result) -> str:
    """The payload of a closed-loop run for its titles ('' when the run does not record it)."""
    m = result.setup.get("payload_kg") if isinstance(getattr(result, "setup", None), dict) else None
    if m is None:
        return ""
    return "empty platform (no payload)" if m <= 0 else f"payload {m / 1e3:.4g} t"


def plot_tracking_error(result, ax=None):
    """Roll, pitch and yaw tracking errors and the boresight error (deg), position error (mm) against time.
    Returns the figure.

    ``result`` is a :class:`~antenna_drake.control.simulate.SimulationResult`
    (``logs`` with ``time_s``, ``rpy_error_rad``, ``position_error_m``);
    ``ax`` optionally two axes (rotation, position).
    """
    import matplotlib.pyplot as plt

    from antenna_drake.plots.common import legend_right

    logs = result.logs
    t = logs["time_s"]
    if ax is None:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, layout="constrained")
    else:
        a1, a2 = ax
        fig = a1.figure
    e = np.degrees(logs["rpy_error_rad"])
    for i, lab in enumerate(("roll", "pitch", "yaw (azimuth)")):
        a1.plot(t, e[:, i], label=lab)
    if "boresight_error_rad" in logs:  # what the beam sees: the angle between commanded and actual dish axis
        a1.plot(t, np.degrees(logs["boresight_error_rad"]), color="k", lw=1.4, label="boresight")
    req = result.summary.get("pointing_requirement_deg") if isinstance(result.summary, dict) else None
    if req is not None and np.isfinite(req):  # the boresight requirement of the run
        a1.axhline(req, color="k", ls="--", lw=0.8, label=f"requirement {req:.3g} deg")
    a1.set_ylabel("rotation error, deg")
    load = _load(result)
    a1.set_title(f"{result.scenario_name}{', ' + load if load else ''} / {result.maneuver.name}: tracking error "
                 f"(E(rpy_d)^-1 log(R_d R^T))", fontsize=9)
    legend_right(a1)
    a1.grid(True, alpha=0.3)
    p = 1e3 * logs["position_error_m"]
    for i, lab in enumerate("xyz"):
        a2.plot(t, p[:, i], label=lab)
    a2.set_ylabel("position error, mm")
    a2.set_xlabel("time, s")
    legend_right(a2)
    a2.grid(True, alpha=0.3)
    return fig


def plot_actuator_forces(result, ax=None):
    """The six leg forces (N) against time with the force limit, the title saying whether any leg saturated.

    The limit (``result.setup["force_limit_n"]``) is drawn when it is within twice the plotted range, else named
    in the title. Returns the figure.
    """
    import matplotlib.pyplot as plt

    from antenna_drake.plots.common import legend_right

    logs = result.logs
    t = logs["time_s"]
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3.8), layout="constrained")
    else:
        fig = ax.figure
    f = logs["actuator_forces_n"]
    for i in range(f.shape[1]):
        ax.plot(t, f[:, i], label=f"leg {i + 1}")
    ax.set_xlabel("time, s")
    ax.set_ylabel("actuator force, N")
    sat = " (saturated)" if result.summary.get("saturated") else ""
    limit = result.setup.get("force_limit_n")
    note = ""
    if limit is not None and np.isfinite(limit):
        if limit <= 2.0 * float(np.nanmax(np.abs(f))):
            ax.axhline(limit, color="k", ls="--", lw=0.8, label=f"force limit +-{limit / 1e3:g} kN")
            ax.axhline(-limit, color="k", ls="--", lw=0.8)
        else:
            note = f"; force limit +-{limit / 1e3:g} kN (off scale)"
    load = _load(result)
    ax.set_title(f"{result.scenario_name}{', ' + load if load else ''} / {result.maneuver.name}: actuator "
                 f"forces{sat}{note}", fontsize=9)
    legend_right(ax)
    ax.grid(True, alpha=0.3)
    return fig


def closed_loop_figures(result) -> dict:
    """The figures of a closed-loop run's folder, {file stem: figure}: ``tracking_error`` and ``actuator_forces``,
    each with a red note when the run stopped early (``result.failure``). The caller writes them
    (:func:`antenna_drake.control.results.write_results` ``figures=``); drawing stays out of the simulation."""
    out = {}
    for name, fn in (("tracking_error", plot_tracking_error), ("actuator_forces", plot_actuator_forces)):
        fig = fn(result)
        if result.failure is not None:
            fig.text(0.01, 0.005, f"INCOMPLETE: stopped at t = {result.failure.time_s:.4g} s "
                                  f"({result.failure.condition})", color="red", fontsize=8, va="bottom")
        out[name] = fig
    return out


def plot_tracking_errors_side_by_side(results, titles):
    """Tracking errors of several runs in columns (rotation above, position below), each titled. Returns the figure."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(results), figsize=(6.5 * len(results), 6.5), sharex=True, squeeze=False,
                             layout="constrained")
    for j, (r, title) in enumerate(zip(results, titles)):
        plot_tracking_error(r, axes[:, j])
        axes[0, j].set_title(title, fontsize=9)
        if j < len(results) - 1:  # one legend per row, right of the last column (it would cover the next one)
            for ax in axes[:, j]:
                ax.get_legend().remove()
    return fig


def plot_pointing_errors(signals, titles, bound_deg: float | None = None):
    """Roll, pitch and yaw pointing errors and the boresight error (deg) of several runs in columns. Returns the
    figure.

    ``signals``: objects with ``time_s`` (N,) and ``rpy_error_rad`` (N, 3)
    (:class:`~antenna_drake.loop_analysis.runs.RunSignals`); ``bound_deg`` draws +- the requirement in every panel.
    """
    import matplotlib.pyplot as plt

    from antenna_drake.plots.common import legend_below

    fig, axes = plt.subplots(1, len(signals), figsize=(6.0 * len(signals), 4.6), squeeze=False, layout="constrained")
    for ax, r, title in zip(axes[0], signals, titles):
        e = np.degrees(r.rpy_error_rad)
        for i, lab in enumerate(("roll", "pitch", "yaw (azimuth)")):
            ax.plot(r.time_s, e[:, i], label=lab, lw=1.0)
        if getattr(r, "desired_pose", None) is not None:  # the boresight error (small-angle, along the command)
            ax.plot(r.time_s, np.linalg.norm(r.boresight_vectors_deg(), axis=1), color="k", lw=1.3,
                    label="boresight")
        if bound_deg is not None:
            ax.axhline(bound_deg, color="k", ls="--", lw=0.8, label=f"requirement +-{bound_deg:g} deg")
            ax.axhline(-bound_deg, color="k", ls="--", lw=0.8)
            top = max(1.15 * bound_deg, 1.1 * max(abs(v) for ln in ax.get_lines() for v in ln.get_ydata()))
            ax.set_ylim(-top, top)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time, s")
        ax.set_ylabel("pointing error (true pose), deg")
        ax.grid(True, alpha=0.3)
        legend_below(ax, ncol=4, offset=-0.16)
    return fig


def plot_loop_bode(bodes: dict, margins: dict | None = None, title: str = ""):
    """Magnitude and phase of the broken leg loops L (one curve per label). Returns the figure.

    ``bodes``: label -> :func:`antenna_drake.loop_analysis.loop.bode_table` dict;
    ``margins``: label -> ``{"gain_margin_hz", "phase_margin_hz"}`` marks the crossovers. The phase is referenced
    at -180 deg: each curve is shifted by whole turns so that it lies in (-360, 0] deg at its gain crossover.
    """
    import matplotlib.pyplot as plt

    from antenna_drake.plots.common import legend_right, phase_referenced_at_minus_180

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8.5, 6.2), sharex=True, layout="constrained")
    for label, b in bodes.items():
        f_hz = np.asarray(b["frequency_hz"], float)
        m = (margins or {}).get(label, {})
        f_gc = m.get("phase_margin_hz")
        at = int(np.argmin(np.abs(np.log(f_hz / f_gc)))) if f_gc is not None and np.isfinite(f_gc) else 0
        phase = phase_referenced_at_minus_180(b["phase_deg"], at)
        (line,) = a1.semilogx(f_hz, b["magnitude_db"], label=label, lw=1.0)
        a2.semilogx(f_hz, phase, color=line.get_color(), lw=1.0)
        for key, ax, data in (("phase_margin_hz", a1, b["magnitude_db"]), ("gain_margin_hz", a2, phase)):
            f = m.get(key)
            if f is not None and np.isfinite(f):
                ax.plot(f, np.interp(np.log(f), np.log(f_hz), data), "o", color=line.get_color(), ms=4)
    a1.axhline(0.0, color="k", lw=0.7, label="0 dB (gain crossover)")
    a2.axhline(-180.0, color="k", lw=0.7, ls="--", label="-180 deg (phase crossover)")
    a1.set_ylabel("|L|, dB")
    a2.set_ylabel("angle L, deg")
    a2.set_xlabel("frequency, Hz")
    fig.suptitle(_wrap(title or "Leg loop broken at the drive command (worst leg); dots: crossovers"), fontsize=9)
    legend_right(a1)
    legend_right(a2)
    for ax in (a1, a2):
        ax.grid(True, which="both", alpha=0.3)
    return fig


def plot_disturbance_response(responses: dict, title: str = ""):
    """Pointing error per newton of horizontal force at the centre of pressure against frequency. Returns the figure.

    ``responses``: label -> :func:`antenna_drake.loop_analysis.loop.disturbance_response` dict.
    """
    import matplotlib.pyplot as plt

    from antenna_drake.plots.common import legend_right

    fig, ax = plt.subplots(figsize=(8.5, 4.2), layout="constrained")
    for label, d in responses.items():
        ax.loglog(d["frequencies_hz"], d["max_rotation_error_deg_per_n"], label=label, lw=1.0)
    ax.set_xlabel("frequency, Hz")
    ax.set_ylabel("pointing error / wind force, deg/N")
    fig.suptitle(_wrap(title or "Wind disturbance response at the initial position (closed loop)"), fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    legend_right(ax)
    return fig


def plot_pointing_budget(budgets, bound_deg: float | None = None, titles=None):
    """The budget lines (maximum and RMS, deg, log scale) of each :class:`PointingBudget`, side by side.

    ``titles`` (one per budget) replace the panel titles. Returns the figure.
    """
    import textwrap

    import matplotlib.pyplot as plt

    from antenna_drake.plots.common import legend_below

    n_lines = max(len(b.contributions) + 3 for b in budgets)
    fig, axes = plt.subplots(1, len(budgets), figsize=(7.5 * len(budgets), 1.5 + 0.42 * n_lines), squeeze=False,
                             layout="constrained")
    for k, (ax, b) in enumerate(zip(axes[0], budgets)):
        lines = [(c.label.strip(), c.max_deg if np.isfinite(c.max_deg) else c.linear_max_deg,
                  c.rms_deg if np.isfinite(c.rms_deg) else c.linear_rms_deg) for c in b.contributions]
        lines += [("sum of maxima", b.sum_of_max_deg, np.nan), ("RSS of maxima", b.rss_of_max_deg, np.nan),
                  ("measured total", b.measured_max_deg, b.measured_rms_deg)]
        y = np.arange(len(lines))[::-1]
        ax.barh(y + 0.2, [max(v[1], 1e-9) for v in lines], 0.4, label="maximum")
        ax.barh(y - 0.2, [max(v[2], 1e-9) if np.isfinite(v[2]) else 0.0 for v in lines], 0.4, label="RMS")
        ax.set_yticks(y, [textwrap.fill(v[0], 38) for v in lines], fontsize=7)
        ax.set_xscale("log")
        if bound_deg is not None:
            ax.axvline(bound_deg, color="k", ls="--", lw=0.8, label=f"requirement {bound_deg:g} deg")
        ax.set_xlabel("pointing error, deg")
        ax.set_title(titles[k] if titles else f"{b.scenario_name}: pointing error budget", fontsize=9)
        ax.grid(True, axis="x", which="both", alpha=0.3)
        legend_below(ax, ncol=3, offset=-0.1)
    return fig


def plot_envelope(envelopes, bound_deg: float | None = None, labels=None, title: str = ""):
    """Maximum pointing error against mean wind speed per payload and controller; dots: simulations.

    ``envelopes``: :class:`~antenna_drake.loop_analysis.envelope.Envelope` objects; ``labels`` (one per envelope)
    replace the legend entries. Returns the figure.
    """
    import matplotlib.pyplot as plt

    from antenna_drake.plots.common import legend_right

    fig, ax = plt.subplots(figsize=(9.0, 4.6), layout="constrained")
    for k, env in enumerate(envelopes):
        beam = env.max_boresight_error_deg is not None  # the boresight error where known (the requirement's)
        (line,) = ax.semilogy(env.speeds_m_s, env.max_boresight_error_deg if beam else env.max_error_deg, lw=1.2,
                              label=labels[k] if labels else f"{env.scenario_name}, {env.controller}")
        for v in env.validation:
            ax.semilogy(v["speed_m_s"], v["simulated_boresight_max_deg" if beam else "simulated_max_deg"], "o",
                        color=line.get_color(), ms=5)
    if bound_deg is not None:
        ax.axhline(bound_deg, color="k", ls="--", lw=0.8, label=f"requirement {bound_deg:g} deg")
    ax.set_xlabel("mean wind speed, m/s")
    ax.set_ylabel("maximum boresight error over the maneuver, deg")
    fig.suptitle(_wrap(title or "Operating envelope (lines: linear superposition; dots: time simulations)"),
                 fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    legend_right(ax)
    return fig
