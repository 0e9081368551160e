"""``antenna-drake sweep``: a design-space sweep into one CSV file (resumable, local or on dask)."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from antenna_drake import sweep as sw
from antenna_drake.analysis.defaults import HARMONIC_FORCE_N, MODAL_DAMPING_RATIO
from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    load_scenario_arg,
)
from antenna_drake.outputs.files import lstat_or_none, read_regular_prefix
from antenna_drake.outputs.formats import is_antenna_drake_png
from antenna_drake.parameters import help_table
from antenna_drake.progress import add_progress_arguments, progress_enabled
from antenna_drake.sweep.dask_client import quiet_distributed

NAME = "sweep"
HELP = ("sweep pose / stiffness / payload / geometry parameters (grid or seeded random) and write "
        "kinematic, force, modal and harmonic metrics per sample to a CSV file")

#: Library field names (antenna_drake.sweep errors) -> the flags of this command.
FLAGS = {
    "grid axis": "--grid", "random axis": "--random", "axes": "--grid/--random", "samples": "--samples",
    "seed": "--seed", "chunk_size": "--chunk-size", "workers": "--workers", "metrics": "--metrics",
    "dynamic_forces.swing_rate_deg_s": "--swing-rate-deg-s", "dynamic_forces.swing_accel_deg_s2":
    "--swing-accel-deg-s2", "modal.method": "--modal-method", "harmonic.method": "--modal-method",
    "harmonic.amplitude_n": "--frf-amplitude-n", "harmonic.damping_ratio": "--frf-damping-ratio",
    "harmonic.f_max_hz": "--frf-max-hz", "tracking.maneuver": "--tracking-maneuver",
    "tracking.duration_s": "--tracking-duration-s", "scheduler": "--scheduler", "security": "--security",
    "timeout_s": "--timeout-s", "out": "--out",
}


def _positive_int(name: str, hi: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a whole number; got '{text}'") from None
        if not 1 <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} = {v} is outside the allowed range [1, {hi}]")
        return v

    return parse


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seed must be a whole number; got '{text}'") from None
    if not 0 <= v < 2**63:
        raise argparse.ArgumentTypeError(f"--seed = {v} is outside the allowed range [0, 2^63)")
    return v


def _epilog() -> str:
    import re
    import textwrap


    def first_line(cls) -> str:
        line = (cls.__doc__ or "").strip().splitlines()[0]
        return re.sub(r":\w+:`~?([^`]+)`", r"\1", line)

    metrics = "\n".join(f"  {n:<15} {first_line(c)}" for n, c in sw.METRICS.items())  # as registered now (plug-ins too)
    limits = textwrap.fill(
        "within_limits (the last column): 1 where an ok sample keeps every limit its metrics check (leg "
        "lengths, the static and dynamic force maxima and the closed loop's force against the drive's peak force, its "
        "nut speed against actuator.speed_limit_m_s), 0 beyond one; the JSON counts them (samples_beyond_limits).",
        width=100)
    status = textwrap.fill(
        "exit status: 0 done; 2 bad input or a refused output path (before any work); 3 the Dask cluster lost "
        "its workers or its scheduler; 1 a file could not be written mid-run; 130/143 Ctrl-C/SIGTERM. After 1, 3, "
        "130 and 143 the finished chunks stay in FILE.parts/: rerun the same command to resume.", width=100)
    return ("parameters (--grid NAME=START:STOP:COUNT, --random NAME=LO:HI; name, allowed range, meaning):\n"
            f"{help_table()}\n\nmetrics (--metrics):\n{metrics}\n\n{limits}\n\n{status}")


def add_arguments(parser):
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = _epilog()
    parser.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                        help="grid axis (repeatable; Cartesian product); the parameters are listed below")
    parser.add_argument("--random", action="append", default=[], metavar="NAME=LO:HI",
                        help="uniformly sampled parameter (repeatable), with --samples and --seed")
    parser.add_argument("--samples", type=_positive_int("--samples", 10_000_000), default=0,
                        help="number of random draws (with --random)")
    parser.add_argument("--seed", type=_seed, default=0, help="seed of the random draws (default 0)")
    parser.add_argument("--metrics", default=None, metavar="LIST",
                        help=f"comma-separated metrics (available: {', '.join(sw.METRICS)}; kinematics is always "
                             "included; default: all but tracking, which runs one closed-loop simulation per scenario)")
    parser.add_argument("--out", required=True, metavar="FILE.csv",
                        help="result file (CSV); with --force only a sweep result antenna-drake wrote is replaced")
    parser.add_argument("--workers", type=_positive_int("--workers", 256), default=1,
                        help="local worker processes, this one included (default 1); extra ones start only when "
                             "the measured cost says they pay")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on an existing dask.distributed cluster, e.g. tcp://10.0.0.5:8786 or "
                             "tls://10.0.0.5:8786 (with --security)")
    parser.add_argument("--security", default=None, metavar="FILE.yaml",
                        help="Dask TLS settings for a tls:// scheduler (tls_ca_file, tls_client_cert, "
                             "tls_client_key, require_encryption ...: distributed.security.Security)")
    parser.add_argument("--timeout-s", type=finite_float("--timeout-s", 0, 86400, lo_open=True), default=60.0,
                        help="dask: stop (exit 3) after this long with no worker connected or no answer from the "
                             "scheduler, s (default 60)")
    parser.add_argument("--chunk-size", type=_positive_int("--chunk-size", 1_000_000), default=32,
                        help="samples per chunk, the unit of work and of resuming (default 32)")
    parser.add_argument("--swing-rate-deg-s", type=finite_float("--swing-rate-deg-s", 0, 3600), default=20.0,
                        help="dynamic_forces: angular rate through each pose, deg/s (default 20)")
    parser.add_argument("--swing-accel-deg-s2", type=finite_float("--swing-accel-deg-s2", 0, 3600), default=40.0,
                        help="dynamic_forces: angular acceleration at each pose, deg/s^2 (default 40)")
    parser.add_argument("--modal-method", choices=["rigid_loop", "linearize"], default="rigid_loop",
                        help="modal/harmonic: rigid_loop (fast, no closure modes) or linearize (Drake "
                             "Linearize of the bushing plant, gives lowest_closure_mode_hz)")
    parser.add_argument("--frf-amplitude-n", type=finite_float("--frf-amplitude-n", 0, 1e9, lo_open=True),
                        default=HARMONIC_FORCE_N,
                        help=f"harmonic: force amplitude at C along x, y, z, N (default {HARMONIC_FORCE_N:g})")
    parser.add_argument("--frf-damping-ratio", type=finite_float("--frf-damping-ratio", 0, 1, hi_open=True),
                        default=MODAL_DAMPING_RATIO,
                        help=f"harmonic: modal damping ratio (default {MODAL_DAMPING_RATIO:g})")
    parser.add_argument("--frf-max-hz", type=finite_float("--frf-max-hz", 0, 1e6, lo_open=True), default=100.0,
                        help="harmonic: upper end of the frequency range, Hz (default 100)")
    parser.add_argument("--tracking-maneuver", default="paper", metavar="NAME",
                        help="tracking: shipped manoeuvre name (default paper)")
    parser.add_argument("--tracking-duration-s", type=finite_float("--tracking-duration-s", 0, 3600, lo_open=True),
                        default=None, help="tracking: simulated time, s (default: the manoeuvre's length)")
    parser.add_argument("--maps", default=None, metavar="FOLDER",
                        help="also write workspace heat maps (first frequency, max actuator force) to "
                             "FOLDER/workspace_maps.png; needs a sweep over exactly roll_deg and pitch_deg")
    parser.add_argument("--force", action="store_true",
                        help="replace an existing --out that antenna-drake sweep wrote, and discard a parts folder "
                             "that cannot be resumed (other files are never replaced)")
    add_progress_arguments(parser)
    add_scenario_argument(parser)
    add_json_argument(parser)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C."""


