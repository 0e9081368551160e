"""Old import path of the kinematics figures: they live in :mod:`antenna_drake.plots.kinematics`,
``workspace_grid`` (a computation) in :mod:`antenna_drake.analysis.workspace` (deprecated, removed in the
next release).
"""

from antenna_drake.deprecation import moved, same_names

__getattr__ = moved(__name__, {
    **same_names("antenna_drake.analysis.workspace", [
        "workspace_grid"]),
    **same_names("antenna_drake.plots.kinematics", [
        "plot_mechanism", "plot_motion_forms", "plot_workspace"]),
})
__all__ = [  # noqa: F822 - served by __getattr__, with the warning
    "plot_mechanism", "plot_motion_forms", "plot_workspace", "workspace_grid"]
