"""``antenna-drake loop``: closed-loop linear analysis (stability, margins, poles, wind disturbance response)."""

from __future__ import annotations

import math

import numpy as np

from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    whole_number,
    with_empty_platform_note,
)
from antenna_drake.cli.outputs import add_output_file_arguments, claim_output_file, write_output_file

NAME = "loop"
HELP = ("closed-loop linear analysis of the sampled controller on the series-elastic plant: stability, gain and "
        "phase margins (worst leg, loop broken at the drive command), sensitivity peak, poles, wind response")
MAX_NUM_FREQUENCIES = 5000
#: How every --out table of this command starts (recognises the files --force may replace).
TABLE_MARKER = "# antenna-drake loop "


def add_arguments(parser):
    from antenna_drake.config.controllers import controller_names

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
    add_output_file_arguments(parser, "FILE.csv", "write the Bode data of the worst leg's loop (and the "
                                                  "disturbance response) as CSV")
    add_json_argument(parser)


def run(args) -> CommandResult:
    from antenna_drake.cli.common import controller_config_for, load_scenario_arg
    from antenna_drake.config.controllers import controller_name_of
    from antenna_drake.loop_analysis.loop import analyse, bode_table, build_loop_model, discrete_loop
    from antenna_drake.progress import progress_enabled, stages

    out = None if args.out is None else claim_output_file(args.out, force=args.force, suffixes=(".csv",),
                                                          marker=TABLE_MARKER)
    scenario = load_scenario_arg(args)
    cfg = controller_config_for(args.controller, scenario)
    args.controller = controller_name_of(cfg)
    try:
        # weights: the analysis (margins of six legs, poles, disturbance response) takes most of the time
        with stages(["model", "analysis"], "loop", progress_enabled(args), weights=(1, 20)) as bar:
            with bar.stage("model"):
                cl, ctx, setup = build_loop_model(scenario, cfg, model_scale=args.model_scale)
            T = float(cl.controller.period_s)
            f = np.geomspace(0.01, 0.49 / T, args.num_frequencies)
            with bar.stage("analysis"):
                r = analyse(cl, ctx, direction_deg=args.wind_direction_deg, f_hz=f)
    except ValueError as e:
        raise UsageError(str(e)) from None
    data = {"scenario": scenario.name, "controller": args.controller, **setup,
            **{k: r[k] for k in ("stable", "gain_margin_db", "phase_margin_deg", "sensitivity_peak_db", "worst_leg",
                                 "closed_loop_poles", "lightest_pole", "disturbance_response", "control_period_s",
                                 "num_states", "per_leg")},
            "derived_gains": cl.controller.gains() if hasattr(cl.controller, "gains") else {}}
    for k in ("gain_margin_db", "phase_margin_deg"):
        if not math.isfinite(data[k]):
            data[k + "_reason"] = "no crossover below the Nyquist frequency"
            data[k] = None
    files = {}
    if out is not None:
        b = bode_table(discrete_loop(cl, ctx), r["worst_leg"] - 1, f)
        d = r["disturbance_response"]
        rows = ["frequency_hz,loop_magnitude_db,loop_phase_deg,pointing_error_deg_per_n,position_error_m_per_n"]
        for i, fi in enumerate(f):
            cells = (fi, b["magnitude_db"][i], b["phase_deg"][i], d["max_rotation_error_deg_per_n"][i],
                     d["position_error_m_per_n"][i])
            rows.append(",".join(repr(float(x)) if math.isfinite(float(x)) else "" for x in cells))
        write_output_file(out, f"{TABLE_MARKER}--scenario {scenario.name} --controller {args.controller}: "
                               f"worst leg {r['worst_leg']} broken at its drive command\n" + "\n".join(rows) + "\n")
        files["bode_csv"] = str(out)
    data["files"] = files
    lp = r["lightest_pole"]
    d = r["disturbance_response"]
    kmax = int(np.argmax(d["max_rotation_error_deg_per_n"]))
    lines = [
        f"scenario {scenario.name}, controller {args.controller}, {r['num_states']} states, period "
        f"{1e3 * r['control_period_s']:g} ms",
        f"stable {r['stable']}; worst leg {r['worst_leg']}: gain margin {r['gain_margin_db']:.3g} dB, "
        f"phase margin {r['phase_margin_deg']:.3g} deg, sensitivity peak {r['sensitivity_peak_db']:.3g} dB",
        f"lightest closed-loop pole {lp['frequency_hz']:.4g} Hz, damping ratio {lp['damping_ratio']:.3g}",
        f"wind disturbance: peak {d['max_rotation_error_deg_per_n'][kmax]:.3g} deg/N at "
        f"{d['frequencies_hz'][kmax]:.3g} Hz, "
        f"static {d['max_rotation_error_deg_per_n'][0]:.3g} deg/N",
    ]
    if files:
        lines.append(f"wrote {files['bode_csv']}")
    return with_empty_platform_note(CommandResult(data, "\n".join(lines)), NAME, scenario)
