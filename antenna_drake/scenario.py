"""Old import path of the mechanism scenarios: they live in :mod:`antenna_drake.config.scenario`
(deprecated, removed in the next release).
"""

from antenna_drake.deprecation import moved, same_names

__getattr__ = moved(__name__, {
    **same_names("antenna_drake.config.scenario", [
        "ActuatorParams", "BodyInertia", "BushingParams", "DEFAULT_SCENARIO", "JointLayout", "JointLimits",
        "LEG_MODELS", "LegParams", "LinkParams", "ModelConfig", "PayloadParams", "Scenario", "ScenarioError",
        "apply_overrides", "inertia_matrix", "layout_joint_positions", "load_scenario", "resolve_scenario_path",
        "scenario_dir", "scenario_from_yaml_string", "scenario_to_yaml", "shipped_scenarios",
        "validate_inertia", "validate_scenario"]),
})
__all__ = [  # noqa: F822 - served by __getattr__, with the warning
    "ActuatorParams", "BodyInertia", "BushingParams", "DEFAULT_SCENARIO", "JointLayout", "JointLimits",
    "LEG_MODELS", "LegParams", "LinkParams", "ModelConfig", "PayloadParams", "Scenario", "ScenarioError",
    "apply_overrides", "inertia_matrix", "layout_joint_positions", "load_scenario", "resolve_scenario_path",
    "scenario_dir", "scenario_from_yaml_string", "scenario_to_yaml", "shipped_scenarios", "validate_inertia",
    "validate_scenario"]
