"""Track a satellite: its passes over a site, the trackable part of each, flown closed loop with wind.

Each pass is sampled every :data:`ATTITUDE_STEP_S` from AOS to LOS; the longest contiguous run of trackable
poses (:mod:`antenna_drake.orbits.attitude`) is flown by the closed loop (``model="full"``: the Drake
simulation of :func:`antenna_drake.control.simulate.simulate_closed_loop`; ``"linear"``: the sampled loop
linearized along the path, :mod:`antenna_drake.loop_analysis.linear_sim`). The run starts at rest at the
first trackable pose while the satellite already moves (an acquisition transient at the start belongs to
the result). Pointing figures come from :mod:`antenna_drake.pointing` (boresight error on the true pose).
"""

from __future__ import annotations

import dataclasses
import datetime as dt
from typing import Any

import numpy as np

from antenna_drake.orbits.attitude import TILT_LIMIT_DEG, base_rotation, leg_speeds, pass_attitude
from antenna_drake.orbits.passes import Pass
from antenna_drake.orbits.path import PathManeuver
from antenna_drake.orbits.topocentric import format_utc, look_angles
from antenna_drake.pointing import boresight_errors_rad, boresight_summary
from antenna_drake.rotations import rpy_to_rotation

#: Sample period of a pass's attitude (the path the closed loop follows is a cubic spline through it), s.
ATTITUDE_STEP_S = 0.5


@dataclasses.dataclass
class TrackSetup:
    """What is tracked and how (units in the names)."""

    tilt_deg: float = 0.0
    tilt_azimuth_deg: float = 0.0
    tilt_limit_deg: float = TILT_LIMIT_DEG
    model: str = "full"  # "full" or "linear"
    max_flown_s: float | None = None  # fly at most this much of each tracked part (None: all of it)


@dataclasses.dataclass
class PassTrack:
    """One pass: its times, the trackable part, the pedestal's and the hexapod's rates, the flown run."""

    pass_: Pass
    t_s: np.ndarray
    attitude: Any
    interval: tuple[int, int] | None
    hexapod_leg_speed_m_s: np.ndarray  # (N, 6) kinematic leg rates along the path (nan outside the tracked part)
    flown: dict | None = None  # the closed-loop run's figures and signals

    def record(self) -> dict:
        p, t0 = self.pass_, self.pass_.t0_utc
        rec = {"aos_utc": format_utc(t0, p.aos_s), "tca_utc": format_utc(t0, p.tca_s), "los_utc": format_utc(t0, p.los_s),
               "max_elevation_deg": p.max_elevation_deg, "duration_s": p.duration_s,
               "aos_clipped": p.aos_clipped, "los_clipped": p.los_clipped,
               "pedestal_peak_azimuth_rate_deg_s": float(np.max(np.abs(self.attitude.pedestal_azimuth_rate_deg_s))),
               "tracked_start_utc": None, "tracked_end_utc": None, "trackable_fraction": 0.0,
               "enters_workspace": self.interval is not None}
        if self.interval is not None:
            i0, i1 = self.interval
            rec.update({"tracked_start_utc": format_utc(t0, self.t_s[i0]), "tracked_end_utc": format_utc(t0, self.t_s[i1]),
                        "trackable_fraction": float((self.t_s[i1] - self.t_s[i0]) / max(p.duration_s, 1e-9)),
                        "hexapod_peak_leg_speed_m_s": float(np.nanmax(np.abs(self.hexapod_leg_speed_m_s)))})
        if self.flown is not None:
            rec["flown"] = {k: v for k, v in self.flown.items() if not isinstance(v, (np.ndarray, dict))}
        return rec


def pass_track(tle, site, p: Pass, geometry, setup: TrackSetup) -> PassTrack:
    """The attitude of pass ``p`` and its tracked interval (no simulation)."""
    n = max(int(np.ceil(p.duration_s / ATTITUDE_STEP_S)), 1)
    t = np.linspace(p.aos_s, p.los_s, n + 1)
    look = look_angles(tle, site, p.t0_utc, t)
    att = pass_attitude(look, geometry, base_rotation(setup.tilt_deg, setup.tilt_azimuth_deg), setup.tilt_limit_deg)
    iv = att.tracked_interval()
    speeds = np.full((t.size, 6), np.nan)
    if iv is not None and iv[1] > iv[0]:
        i0, i1 = iv
        speeds[i0:i1 + 1] = leg_speeds(geometry, t[i0:i1 + 1], att.poses[i0:i1 + 1])
    elif iv is not None:
        iv = None  # a single trackable sample is no segment to fly
    return PassTrack(p, t, att, iv, speeds)


