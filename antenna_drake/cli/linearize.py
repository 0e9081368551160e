"""``antenna-drake linearize``: the state-space model at a pose, for MATLAB (``.mat``), numpy (``.npz``) or JSON.

The open-loop plant (free or locked actuators) or, with ``--closed-loop``, the
sampled loop with the controller; see :mod:`antenna_drake.loop_analysis.linear_model`
for the signals. Nothing is computed before the arguments, the pose and the
output path are checked.
"""

from __future__ import annotations

from antenna_drake import kinematics as kin
from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    controller_config_for,
    finite_float,
    load_scenario_arg,
    with_empty_platform_note,
)
from antenna_drake.cli.outputs import claim_output_file
from antenna_drake.config.controllers import controller_name_of, controller_names
from antenna_drake.loop_analysis import linear_model as lm
from antenna_drake.loop_analysis.linear_model import FORMATS, load
from antenna_drake.loop_analysis.loop_transfer import parse_loop_break

NAME = "linearize"
HELP = ("write the linear state-space model (A, B, C, D) of the plant or, with --closed-loop, of the sampled loop at "
        "a pose, with named and unit-annotated signals: .mat (MATLAB ss), .npz or .json")


def add_arguments(parser):
    add_scenario_argument(parser)
    for a in ("roll", "pitch", "yaw"):
        parser.add_argument(f"--{a}-deg", type=finite_float(f"--{a}-deg", -90.0, 90.0), default=0.0,
                            help=f"{a} of the operating point from home, deg (default 0); must be in the workspace")
    parser.add_argument("--closed-loop", action="store_true",
                        help="the sampled closed loop with --controller (discrete, Ts = control period) "
                             "instead of the open-loop plant")
    parser.add_argument("--loop-break", type=_loop_break, default=None, metavar="drives|legN",
                        help="with --closed-loop: write the loop transfer L instead, broken where antenna-drake loop "
                             "breaks it: legN (N = 1..6, numbered as loop's worst_leg; single input and output, "
                             "MATLAB/Octave margin(sys) gives loop's margins) or drives (all six drive commands, "
                             "6 x 6); feedback(L, 1) / feedback(L, eye(6)) is the closed loop")
    parser.add_argument("--controller", default=None, choices=controller_names(), metavar="NAME",
                        help="controller of --closed-loop (default: the scenario's controller section, else cascade): " + ", ".join(controller_names()))
    parser.add_argument("--actuators", choices=("free", "locked"), default=None,
                        help="open loop: free drives (series-elastic legs, the closed loop's plant) or locked "
                             "(the modal model of Tables 3-4); default from the scenario's leg_model")
    parser.add_argument("--out", required=True, metavar="FILE" + "|".join(FORMATS),
                        help="output file; the format from its extension: " + ", ".join(FORMATS))
    parser.add_argument("--force", action="store_true",
                        help="replace an existing --out file that antenna-drake linearize wrote (never any other)")
    add_json_argument(parser)


def _loop_break(text: str) -> str:
    import argparse

    try:
        leg = parse_loop_break(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e).removeprefix(f"--loop-break {text}: ")) from None
    return "drives" if leg is None else f"leg{leg + 1}"


def _check_replaceable(path) -> None:
    """An existing --out must be a model this command wrote (its description says so)."""
    try:
        desc = str(load(path).get("description", ""))
    except Exception:  # noqa: BLE001 - any unreadable file is not ours
        desc = ""
    if not desc.startswith("antenna-drake "):
        raise UsageError(f"--out {path}: exists and was not written by antenna-drake linearize; --force replaces "
                         "only such files: remove it yourself")


