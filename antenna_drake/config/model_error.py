"""Model error: how the controller's picture of the mount differs from the simulated plant.

The plant is simulated with the scenario's values (the truth); the controller
is designed for, and computes with, a model that is wrong by the terms below
(:func:`antenna_drake.control.model_error.controller_scenario`). A run file's
``model_error`` section (``simulate --model-error KEY=VALUE``) sets them::

    model_error: {leg_stiffness: -0.10, joint_position_m: 5.0e-5, payload_mass: 0.20}

Conventions
-----------
* Relative terms (``payload_mass``, ``leg_stiffness``, ``reflected_mass``,
  ``friction``) are the model's value relative to the plant's:
  ``model = plant x (1 + value)``. ``leg_stiffness: -0.1`` is a model 10 % softer
  than the legs; ``payload_mass: 0.2`` a model 20 % heavy (the run file's
  ``model_scale: 1.2``).
* Sensor scale factors are the sensors' own (the controller takes them as
  exact): a motor encoder reads ``l_home + (1 + encoder_scale) (l - l_home)``
  (its scale acts on the travel from the index at home), a load cell
  ``(1 + load_cell_scale) f``.
* Joint positions: the model's 12 joint centres are displaced from the plant's,
  each by ``joint_position_m`` in a direction drawn from ``joint_position_seed``
  (uniform on the sphere), or by the explicit ``base_joint_offsets_m`` (world) and
  ``platform_joint_offsets_m`` (platform frame P).
* Thermal expansion: the legs' temperatures vary linearly across the mount along
  ``thermal_gradient_azimuth_deg`` (the warm side), the warmest leg
  ``leg_temperature_difference_k`` above the coldest, relative to the legs' mean
  (a uniform temperature change only heaves the platform). Leg i grows by
  ``alpha L_i dT_i`` (``alpha = leg_expansion_coefficient_per_k``, ``L_i`` its
  home length) between the motor encoder and the joints; the controller's model
  has no expansion, so its encoder-based leg lengths are short by that growth.
"""

import dataclasses
from dataclasses import field

from antenna_drake.config import validation as v
from antenna_drake.config.validation import ConfigError

#: Largest magnitude of a relative term, 1.
MAX_RELATIVE = 0.9
#: Largest joint displacement, m.
MAX_JOINT_OFFSET_M = 0.05


@dataclasses.dataclass
class ModelErrorConfig:
    """What the controller is told wrong (module docstring); every field 0 is today's exact model."""

    # Platform and payload mass and inertia of the model relative to the plant's (model = plant x (1 + value)), 1.
    payload_mass: float = 0.0
    # Leg stiffness of the model relative to the plant's, 1.
    leg_stiffness: float = 0.0
    # Reflected (rotor) mass of the drives in the model relative to the plant's, 1.
    reflected_mass: float = 0.0
    # Viscous and Coulomb friction of the drives in the model relative to the plant's, 1.
    friction: float = 0.0
    # Scale-factor error of the motor encoders (on the travel from home), 1.
    encoder_scale: float = 0.0
    # Scale-factor error of the load cells, 1.
    load_cell_scale: float = 0.0
    # Distance by which each of the model's 12 joint centres is displaced (random directions), m.
    joint_position_m: float = 0.0
    # Seed of the joint displacement directions, 1.
    joint_position_seed: int = 0
    # Explicit displacements of the model's base joints A_i, [[dx, dy, dz] x 6] in world, m (replace the random
    # ones of the base when given).
    base_joint_offsets_m: list[list[float]] = field(default_factory=list)
    # Explicit displacements of the model's platform joints B_i, [[dx, dy, dz] x 6] in the platform frame, m.
    platform_joint_offsets_m: list[list[float]] = field(default_factory=list)
    # Temperature difference between the warmest and the coldest leg, K.
    leg_temperature_difference_k: float = 0.0
    # Direction of the temperature gradient (towards the warm side) in the base plane, from world x, deg.
    thermal_gradient_azimuth_deg: float = 0.0
    # Linear expansion coefficient of the legs, 1/K (steel: 1.2e-5).
    leg_expansion_coefficient_per_k: float = 1.2e-5

    def validate(self, p: str = "model_error") -> None:
        """Raise ConfigError naming the first field outside its allowed range."""
        for name in ("payload_mass", "leg_stiffness", "reflected_mass", "friction", "encoder_scale",
                     "load_cell_scale"):
            v.in_range(getattr(self, name), f"{p}.{name}", -MAX_RELATIVE, MAX_RELATIVE)
        v.in_range(self.joint_position_m, f"{p}.joint_position_m", 0.0, MAX_JOINT_OFFSET_M, "m")
        v.integer(self.joint_position_seed, f"{p}.joint_position_seed", 0, 2**63 - 1)
        for name in ("base_joint_offsets_m", "platform_joint_offsets_m"):
            rows = getattr(self, name)
            if not rows:
                continue
            if len(rows) != 6 or any(not isinstance(r, list) or len(r) != 3 for r in rows):
                raise ConfigError(f"{p}.{name} must be 6 rows of [dx, dy, dz] (m); got {rows!r}")
            for i, r in enumerate(rows):
                for j, x in enumerate(r):
                    v.in_range(x, f"{p}.{name}[{i}][{j}]", -MAX_JOINT_OFFSET_M, MAX_JOINT_OFFSET_M, "m")
        v.in_range(self.leg_temperature_difference_k, f"{p}.leg_temperature_difference_k", 0.0, 200.0, "K")
        v.in_range(self.thermal_gradient_azimuth_deg, f"{p}.thermal_gradient_azimuth_deg", -360.0, 360.0, "deg")
        v.in_range(self.leg_expansion_coefficient_per_k, f"{p}.leg_expansion_coefficient_per_k", 0.0, 1e-4, "1/K")

    def is_exact(self) -> bool:
        """True when the controller's model equals the plant (every term zero)."""
        return self == ModelErrorConfig(leg_expansion_coefficient_per_k=self.leg_expansion_coefficient_per_k,
                                        joint_position_seed=self.joint_position_seed,
                                        thermal_gradient_azimuth_deg=self.thermal_gradient_azimuth_deg)

    def as_dict(self) -> dict:
        """JSON-ready: every field with its value."""
        return dataclasses.asdict(self)


#: Fields ``--model-error KEY=VALUE`` sets (all of them; the lists as YAML flow sequences).
FIELDS = tuple(f.name for f in dataclasses.fields(ModelErrorConfig))


__all__ = ["FIELDS", "MAX_JOINT_OFFSET_M", "MAX_RELATIVE", "ModelErrorConfig"]