def _on_sigterm(signum, frame):
    raise _Terminated()


def _metric_settings(args, names: list[str]) -> dict:
    settings: dict = {}
    if "dynamic_forces" in names:
        settings["dynamic_forces"] = {"swing_rate_deg_s": args.swing_rate_deg_s,
                                      "swing_accel_deg_s2": args.swing_accel_deg_s2}
    if "modal" in names:
        settings["modal"] = {"method": args.modal_method}
    if "harmonic" in names:
        settings["harmonic"] = {"method": args.modal_method, "amplitude_n": args.frf_amplitude_n,
                                "damping_ratio": args.frf_damping_ratio, "f_max_hz": args.frf_max_hz}
    if "tracking" in names:
        settings["tracking"] = {"maneuver": args.tracking_maneuver, "duration_s": args.tracking_duration_s}
    return settings


#: Metric columns ``--maps`` draws: a first frequency (optional) and an actuator force (one of these metrics).
MAPS_FORCE_METRICS = ("static_forces", "dynamic_forces")


def _check_maps_folder(folder: str, force: bool) -> None:
    """Refuse, before the sweep, a --maps folder whose workspace_maps.png cannot or must not be written."""
    import stat
    if folder == "":
        raise UsageError("--maps: must name a folder (got an empty string)")
    p = Path(folder)
    st = lstat_or_none(p)
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise UsageError(f"--maps {folder}: exists and is not a folder")
    png = p / "workspace_maps.png"
    st = lstat_or_none(png)
    if st is None:
        return
    if not stat.S_ISREG(st.st_mode):
        raise UsageError(f"--maps {folder}: {png} exists and is not a regular file (never replaced, even with "
                         "--force)")
    if not force:
        raise UsageError(f"--maps {folder}: {png} exists; pass --force to replace it")
    if not is_antenna_drake_png(read_regular_prefix(png, 1 << 16)):
        raise UsageError(f"--maps {folder}: {png} exists and was not written by antenna-drake (no antenna-drake "
                         "Software chunk); --force replaces only figures antenna-drake wrote: remove it yourself")