def run(args) -> CommandResult:
    import numpy as np


    out = claim_output_file(args.out, force=args.force, suffixes=lm.FORMATS, marker=None)
    if out.exists():
        _check_replaceable(out)
    if args.controller is not None and not args.closed_loop:
        raise UsageError(f"--controller {args.controller} applies to --closed-loop only (the open-loop plant has no "
                         "controller); add --closed-loop or leave --controller out")
    if args.loop_break is not None and not args.closed_loop:
        raise UsageError(f"--loop-break {args.loop_break} applies to --closed-loop only (the loop it breaks is the "
                         "controller's); add --closed-loop")
    if args.closed_loop and args.actuators == "locked":
        raise UsageError("--closed-loop with --actuators locked: the closed loop drives the actuators; "
                         "leave --actuators out (the loop's plant has free, series-elastic drives)")
    scenario = load_scenario_arg(args)
    X = kin.pose_from_rpy_deg(args.roll_deg, args.pitch_deg, args.yaw_deg, home_pose=scenario.home_pose)
    kin.require_in_workspace(scenario.geometry(), X, "operating point")
    try:
        if args.closed_loop:
            cfg = controller_config_for(args.controller, scenario)
            args.controller = controller_name_of(cfg)
            if args.loop_break is not None:
                from antenna_drake.loop_analysis.loop_transfer import loop_transfer_model

                model = loop_transfer_model(scenario, X, cfg, loop_break=args.loop_break)
            else:
                model = lm.closed_loop_model(scenario, X, cfg)
        else:
            model = lm.open_loop_model(scenario, X, actuators=args.actuators)
    except ValueError as e:
        raise UsageError(str(e)) from None
    try:
        model.save(out)
    except OSError as e:
        raise UsageError(f"--out {out}: could not be written ({e.strerror or e}); nothing was replaced") from None
    summary = {"scenario": scenario.name, **model.summary(), "file": str(out)}
    if args.closed_loop:
        summary["controller"] = args.controller
    if args.loop_break is not None:
        summary["loop_break"] = args.loop_break
        summary["margins_by_antenna_drake_loop"] = model.loop_break["margins_by_antenna_drake_loop"]
    poles = summary["poles"]
    lam = np.linalg.eigvals(model.A)
    stable = bool(np.all(np.abs(lam) < 1.0)) if model.sample_time_s > 0 else bool(np.all(lam.real < 0))
    summary["stable"] = stable
    what = (f"loop transfer L broken at {args.loop_break} ({args.controller}, Ts {1e3 * model.sample_time_s:g} ms)"
            if args.loop_break is not None else
            f"closed loop ({args.controller}, Ts {1e3 * model.sample_time_s:g} ms)" if args.closed_loop
            else f"open-loop plant, {model.actuators} actuators")
    osc = [p for p in poles if p["frequency_hz"] > 1e-6 and abs(p["damping_ratio"]) < 1.0]
    s_cont = np.log(lam[np.abs(lam) > 1e-12].astype(complex)) / model.sample_time_s if model.sample_time_s > 0 else lam
    unstable = np.sort(s_cont.real[s_cont.real >= 0])[::-1]
    summary["num_unstable_poles"] = int(unstable.size)
    lines = [f"scenario {scenario.name}: {what} at roll {args.roll_deg:g}, pitch {args.pitch_deg:g}, "
             f"yaw {args.yaw_deg:g} deg",
             f"{model.A.shape[0]} states, {model.B.shape[1]} inputs, {model.C.shape[0]} outputs; "
             + ("asymptotically stable" if stable else
                f"{unstable.size} pole(s) with Re s >= 0, the fastest growing at {unstable[0]:.3g} 1/s"
                + (" (free drives at constant force: the legs' geometric stiffness under load; the closed "
                   "loop stabilises it)" if model.actuators == "free" and model.sample_time_s == 0 else "")),
             "lowest oscillatory poles (Hz / damping ratio): " + ", ".join(
                 f"{p['frequency_hz']:.4g}/{p['damping_ratio']:.3g}" for p in osc[:6]),
             f"wrote {out}"]
    if args.loop_break is not None:
        stable_note = ("L itself is " + ("stable; " if stable else f"unstable ({unstable.size} pole(s) outside "
                       "the unit circle, counted by the Nyquist criterion); ") +
                       f"{model.loop_break['closed_loop']} is the closed loop")
        lines.insert(2, stable_note)
        for leg, m in model.loop_break["margins_by_antenna_drake_loop"].items():
            lines.insert(-1, f"{leg}: gain margin {_num(m.get('gain_margin_db'))} dB at "
                             f"{_num(m.get('gain_margin_hz'))} Hz, phase margin {_num(m.get('phase_margin_deg'))} deg at "
                             f"{_num(m.get('phase_margin_hz'))} Hz (as antenna-drake loop computes them)")
    result = CommandResult(summary, "\n".join(lines))
    return with_empty_platform_note(result, NAME, scenario) if args.closed_loop else result


def _num(x) -> str:
    return "n/a" if x is None else f"{x:.4g}"
