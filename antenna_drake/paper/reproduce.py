"""``antenna-drake reproduce``: every study of the paper, end to end, into one folder.

Each study (:mod:`antenna_drake.paper.studies`) is a function ``study_*(options) -> report.Section``; :func:`run`
calls them in order with a progress display on stderr (:mod:`antenna_drake.progress`), writes their tables
(CSV + Markdown) and figures (PNG) into a fresh temporary folder beside the
output folder, writes ``report.md`` and ``summary.json``, and only then puts
the folder in place. A failed or interrupted run therefore leaves an existing
output folder untouched, and a non-empty folder is refused without ``force``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from antenna_drake.outputs.files import atomic_write_text
from antenna_drake.outputs.folders import staged_output_dir
from antenna_drake.outputs.formats import atomic_write_json
from antenna_drake.outputs.metadata import run_metadata
from antenna_drake.paper.band_studies import study_control_uncertainty, study_hypotheses, study_uncertainty
from antenna_drake.paper.sizing_study import study_sizing
from antenna_drake.paper.studies import (
    ReproduceOptions,
    study_calibration,
    study_control,
    study_forces,
    study_harmonic,
    study_kinematics,
    study_modal,
)
from antenna_drake.progress import stages

# Name -> study, in report order.
STUDIES = {
    "kinematics": study_kinematics,
    "forces": study_forces,
    "calibration": study_calibration,
    "hypotheses": study_hypotheses,
    "modal": study_modal,
    "harmonic": study_harmonic,
    "uncertainty": study_uncertainty,
    "control": study_control,
    "sizing": study_sizing,
}
# Studies run only when named with --only (minutes on a 2-core machine).
OPTIONAL_STUDIES = {
    "control_uncertainty": study_control_uncertainty,
}


REPORT_HEADER = """# antenna-drake: reproduction of Zhang et al. (2022)

G. Zhang, J. He, J. Guo, X. Xia, *Dynamic modeling and vibration characteristics analysis of parallel
antenna*, Mechanical Sciences 13, 1019 (2022).

Every number below is marked as **given** (taken from the paper), **assumed** (chosen by antenna-drake
because the paper does not state it: the joint layout, home height, link centre-of-mass offsets, stroke,
load geometry, swing profile), **fitted** (adjusted by least squares to paper data) or **predicted**
(computed by antenna-drake from given, assumed and fitted inputs; compared with the paper where it
reports a value). Paper values are printed beside ours; nothing is tuned to them unless it says fitted.
"""


def _previous_times(out: Path, names: list[str]) -> list[float] | None:
    """Each study's wall time in the previous run's summary.json in ``out`` (the progress bar's weights)."""
    import json

    try:
        studies = json.loads((out / "summary.json").read_text(encoding="utf-8"))["studies"]
        times = [float(studies[n]["wall_time_s"]) for n in names]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return times if all(t >= 0 for t in times) and sum(times) > 0 else None


def run(opt: ReproduceOptions) -> dict:
    """Run the studies and write everything into ``opt.out``; returns the summary."""

    out = Path(opt.out)
    names = list(opt.only) if opt.only else list(STUDIES)
    every = {**STUDIES, **OPTIONAL_STUDIES}
    unknown = [n for n in names if n not in every]
    if unknown:
        raise ValueError(f"--only: unknown studies {unknown}; choose from {list(every)}")
    t_start = time.perf_counter()
    summary: dict[str, Any] = {"studies": {}, "files": []}
    # Refuses a non-empty folder before any work; writes into a hidden sibling folder that replaces
    # ``out`` only when everything is written (removed again if a study fails or the run is interrupted).
    with staged_output_dir(out, opt.force, command="reproduce") as stage:
        tmp = stage.path
        sections = []
        # the bar's stages weighted by the previous run's times when there is one (a better time left)
        with stages(names, "reproduce", opt.progress, weights=_previous_times(out, names)) as bar:
            for name in names:
                t0 = time.perf_counter()
                with bar.stage(name):
                    section = every[name](opt)
                    paths = section.write(tmp)
                sections.append(section)
                dt = time.perf_counter() - t0
                summary["studies"][name] = {**section.summary, "wall_time_s": dt}
                summary["files"] += [p.name for p in paths]
        report = REPORT_HEADER + "\n" + "\n".join(s.to_markdown() for s in sections)
        atomic_write_text(tmp / "report.md", report)
        summary["files"].append("report.md")
        summary["wall_time_s"] = time.perf_counter() - t_start
        summary["metadata"] = run_metadata(extra={"studies": names, "short": opt.short})
        atomic_write_json(tmp / "summary.json", summary)
        summary["files"].append("summary.json")
    summary["output_dir"] = str(out)
    return summary
