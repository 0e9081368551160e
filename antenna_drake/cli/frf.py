"""``antenna-drake frf``: harmonic response of the platform along x, y or z."""

from __future__ import annotations

import math

from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
)
from antenna_drake.cli.modal import add_pose_arguments, analyse_from_args

NAME = "frf"
HELP = "harmonic response: displacement amplitude (mm) against frequency for a force at the platform centre"


def add_arguments(parser):
    add_scenario_argument(parser)
    parser.add_argument("--direction", choices=("x", "y", "z"), required=True, help="force direction (world axis)")
    parser.add_argument("--amplitude-n", type=finite_float("--amplitude-n", 0.0, math.inf, lo_open=True),
                        default=500.0, help="force amplitude, N, in (0, inf) (default 500)")
    parser.add_argument("--damping-ratio", type=finite_float("--damping-ratio", 0.0, 1.0, hi_open=True),
                        default=0.02, help="modal damping ratio in [0, 1) (default 0.02)")
    parser.add_argument("--physical-damping", action="store_true",
                        help="use the plant's own dampers instead of a modal damping ratio")
    parser.add_argument("--f-min-hz", type=finite_float("--f-min-hz", 0.0, math.inf), default=0.0,
                        help="lowest frequency, Hz, >= 0 (default 0)")
    parser.add_argument("--f-max-hz", type=finite_float("--f-max-hz", 0.0, math.inf, lo_open=True), default=100.0,
                        help="highest frequency, Hz, > --f-min-hz (default 100)")
    parser.add_argument("--num-frequencies", type=int, default=501, help="grid points, >= 2 (default 501)")
    add_pose_arguments(parser)
    add_json_argument(parser)


def run(args) -> CommandResult:
    from antenna_drake.analysis.frf import harmonic_response

    if not args.f_min_hz < args.f_max_hz:
        raise UsageError(f"--f-min-hz {args.f_min_hz:g} must be < --f-max-hz {args.f_max_hz:g} "
                         f"(the frequency range must be non-empty)")
    if args.num_frequencies < 2:
        raise UsageError(f"--num-frequencies = {args.num_frequencies} is outside the allowed range [2, inf)")
    an, m = analyse_from_args(args)
    r = harmonic_response(m, directions=(args.direction,), amplitude_n=args.amplitude_n,
                          damping_ratio=args.damping_ratio, damping="physical" if args.physical_damping else "modal",
                          f_min_hz=args.f_min_hz, f_max_hz=args.f_max_hz, num_frequencies=args.num_frequencies)
    data = {
        "scenario": an.scenario.name, "direction": args.direction, "roll_deg": args.roll_deg,
        "pitch_deg": args.pitch_deg, "leg_stiffness_n_per_m": m.leg_stiffness_n_per_m, "method": m.method,
        "amplitude_n": r.amplitude_n, "damping": r.damping, "damping_ratio": r.damping_ratio,
        "peak_amplitude_mm": float(r.peak_amplitude_mm[0]), "peak_frequency_hz": float(r.peak_frequency_hz[0]),
        "peaks": r.peaks[0],
        "grid_50_per_decade_peak_amplitude_mm": float(r.grid_peak_amplitude_mm[0]),
        "grid_50_per_decade_peak_frequency_hz": float(r.grid_peak_frequency_hz[0]),
        "static_mm": float(r.static_mm[0]),
        "frequencies_hz": r.frequencies_hz, "amplitude_mm": r.amplitude_mm[0],
    }
    lines = [
        f"scenario {an.scenario.name}, force {r.amplitude_n:g} N along {args.direction} at the platform centre, "
        f"roll {args.roll_deg:g} deg, pitch {args.pitch_deg:g} deg, leg stiffness {m.leg_stiffness_n_per_m:.4g} N/m",
        f"damping: {r.damping}" + (f" (ratio {r.damping_ratio:g})" if r.damping == "modal" else ""),
        f"peak (exact)          {r.peak_amplitude_mm[0]:.5g} mm at {r.peak_frequency_hz[0]:.5g} Hz",
        f"peak (50/decade grid) {r.grid_peak_amplitude_mm[0]:.5g} mm at {r.grid_peak_frequency_hz[0]:.5g} Hz",
        f"static (0 Hz)         {r.static_mm[0]:.5g} mm",
        "resonance peaks: " + (", ".join(f"{p['amplitude_mm']:.4g} mm at {p['frequency_hz']:.4f} Hz"
                                         for p in r.peaks[0]) or "none in range"),
    ]
    return CommandResult(data, "\n".join(lines))
