"""Old import path of the paper's numbers: they live in :mod:`antenna_drake.paper.values`
(deprecated, removed in the next release).
"""

from antenna_drake.deprecation import moved, same_names

__getattr__ = moved(__name__, {
    **same_names("antenna_drake.paper.values", [
        "HARMONIC_FORCE_N", "HARMONIC_GRID_POINTS_PER_DECADE", "LEG_STIFFNESS_N_PER_M", "MOTION_RANGE_DEG",
        "STRUCTURAL_DAMPING_RATIO", "TABLE2_LOAD_KG", "TABLE2_MAX_FORCE_N", "TABLE2_SWING_AMPLITUDE_DEG",
        "TABLE3_FREQUENCIES_HZ", "TABLE3_POSITIONS_ROLL_DEG", "TABLE4", "TABLE4_FREQUENCY_RANGE_HZ",
        "TRACKING_DURATION_S", "TRACKING_ERROR_BOUND_DEG"]),
})
__all__ = [  # noqa: F822 - served by __getattr__, with the warning
    "HARMONIC_FORCE_N", "HARMONIC_GRID_POINTS_PER_DECADE", "LEG_STIFFNESS_N_PER_M", "MOTION_RANGE_DEG",
    "STRUCTURAL_DAMPING_RATIO", "TABLE2_LOAD_KG", "TABLE2_MAX_FORCE_N", "TABLE2_SWING_AMPLITUDE_DEG",
    "TABLE3_FREQUENCIES_HZ", "TABLE3_POSITIONS_ROLL_DEG", "TABLE4", "TABLE4_FREQUENCY_RANGE_HZ",
    "TRACKING_DURATION_S", "TRACKING_ERROR_BOUND_DEG"]
