"""The antenna a mount carries: dish size, frequency, boresight axis and the pointing requirement they give.

The ``antenna`` section of a scenario::

    antenna:
      dish_diameter_m: 1.8          # reflector diameter D, m
      frequency_ghz: 12.0           # operating frequency, GHz (optional; none: the paper's 0.05 deg bound)
      beamwidth_fraction: 0.1       # pointing requirement as a fraction of the half-power beamwidth, 1
      boresight_axis: [0, 0, 1]     # dish axis in the platform frame P (unit vector after normalising), 1
      final_window_s: 0.2           # the "final" pointing error is the mean over the last this many s, s

With a frequency the requirement is ``beamwidth_fraction * theta_3dB``, ``theta_3dB = 70 deg lambda / D``
(:func:`antenna_drake.pointing.half_power_beamwidth_deg`); without one it is the paper's bound
(:data:`antenna_drake.pointing.PAPER_POINTING_REQUIREMENT_DEG`). :func:`pointing_requirement` is the one
place that turns an antenna section (and a command's ``--frequency-ghz``) into those numbers.
"""

import dataclasses
import math
from dataclasses import field

import numpy as np

from antenna_drake.config import validation as v
from antenna_drake.config.validation import ConfigError
from antenna_drake.pointing import (
    BEAMWIDTH_CONSTANT_DEG,
    PAPER_POINTING_REQUIREMENT_DEG,
    half_power_beamwidth_deg,
)

#: Allowed ranges (beyond them a value is a typo, not an antenna).
DISH_DIAMETER_RANGE_M = (0.05, 100.0)
FREQUENCY_RANGE_GHZ = (0.01, 1000.0)
BEAMWIDTH_FRACTION_RANGE = (0.0, 1.0)  # (0, 1]
FINAL_WINDOW_RANGE_S = (0.0, 3600.0)


@dataclasses.dataclass
class AntennaConfig:
    """The reflector on the platform and what pointing it needs (see the module docstring)."""

    # Reflector diameter D, m.
    dish_diameter_m: float = 1.8
    # Operating frequency, GHz (None: no beam; the paper's 0.05 deg bound is the requirement).
    frequency_ghz: float | None = None
    # Pointing requirement as a fraction of the half-power beamwidth, 1, (0, 1].
    beamwidth_fraction: float = 0.1
    # Direction of the dish axis (boresight) in the platform frame P, 1 (normalised; not the zero vector).
    boresight_axis: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    # Length of the end of a run over which the final pointing error is averaged, s.
    final_window_s: float = 0.2

    def validate(self, error: type[ConfigError] = ConfigError, prefix: str = "antenna.") -> None:
        """Raise ``error`` naming the first field outside its allowed range."""
        v.in_range(self.dish_diameter_m, f"{prefix}dish_diameter_m", *DISH_DIAMETER_RANGE_M, "m", error=error)
        if self.frequency_ghz is not None:
            v.in_range(self.frequency_ghz, f"{prefix}frequency_ghz", *FREQUENCY_RANGE_GHZ, "GHz", error=error)
        v.in_range(self.beamwidth_fraction, f"{prefix}beamwidth_fraction", *BEAMWIDTH_FRACTION_RANGE, lo_open=True,
                   error=error)
        a = v.vector(self.boresight_axis, f"{prefix}boresight_axis", 3, bound=1e6, error=error)
        if float(np.linalg.norm(a)) < 1e-9:
            raise error(f"{prefix}boresight_axis = {list(self.boresight_axis)} must not be the zero vector "
                        f"(a direction in the platform frame, e.g. [0, 0, 1])")
        v.in_range(self.final_window_s, f"{prefix}final_window_s", *FINAL_WINDOW_RANGE_S, "s", error=error)

    @property
    def axis_P(self) -> np.ndarray:
        """The boresight as a unit vector in the platform frame, (3,)."""
        a = np.asarray(self.boresight_axis, float)
        return a / np.linalg.norm(a)


def check_frequency_ghz(value, field_name: str = "--frequency-ghz") -> float:
    """A command's frequency in GHz, checked against :data:`FREQUENCY_RANGE_GHZ` (ConfigError naming the field)."""
    return v.in_range(value, field_name, *FREQUENCY_RANGE_GHZ, "GHz")


def with_frequency(antenna: AntennaConfig, frequency_ghz: float | None) -> AntennaConfig:
    """``antenna`` with its frequency replaced by ``frequency_ghz`` (None keeps the section's own)."""
    if frequency_ghz is None:
        return antenna
    return dataclasses.replace(antenna, frequency_ghz=check_frequency_ghz(frequency_ghz))


def pointing_requirement(antenna: AntennaConfig | None = None, frequency_ghz: float | None = None) -> dict:
    """The pointing requirement of an antenna (JSON-ready; every angle in deg).

    ``frequency_ghz`` (a command's ``--frequency-ghz``) replaces the section's frequency. Keys:
    ``beamwidth_deg`` (half-power beamwidth ``70 deg lambda / D``; None without a frequency),
    ``pointing_requirement_deg``, ``requirement_source`` (``"beamwidth"`` or ``"paper"``),
    ``frequency_ghz``, ``dish_diameter_m``, ``beamwidth_fraction``, ``boresight_axis``,
    ``beamwidth_formula``.
    """
    a = with_frequency(AntennaConfig() if antenna is None else antenna, frequency_ghz)
    a.validate()
    f = a.frequency_ghz
    beam = None if f is None else half_power_beamwidth_deg(1e9 * float(f), float(a.dish_diameter_m))
    req = PAPER_POINTING_REQUIREMENT_DEG if beam is None else float(a.beamwidth_fraction) * beam
    if not math.isfinite(req) or req <= 0:  # pragma: no cover - excluded by the ranges above
        raise ConfigError(f"pointing requirement {req!r} deg is not a positive number")
    return {
        "beamwidth_deg": beam,
        "pointing_requirement_deg": req,
        "requirement_source": "paper" if beam is None else "beamwidth",
        "frequency_ghz": None if f is None else float(f),
        "dish_diameter_m": float(a.dish_diameter_m),
        "beamwidth_fraction": float(a.beamwidth_fraction),
        "boresight_axis": [float(x) for x in a.axis_P],
        "beamwidth_formula": f"theta_3dB = {BEAMWIDTH_CONSTANT_DEG:g} deg * lambda / D, lambda = c / f",
    }


__all__ = ["AntennaConfig", "check_frequency_ghz", "pointing_requirement", "with_frequency"]
