"""Old import path of ``antenna-drake reproduce``: the runner lives in :mod:`antenna_drake.paper.reproduce`,
the studies in :mod:`antenna_drake.paper.studies` (deprecated, removed in the next release).
"""

from antenna_drake.deprecation import moved, same_names

__getattr__ = moved(__name__, {
    **same_names("antenna_drake.paper.reproduce", [
        "REPORT_HEADER", "ReproduceOptions", "STUDIES", "run"]),
    **same_names("antenna_drake.paper.studies", [
        "study_calibration", "study_control", "study_forces", "study_harmonic", "study_kinematics",
        "study_modal"]),
})
__all__ = [  # noqa: F822 - served by __getattr__, with the warning
    "REPORT_HEADER", "ReproduceOptions", "STUDIES", "run", "study_calibration", "study_control", "study_forces",
    "study_harmonic", "study_kinematics", "study_modal"]
