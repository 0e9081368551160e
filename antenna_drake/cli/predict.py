"""``antenna-drake predict``: a paper table (or the workspace, the closed loop) with its 95 % band."""

from __future__ import annotations

import math

from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    load_scenario_arg,
)
from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.uncertainty import load_uncertainty
from antenna_drake.paper.predictions import default_uncertainty_path, predict
from antenna_drake.progress import progress_enabled
from antenna_drake.sweep.dask_client import SchedulerAddress, check_scheduler
from antenna_drake.sweep.errors import SweepSpecError
from antenna_drake.uncertainty.model_error import bias_per_term, range_edges

NAME = "predict"
HELP = ("predict the paper's Table 2, 3 or 4 (or the reachable workspace, the closed loop) with uncertainty bands "
        "from the assumed quantities' stated ranges and the calibration's covariance, linearised and by seeded "
        "Monte Carlo on the sweep engine")
STUDIES = ("table2", "table3", "table4", "workspace", "control")


def _int_in(name: str, lo: int, hi: int):
    import argparse

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer; got '{text}'") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} = {text} is outside the allowed range [{lo}, {hi}]")
        return v

    return parse


#: Monte Carlo draws without --samples.
DEFAULT_SAMPLES = 64


def add_arguments(parser):
    add_scenario_argument(parser)
    parser.set_defaults(scenario="paper_calibrated")
    parser.add_argument("--study", required=True, choices=STUDIES,
                        help="table2 (actuator forces, hypotheses H1-H4), table3 (natural frequencies), table4 "
                             "(harmonic peaks), workspace (reachable roll/pitch), control (closed loop, seconds per "
                             "evaluation); the default scenario here is paper_calibrated")
    parser.add_argument("--method", choices=("linearized", "montecarlo", "both"), default="both",
                        help="linearised (central differences, ranked sensitivities), Monte Carlo, or both "
                             "(default; the entries' band is then the Monte Carlo one, the linearised one beside it)")
    parser.add_argument("--samples", type=_int_in("--samples", 2, 100_000), default=None, metavar="N",
                        help="Monte Carlo draws, [2, 100000] (default 64)")
    parser.add_argument("--seed", type=_int_in("--seed", 0, 2**63 - 1), default=0, metavar="K",
                        help="seed of the draws (default 0); the same seed gives the same numbers")
    parser.add_argument("--workers", type=_int_in("--workers", 1, 256), default=1, metavar="N",
                        help="local worker processes of the sweep engine, [1, 256] (default 1)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="a dask.distributed scheduler (tcp://HOST:8786) instead of local processes")
    parser.add_argument("--timeout-s", type=finite_float("--timeout-s", 0, 86400, lo_open=True), default=None,
                        metavar="S",
                        help="with --scheduler: how long to wait for the scheduler to answer, or with no worker "
                             "connected, before stopping, (0, 86400] s (default 60)")
    parser.add_argument("--uncertainty", metavar="FILE.yaml", default=None,
                        help="the assumed quantities' distributions (default: the shipped "
                             "scenarios/uncertainty/paper_uncertainty.yaml)")
    parser.add_argument("--covariance", metavar="FILE.yaml|none", default=None,
                        help="the calibration covariance (default: the scenario's NAME.covariance.yaml when it "
                             "exists, as written by antenna-drake calibrate --out); 'none' for none")
    parser.add_argument("--frequency-uncertainty", type=finite_float("--frequency-uncertainty", 0.0, 1.0, hi_open=True),
                        default=None, metavar="REL",
                        help="relative 1-sigma uncertainty of the calibration's target frequencies, [0, 1) "
                             "(default: the uncertainty file's, 0.005)")
    parser.add_argument("--no-refit", action="store_true",
                        help="hold the calibrated parameters at their covariance when the geometry moves (default: "
                             "refit them, linearised, so the calibration stays conditional on the geometry)")
    add_json_argument(parser)


def _fmt(x) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.5g}"


def _model_error_bias(args) -> dict:
    """The steady bias of each model-error term alone at the edge of its range (control study)."""

    edges = range_edges(load_uncertainty(args.uncertainty or default_uncertainty_path()))
    return bias_per_term(load_scenario(args.scenario, args.overrides), edges)


def run(args) -> CommandResult:
    if args.scheduler is not None and not args.scheduler.strip():
        raise UsageError("--scheduler: give a scheduler address such as tcp://HOST:8786")
    if args.timeout_s is not None and args.scheduler is None:
        raise UsageError(f"--timeout-s {args.timeout_s:g} applies to --scheduler only (local worker processes "
                         "have no network wait); leave it out or give --scheduler")
    scheduler = None
    if args.scheduler is not None:
        try:
            check_scheduler(args.scheduler, None)
        except SweepSpecError as err:
            raise UsageError(err.message_for({"scheduler": "--scheduler", "security": "--scheduler"})) from None
        if args.workers != 1:
            raise UsageError("--workers applies to local runs; with --scheduler the cluster's workers are used")
        scheduler = SchedulerAddress(args.scheduler, None, 60.0 if args.timeout_s is None else args.timeout_s)
    if args.samples is not None and args.method == "linearized":
        raise UsageError(f"--samples {args.samples} applies to --method montecarlo or both only (the linearised "
                         "prediction draws nothing); leave it out or choose --method montecarlo|both")
    if args.samples is None:
        args.samples = DEFAULT_SAMPLES
    load_scenario_arg(args)  # refuse a bad scenario or --set before any work
    try:
        p = predict(args.study, args.scenario, overrides=args.overrides, uncertainty=args.uncertainty,
                    covariance=args.covariance, frequency_uncertainty_rel=args.frequency_uncertainty,
                    refit=False if args.no_refit else None, method=args.method, samples=args.samples, seed=args.seed,
                    workers=args.workers, scheduler=scheduler, progress=progress_enabled(args))
    except SweepSpecError as err:
        if err.field != "scheduler":
            raise
        raise UsageError(err.message_for({"scheduler": "--scheduler"})) from None
    d = p.to_dict()
    d["scenario"] = args.scenario
    bias = _model_error_bias(args) if args.study == "control" else None
    if bias is not None:
        d["model_error_bias"] = bias
    lines = [f"{d['title']} - scenario {args.scenario}, method {d['method']}, {d['samples']} draws (seed "
             f"{d['seed']}, {d['num_ok']} evaluated), {d['wall_time_s']:.1f} s",
             f"{'entry':<40}{'nominal':>11}{'mean':>11}{'std':>10}{'p2.5':>11}{'p97.5':>11}{'paper':>11}  inside"]
    for e in d["entries"]:
        inside = "" if e["inside_95"] is None else ("yes" if e["inside_95"] else "NO")
        lines.append(f"{e['name']:<40}{_fmt(e['nominal']):>11}{_fmt(e['mean']):>11}{_fmt(e['std']):>10}"
                     f"{_fmt(e['p2_5']):>11}{_fmt(e['p97_5']):>11}{_fmt(e['paper']):>11}  {inside}")
    if d["failures"]:
        lines.append("draws not evaluated: " + ", ".join(f"{k}: {v}" for k, v in d["failures"].items()))
    lines.append("largest contributors (mean variance share): " +
                 ", ".join(f"{r['parameter']} {r['mean_variance_share']:.2f}" for r in d["ranking"][:5]))
    if bias is not None:
        lines.append(f"steady boresight bias of each model-error term alone (range edge; {bias['maneuver']} "
                     f"maneuver, then {bias['hold_s']:g} s hold, no wind or noise): " +
                     ", ".join(f"{r['term']} {r['value']} -> {r['bias_deg']:.3g} deg" for r in bias["terms"]))
    lines += d["notes"]
    return CommandResult(d, "\n".join(lines))
