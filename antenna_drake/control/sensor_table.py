"""The one table of sensors: what the simulation, the logs, the CSV, the controllers and the error budget read.

Each :class:`Sensor` is one output port of :class:`antenna_drake.control.sensors.SensorSuite` (and an input port
a controller may name), with its log key, its CSV columns, its settings (sample period, latency, quantisation
step and noise) and its true value as a function of the plant state. Every consumer iterates :func:`sensors`:
the suite declares a port per entry, the closed loop logs each one, ``closed_loop.csv`` writes its columns, the
controller contract accepts its port, the "ideal sensors" line of the error budget removes its noise and
quantisation (``SensorsConfig(noise=False, quantise=False)``).

A new sensor is one module and one entry: :func:`register_sensor` (in the package, or in a package of its own
through the entry-point group ``antenna_drake.sensors``: an entry point names a module whose import registers its
sensor(s), or a function that does when called). A sensor outside the package reads its settings from its
``settings`` object (any object with ``sample_period_s``, ``latency_samples`` and the attributes that
``resolution`` and ``noise`` name); the four built-in ones from the run's ``sensors`` section.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from antenna_drake.config.plugins import load_entry_point_group

#: Entry-point group of sensors outside the package.
ENTRY_POINT_GROUP = "antenna_drake.sensors"


@dataclasses.dataclass(frozen=True)
class Sensor:
    """One sensor (see the module docstring)."""

    #: Output port of the suite and input port of a controller, e.g. ``encoder_leg_lengths``.
    port: str
    #: Number of values.
    width: int
    #: Unit of the values (m, N, rad, rad/s).
    unit: str
    #: Key of the run's logs (``closed_loop.npz``), the unit in the name.
    log: str
    #: Column names in ``closed_loop.csv`` (empty: logged in the npz only).
    columns: tuple[str, ...]
    #: ``measure(suite, x, context) -> (width,)``: the true value for the plant state ``x`` (noiseless, exact).
    measure: Callable[[Any, np.ndarray, Any], np.ndarray]
    #: The section of ``SensorsConfig`` holding its settings (built-in sensors), or None (``settings``).
    section: str | None
    #: Attribute of the settings: the quantisation step (0: none).
    resolution: str
    #: Attribute of the settings: the standard deviation of white noise.
    noise: str
    #: Stream number of its noise (a function of the seed, this number and the sample index only).
    stream: int
    #: The settings of a sensor outside the package (None for the built-in ones).
    settings: Any = None
    #: One line: what it measures.
    description: str = ""

    def settings_in(self, config) -> Any:
        """Its settings: the section of the run's ``SensorsConfig``, or its own ``settings``."""
        return getattr(config, self.section) if self.section else self.settings


_N = 6
_SENSORS: dict[str, Sensor] = {}
_BUILT_IN = ("encoder_leg_lengths", "load_cell_forces", "imu_attitude", "imu_angular_velocity")


def register_sensor(sensor: Sensor) -> Sensor:
    """Add ``sensor`` to the table. A port, log key, CSV column or noise stream in use is refused (ValueError):
    a plug-in cannot replace or shadow a sensor; registering the same sensor again changes nothing."""
    old = _SENSORS.get(sensor.port)
    if old is not None:
        if old == sensor:
            return old
        raise ValueError(f"sensor port '{sensor.port}' is registered already: choose another port name")
    if not sensor.port.isidentifier() or int(sensor.width) < 1:
        raise ValueError(f"sensor '{sensor.port}': the port must be an identifier and the width at least 1")
    if sensor.section is None and sensor.settings is None:
        raise ValueError(f"sensor '{sensor.port}': a sensor outside the run's sensors section needs its settings")
    if len(sensor.columns) not in (0, sensor.width):
        raise ValueError(f"sensor '{sensor.port}': {len(sensor.columns)} CSV columns for {sensor.width} values")
    for s in _SENSORS.values():
        common = sorted(set(s.columns) & set(sensor.columns))
        taken: list[tuple[str, object]] = [("log key", s.log)] if s.log == sensor.log else []
        taken += [("noise stream", s.stream)] if s.stream == sensor.stream else []
        taken += [("CSV column", c) for c in common]
        if taken:
            what, value = taken[0]
            raise ValueError(f"sensor '{sensor.port}': {what} {value!r} is sensor '{s.port}''s already")
    _SENSORS[sensor.port] = sensor
    return sensor


def load_entry_points() -> None:
    """Import the sensors of installed packages (entry-point group ``antenna_drake.sensors``), once."""
    load_entry_point_group(ENTRY_POINT_GROUP, "sensor")


def sensors() -> tuple[Sensor, ...]:
    """Every sensor, built-in first, plug-ins of installed packages included."""
    load_entry_points()
    return tuple(_SENSORS.values())


def sensor_ports() -> dict[str, int]:
    """Port name -> width of every sensor."""
    return {s.port: s.width for s in sensors()}


def is_built_in(sensor: Sensor) -> bool:
    return sensor.port in _BUILT_IN


register_sensor(Sensor(
    "encoder_leg_lengths", _N, "m", "encoder_leg_lengths_m", tuple(f"leg{i + 1}_encoder_m" for i in range(_N)),
    lambda suite, x, ctx: suite._measure_encoders(x, ctx), "encoders", "resolution_m", "noise_std_m", 1,
    description="motor-side leg length (home length + nut travel), motor encoders"))
register_sensor(Sensor(
    "load_cell_forces", _N, "N", "load_cell_forces_n", tuple(f"leg{i + 1}_load_cell_n" for i in range(_N)),
    lambda suite, x, ctx: suite._measure_load_cells(x, ctx), "load_cells", "resolution_n", "noise_std_n", 2,
    description="axial force of each leg spring on its piston (positive pushes the platform away)"))
register_sensor(Sensor(
    "imu_attitude", 2, "rad", "imu_attitude_rad", ("imu_roll_rad", "imu_pitch_rad"),
    lambda suite, x, ctx: suite._measure_attitude(x, ctx), "imu", "angle_resolution_rad", "angle_noise_std_rad", 3,
    description="dish roll and pitch (an ideal attitude reference: the true angles, see control.sensors)"))
register_sensor(Sensor(
    "imu_angular_velocity", 3, "rad/s", "imu_angular_velocity_rad_s", (),  # npz only (the CSV format predates it)
    lambda suite, x, ctx: suite._measure_rate(x, ctx), "imu", "rate_resolution_rad_s", "rate_noise_std_rad_s", 4,
    description="dish angular velocity in the platform frame, a rate gyro"))


__all__ = ["ENTRY_POINT_GROUP", "Sensor", "register_sensor", "sensor_ports", "sensors"]