def path_of(track: PassTrack, setup: TrackSetup, name: str) -> PathManeuver:
    """The tracked part of ``track`` as a maneuver (times from the tracked start)."""
    assert track.interval is not None
    i0, i1 = track.interval
    t = track.t_s[i0:i1 + 1] - track.t_s[i0]
    X = track.attitude.poses[i0:i1 + 1]
    if setup.max_flown_s is not None and t[-1] > setup.max_flown_s:
        keep = t <= setup.max_flown_s + 1e-9
        t, X = t[keep], X[keep]
        if t.size < 2:
            t, X = np.r_[0.0, setup.max_flown_s], np.vstack([X[0], X[0]])
    return PathManeuver(name, f"satellite {name}: tracked part from {format_utc(track.pass_.t0_utc, track.t_s[i0])}",
                        t, X)


def flown_figures(time_s, desired_pose, platform_pose, actuator_forces_n, actuator_speed_m_s, axis_P=(0, 0, 1)) -> dict:
    """Pointing (:func:`antenna_drake.pointing.boresight_summary`), leg force and speed peaks of a flown run."""

    R_d, R = rpy_to_rotation(desired_pose[:, 3:]), rpy_to_rotation(platform_pose[:, 3:])
    out = boresight_summary(time_s, R_d, R, axis_P)
    out["boresight_error_deg"] = np.degrees(boresight_errors_rad(R_d, R, axis_P)[0])
    out["max_actuator_force_n"] = float(np.max(np.abs(actuator_forces_n)))
    out["max_leg_speed_m_s"] = float(np.max(np.abs(actuator_speed_m_s)))
    out["peak_force_per_leg_n"] = np.max(np.abs(actuator_forces_n), axis=0)
    out["peak_speed_per_leg_m_s"] = np.max(np.abs(actuator_speed_m_s), axis=0)
    return out


def fly(scenario, path: PathManeuver, config, model: str = "full", progress=None, stop=None) -> dict:
    """Fly ``path`` closed loop; returns the figures of :func:`flown_figures` plus the run's signals."""
    if model == "linear":
        from antenna_drake.loop_analysis.linear_sim import simulate_linear

        r = simulate_linear(scenario, path, config, progress=progress)
        logs, summary = r.logs, r.summary
    else:
        from antenna_drake.control.simulate import simulate_closed_loop

        res = simulate_closed_loop(scenario, path, config, progress=progress, stop=stop)  # type: ignore[arg-type]
        logs, summary = res.logs, res.summary
    fig = flown_figures(logs["time_s"], logs["desired_pose"], logs["platform_pose"], logs["actuator_forces_n"],
                        logs["actuator_speed_m_s"])
    if "leg_lengths_m" not in logs:  # the linear mode: rigid legs at the true pose (spring deflection left out)
        from antenna_drake import kinematics as kin

        logs["leg_lengths_m"] = kin.leg_lengths(scenario.geometry(), logs["platform_pose"])
    fig.update({"model": model, "simulated_time_s": float(summary["simulated_time_s"]),
                "wall_time_s": float(summary["wall_time_s"]), "real_time_factor": float(summary["real_time_factor"]),
                "time_s": logs["time_s"], "actuator_forces_n": logs["actuator_forces_n"],
                "actuator_speed_m_s": logs["actuator_speed_m_s"], "saturated": bool(summary.get("saturated", False)),
                "logs": {k: logs[k] for k in SIZING_LOGS}})
    return fig


#: The logs of a flown pass written as ``closed_loop.npz`` (what ``antenna-drake size --run-dir`` reads).
SIZING_LOGS = ("time_s", "desired_pose", "platform_pose", "actuator_forces_n", "actuator_speed_m_s", "leg_lengths_m")


def track_start_end(t0_utc: dt.datetime, track: PassTrack) -> tuple[str, str]:
    i0, i1 = track.interval  # type: ignore[misc]
    return format_utc(t0_utc, track.t_s[i0]), format_utc(t0_utc, track.t_s[i1])
