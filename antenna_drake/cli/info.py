"""``antenna-drake info``: the model summary."""

from __future__ import annotations

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.cli.common import CommandResult, add_json_argument, add_scenario_argument, load_scenario_arg
from antenna_drake.cli.outputs import strict_json
from antenna_drake.plant import build_plant
from antenna_drake.sdf_model import default_sdf_path

NAME = "info"
HELP = "print the model summary: bodies, joints, degrees of freedom, leg lengths, stroke, reachable roll/pitch"


def add_arguments(parser):
    add_scenario_argument(parser)
    add_json_argument(parser)


def model_info(scenario) -> dict:
    ap = build_plant(scenario)
    g = ap.geometry
    summary = ap.summary()
    roll = kin.reachable_angle_range_deg(g, 0)
    pitch = kin.reachable_angle_range_deg(g, 1)
    yaw = kin.reachable_angle_range_deg(g, 2)
    mass = ap.plant.CalcTotalMass(ap.plant.CreateDefaultContext())
    sdf_path = str(default_sdf_path()) if scenario.model.sdf_url.endswith("antenna_6ups.sdf") else (
        scenario.model.sdf_url or "(generated from the scenario)")
    return {
        **summary,
        "sdf_path": sdf_path,
        "description": scenario.description,
        "total_mass_kg": mass,
        "home_pose": g.home_pose,
        "home_leg_lengths_m": ap.home_lengths_m,
        "leg_length_min_m": g.leg_length_min_m,
        "leg_length_max_m": g.leg_length_max_m,
        "stroke_m": g.leg_length_max_m - g.leg_length_min_m,
        "home_jacobian_condition": kin.jacobian_condition(g, g.home_pose),
        "reachable_roll_deg": list(roll),
        "reachable_pitch_deg": list(pitch),
        "reachable_yaw_deg": list(yaw),
        "base_joints_m": g.p_WA,
        "platform_joints_m": g.p_PB,
    }


def format_info(d: dict) -> str:
    lines = [
        f"scenario        {d['scenario']}: {d['description']}",
        f"model           {d['sdf_path']}",
        f"bodies          {d['num_bodies']} (incl. world): {', '.join(d['bodies'])}",
        "joints          " + ", ".join(f"{k} ({v})" for k, v in d["joints"].items()),
        f"DOF             {d['num_positions']} positions, {d['num_velocities']} velocities, "
        f"{d['num_actuators']} actuators, {d['num_bushings']} bushings, {d['num_leg_springs']} leg springs",
        f"total mass      {d['total_mass_kg']:.4f} kg",
        f"home leg length {np.round(d['home_leg_lengths_m'], 6).tolist()} m",
        f"stroke          [{d['leg_length_min_m']:.4g}, {d['leg_length_max_m']:.4g}] m ({d['stroke_m']:.4g} m)",
        f"reachable roll  [{d['reachable_roll_deg'][0]:.2f}, {d['reachable_roll_deg'][1]:.2f}] deg",
        f"reachable pitch [{d['reachable_pitch_deg'][0]:.2f}, {d['reachable_pitch_deg'][1]:.2f}] deg",
        f"reachable yaw   [{d['reachable_yaw_deg'][0]:.2f}, {d['reachable_yaw_deg'][1]:.2f}] deg",
        f"cond(J) home    {d['home_jacobian_condition']:.4g}",
    ]
    return "\n".join(lines)


def run(args) -> CommandResult:
    d = model_info(load_scenario_arg(args))
    return CommandResult(strict_json(d), format_info(d))
