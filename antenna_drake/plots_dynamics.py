"""Old import path of the actuator-force figures (Figs. 7-8): they live in
:mod:`antenna_drake.plots.forces` (deprecated, removed in the next release).
"""

from antenna_drake.deprecation import moved, same_names

__getattr__ = moved(__name__, {
    **same_names("antenna_drake.plots.forces", [
        "plot_figures_7_8", "plot_leg_forces"]),
})
__all__ = [  # noqa: F822 - served by __getattr__, with the warning
    "plot_figures_7_8", "plot_leg_forces"]
