"""Figures of the kinematics: the mechanism at a pose, the motion forms (paper Fig. 5) and the workspace."""

from __future__ import annotations

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.analysis.workspace import workspace_grid


def plot_mechanism(geometry: kin.Geometry, X: np.ndarray, ax=None, title: str = "", reflector_radius_m: float = 0.9):
    """3-D sketch of base, legs, platform and reflector rim at pose X (6,) [m, rad]; returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(5, 5))
        ax = fig.add_subplot(projection="3d")
    ik = kin.inverse_kinematics(geometry, X)
    A, B = geometry.p_WA, ik.p_WB[0]
    loop = lambda P: np.vstack([P, P[:1]])  # noqa: E731
    ax.plot(*loop(A).T, color="0.3", lw=2)
    ax.plot(*loop(B).T, color="tab:blue", lw=2)
    for i in range(kin.NUM_LEGS):
        ax.plot(*np.stack([A[i], B[i]]).T, color="tab:orange", lw=3)
        ax.text(*((A[i] + B[i]) / 2), str(i + 1), fontsize=8)
    t = np.linspace(0, 2 * np.pi, 73)
    rim_P = np.stack([reflector_radius_m * np.cos(t), reflector_radius_m * np.sin(t), np.full_like(t, 0.05)], 1)
    rim = X[:3] + rim_P @ ik.R_WP[0].T
    ax.plot(*rim.T, color="0.6", lw=1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    r = max(np.abs(A[:, :2]).max(), reflector_radius_m)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(0, 2 * r)
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # few ticks: a 3-D axis crowds its labels
        axis.set_major_locator(MaxNLocator(4))
    ax.tick_params(labelsize=7)
    ax.set_box_aspect(None, zoom=0.85)  # room for the axis labels inside the panel
    ax.set_title(title, fontsize=10)
    return ax


def plot_motion_forms(geometry: kin.Geometry, angle_deg: float = 20.0):
    """Initial position, roll and pitch by ``angle_deg`` (paper Fig. 5): one figure with three panels."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 5.0), layout="constrained")
    poses = [
        ("initial position", geometry.home_pose),
        (f"roll {angle_deg:g} deg", kin.pose_from_rpy_deg(angle_deg, 0, 0, geometry.home_pose)),
        (f"pitch {angle_deg:g} deg", kin.pose_from_rpy_deg(0, angle_deg, 0, geometry.home_pose)),
    ]
    for k, (name, X) in enumerate(poses):
        ax = fig.add_subplot(1, 3, k + 1, projection="3d")
        L = kin.leg_lengths(geometry, X)
        plot_mechanism(geometry, X, ax, f"{name}\nlegs {L.min():.3f}-{L.max():.3f} m")
    return fig


def plot_workspace(geometry: kin.Geometry, limit_deg: float = 25.0, count: int = 51, requirement_deg: float = 20.0):
    """Heat maps of the leg-length range and the Jacobian condition number over roll/pitch.

    The white contour is the feasibility boundary; the dashed red square the
    required range +-``requirement_deg`` (the paper's +-20 deg by default).
    """
    import matplotlib.pyplot as plt

    w = workspace_grid(geometry, limit_deg, count)
    ext = [w["roll_deg"][0], w["roll_deg"][-1], w["pitch_deg"][0], w["pitch_deg"][-1]]
    fig, axs = plt.subplots(1, 3, figsize=(14, 4))
    r = requirement_deg
    for ax, key, label in zip(axs, ["min_length_m", "max_length_m", "condition"],
                              ["shortest leg (m)", "longest leg (m)", "cond(J), dimensionless"]):
        im = ax.imshow(w[key], origin="lower", extent=ext, aspect="auto")
        ax.contour(w["roll_deg"], w["pitch_deg"], w["feasible"].astype(float), levels=[0.5], colors="w")
        ax.add_patch(plt.Rectangle((-r, -r), 2 * r, 2 * r, fill=False, ec="r", ls="--"))
        ax.set_xlabel("roll (deg)")
        ax.set_ylabel("pitch (deg)")
        ax.set_title(label)
        fig.colorbar(im, ax=ax)
    fig.suptitle(f"workspace (white: feasibility boundary; red: required +-{r:g} deg); stroke "
                 f"[{geometry.leg_length_min_m:g}, {geometry.leg_length_max_m:g}] m; kinematics: the same for "
                 f"every payload")
    fig.tight_layout()
    return fig
