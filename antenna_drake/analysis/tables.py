"""Old import path of the Table 3 / Table 4 layouts and the Figs. 9-10 plots: the layouts live in
:mod:`antenna_drake.paper.tables`, the figures in :mod:`antenna_drake.plots.modal` (deprecated, removed in the
next release).
"""

from antenna_drake.deprecation import moved, same_names

__getattr__ = moved(__name__, {
    **same_names("antenna_drake.paper.tables", [
        "POSITIONS", "format_table3", "format_table4", "table3", "table4"]),
    **same_names("antenna_drake.plots.modal", [
        "plot_frf", "plot_mode_shapes"]),
})
__all__ = [  # noqa: F822 - served by __getattr__, with the warning
    "POSITIONS", "format_table3", "format_table4", "plot_frf", "plot_mode_shapes", "table3", "table4"]
