"""What every closed-loop command says about pointing: the ``--frequency-ghz`` option, JSON keys, text lines.

Shared by ``simulate`` and ``track`` (one option, one set of keys). The numbers come from
:func:`antenna_drake.control.simulate.pointing_summary` (a run's boresight errors and the antenna's
requirement, :func:`antenna_drake.config.antenna.pointing_requirement`).
"""

from __future__ import annotations

from antenna_drake.cli.common import finite_float
from antenna_drake.config.antenna import FREQUENCY_RANGE_GHZ

#: Pointing keys of a closed-loop command's ``--json`` (and of summary.json).
POINTING_KEYS = ("max_boresight_error_deg", "rms_boresight_error_deg", "max_polarization_error_deg",
                 "final_boresight_error_deg", "final_boresight_error_rms_deg", "final_window_s", "beamwidth_deg",
                 "pointing_requirement_deg", "requirement_source", "frequency_ghz", "dish_diameter_m",
                 "beamwidth_fraction", "boresight_axis", "meets_requirement", "max_rotation_angle_deg")


def add_frequency_argument(parser) -> None:
    """``--frequency-ghz F``: the antenna's frequency (the scenario's ``antenna.frequency_ghz``)."""
    lo, hi = FREQUENCY_RANGE_GHZ
    parser.add_argument("--frequency-ghz", type=finite_float("--frequency-ghz", lo, hi), default=None, metavar="F",
                        help=f"operating frequency of the dish, GHz, [{lo:g}, {hi:g}]: the pointing requirement "
                             "becomes antenna.beamwidth_fraction (default 0.1) of the half-power beamwidth "
                             "70 deg lambda / D (D = antenna.dish_diameter_m, default 1.8 m); without it the "
                             "scenario's antenna.frequency_ghz, else the paper's 0.05 deg")


def pointing_lines(summary: dict) -> list[str]:
    """The text lines of a run's pointing: boresight max / RMS / final, polarization, the requirement."""
    s = summary
    if s.get("beamwidth_deg") is not None:
        req = (f"{s['pointing_requirement_deg']:.4g} deg = {s['beamwidth_fraction']:g} x beamwidth "
               f"{s['beamwidth_deg']:.4g} deg ({s['frequency_ghz']:g} GHz, D {s['dish_diameter_m']:g} m)")
    else:
        req = f"{s['pointing_requirement_deg']:.4g} deg (the paper's bound; no frequency given)"
    verdict = "met" if s.get("meets_requirement") else "NOT met"
    return [
        f"max boresight error  {s['max_boresight_error_deg']:.4g} deg (RMS {s['rms_boresight_error_deg']:.3g}, "
        f"final {s['final_boresight_error_deg']:.3g} deg: mean over the last {s['final_window_s']:g} s)",
        f"max polarization     {s['max_polarization_error_deg']:.3g} deg (rotation about the boresight)",
        f"pointing requirement {req}: {verdict}",
    ]


__all__ = ["POINTING_KEYS", "add_frequency_argument", "pointing_lines"]
