"""``antenna-drake forces``: maximum actuator forces over a roll or pitch swing (paper Table 2).

Every sample is judged against the scenario's actuator limits (force ``legs.force_limit_n``, or the drive's
torque-speed envelope at the sample's speed where ``actuator.drive_envelope`` is ``torque_speed``, nut speed
``actuator.speed_limit_m_s`` against the leg length rate, stroke ``legs.length_min_m``/``length_max_m``):
the JSON gives ``samples_beyond_limits`` (a count), ``within_limits`` (every sample inside) and the legs
beyond a limit; ``--out FILE.csv`` writes the samples with a ``within_limits`` column.
"""

from __future__ import annotations

from antenna_drake import kinematics as kin
from antenna_drake import motion
from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    load_scenario_arg,
)
from antenna_drake.cli.outputs import add_output_file_arguments, claim_output_file, csv_text, write_output_file
from antenna_drake.loads import DEFAULT_BLOCK_SIZE_M
from antenna_drake.paper.forces import paper_row
from antenna_drake.paper.tables import format_table2
from antenna_drake.sizing import actuator_limits

#: How every --out table of this command starts (recognises the files --force may replace).
TABLE_MARKER = "time_s,leg1_force_n,"

NAME = "forces"
HELP = ("actuator forces of the six legs over a sinusoidal roll or pitch swing (closed-form Newton-Euler "
        "model): maximum |force| per leg, like the paper's Table 2")


def add_arguments(parser):
    add_scenario_argument(parser)
    parser.add_argument("--motion", choices=sorted(motion.AXES), default="roll",
                        help="swing about roll or pitch from the initial position (default roll)")
    parser.add_argument("--amplitude-deg", type=finite_float("--amplitude-deg", 0.0, 60.0),
                        default=motion.DEFAULT_AMPLITUDE_DEG, metavar="A",
                        help=f"swing amplitude in deg, [0, 60] (default {motion.DEFAULT_AMPLITUDE_DEG:g})")
    parser.add_argument("--period-s", type=finite_float("--period-s", 0.01, 1e4),
                        default=motion.DEFAULT_PERIOD_S, metavar="T",
                        help=f"swing period in s, [0.01, 1e4] (default {motion.DEFAULT_PERIOD_S:g}); "
                             "theta(t) = A sin(2 pi t / T) over one period")
    parser.add_argument("--load-kg", type=finite_float("--load-kg", 0.0, 1e6), default=None, metavar="M",
                        help="REPLACES the scenario's payload mass, kg, [0, 1e6] (default: the payload as it is): a "
                             "payload keeps its shape (centre of mass, inertia scaled); a scenario without payload "
                             "gets the default block (uniform 1.5 x 1.5 x 1.0 m, centre of mass 0.5 m above C, as "
                             "paper_10t); the JSON says which (load_semantics, load_geometry)")
    parser.add_argument("--added-load-kg", type=finite_float("--added-load-kg", 0.0, 1e6, lo_open=True), default=None,
                        metavar="M",
                        help="ADDS a rigid load of M kg, (0, 1e6], to the scenario's payload (masses add, mass-weighted "
                             "centre of mass, parallel-axis inertia): a uniform block of --load-size-m whose centre of "
                             "mass is --load-com-height-m above C")
    parser.add_argument("--load-com-height-m", type=finite_float("--load-com-height-m", -5.0, 5.0), default=None,
                        metavar="H",
                        help="centre-of-mass height of the added load above C, m, [-5, 5] (default: half the block's "
                             "height, 0.5 m for the default block standing on the platform at C's height: assumed)")
    parser.add_argument("--load-size-m", default=None, metavar="LX,LY,LZ",
                        help="edge lengths of the added uniform block, m (default 1.5,1.5,1.0, assumed)")
    parser.add_argument("--profile", choices=("sine", "ramp"), default="sine",
                        help="sine: A sin(2 pi t / T) over one period (default); ramp: one-way move 0 -> A, rest to "
                             "rest, over T/2 (the reading of Table 2 supported by hypothesis H3)")
    parser.add_argument("--samples", type=int, default=motion.DEFAULT_SAMPLES, metavar="N",
                        help=f"time samples over the period, [2, 1000000] (default {motion.DEFAULT_SAMPLES})")
    add_output_file_arguments(parser, "FILE.csv", "write every sample (time, leg forces, leg speeds, "
                                                  "within_limits) as CSV")
    add_json_argument(parser)


def _parse_size(text):
    if text is None:
        return DEFAULT_BLOCK_SIZE_M
    try:
        vals = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise UsageError(f"--load-size-m {text}: must be three comma-separated lengths in m") from None
    if len(vals) != 3 or not all(0.0 < v <= 100.0 for v in vals):
        raise UsageError(f"--load-size-m {text}: must be three lengths in (0, 100] m")
    return vals


