"""``antenna-drake frf``: harmonic response of the platform along x, y or z.

Range: ``--f-min-hz`` (default 0) to ``--f-max-hz``; without ``--f-max-hz``
the range ends at twice the highest mechanism mode at that pose, rounded up
to two significant digits (:func:`antenna_drake.analysis.frf.default_f_max_hz`;
350 Hz for the default scenario at the initial position). When the largest
response lies at the end of the range, a warning goes to stderr and to the
JSON key ``warnings``.

``--out FILE.csv`` writes ``frequency_hz, amplitude_<d>_mm, phase_<d>_deg``
(d the direction): the displacement amplitude along the force and its phase
relative to the force (deg, in (-180, 180]; the displacement lags by -phase).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from antenna_drake.analysis.defaults import HARMONIC_FORCE_N, MODAL_DAMPING_RATIO
from antenna_drake.analysis.frf import default_f_max_hz, harmonic_response
from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
)
from antenna_drake.cli.modal import add_pose_arguments, analyse_from_args
from antenna_drake.cli.outputs import (
    add_output_file_arguments,
    claim_output_file,
    csv_text,
    strict_json,
    write_output_file,
)

NAME = "frf"
HELP = "harmonic response: displacement amplitude (mm) and phase against frequency for a force at the platform centre"
MAX_FREQUENCY_HZ = 1.0e6
MAX_AMPLITUDE_N = 1.0e9
MAX_NUM_FREQUENCIES = 100_000
TABLE_MARKER = "frequency_hz,amplitude_"


def _num_frequencies(text: str) -> int:
    import argparse

    v = finite_float("--num-frequencies", 2, MAX_NUM_FREQUENCIES)(text)
    if not v.is_integer():
        raise argparse.ArgumentTypeError(f"--num-frequencies must be a whole number; got '{text}'")
    return int(v)


def add_arguments(parser):
    add_scenario_argument(parser)
    parser.add_argument("--direction", choices=("x", "y", "z"), required=True, help="force direction (world axis)")
    parser.add_argument("--amplitude-n", type=finite_float("--amplitude-n", 0.0, MAX_AMPLITUDE_N, lo_open=True),
                        default=HARMONIC_FORCE_N,
                        help=f"force amplitude, N, in (0, {MAX_AMPLITUDE_N:g}] (default {HARMONIC_FORCE_N:g})")
    parser.add_argument("--damping-ratio", type=finite_float("--damping-ratio", 0.0, 1.0, hi_open=True),
                        default=None,
                        help=f"modal damping ratio in [0, 1) (default {MODAL_DAMPING_RATIO:g}); not with "
                             f"--physical-damping")
    parser.add_argument("--physical-damping", action="store_true",
                        help="use the plant's own dampers instead of a modal damping ratio (not with "
                             "--damping-ratio)")
    # Its upper bound is the range check: --f-min-hz < --f-max-hz <= MAX_FREQUENCY_HZ.
    parser.add_argument("--f-min-hz", type=finite_float("--f-min-hz", 0.0, math.inf), default=0.0,
                        help="lowest frequency, Hz, >= 0 and < --f-max-hz (default 0)")
    parser.add_argument("--f-max-hz", type=finite_float("--f-max-hz", 0.0, MAX_FREQUENCY_HZ, lo_open=True),
                        default=None,
                        help=f"highest frequency, Hz, in (0, {MAX_FREQUENCY_HZ:g}], > --f-min-hz (default: twice the "
                             f"highest mechanism mode at the pose, rounded up to two significant digits)")
    parser.add_argument("--num-frequencies", type=_num_frequencies, default=501,
                        help=f"grid points in [2, {MAX_NUM_FREQUENCIES}] (default 501)")
    add_pose_arguments(parser)
    add_output_file_arguments(parser, "FILE.csv", "also write frequency, amplitude and phase as a CSV table")
    add_json_argument(parser)


def run(args) -> CommandResult:
    if args.physical_damping and args.damping_ratio is not None:
        raise UsageError(f"--damping-ratio {args.damping_ratio:g} applies to modal damping; --physical-damping uses "
                         "the plant's own dampers: give one of them")
    if args.damping_ratio is None:
        args.damping_ratio = MODAL_DAMPING_RATIO
    if args.f_max_hz is not None and not args.f_min_hz < args.f_max_hz:
        raise UsageError(f"--f-min-hz {args.f_min_hz:g} must be < --f-max-hz {args.f_max_hz:g} "
                         f"(the frequency range must be non-empty)")
    out = None if args.out is None else claim_output_file(args.out, force=args.force, suffixes=(".csv",),
                                                          marker=TABLE_MARKER)
    an, m = analyse_from_args(args)
    f_max = default_f_max_hz(m) if args.f_max_hz is None else args.f_max_hz
    if not args.f_min_hz < f_max:
        raise UsageError(f"--f-min-hz {args.f_min_hz:g} must be < the default --f-max-hz {f_max:g} (twice the "
                         f"highest mechanism mode); give --f-max-hz")
    r = harmonic_response(m, directions=(args.direction,), amplitude_n=args.amplitude_n,
                          damping_ratio=args.damping_ratio, damping="physical" if args.physical_damping else "modal",
                          f_min_hz=args.f_min_hz, f_max_hz=f_max, num_frequencies=args.num_frequencies)
    warnings = r.range_end_warnings()
    if warnings:
        warnings = [w + f" (highest mechanism mode {m.frequencies_hz[-1]:.4g} Hz)" for w in warnings]
    for w in warnings:
        print(f"antenna-drake frf: warning: {w}", file=sys.stderr)
    d = args.direction
    data = {
        "scenario": an.scenario.name, "direction": d, "roll_deg": args.roll_deg,
        "pitch_deg": args.pitch_deg, "leg_stiffness_n_per_m": m.leg_stiffness_n_per_m, "method": m.method,
        "amplitude_n": r.amplitude_n, "damping": r.damping, "damping_ratio": r.damping_ratio,
        "f_min_hz": float(r.frequencies_hz[0]), "f_max_hz": float(r.frequencies_hz[-1]),
        "f_max_rule": "given" if args.f_max_hz is not None else "twice the highest mechanism mode",
        "mechanism_frequencies_hz": m.frequencies_hz,
        "peak_amplitude_mm": float(r.peak_amplitude_mm[0]), "peak_frequency_hz": float(r.peak_frequency_hz[0]),
        "peaks": r.peaks[0],
        "grid_50_per_decade_peak_amplitude_mm": float(r.grid_peak_amplitude_mm[0]),
        "grid_50_per_decade_peak_frequency_hz": float(r.grid_peak_frequency_hz[0]),
        "static_mm": float(r.static_mm[0]),
        "frequencies_hz": r.frequencies_hz, "amplitude_mm": r.amplitude_mm[0], "phase_deg": r.phase_deg[0],
        "warnings": warnings,
    }
    if out is not None:
        rows = np.column_stack([r.frequencies_hz, r.amplitude_mm[0], r.phase_deg[0]]).tolist()
        text = csv_text(["frequency_hz", f"amplitude_{d}_mm", f"phase_{d}_deg"], rows)
        data["output_path"] = str(write_output_file(out, text))
    no_grid = (f"the 50-per-decade grid has no point in [{max(r.frequencies_hz[0], 1e-3):g}, "
               f"{r.frequencies_hz[-1]:g}] Hz")
    data = strict_json(data, {"grid_50_per_decade_peak_amplitude_mm": no_grid,
                              "grid_50_per_decade_peak_frequency_hz": no_grid})
    grid = (f"{r.grid_peak_amplitude_mm[0]:.5g} mm at {r.grid_peak_frequency_hz[0]:.5g} Hz"
            if np.isfinite(r.grid_peak_amplitude_mm[0]) else "none (" + no_grid + ")")
    lines = [
        f"scenario {an.scenario.name}, force {r.amplitude_n:g} N along {d} at the platform centre, "
        f"roll {args.roll_deg:g} deg, pitch {args.pitch_deg:g} deg, leg stiffness {m.leg_stiffness_n_per_m:.4g} N/m",
        f"damping: {r.damping}" + (f" (ratio {r.damping_ratio:g})" if r.damping == "modal" else ""),
        f"range {r.frequencies_hz[0]:g} to {r.frequencies_hz[-1]:g} Hz ({data['f_max_rule']}), "
        f"{r.frequencies_hz.size} points; mechanism modes "
        + ", ".join(f"{f:.4g}" for f in m.frequencies_hz) + " Hz",
        f"peak (exact)          {r.peak_amplitude_mm[0]:.5g} mm at {r.peak_frequency_hz[0]:.5g} Hz",
        f"peak (50/decade grid) {grid}",
        f"static (0 Hz)         {r.static_mm[0]:.5g} mm",
        "resonance peaks: " + (", ".join(f"{p['amplitude_mm']:.4g} mm at {p['frequency_hz']:.4f} Hz"
                                         for p in r.peaks[0]) or "none in range"),
    ]
    if out is not None:
        lines.append(f"wrote {out}")
    return CommandResult(data, "\n".join(lines))
