"""Sensors between the plant and the controller: each with its rate, latency, quantisation and noise.

Used by :mod:`antenna_drake.control.sensors`. Noise is seeded (``seed``) and
a function of the sample index only, so a rerun with the same seed gives the
same readings bit for bit. Defaults are assumed values for industrial parts
(documented per field); ``noise: false`` keeps quantisation and latency but
removes the random part.
"""


import dataclasses
from dataclasses import field

from antenna_drake.config import validation as v


def _check_common(c, p: str) -> None:
    v.in_range(c.sample_period_s, f"{p}.sample_period_s", 1e-5, 1.0, "s")
    v.integer(c.latency_samples, f"{p}.latency_samples", 1, 1000)


@dataclasses.dataclass
class EncoderConfig:
    """Motor encoders: leg length on the motor side of the spring (nut position), per leg."""

    # Sample period, s.
    sample_period_s: float = 1.0e-3
    # Latency in samples (>= 1: a reading is available one sample after it was taken), 1.
    latency_samples: int = 1
    # Quantisation step of the leg length, m (assumed: 17-bit single-turn encoder on a 20 mm lead).
    resolution_m: float = 1.5e-7
    # Standard deviation of white noise added before quantisation, m.
    noise_std_m: float = 5.0e-8

    def validate(self, p: str = "sensors.encoders") -> None:
        _check_common(self, p)
        v.in_range(self.resolution_m, f"{p}.resolution_m", 0.0, 1e-2, "m")
        v.in_range(self.noise_std_m, f"{p}.noise_std_m", 0.0, 1e-2, "m")


@dataclasses.dataclass
class LoadCellConfig:
    """Leg load cells: axial force in each leg's spring (piston side), per leg."""

    # Sample period, s.
    sample_period_s: float = 1.0e-3
    # Latency in samples, 1.
    latency_samples: int = 1
    # Quantisation step, N (assumed: 16 bits over +-60 kN).
    resolution_n: float = 2.0
    # Standard deviation of white noise, N.
    noise_std_n: float = 5.0

    def validate(self, p: str = "sensors.load_cells") -> None:
        _check_common(self, p)
        v.in_range(self.resolution_n, f"{p}.resolution_n", 0.0, 1e5, "N")
        v.in_range(self.noise_std_n, f"{p}.noise_std_n", 0.0, 1e5, "N")


@dataclasses.dataclass
class ImuConfig:
    """An ideal attitude reference: the dish's true roll and pitch and its true angular velocity (platform frame),
    with the quantisation and white noise below; not a model of an inclinometer (which reads the specific force,
    wrong during motion) or of a gyro (bias, drift). No shipped controller reads it (antenna_drake.control.sensors)."""

    # Sample period, s.
    sample_period_s: float = 5.0e-3
    # Latency in samples, 1.
    latency_samples: int = 1
    # Inclinometer quantisation, rad (assumed: 0.001 deg).
    angle_resolution_rad: float = 1.7e-5
    # Inclinometer white noise, rad (assumed: 0.002 deg).
    angle_noise_std_rad: float = 3.5e-5
    # Gyro quantisation, rad/s.
    rate_resolution_rad_s: float = 1.0e-5
    # Gyro white noise, rad/s.
    rate_noise_std_rad_s: float = 1.0e-4

    def validate(self, p: str = "sensors.imu") -> None:
        _check_common(self, p)
        v.in_range(self.angle_resolution_rad, f"{p}.angle_resolution_rad", 0.0, 0.1, "rad")
        v.in_range(self.angle_noise_std_rad, f"{p}.angle_noise_std_rad", 0.0, 0.1, "rad")
        v.in_range(self.rate_resolution_rad_s, f"{p}.rate_resolution_rad_s", 0.0, 1.0, "rad/s")
        v.in_range(self.rate_noise_std_rad_s, f"{p}.rate_noise_std_rad_s", 0.0, 1.0, "rad/s")


@dataclasses.dataclass
class SensorsConfig:
    """The sensor suite of a closed-loop run."""

    encoders: EncoderConfig = field(default_factory=EncoderConfig)
    load_cells: LoadCellConfig = field(default_factory=LoadCellConfig)
    imu: ImuConfig = field(default_factory=ImuConfig)
    # Add the random noise (quantisation and latency always apply).
    noise: bool = True
    # Seed of every sensor's noise.
    seed: int = 0
    # Apply each sensor's quantisation step (false: exact readings, the "ideal sensors" of the error budget).
    quantise: bool = True

    def validate(self) -> None:
        self.encoders.validate()
        self.load_cells.validate()
        self.imu.validate()
        v.boolean(self.noise, "sensors.noise")
        v.boolean(self.quantise, "sensors.quantise")
        v.integer(self.seed, "sensors.seed", 0, 2**63 - 1)
