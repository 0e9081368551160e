"""``antenna-drake loop``: closed-loop linear analysis (stability, margins, poles, wind disturbance response)."""

from __future__ import annotations

import math

import numpy as np

from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    controller_config_for,
    finite_float,
    load_scenario_arg,
    whole_number,
    with_empty_platform_note,
)
from antenna_drake.cli.outputs import add_output_file_arguments, claim_output_file, write_output_file
from antenna_drake.config.controllers import controller_name_of, controller_names
from antenna_drake.config.maneuver import MANEUVERS, get_maneuver
from antenna_drake.loop_analysis.loop import analyse, bode_table, build_loop_model, discrete_loop
from antenna_drake.loop_analysis.pose_margins import (
    MAX_GRID,
    WORKSPACE_HALF_RANGE_DEG,
    maneuver_poses,
    pose_margins,
    workspace_poses,
)
from antenna_drake.progress import progress_enabled, stages

NAME = "loop"
HELP = ("closed-loop linear analysis of the sampled controller on the series-elastic plant: stability, gain and "
        "phase margins (worst leg, loop broken at the drive command), disk, delay and gain-interval margins of all "
        "six drives at once, sensitivity peak, poles, wind response; at one pose or the worst over a maneuver or "
        "a workspace grid")
MAX_NUM_FREQUENCIES = 5000
#: Most poses along a maneuver.
MAX_NUM_POSES = 50
#: How every --out table of this command starts (recognises the files --force may replace).
TABLE_MARKER = "# antenna-drake loop "
#: Columns of the --out table of a pose set.
POSE_COLUMNS = ("t_s", "roll_deg", "pitch_deg", "yaw_deg", "disk_margin_db", "disk_margin_deg", "disk_margin_hz",
                "delay_margin_ms", "delay_margin_hz", "gain_margin_low_db", "gain_margin_high_db",
                "open_loop_unstable_poles", "gain_margin_db", "phase_margin_deg", "sensitivity_peak_db")


def add_arguments(parser):
    add_scenario_argument(parser)
    parser.add_argument("--controller", default=None, choices=controller_names(), metavar="NAME",
                        help="controller (default: the scenario's controller section, else cascade): "
                             + ", ".join(controller_names()))
    parser.add_argument("--model-scale", type=finite_float("--model-scale", 0.1, 10.0), default=1.0,
                        help="scale of the controller's platform/payload mass and inertia (model error), [0.1, 10]")
    parser.add_argument("--wind-direction-deg", type=finite_float("--wind-direction-deg", -360.0, 360.0),
                        default=0.0, help="direction of the horizontal disturbance force, deg (default 0: world x)")
    parser.add_argument("--num-frequencies", type=whole_number("--num-frequencies", 2, MAX_NUM_FREQUENCIES),
                        default=200, help=f"frequencies of the disturbance response, [2, {MAX_NUM_FREQUENCIES}] "
                                          f"(default 200)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--maneuver", default=None, choices=list(MANEUVERS),
                       help="analyse at --num-poses poses along this maneuver (equal times over the move) and "
                            "report the worst: " + ", ".join(MANEUVERS))
    where.add_argument("--workspace-grid", type=whole_number("--workspace-grid", 2, MAX_GRID), default=None,
                       metavar="N", help=f"analyse on an N x N roll/pitch grid over +-{WORKSPACE_HALF_RANGE_DEG:g} deg "
                                         f"(yaw 0, home position) and report the worst, N in [2, {MAX_GRID}]")
    parser.add_argument("--num-poses", type=whole_number("--num-poses", 2, MAX_NUM_POSES), default=None,
                        help=f"poses along --maneuver, [2, {MAX_NUM_POSES}] (default 5)")
    add_output_file_arguments(parser, "FILE.csv", "write the Bode data of the worst leg's loop (and the "
                                                  "disturbance response) as CSV; with --maneuver or "
                                                  "--workspace-grid the margins at every pose")
    add_json_argument(parser)


def _fmt(x, spec: str = ".3g") -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def _drive_summary(r: dict) -> str:
    """key=value pairs of the all-drives margins (the --out table's first line)."""
    gi = r.get("gain_margin_interval_db") or [None, None]
    pairs = (("disk_margin_db", r.get("disk_margin_db")), ("disk_margin_deg", r.get("disk_margin_deg")),
             ("disk_margin_hz", r.get("disk_margin_hz")), ("delay_margin_ms", r.get("delay_margin_ms")),
             ("delay_margin_hz", r.get("delay_margin_hz")), ("gain_margin_low_db", gi[0]),
             ("gain_margin_high_db", gi[1]), ("open_loop_unstable_poles", r.get("open_loop_unstable_poles")))
    return " ".join(f"{k}={_fmt(v, '.6g')}" for k, v in pairs)


