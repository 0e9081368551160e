"""Model error in the closed loop: the steady bias of each term alone, and the terms as study parameters.

The control study (``predict --study control``) draws the plant from the
assumed quantities and the controller's model error from the ``model_error_*``
quantities of the uncertainty file (:data:`STUDY_PARAMETERS`), and propagates
both to the boresight error. :func:`bias_per_term` runs each term of a model
error alone (no wind, no sensor noise) through a maneuver and a hold at its end
pose, and reports the boresight error left at the end (mean over the last
``final_window_s``) against the exact model's: the steady bias of that term.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from antenna_drake.config.model_error import ModelErrorConfig
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.control.simulate import simulate_closed_loop
from antenna_drake.control.trajectory import get_maneuver
from antenna_drake.uncertainty.inputs import StudyParameter

#: Scalar terms of :class:`ModelErrorConfig` a study draws: field -> (unit, meaning).
TERMS = {
    "payload_mass": ("1", "platform and payload mass of the controller's model relative to the plant's"),
    "leg_stiffness": ("1", "leg stiffness of the model relative to the plant's"),
    "reflected_mass": ("1", "reflected (rotor) mass of the model relative to the plant's"),
    "friction": ("1", "drive friction of the model relative to the plant's"),
    "encoder_scale": ("1", "scale-factor error of the motor encoders"),
    "load_cell_scale": ("1", "scale-factor error of the load cells"),
    "joint_position_m": ("m", "displacement of each of the model's joint centres (seeded directions)"),
    "leg_temperature_difference_k": ("K", "temperature difference between the warmest and the coldest leg"),
}
#: Study parameter name of each term (``model_error_`` + the field).
PREFIX = "model_error_"
STUDY_PARAMETERS = {PREFIX + k: StudyParameter(PREFIX + k, 0.0, f"{m}, {u}",
                                               0.0 if k in ("joint_position_m", "leg_temperature_difference_k")
                                               else -0.9, 0.05 if k == "joint_position_m" else
                                               200.0 if k == "leg_temperature_difference_k" else 0.9)
                    for k, (u, m) in TERMS.items()}


def model_error_from_values(values: dict, base: ModelErrorConfig | None = None) -> ModelErrorConfig:
    """``base`` (default exact) with the terms of ``values`` (``model_error_FIELD`` -> value) set."""
    changes: dict[str, Any] = {k[len(PREFIX):]: float(v) for k, v in values.items()
                               if k.startswith(PREFIX) and k[len(PREFIX):] in TERMS}
    out = dataclasses.replace(base or ModelErrorConfig(), **changes)
    out.validate()
    return out


def _terms_of(error: ModelErrorConfig) -> list[tuple[str, ModelErrorConfig]]:
    """Each non-zero term of ``error`` alone (joint offsets and the thermal settings kept with their term)."""
    exact = ModelErrorConfig(joint_position_seed=error.joint_position_seed,
                             thermal_gradient_azimuth_deg=error.thermal_gradient_azimuth_deg,
                             leg_expansion_coefficient_per_k=error.leg_expansion_coefficient_per_k)
    out = []
    for k in TERMS:
        if getattr(error, k) != 0.0:
            out.append((k, dataclasses.replace(exact, **{k: getattr(error, k)})))
    if error.base_joint_offsets_m or error.platform_joint_offsets_m:
        out.append(("joint_offsets_m", dataclasses.replace(exact, base_joint_offsets_m=error.base_joint_offsets_m,
                                                           platform_joint_offsets_m=error.platform_joint_offsets_m)))
    return out


def bias_per_term(scenario, error: ModelErrorConfig, maneuver="paper", hold_s: float = 2.0,
                  final_window_s: float = 0.2, controller=None) -> dict:
    """The steady boresight bias of each term of ``error`` alone (module docstring), deg.

    Runs ``maneuver`` and ``hold_s`` seconds of hold at its end pose, no wind, no sensor noise, once with
    the exact model and once per non-zero term. Returns ``{"exact_final_boresight_error_deg": ...,
    "terms": [{"term", "value", "final_boresight_error_deg", "bias_deg"}, ...]}`` (``bias_deg``: the
    term's final error minus the exact model's), the terms in decreasing bias.
    """

    man = get_maneuver(maneuver) if isinstance(maneuver, str) else maneuver
    duration = float(man.move_duration_s) + float(hold_s)

    def final(me: ModelErrorConfig) -> float:
        cfg = SimulationConfig(duration_s=duration, sensors=SensorsConfig(noise=False), model_error=me,
                               controller=controller)
        sc = scenario
        if final_window_s != sc.antenna.final_window_s:
            sc = dataclasses.replace(sc, antenna=dataclasses.replace(sc.antenna, final_window_s=final_window_s))
        return float(simulate_closed_loop(sc, man, cfg).summary["final_boresight_error_deg"])

    e0 = final(ModelErrorConfig())
    rows: list[dict[str, Any]] = []
    for name, me in _terms_of(error):
        f = final(me)
        value = getattr(me, name) if name in TERMS else me.base_joint_offsets_m or me.platform_joint_offsets_m
        rows.append({"term": name, "value": value, "final_boresight_error_deg": f, "bias_deg": f - e0})
    rows.sort(key=lambda r: -abs(r["bias_deg"]))
    return {"maneuver": man.name, "hold_s": float(hold_s), "final_window_s": float(final_window_s),
            "exact_final_boresight_error_deg": e0, "terms": rows,
            "sum_of_biases_deg": float(np.sum([r["bias_deg"] for r in rows]))}


def range_edges(config) -> ModelErrorConfig:
    """The model error at the edge of each ``model_error_*`` range of an uncertainty config (the bound of larger
    magnitude; the terms it does not list stay exact)."""
    values = {}
    for q in config.quantities:
        if q.parameter.startswith(PREFIX) and q.parameter[len(PREFIX):] in TERMS:
            if q.distribution == "normal":
                lo, hi = float(q.mean) - 2 * float(q.std), float(q.mean) + 2 * float(q.std)
            else:
                lo, hi = float(q.lower), float(q.upper)
            values[q.parameter] = hi if abs(hi) >= abs(lo) else lo
    return model_error_from_values(values)


__all__ = ["PREFIX", "range_edges", "STUDY_PARAMETERS", "TERMS", "bias_per_term", "model_error_from_values"]
