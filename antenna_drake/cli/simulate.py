"""``antenna-drake simulate``: a headless closed-loop run (paper Sec. 5, Figs. 11-12)."""

import dataclasses

from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    load_scenario_arg,
)

NAME = "simulate"
HELP = ("run the workspace inverse-dynamics closed loop on a pointing maneuver; write logs (.npz, .csv), "
        "metadata.json and plots to --out")


def add_arguments(parser):
    from antenna_drake.control.controller import LAWS
    from antenna_drake.control.trajectory import MANEUVERS

    add_scenario_argument(parser)
    parser.add_argument("--maneuver", default="paper", choices=list(MANEUVERS),
                        help="pointing maneuver (default: paper, the assumed 2 s roll/pitch/yaw slew)")
    parser.add_argument("--duration", type=finite_float("--duration", 0.0, 600.0, lo_open=True), default=None,
                        metavar="T", help="simulated time in s, (0, 600] (default: the maneuver's duration)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (must be empty unless --force)")
    parser.add_argument("--force", action="store_true", help="write into a non-empty --out folder")
    parser.add_argument("--wind", action="store_true", help="apply the wind load (steady 10 m/s plus seeded gusts)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the wind gusts (default 0)")
    parser.add_argument("--law", choices=list(LAWS), default=None,
                        help="controller law (default: the scenario's, normally inverse_dynamics)")
    parser.add_argument("--model-scale", type=finite_float("--model-scale", 0.1, 10.0), default=1.0,
                        help="scale of the controller's platform/payload mass and inertia (model error), [0.1, 10]")
    parser.add_argument("--bushing-stiffness", type=finite_float("--bushing-stiffness", 1e6, 1e13), default=1e9,
                        metavar="N_PER_M", help="bushing stiffness of the simulated plant, N/m, [1e6, 1e13] "
                                                "(default 1e9; the scenarios use 1e10)")
    parser.add_argument("--meshcat", action="store_true",
                        help="add a Meshcat visualizer and write animation.html to --out (off by default)")
    add_json_argument(parser)


def run(args) -> CommandResult:
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.control.simulate import (
        SimulationConfig,
        scaled_model_scenario,
        simulate_closed_loop,
        write_animation_html,
        write_results,
    )
    from antenna_drake.control.trajectory import check_maneuver_in_workspace, get_maneuver
    from antenna_drake.control.wind import WindConfig
    from antenna_drake.io import prepare_output_dir

    scenario = load_scenario_arg(args)
    if args.law is not None:
        scenario = dataclasses.replace(scenario, controller=dataclasses.replace(scenario.controller, law=args.law))
    try:
        scenario.controller.validate()
    except ValueError as e:
        raise UsageError(f"--scenario: {e}") from None
    maneuver = get_maneuver(args.maneuver)
    check_maneuver_in_workspace(scenario.geometry(), maneuver)
    config = SimulationConfig(duration_s=args.duration, bushing_stiffness_n_per_m=args.bushing_stiffness,
                              wind=WindConfig(seed=args.seed) if args.wind else None)
    out = prepare_output_dir(args.out, args.force)  # refuses before any work
    model = ClosedFormModel(scaled_model_scenario(scenario, args.model_scale))
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import StartMeshcat

        meshcat = StartMeshcat()
    result = simulate_closed_loop(scenario, maneuver, config, controller_model=model, meshcat=meshcat)
    files = write_results(result, out, scenario, extra_metadata={"model_scale": args.model_scale,
                                                                 "command": "simulate"})
    if meshcat is not None:
        files["animation"] = write_animation_html(meshcat, out / "animation.html")
    s = result.summary
    data = {k: s[k] for k in ("max_tracking_error_deg", "max_position_error_m", "max_actuator_force_n",
                              "saturated", "wall_time_s", "real_time_factor")}
    data.update({"max_tracking_error_rpy_deg": s["max_tracking_error_rpy_deg"], "scenario": scenario.name,
                 "maneuver": maneuver.name, "law": scenario.controller.law, "wind": args.wind,
                 "files": files})
    text = "\n".join([
        f"scenario {scenario.name}, maneuver {maneuver.name} ({maneuver.description}), law {scenario.controller.law}"
        + (", wind on" if args.wind else ""),
        "max tracking error  roll/pitch/yaw "
        + " / ".join(f"{v:.3g}" for v in s["max_tracking_error_rpy_deg"]) + " deg",
        f"max position error  {1e3 * s['max_position_error_m']:.4g} mm",
        f"max actuator force  {s['max_actuator_force_n']:.6g} N" + ("  (SATURATED)" if s["saturated"] else ""),
        f"wall time           {s['wall_time_s']:.3g} s for {s['simulated_time_s']:.3g} s simulated "
        f"(real-time factor {s['real_time_factor']:.3g})",
        f"wrote               {', '.join(sorted(files.values()))}",
    ])
    return CommandResult(data, text)
