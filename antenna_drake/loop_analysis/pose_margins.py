"""The loop's margins at many poses: along a maneuver or over a roll/pitch grid of the workspace.

At each pose the loop of :func:`antenna_drake.loop_analysis.loop.build_loop_model` is held at rest
there (a frozen, linear time-invariant loop: the velocity terms of the moving operating point are
left out, as in :mod:`antenna_drake.loop_analysis.loop_response`) and analysed by
:func:`antenna_drake.loop_analysis.loop.analyse`. The summary gives, under the keys of one pose,
the worst value over the poses, and ``worst_pose``: the pose of the smallest disk margin.

A pose whose static leg forces exceed the drive force limit cannot be held (the drives saturate, the
loop has no equilibrium to linearize about): it is listed in ``unholdable_poses`` with its forces and
left out of the worst values.
"""

from __future__ import annotations

import numpy as np

from antenna_drake.control.trajectory import evaluate_maneuver
from antenna_drake.loop_analysis.loop import analyse, build_loop_model

#: Largest workspace grid (N x N poses).
MAX_GRID = 15
#: Half range of the workspace grid's roll and pitch, deg.
WORKSPACE_HALF_RANGE_DEG = 20.0

#: Per-pose figures copied from the analysis (the summary takes the worst of each).
POSE_KEYS = ("stable", "disk_margin_db", "disk_margin_deg", "disk_margin_hz", "delay_margin_ms", "delay_margin_hz",
             "gain_margin_interval_db", "gain_margin_interval_hz", "open_loop_unstable_poles", "gain_margin_db",
             "gain_margin_hz", "phase_margin_deg", "phase_margin_hz", "sensitivity_peak_db", "sensitivity_peak_hz",
             "worst_leg", "lightest_pole")


def maneuver_poses(maneuver, home_pose, num: int) -> list[dict]:
    """``num`` poses at equal times over the move (start and end included): t_s and X (m, rad)."""
    t = np.linspace(0.0, float(maneuver.move_duration_s), int(num))
    X = evaluate_maneuver(maneuver, np.asarray(home_pose, float), t)[0]
    return [{"t_s": float(ti), "X": Xi} for ti, Xi in zip(t, X)]


def workspace_poses(home_pose, num: int, half_range_deg: float = WORKSPACE_HALF_RANGE_DEG) -> list[dict]:
    """An num x num grid of roll and pitch over +-half_range_deg at the home position, yaw 0 (t_s None)."""
    a = np.radians(np.linspace(-half_range_deg, half_range_deg, int(num)))
    home = np.asarray(home_pose, float)
    return [{"t_s": None, "X": home + np.r_[0.0, 0.0, 0.0, r, p, 0.0]} for r in a for p in a]


def _pose_record(p: dict) -> dict:
    roll, pitch, yaw = np.degrees(p["X"][3:])
    return {"t_s": p["t_s"], "roll_deg": float(roll), "pitch_deg": float(pitch), "yaw_deg": float(yaw)}


def _worst(records: list[dict]) -> dict:
    """The worst value of each figure over the poses (margins: smallest; sensitivity peak: largest), each with the
    frequency of that value at its pose."""
    out: dict = {"stable": all(r["stable"] for r in records)}
    for k, hz, largest in (("disk_margin_db", "disk_margin_hz", False), ("disk_margin_deg", "disk_margin_hz", False),
                           ("phase_margin_deg", "phase_margin_hz", False), ("delay_margin_ms", "delay_margin_hz", False),
                           ("gain_margin_db", "gain_margin_hz", False),
                           ("sensitivity_peak_db", "sensitivity_peak_hz", True)):
        j = _argworst(records, k, largest)
        out[k] = None if j is None else records[j][k]
        out[hz] = None if j is None else records[j][hz]
    gi = [r for r in records if r.get("gain_margin_interval_db") is not None]
    if gi:
        lo = max(gi, key=lambda r: r["gain_margin_interval_db"][0])
        hi = min(gi, key=lambda r: r["gain_margin_interval_db"][1])
        out["gain_margin_interval_db"] = [lo["gain_margin_interval_db"][0], hi["gain_margin_interval_db"][1]]
        out["gain_margin_interval_hz"] = [lo["gain_margin_interval_hz"][0], hi["gain_margin_interval_hz"][1]]
    else:
        out["gain_margin_interval_db"] = out["gain_margin_interval_hz"] = None
    out["open_loop_unstable_poles"] = max(r["open_loop_unstable_poles"] for r in records)
    return out


def _argworst(records: list[dict], key: str, largest: bool = False) -> int | None:
    idx = [i for i, r in enumerate(records) if r.get(key) is not None]
    if not idx:
        return None
    if key == "gain_margin_db":
        return min(idx, key=lambda i: abs(records[i][key]))
    return (max if largest else min)(idx, key=lambda i: records[i][key])


def pose_margins(scenario, controller, poses: list[dict], *, model_scale: float = 1.0, direction_deg: float = 0.0,
                 f_hz=None, progress=None) -> dict:
    """The analysis at each pose and the worst figures over them (JSON-ready; see the module docstring).

    Returns ``{**worst values, "worst_pose", "worst_pose_by_key", "poses", "unholdable_poses",
    "analysis", "worst_pose_index"}``: ``analysis`` is the full
    :func:`~antenna_drake.loop_analysis.loop.analyse` result at the worst pose, ``worst_pose_index``
    its index in ``poses``.
    """
    home = np.asarray(scenario.home_pose, float)
    limit = float(scenario.legs.force_limit_n)
    records, full, unholdable, index = [], [], [], []
    for i, p in enumerate(poses):
        at_home = bool(np.allclose(p["X"], home, atol=1e-12))
        cl, ctx, setup = build_loop_model(scenario, controller, model_scale=model_scale,
                                          pose=None if at_home else p["X"])
        rec = _pose_record(p)
        forces = np.asarray(setup["static_drive_forces_n"], float)
        if np.abs(forces).max() > limit:
            unholdable.append({**rec, "max_static_leg_force_n": float(np.abs(forces).max()),
                               "force_limit_n": limit})
            if progress is not None:
                progress(i + 1, len(poses))
            continue
        a = analyse(cl, ctx, direction_deg=direction_deg, f_hz=f_hz)
        rec.update({k: a.get(k) for k in POSE_KEYS})
        records.append(rec)
        full.append(a)
        index.append(i)
        if progress is not None:
            progress(i + 1, len(poses))
    if not records:
        raise ValueError("no pose of the set can be held within the drive force limit "
                         f"({limit:g} N): nothing to analyse")
    out = _worst(records)
    w = _argworst(records, "disk_margin_deg")
    w = 0 if w is None else w
    out["worst_pose"] = {k: records[w][k] for k in ("t_s", "roll_deg", "pitch_deg", "yaw_deg")}
    by_key = {}
    for k, largest in (("disk_margin_deg", False), ("delay_margin_ms", False), ("gain_margin_db", False),
                       ("phase_margin_deg", False), ("sensitivity_peak_db", True)):
        j = _argworst(records, k, largest)
        if j is not None:
            by_key[k] = {kk: records[j][kk] for kk in ("t_s", "roll_deg", "pitch_deg", "yaw_deg")}
    out["worst_pose_by_key"] = by_key
    out["poses"] = records
    out["unholdable_poses"] = unholdable
    out["analysis"] = full[w]
    out["control_period_s"] = full[w]["control_period_s"]
    out["worst_pose_index"] = index[w]
    return out
