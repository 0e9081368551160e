"""Old import path of the closed-loop figures (Fig. 12): they live in :mod:`antenna_drake.plots.control`
(deprecated, removed in the next release).
"""

from antenna_drake.deprecation import moved, same_names

__getattr__ = moved(__name__, {
    **same_names("antenna_drake.plots.control", [
        "plot_actuator_forces", "plot_tracking_error"]),
})
__all__ = [  # noqa: F822 - served by __getattr__, with the warning
    "plot_actuator_forces", "plot_tracking_error"]
