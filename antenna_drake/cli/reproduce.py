"""``antenna-drake reproduce``: the paper end to end (the README's main job)."""

from __future__ import annotations

from pathlib import Path

from antenna_drake.cli.common import CommandResult, UsageError, add_json_argument
from antenna_drake.paper import reproduce
from antenna_drake.progress import progress_enabled

NAME = "reproduce"
HELP = "run every study on the paper scenarios and write tables, figures and report.md into --out"


def add_arguments(parser):
    parser.add_argument("--out", default="results", metavar="DIR", help="output folder (default: results)")
    parser.add_argument("--force", action="store_true", help="replace a non-empty output folder")
    parser.add_argument("--short", action="store_true", help="coarser grids and shorter runs (for tests)")
    parser.add_argument("--only", action="append", default=[], metavar="STUDY",
                        help="run only this study (repeatable); control_uncertainty (the closed loop's band, minutes) "
                             "runs only when named")
    parser.add_argument("--workers", type=int, default=2, metavar="N",
                        help="local worker processes of the uncertainty studies, [1, 64] (default 2)")
    add_json_argument(parser)


def run(args) -> CommandResult:
    every = [*reproduce.STUDIES, *reproduce.OPTIONAL_STUDIES]
    unknown = [n for n in args.only if n not in every]
    if unknown:
        raise UsageError(f"--only {unknown[0]}: unknown study; allowed: {', '.join(every)}")
    if not 1 <= args.workers <= 64:
        raise UsageError(f"--workers = {args.workers} is outside the allowed range [1, 64]")
    opt = reproduce.ReproduceOptions(out=Path(args.out), force=args.force, short=args.short, only=tuple(dict.fromkeys(args.only)),
                                     workers=args.workers, progress=progress_enabled(args))
    summary = reproduce.run(opt)
    text = "\n".join([f"wrote {len(summary['files'])} files to {summary['output_dir']} "
                      f"in {summary['wall_time_s']:.1f} s", f"report: {Path(summary['output_dir']) / 'report.md'}"])
    return CommandResult({k: v for k, v in summary.items() if k != "metadata"}, text)
