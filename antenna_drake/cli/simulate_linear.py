"""``antenna-drake simulate --model linear``: the run's loop linearized along the maneuver (no Drake simulation).

The model and what it leaves out: :mod:`antenna_drake.loop_analysis.linear_sim`. Writes ``linear_logs.npz``
(time, desired and true pose, applied and commanded forces, actuator speeds, boresight error) and
``summary.json`` into ``--out`` (staged like every run). Options the linear model has no counterpart for
(``--meshcat``, ``--exact-state``, ideal-force legs, a model error, ``--plots``, ``--fast``, the health-check
flags) exit 2 before any work.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from antenna_drake.cli.common import CommandResult, UsageError
from antenna_drake.control.simulate import pointing_summary, scaled_model_scenario
from antenna_drake.loop_analysis.linear_sim import simulate_linear
from antenna_drake.outputs.files import atomic_write_bytes
from antenna_drake.outputs.folders import staged_output_dir
from antenna_drake.outputs.formats import atomic_write_json
from antenna_drake.pointing import boresight_errors_rad
from antenna_drake.rotations import pose_error, rpy_equivalent_error, rpy_to_rotation

#: Health-check flags of the Drake simulation (the linear mode has no health checks), (flag, argparse name).
_HEALTH_FLAGS = (("--max-saturation-time-s", "max_saturation_time_s"),
                 ("--max-bushing-deflection-m", "max_bushing_deflection_m"), ("--fk-tolerance-m", "fk_tolerance_m"))


def check_linear_options(args, cfg, scenario) -> None:
    """Exit 2 for what the linear mode cannot do."""
    if getattr(args, "meshcat", False):
        raise UsageError("--meshcat needs the Drake simulation; it has no effect with --model linear")
    if cfg.exact_state_feedback:
        raise UsageError("--exact-state belongs to the ideal-force model; --model linear needs series-elastic legs")
    if (cfg.leg_model or scenario.leg_model) != "series_elastic":
        raise UsageError("--model linear needs series-elastic legs (--leg-model series_elastic)")
    if not cfg.model_error.is_exact():
        raise UsageError("model_error (--model-error or the run file's model_error section) needs the Drake "
                         "simulation; --model linear's controller has no model error (only --model-scale)")
    for flag, given in (("--plots", cfg.plots), ("--fast", cfg.mode == "fast"),
                        *((f, getattr(args, a, None) is not None) for f, a in _HEALTH_FLAGS),
                        ("--no-fk-check", getattr(args, "no_fk_check", False))):
        if given:
            raise UsageError(f"{flag} belongs to the Drake simulation (plots, step rule, health checks); it has no "
                             f"effect with --model linear")


def run_linear(args, cfg, scenario, maneuver) -> CommandResult:
    """Run and write the linear mode of a resolved run (``cfg``, ``scenario``, ``maneuver``)."""

    check_linear_options(args, cfg, scenario)
    ctrl_scenario = scaled_model_scenario(scenario, cfg.model_scale) if cfg.model_scale != 1.0 else None
    res = simulate_linear(scenario, maneuver, cfg, controller_scenario=ctrl_scenario)
    lg = res.logs
    R_d, R = rpy_to_rotation(lg["desired_pose"][:, 3:]), rpy_to_rotation(lg["platform_pose"][:, 3:])
    axis = scenario.antenna.axis_P
    bore = pointing_summary(lg, scenario.antenna)  # about the scenario's dish axis, with its requirement
    e = pose_error(lg["desired_pose"], lg["platform_pose"])
    rpy = np.degrees(np.abs(rpy_equivalent_error(lg["desired_pose"], e)))
    s = res.summary
    data = {"model": "linear", "scenario": scenario.name, "maneuver": maneuver.name, **bore,
            "max_tracking_error_deg": float(rpy[:, 3:].max()) if rpy.shape[1] > 3 else float(rpy.max()),
            "max_tracking_error_rpy_deg": rpy[:, -3:].max(axis=0).tolist(),
            "max_position_error_m": float(np.max(np.linalg.norm(e[:, :3], axis=1))),
            "max_rotation_angle_deg": float(np.degrees(np.max(np.linalg.norm(e[:, 3:], axis=1)))),
            "max_actuator_force_n": s["max_actuator_force_n"], "max_actuator_speed_m_s": s["max_actuator_speed_m_s"],
            "saturated": s["saturated"], "simulated_time_s": s["simulated_time_s"], "wall_time_s": s["wall_time_s"],
            "model_build_s": s["model_build_s"], "real_time_factor": s["real_time_factor"],
            "nodes": s["nodes"], "states": s["states"], "left_out": s["left_out"],
            "wind": cfg.wind is not None, "wind_speed_m_s": None if cfg.wind is None else cfg.wind.mean_speed_m_s,
            "complete": True}
    out = Path(args.out)
    with staged_output_dir(out, args.force, command="simulate") as stage:
        buf = io.BytesIO()
        np.savez(buf, **lg, boresight_error_deg=np.degrees(boresight_errors_rad(R_d, R, axis)[0]))
        atomic_write_bytes(stage.path / "linear_logs.npz", buf.getvalue())
        atomic_write_json(stage.path / "summary.json", data)
    dest = Path(stage.target).absolute()
    data["output_dir"] = str(dest)
    data["files"] = {"npz": str(dest / "linear_logs.npz"), "summary": str(dest / "summary.json")}
    text = "\n".join([
        f"scenario {scenario.name}, maneuver {maneuver.name}: linear model ({s['nodes']} nodes, {s['states']} states)",
        f"max boresight error  {bore['max_boresight_error_deg']:.4g} deg (rms {bore['rms_boresight_error_deg']:.3g}; "
        f"requirement {bore['pointing_requirement_deg']:.4g} deg: {'met' if bore['meets_requirement'] else 'NOT met'})",
        f"max actuator force   {s['max_actuator_force_n']:.6g} N, max actuator speed "
        f"{s['max_actuator_speed_m_s']:.4g} m/s",
        f"wall time            {s['wall_time_s']:.3g} s for {s['simulated_time_s']:.3g} s (model {s['model_build_s']:.3g} s; "
        f"real-time factor {s['real_time_factor']:.3g})",
        "left out             " + "; ".join(s["left_out"]),
        f"wrote                {dest}"])
    return CommandResult(data, text, 0)