def _margin_lines(r: dict, where: str) -> list[str]:
    gi = r.get("gain_margin_interval_db") or [None, None]
    gih = r.get("gain_margin_interval_hz") or [None, None]
    return [
        f"all six drives at once{where}: disk margin +-{_fmt(r.get('disk_margin_db'))} dB / "
        f"+-{_fmt(r.get('disk_margin_deg'))} deg at {_fmt(r.get('disk_margin_hz'))} Hz; delay margin "
        f"{_fmt(r.get('delay_margin_ms'))} ms (crossover {_fmt(r.get('delay_margin_hz'))} Hz); gain margin "
        f"interval [{_fmt(gi[0])}, {_fmt(gi[1])}] dB (at {_fmt(gih[0])} and {_fmt(gih[1])} Hz); "
        f"{r.get('open_loop_unstable_poles')} open-loop unstable poles",
    ]


def run(args) -> CommandResult:
    pose_set = args.maneuver is not None or args.workspace_grid is not None
    if args.num_poses is not None and args.maneuver is None:
        raise UsageError(f"--num-poses {args.num_poses} counts poses along --maneuver; give --maneuver too (or "
                         f"leave --num-poses out)")
    num_poses = 5 if args.num_poses is None else args.num_poses
    out = None if args.out is None else claim_output_file(args.out, force=args.force, suffixes=(".csv",),
                                                          marker=TABLE_MARKER)
    scenario = load_scenario_arg(args)
    cfg = controller_config_for(args.controller, scenario)
    args.controller = controller_name_of(cfg)
    poses: list[dict] = []
    set_info: dict = {}
    if args.maneuver is not None:
        from antenna_drake.control.trajectory import check_maneuver_in_workspace

        man = get_maneuver(args.maneuver)
        check_maneuver_in_workspace(scenario.geometry(), man)
        poses = maneuver_poses(man, scenario.home_pose, num_poses)
        set_info = {"maneuver": args.maneuver, "num_poses": num_poses}
    elif args.workspace_grid is not None:
        poses = workspace_poses(scenario.home_pose, args.workspace_grid)
        from antenna_drake import kinematics as kin

        kin.require_in_workspace(scenario.geometry(), np.array([p["X"] for p in poses]), "workspace grid pose")
        set_info = {"workspace_grid": args.workspace_grid, "half_range_deg": WORKSPACE_HALF_RANGE_DEG}
    try:
        # weights: the analysis (margins of six legs and of all drives, poles, disturbance response) takes most
        # of the time; over a pose set, each pose a model and an analysis
        names = ["model", "analysis"] if not pose_set else ["model", "poses", "worst pose"]
        weights = (1, 20) if not pose_set else (1, 21 * len(poses), 1)
        with stages(names, "loop", progress_enabled(args), weights=weights) as bar:
            with bar.stage("model"):
                cl, ctx, setup = build_loop_model(scenario, cfg, model_scale=args.model_scale)
            T = float(cl.controller.period_s)
            f = np.geomspace(0.01, 0.49 / T, args.num_frequencies)
            if pose_set:
                with bar.stage("poses", total=len(poses)) as count:
                    pm = pose_margins(scenario, cfg, poses, model_scale=args.model_scale,
                                      direction_deg=args.wind_direction_deg, f_hz=f,
                                      progress=lambda i, n: count.set(i))
                r = pm["analysis"]
                X_w = poses[pm["worst_pose_index"]]["X"]
                with bar.stage("worst pose"):
                    cl, ctx, setup = build_loop_model(scenario, cfg, model_scale=args.model_scale,
                                                      pose=None if np.allclose(X_w, scenario.home_pose) else X_w)
            else:
                with bar.stage("analysis"):
                    r = analyse(cl, ctx, direction_deg=args.wind_direction_deg, f_hz=f)
    except ValueError as e:
        raise UsageError(str(e)) from None
    drive_keys = ("disk_margin_db", "disk_margin_deg", "disk_margin_alpha", "disk_margin_hz", "delay_margin_ms",
                  "delay_margin_periods", "delay_margin_hz", "delay_margin_estimate_ms", "gain_margin_interval_db",
                  "gain_margin_interval_hz", "gain_margin_interval_checked", "open_loop_unstable_poles",
                  "open_loop_unstable_poles_list", "drives_closed_loop_stable")
    data = {"scenario": scenario.name, "controller": args.controller, **setup,
            **{k: r[k] for k in ("stable", "gain_margin_db", "phase_margin_deg", "gain_margin_hz", "phase_margin_hz",
                                 "sensitivity_peak_db", "sensitivity_peak_hz", "worst_leg",
                                 "closed_loop_poles", "lightest_pole", "disturbance_response", "control_period_s",
                                 "num_states", "per_leg")},
            **{k: r.get(k) for k in drive_keys},
            "derived_gains": cl.controller.gains() if hasattr(cl.controller, "gains") else {}}
    if pose_set:
        for k in ("stable", "disk_margin_db", "disk_margin_deg", "disk_margin_hz", "delay_margin_ms",
                  "delay_margin_hz", "gain_margin_interval_db", "gain_margin_interval_hz", "open_loop_unstable_poles",
                  "gain_margin_db", "gain_margin_hz", "phase_margin_deg", "phase_margin_hz", "sensitivity_peak_db",
                  "sensitivity_peak_hz"):
            data[k] = pm[k]
        data.update(pose_set=set_info, worst_pose=pm["worst_pose"], worst_pose_by_key=pm["worst_pose_by_key"],
                    poses=pm["poses"], unholdable_poses=pm["unholdable_poses"])
    for k in ("gain_margin_db", "phase_margin_deg"):
        if data[k] is None or not math.isfinite(data[k]):
            data[k + "_reason"] = "no crossover below the Nyquist frequency"
            data[k] = None
    files = {}
    if out is not None:
        if pose_set:
            rows = [",".join(POSE_COLUMNS)]
            for p in pm["poses"]:
                gi = p["gain_margin_interval_db"] or [None, None]
                vals = {**p, "gain_margin_low_db": gi[0], "gain_margin_high_db": gi[1]}
                rows.append(",".join("" if vals[c] is None or not math.isfinite(float(vals[c]))
                                     else repr(float(vals[c])) for c in POSE_COLUMNS))
            head = (f"{TABLE_MARKER}--scenario {scenario.name} --controller {args.controller}: margins at every pose "
                    f"({', '.join(f'{k} {v}' for k, v in set_info.items())}); worst {_drive_summary(data)}")
        else:
            b = bode_table(discrete_loop(cl, ctx), r["worst_leg"] - 1, f)
            d = r["disturbance_response"]
            rows = ["frequency_hz,loop_magnitude_db,loop_phase_deg,pointing_error_deg_per_n,position_error_m_per_n"]
            for i, fi in enumerate(f):
                cells = (fi, b["magnitude_db"][i], b["phase_deg"][i], d["max_rotation_error_deg_per_n"][i],
                         d["position_error_m_per_n"][i])
                rows.append(",".join(repr(float(x)) if math.isfinite(float(x)) else "" for x in cells))
            head = (f"{TABLE_MARKER}--scenario {scenario.name} --controller {args.controller}: "
                    f"worst leg {r['worst_leg']} broken at its drive command; all drives {_drive_summary(data)}")
        write_output_file(out, head + "\n" + "\n".join(rows) + "\n")
        files["bode_csv" if not pose_set else "poses_csv"] = str(out)
    data["files"] = files
    lp = r["lightest_pole"]
    d = r["disturbance_response"]
    where = ""
    lines = [f"scenario {scenario.name}, controller {args.controller}, {r['num_states']} states, period "
             f"{1e3 * r['control_period_s']:g} ms"]
    if pose_set:
        wp = data["worst_pose"]
        what = f"maneuver {args.maneuver}" if args.maneuver else \
            f"{args.workspace_grid} x {args.workspace_grid} workspace grid"
        lines.append(f"{len(pm['poses'])} poses of the {what}; worst values over them below (worst disk margin at "
                     f"t {_fmt(wp['t_s'])} s, roll {wp['roll_deg']:.3g}, pitch {wp['pitch_deg']:.3g}, "
                     f"yaw {wp['yaw_deg']:.3g} deg)")
        for u in pm["unholdable_poses"]:
            lines.append(f"not analysed: roll {u['roll_deg']:.3g}, pitch {u['pitch_deg']:.3g} deg needs "
                         f"{u['max_static_leg_force_n']:.4g} N of drive force (limit {u['force_limit_n']:.4g} N)")
        where = " (worst pose)"
    lines += [
        f"stable {data['stable']}; worst leg {r['worst_leg']}"
        f"{' (at the worst pose; each figure the worst over the poses)' if pose_set else ''}: "
        f"gain margin {_fmt(data['gain_margin_db'])} dB "
        f"at {_fmt(data['gain_margin_hz'])} Hz, phase margin {_fmt(data['phase_margin_deg'])} deg at "
        f"{_fmt(data['phase_margin_hz'])} Hz, sensitivity peak {_fmt(data['sensitivity_peak_db'])} dB at "
        f"{_fmt(data['sensitivity_peak_hz'])} Hz",
        *_margin_lines(data, " (worst over the poses)" if pose_set else ""),
        f"lightest closed-loop pole{where} {lp['frequency_hz']:.4g} Hz, damping ratio {lp['damping_ratio']:.3g}",
        f"wind disturbance{where}: peak {d['peak_max_rotation_error_deg_per_n']:.4g} deg/N at "
        f"{d['peak_frequency_hz']:.4g} Hz, DC (0 Hz) {d['dc_max_rotation_error_deg_per_n']:.4g} deg/N, "
        f"{d['max_rotation_error_deg_per_n'][0]:.4g} deg/N at {d['frequencies_hz'][0]:.3g} Hz",
    ]
    if files:
        lines.append(f"wrote {next(iter(files.values()))}")
    return with_empty_platform_note(CommandResult(data, "\n".join(lines)), NAME, scenario)