def run(args) -> CommandResult:
    if not 2 <= args.samples <= 1_000_000:
        raise UsageError(f"--samples = {args.samples} is outside the allowed range [2, 1000000]")
    if args.added_load_kg is None and (args.load_com_height_m is not None or args.load_size_m is not None):
        raise UsageError("--load-com-height-m / --load-size-m describe an added load: give --added-load-kg M")
    if args.added_load_kg is not None and args.load_kg is not None:
        raise UsageError("--load-kg replaces the payload, --added-load-kg adds to it: give one of them")
    size = _parse_size(args.load_size_m)
    out = None if args.out is None else claim_output_file(args.out, force=args.force, suffixes=(".csv",),
                                                          marker=TABLE_MARKER)
    scenario = load_scenario_arg(args)
    added = None
    if args.added_load_kg is not None:
        from antenna_drake.loads import add_load, block_load

        added = block_load(args.added_load_kg, size, args.load_com_height_m)
        scenario = add_load(scenario, added)
    profile = motion.SwingProfile(args.motion, args.amplitude_deg, args.period_s, args.profile)
    result = motion.force_study(scenario, profile, args.load_kg, args.samples)
    case = args.added_load_kg if added is not None else result.load_kg
    result.paper_max_force_n = paper_row(args.motion, case, args.amplitude_deg)
    d = result.to_dict()
    if added is not None:
        d.update({"load_semantics": "add", "added_load_kg": added.mass_kg, "added_load": added.to_dict()})
    elif args.load_kg is None:
        d["load_semantics"] = "scenario"
    semantics = {"replace": "payload mass REPLACED", "add": "load ADDED to the payload",
                 "scenario": "the scenario's payload"}[d["load_semantics"]]
    geometry = d.get("load_geometry") or (added.description if added is not None else "")
    speed, inside, judged = _limits(scenario, result)
    d.update(judged)
    lines = [
        f"load: {semantics}" + (f" ({geometry})" if geometry else "") + f"; payload {result.load_kg:g} kg",
        "time of max (s) " + " ".join(f"{v:9.3f}" for v in result.time_of_max_s),
        "static (N)      " + " ".join(f"{v:9.1f}" for v in result.static_force_n),
        "peak speed (m/s)" + " ".join(f"{v:9.4f}" for v in judged["peak_leg_speed_m_s"]),
        f"limits: force {judged['force_limit_n']:g} N, speed {judged['speed_limit_m_s']:g} m/s: "
        + ("every sample within limits" if judged["within_limits"] else
           f"{judged['samples_beyond_limits']} of {inside.size} samples BEYOND A LIMIT (legs "
           f"{', '.join(str(i) for i in judged['legs_beyond_limits'])}; first at t = "
           f"{judged['first_time_beyond_limits_s']:.3f} s)"),
    ]
    if judged["tension_legs"]:
        lines.append(f"tension: legs {', '.join(str(i) for i in judged['tension_legs'])} pull at some time (min force "
                     f"{float(result.tau_n.min()):.1f} N)")
    if out is not None:
        cols = (["time_s"] + [f"leg{i + 1}_force_n" for i in range(6)] + [f"leg{i + 1}_speed_m_s" for i in range(6)]
                + ["within_limits"])
        rows = [[t, *f, *v, int(ok)] for t, f, v, ok in zip(result.t_s.tolist(), result.tau_n.tolist(),
                                                             speed.tolist(), inside.tolist())]
        d["output_path"] = str(write_output_file(out, csv_text(cols, rows)))
        lines.append(f"wrote {d['output_path']}")
    text = format_table2([result]) + "\n" + "\n".join(lines)
    return CommandResult(d, text)


def _limits(scenario, result):
    """(leg speeds (N, 6) m/s, within_limits (N,), JSON keys) of a force study against the scenario's limits."""
    import numpy as np

    speed = kin.leg_rates(scenario.geometry(), result.X, result.V).length_rates
    L = kin.leg_lengths(scenario.geometry(), result.X)
    lim = actuator_limits(scenario)  # the drive's force range at each speed (its torque-speed envelope)
    lo, hi = lim.force_range_at(speed)
    f_lim, v_lim = lim.force_limit_n, lim.speed_limit_m_s
    F = result.tau_n
    ok_leg = ((F >= lo) & (F <= hi) & (np.abs(speed) <= v_lim)
              & (L >= scenario.legs.length_min_m) & (L <= scenario.legs.length_max_m))
    inside = np.all(ok_leg, axis=1)
    out = np.flatnonzero(~inside)
    return speed, inside, {
        "force_limit_n": f_lim, "speed_limit_m_s": v_lim, "drive_envelope": lim.force_limit_source,
        "within_limits": bool(inside.all()),
        "samples_beyond_limits": int(out.size), "num_samples": int(inside.size),
        "legs_beyond_limits": [int(i) + 1 for i in np.flatnonzero(~ok_leg.all(axis=0))],
        "first_time_beyond_limits_s": float(result.t_s[out[0]]) if out.size else None,
        "peak_leg_speed_m_s": np.abs(speed).max(axis=0).tolist(),
        "tension_legs": [int(i) + 1 for i in np.flatnonzero(result.tau_n.min(axis=0) < 0.0)],
    }
