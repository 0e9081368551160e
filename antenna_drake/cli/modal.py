"""``antenna-drake modal``: natural frequencies and mode labels at a pose.

``--out FILE.csv`` writes the modes as a plain table (one row per mechanism
mode): ``mode, frequency_hz, damping_ratio, label`` and the normalised mode
shape ``shape_x_m, shape_y_m, shape_z_m`` (translation of the platform centre
C) and ``shape_roll_rad, shape_pitch_rad, shape_yaw_rad`` (small rotation
about the world x, y, z axes), as in the JSON ``mode_shapes``.
"""

from __future__ import annotations

import numpy as np

from antenna_drake.analysis.defaults import MODAL_DAMPING_RATIO
from antenna_drake.analysis.modal import ModalAnalyser, pose_from_angles, require_statically_stable
from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    load_scenario_arg,
)
from antenna_drake.cli.outputs import (
    add_output_file_arguments,
    claim_output_file,
    csv_text,
    strict_json,
    write_output_file,
)
from antenna_drake.config.plausibility import MIN_STIFFNESS_N_PER_M
from antenna_drake.config.scenario import MAX_STIFFNESS_N_PER_M

NAME = "modal"
HELP = "modal analysis at a pose: natural frequencies, damping ratios, mode shapes and labels"
TABLE_COLUMNS = ["mode", "frequency_hz", "damping_ratio", "label", "shape_x_m", "shape_y_m", "shape_z_m",
                 "shape_roll_rad", "shape_pitch_rad", "shape_yaw_rad"]
TABLE_MARKER = ",".join(TABLE_COLUMNS[:4])


def add_pose_arguments(parser) -> None:
    """--roll-deg, --pitch-deg, --leg-stiffness, --method (shared with ``frf``)."""

    parser.add_argument("--roll-deg", type=finite_float("--roll-deg", -90.0, 90.0, lo_open=True, hi_open=True),
                        default=0.0, help="platform roll from the initial position, deg, in (-90, 90) (default 0)")
    parser.add_argument("--pitch-deg", type=finite_float("--pitch-deg", -90.0, 90.0, lo_open=True, hi_open=True),
                        default=0.0, help="platform pitch from the initial position, deg, in (-90, 90) (default 0)")
    parser.add_argument("--leg-stiffness", type=finite_float("--leg-stiffness", MIN_STIFFNESS_N_PER_M,
                                                             MAX_STIFFNESS_N_PER_M),
                        default=None, metavar="N_PER_M",
                        help=f"axial leg stiffness, N/m, in [{MIN_STIFFNESS_N_PER_M:g}, {MAX_STIFFNESS_N_PER_M:g}] "
                             f"(default: the scenario's)")
    parser.add_argument("--method", choices=("linearize", "rigid_loop"), default="linearize",
                        help="Drake Linearize of the bushing plant (default) or the rigid-loop model")


def add_arguments(parser):
    add_scenario_argument(parser)
    add_pose_arguments(parser)
    add_output_file_arguments(parser, "FILE.csv", "also write the modes as a CSV table (module doc of "
                              "antenna_drake.cli.modal: frequencies, damping, labels, mode shapes)")
    add_json_argument(parser)


def modal_table_rows(result) -> list[list]:
    """Rows of the ``--out`` table (columns ``TABLE_COLUMNS``) of a ModalResult."""
    return [[j + 1, float(result.frequencies_hz[j]), float(result.damping_ratios[j]), result.labels[j],
             *map(float, result.mode_shapes[:, j])] for j in range(result.frequencies_hz.size)]


def analyse_from_args(args):
    """(analyser, ModalResult) for the parsed pose options; bad poses raise WorkspaceError."""
    scenario = load_scenario_arg(args)
    an = ModalAnalyser(scenario)
    X = pose_from_angles(an, args.roll_deg, args.pitch_deg)
    try:
        return an, require_statically_stable(an.analyse(X, leg_stiffness=args.leg_stiffness, method=args.method))
    except ValueError as e:
        from antenna_drake.kinematics import WorkspaceError

        if isinstance(e, WorkspaceError):
            raise UsageError(f"--roll-deg {args.roll_deg:g} --pitch-deg {args.pitch_deg:g}: {e}") from None
        raise


def run(args) -> CommandResult:
    out = None if args.out is None else claim_output_file(args.out, force=args.force, suffixes=(".csv",),
                                                          marker=TABLE_MARKER)
    an, r = analyse_from_args(args)
    data = {"scenario": an.scenario.name, "roll_deg": args.roll_deg, "pitch_deg": args.pitch_deg, **r.summary()}
    if out is not None:
        data["output_path"] = str(write_output_file(out, csv_text(TABLE_COLUMNS, modal_table_rows(r))))
    data = strict_json(data, {"lowest_closure_mode_hz": "the rigid-loop model has no closure modes",
                              "separation_ratio": "the rigid-loop model has no closure modes"})
    lines = [
        f"scenario {an.scenario.name}, roll {args.roll_deg:g} deg, pitch {args.pitch_deg:g} deg, "
        f"leg stiffness {r.leg_stiffness_n_per_m:.4g} N/m, method {r.method}",
        f"{'mode':>4} {'frequency_hz':>13} {'damping':>9}  label    shape [x y z, r*roll r*pitch r*yaw] (unit norm, r = platform joint radius)",
    ]
    for j in range(r.frequencies_hz.size):
        sh = r.mode_shapes[:, j] * np.array([1, 1, 1] + [an.geometry.characteristic_length_m] * 3)
        lines.append(f"{j + 1:>4} {r.frequencies_hz[j]:>13.4f} {r.damping_ratios[j]:>9.2e}  {r.labels[j]:<8} "
                     + " ".join(f"{v:6.3f}" for v in sh))
    if np.isfinite(r.lowest_closure_mode_hz):
        lines.append(f"lowest closure (bushing) mode {r.lowest_closure_mode_hz:.1f} Hz, "
                     f"separation ratio {r.separation_ratio:.1f}")
    else:
        lines.append("rigid-loop model: no closure modes")
    lines.append(f"equilibrium residual {r.equilibrium_residual_n:.2e} N; leg forces "
                 + ", ".join(f"{v:.1f}" for v in r.leg_forces_n) + " N")
    lines.append("damping: the plant's physical damping (leg and bushing dampers); `antenna-drake frf` adds a "
                 f"structural damping ratio per mode (--damping-ratio, default {MODAL_DAMPING_RATIO:g})")
    if out is not None:
        lines.append(f"wrote {out}")
    return CommandResult(data, "\n".join(lines))