def run(args) -> CommandResult:
    import threading

    main_thread = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        return _run(args)
    except KeyboardInterrupt as e:
        from antenna_drake.sweep import parts_dir

        name = "SIGTERM" if isinstance(e, _Terminated) else "SIGINT"
        pdir = parts_dir(args.out)
        if any(pdir.glob("chunk-*.csv")):
            print(f"antenna-drake sweep: interrupted; finished chunks are kept in {pdir}; "
                  f"rerun the same command to resume ({name})", file=sys.stderr)
        else:
            print(f"antenna-drake sweep: interrupted before any chunk finished ({name})", file=sys.stderr)
        raise SystemExit(143 if isinstance(e, _Terminated) else 130) from None
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, old)


def _run(args) -> CommandResult:
    try:
        spec = sw.make_spec(args.grid, args.random, args.samples, args.seed)
        names = list(sw.CLI_DEFAULT_METRICS) if args.metrics is None else [m.strip() for m in args.metrics.split(",") if m.strip()]
        metrics = sw.make_metrics(names, _metric_settings(args, names))
        if args.security is not None and args.scheduler is None:
            raise UsageError("--security applies to a tls:// --scheduler")
        if args.scheduler is not None:
            from antenna_drake.sweep.dask_client import check_scheduler

            check_scheduler(args.scheduler, args.security)
    except (sw.SweepSpecError, sw.SweepOutputError) as e:
        raise UsageError(e.message_for(FLAGS)) from None
    if args.scheduler is not None and args.workers != 1:
        raise UsageError("--workers applies to local runs; with --scheduler the cluster's workers are used")
    if args.maps is not None and sorted(spec.names) != ["pitch_deg", "roll_deg"]:
        raise UsageError(f"--maps needs a sweep over exactly roll_deg and pitch_deg; this one sweeps "
                         f"{', '.join(spec.names)}")
    if args.maps is not None and not set(MAPS_FORCE_METRICS) & {m.name for m in metrics}:
        raise UsageError(f"--maps draws the actuator forces: give --metrics with {' or '.join(MAPS_FORCE_METRICS)} "
                         f"(this sweep has {', '.join(m.name for m in metrics)})")
    if args.maps is not None:
        _check_maps_folder(args.maps, args.force)
    scenario = load_scenario_arg(args)
    import contextlib

    try:
        with quiet_distributed(restore=False) if args.scheduler is not None else contextlib.nullcontext():
            res = sw.run_sweep(spec, scenario, args.out, metrics=metrics, workers=args.workers,
                               scheduler=args.scheduler, chunk_size=args.chunk_size,
                               progress=progress_enabled(args), force=args.force, timeout_s=args.timeout_s,
                               security=args.security)
    except (sw.SweepSpecError, sw.SweepOutputError) as e:
        raise UsageError(e.message_for(FLAGS)) from None
    except (sw.SweepFailed, sw.SweepWriteError) as e:
        code = 3 if isinstance(e, sw.SweepFailed) else 1
        print(f"antenna-drake sweep: error: {e}; finished chunks are kept in {sw.parts_dir(args.out)}; rerun the "
              "same command to resume", file=sys.stderr)
        raise SystemExit(code) from None
    d = res.to_dict()
    if args.maps is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from antenna_drake.plots.workspace_maps import plot_workspace_maps

        try:
            maps = plot_workspace_maps(res.output_path, args.maps, replace=args.force)
        except FileExistsError as e:
            raise UsageError(f"--maps {args.maps}: {e.filename or args.maps} appeared during the sweep and is not "
                             f"replaced; the sweep's result is {res.output_path}") from None
        plt.close(maps["figure"])
        d["map_files"] = maps["files"]
    d["metrics"] = [m.name for m in metrics]
    d["parameters"] = spec.names
    text = (f"{res.num_samples} samples ({', '.join(f'{k} {v}' for k, v in res.status_counts.items() if v)}) "
            f"in {res.num_chunks} chunks ({res.chunks_reused} resumed, {res.chunks_computed} computed), "
            f"{res.wall_time_s:.2f} s -> {res.output_path}"
            + (f"\nBEYOND A LIMIT: {res.samples_beyond_limits} ok samples (within_limits = 0: a leg force, speed or "
               f"length beyond the scenario's limits)" if res.samples_beyond_limits else "")
            + "".join(f"\nmap: {f}" for f in d.get("map_files", [])))
    return CommandResult(d, text)
