"""A sensor outside antenna-drake: a laser distance sensor reading the platform centre's height (m).

Importing this module registers it (entry point ``laser_height`` of the group ``antenna_drake.sensors``):
the closed loop then samples it, logs it (``laser_height_m`` in ``closed_loop.npz``, a column
``laser_height_m`` in ``closed_loop.csv``) and a controller may read its port ``laser_height``.
"""

import dataclasses

import numpy as np

from antenna_drake.control.sensor_table import Sensor, register_sensor


@dataclasses.dataclass(frozen=True)
class LaserSettings:
    # Sample period, s.
    sample_period_s: float = 1.0e-3
    # Latency in samples (>= 1), 1.
    latency_samples: int = 1
    # Quantisation step, m.
    resolution_m: float = 1.0e-6
    # Standard deviation of white noise, m.
    noise_std_m: float = 2.0e-6


def height(suite, x, context):
    """The true value: z of the platform centre C in world (m), from the plant state."""
    return np.array([x[suite.plant.platform_q_index[2]]])


register_sensor(Sensor("laser_height", 1, "m", "laser_height_m", ("laser_height_m",), height, None, "resolution_m",
                       "noise_std_m", 101, LaserSettings(), "platform centre height, a laser distance sensor"))
