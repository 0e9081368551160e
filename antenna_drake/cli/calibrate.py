"""``antenna-drake calibrate``: fit scenario parameters to measured natural frequencies."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from antenna_drake.calibration import (
    calibrate,
    covariance_path,
    covariance_record,
    default_frequency_model,
    fit_id_line,
    known_parameters,
)
from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    load_scenario_arg,
)
from antenna_drake.cli.outputs import claim_output_file
from antenna_drake.config.scenario import scenario_to_yaml
from antenna_drake.config.uncertainty import covariance_to_yaml
from antenna_drake.outputs.files import AtomicFile, remove_file_if
from antenna_drake.outputs.signals import signals_held
from antenna_drake.parameters import PARAMETERS

NAME = "calibrate"
HELP = "fit scenario parameters (payload, stiffness, geometry) to measured natural frequencies by least squares"


def add_arguments(parser):
    add_scenario_argument(parser)
    parser.add_argument("--target-hz", metavar="F1,F2,...",
                        help="measured natural frequencies in Hz, matched to the lowest mechanism modes "
                             "(required unless --paper)")
    parser.add_argument("--paper", action="store_true",
                        help="fit the paper's modal payload (mass, transverse and axial inertia, centre-of-mass "
                             "height) to Table 3, initial position, K1, from paper_k1 (or --scenario); with --out "
                             "writes the layered scenario (as the shipped paper_calibrated.yaml) and its covariance")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=LO:HI",
                        help="parameter to fit with its bounds (repeatable), e.g. payload_mass_kg=100:20000")
    parser.add_argument("--roll-deg", type=finite_float("--roll-deg", -60, 60), default=0.0,
                        help="roll of the measurement pose, deg (default 0)")
    parser.add_argument("--pitch-deg", type=finite_float("--pitch-deg", -60, 60), default=0.0,
                        help="pitch of the measurement pose, deg (default 0)")
    parser.add_argument("--uncertainty", type=finite_float("--uncertainty", 0, 1, lo_open=True, hi_open=True),
                        default=0.005, help="relative 1-sigma uncertainty of each measured frequency (default 0.005)")
    parser.add_argument("--max-error-rel", type=finite_float("--max-error-rel", 0, 1, lo_open=True), default=0.01,
                        help="largest acceptable relative frequency error of the fit (default 0.01); a worse fit "
                             "exits with status 3 and writes no --out file")
    parser.add_argument("--out", metavar="FILE.yaml",
                        help="write the calibrated scenario here, and the fit's linearised parameter covariance "
                             "(for antenna-drake predict) beside it as FILE.covariance.yaml")
    parser.add_argument("--force", action="store_true", help="overwrite --out")
    add_json_argument(parser)


def parse_targets(text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UsageError(f"--target-hz {text}: must be comma-separated numbers (Hz)") from None
    if not vals or any(not math.isfinite(v) or not 0 < v <= 1e6 for v in vals):
        raise UsageError(f"--target-hz {text}: every frequency must be a number in the allowed range (0, 1e6] Hz")
    return vals


def parse_params(items: list[str]) -> dict[str, tuple[float, float]]:
    if not items:
        raise UsageError("--param: give at least one NAME=LO:HI (known: " + ", ".join(known_parameters()) + ")")
    out = {}
    for item in items:
        name, sep, rng = item.partition("=")
        lo, sep2, hi = rng.partition(":")
        if not sep or not sep2:
            raise UsageError(f"--param {item}: expected NAME=LO:HI")
        if name not in known_parameters():
            raise UsageError(f"--param {item}: unknown parameter '{name}'; known: {', '.join(known_parameters())}")
        try:
            lo_v, hi_v = float(lo), float(hi)
        except ValueError:
            raise UsageError(f"--param {item}: LO and HI must be numbers") from None
        if not (math.isfinite(lo_v) and math.isfinite(hi_v) and 0 < lo_v < hi_v):
            raise UsageError(f"--param {item}: bounds must satisfy 0 < LO < HI < inf")
        p = PARAMETERS[name]
        for which, value in (("LO", lo_v), ("HI", hi_v)):
            if not ((value > p.lo if p.lo_open else value >= p.lo) and value <= p.hi):
                lb = "(" if p.lo_open else "["
                raise UsageError(f"--param {item}: {which} = {value:g} is outside the allowed range of {name} "
                                 f"{lb}{p.lo:g}, {p.hi:g}] ({p.meaning})")
        out[name] = (lo_v, hi_v)
    return out


def _check_outputs(args) -> None:
    """Refuse, before the fit, an --out that cannot be written or that antenna-drake calibrate did not write.

    A folder, FIFO, device or symbolic link is never replaced; with --force only a scenario or covariance
    file this command wrote (recognised by its first line) is.
    """
    if not args.out:
        return
    claim_output_file(args.out, force=args.force, suffixes=(".yaml", ".yml"),
                      marker="# Calibrated by antenna_drake" if args.paper else "# Written by antenna-drake calibrate")
    claim_output_file(str(covariance_path(args.out)), force=args.force, suffixes=(".yaml",),
                      marker="# Written by antenna-drake calibrate")


def _write_outputs(args, res, scenario, targets, params) -> str | None:
    """Write the scenario and its covariance together; return the covariance path (None without full rank).

    Both files are written to temporaries first and put in place with SIGINT/SIGTERM held: the covariance
    first (or, for a fit without full rank, the previous fit's covariance removed), then the scenario. Both
    carry the same fit id (:func:`antenna_drake.calibration.fit_id`), so a pair torn by a SIGKILL between the
    two renames is refused by ``predict`` rather than mixed.
    """
    import dataclasses


    out = Path(args.out)
    name = out.name[:-len(out.suffix)] if out.suffix in (".yaml", ".yml") else out.name
    if args.paper:
        from antenna_drake.paper.calibration import paper_calibration_files

        scenario_text, cov_text = paper_calibration_files(res, name)
    else:
        s = dataclasses.replace(res.scenario, name=name,
                                description=f"{scenario.name} calibrated to {targets} Hz ({', '.join(params)} fitted)")
        scenario_text = "# Written by antenna-drake calibrate\n" + scenario_to_yaml(s)
        cov_text = None
        if np.all(np.isfinite(res.log_covariance)):
            cov_text = covariance_to_yaml(covariance_record(res, name, (args.roll_deg, args.pitch_deg, 0.0)),
                                          f"Written by antenna-drake calibrate: covariance of the fit of {out.name}")
    tag = fit_id_line(scenario_text)
    scenario_text += tag
    cov = covariance_path(out)
    pending = [(AtomicFile(out), scenario_text)]
    if cov_text is not None:
        pending.insert(0, (AtomicFile(cov), cov_text + tag))
    try:
        for f, text in pending:
            f.write(text.encode())
        with signals_held():
            if cov_text is None:  # the previous fit's covariance must not outlive it (claimed and checked as ours)
                remove_file_if(cov, lambda fd: True)
            for f, _ in pending:
                f.commit()
    except BaseException:
        for f, _ in pending:
            f.abort()
        raise
    return None if cov_text is None else str(cov)


def run(args) -> CommandResult:
    if args.paper:
        from antenna_drake.paper.calibration import PAPER_CALIBRATION_PARAMETERS

        if args.target_hz or args.param:
            raise UsageError("--paper: the targets and parameters are the paper's; give neither --target-hz nor --param")
        params = dict(PAPER_CALIBRATION_PARAMETERS)
        targets = []
    else:
        if not args.target_hz:
            raise UsageError("--target-hz: required (or --paper for the paper's calibration)")
        targets = parse_targets(args.target_hz)
        params = parse_params(args.param)
    _check_outputs(args)
    scenario = load_scenario_arg(args)
    if args.paper:
        from antenna_drake.paper.calibration import calibrate_paper

        res = calibrate_paper(scenario, args.uncertainty)
        targets = res.target_hz.tolist()
    else:
        res = calibrate(scenario, targets, params, frequency_uncertainty_rel=args.uncertainty,
                        frequency_model=default_frequency_model((args.roll_deg, args.pitch_deg, 0.0), len(targets)))
    fit_ok = res.max_relative_error <= args.max_error_rel
    cov_path = _write_outputs(args, res, scenario, targets, params) if args.out and fit_ok else None
    d = res.summary()
    d["output_path"] = args.out if fit_ok else None
    d["covariance_path"] = cov_path
    d["fit_within_max_error"] = fit_ok
    lines = ["parameter                          initial        fitted   identifiable  rel. std"]
    for j, n in enumerate(res.parameter_names):
        lines.append(f"{n:32s} {res.initial[n]:12.6g} {res.fitted[n]:12.6g}   {str(res.identifiable[n]):12s}"
                     f" {np.expm1(res.log_std[j]):.3g}")
    lines.append("mode  target (Hz)  fitted (Hz)  error (%)")
    for i, (t, f) in enumerate(zip(res.target_hz, res.fitted_hz)):
        lines.append(f"{i + 1:4d}  {t:11.4f}  {f:11.4f}  {100 * (f - t) / t:+9.4f}")
    lines.append(f"singular values of d ln f / d ln p: {np.array2string(res.singular_values, precision=4)}")
    if not fit_ok:
        import sys

        msg = (f"the fit misses the targets by up to {100 * res.max_relative_error:.3g} % (> --max-error-rel "
               f"{100 * args.max_error_rel:g} %); targets are matched to the lowest modes in order, so list "
               f"repeated modes (e.g. both members of a lateral pair) and choose parameters that move them")
        print(f"antenna-drake calibrate: {msg}", file=sys.stderr)
        lines.append(f"NOT CONVERGED: {msg}" + ("; no --out file written" if args.out else ""))
        return CommandResult(d, "\n".join(lines), exit_code=3)
    if args.out:
        lines.append(f"wrote {args.out}" + (f" and {cov_path}" if cov_path else " (no covariance: rank deficient)"))
    return CommandResult(d, "\n".join(lines))
