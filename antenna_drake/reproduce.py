"""``antenna-drake reproduce``: every study of the paper, end to end, into one folder.

Each study is a function ``study_*(options) -> report.Section``; :func:`run`
calls them in order with a progress display on stderr, writes their tables
(CSV + Markdown) and figures (PNG) into a fresh temporary folder beside the
output folder, writes ``report.md`` and ``summary.json``, and only then puts
the folder in place. A failed or interrupted run therefore leaves an existing
output folder untouched, and a non-empty folder is refused without ``force``.
"""

from __future__ import annotations

import dataclasses
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.report import Section, Table


@dataclasses.dataclass
class ReproduceOptions:
    # Output folder.
    out: Path = Path("results")
    # Replace a non-empty output folder.
    force: bool = False
    # Shorter simulations and coarser grids (tests, notebooks).
    short: bool = False
    # Studies to run (names of STUDIES); empty for all.
    only: tuple = ()


def study_kinematics(opt: ReproduceOptions) -> Section:
    """Paper Sec. 3.1 and Fig. 5: motion forms, leg lengths, workspace."""
    from antenna_drake.plots_kinematics import plot_motion_forms, plot_workspace
    from antenna_drake.scenario import load_scenario

    s = load_scenario("paper_k1")
    g = s.geometry()
    rows = []
    poses = [("initial position", g.home_pose), ("roll 20 deg", kin.pose_from_rpy_deg(20, 0, 0, g.home_pose)),
             ("pitch 20 deg", kin.pose_from_rpy_deg(0, 20, 0, g.home_pose)),
             ("roll -20 deg", kin.pose_from_rpy_deg(-20, 0, 0, g.home_pose)),
             ("pitch -20 deg", kin.pose_from_rpy_deg(0, -20, 0, g.home_pose))]
    for name, X in poses:
        L = kin.leg_lengths(g, X)
        rows.append([name, *L, kin.jacobian_condition(g, X), bool(kin.check_workspace(g, X).feasible[0])])
    legs = Table(
        "kinematics_leg_lengths",
        "Leg lengths (m) at the paper's motion forms (Fig. 5), assumed geometry",
        ["pose", *[f"leg {i + 1} (m)" for i in range(6)], "cond(J)", "feasible"],
        rows,
        note="Predicted from the assumed geometry (the paper gives no leg lengths). cond(J): condition number "
             "of the dimensionless Jacobian.",
    )
    reach = []
    for axis, name in enumerate(["roll", "pitch", "yaw"]):
        lo, hi = kin.reachable_angle_range_deg(g, axis)
        reach.append([name, lo, hi, 20.0 if axis < 2 else float("nan")])
    reach_t = Table("kinematics_reachable_range", "Reachable rotation from the initial position (deg)",
                    ["axis", "min (deg)", "max (deg)", "paper requirement +- (deg)"], reach,
                    note="Search limit 60 deg. Limits: stroke, joint angles, Jacobian condition number.")
    # Forward kinematics accuracy over the workspace.
    rng = np.random.default_rng(1)
    X = kin.sample_workspace_poses(g, 200 if opt.short else 2000, rng)
    fk = kin.forward_kinematics(g, kin.leg_lengths(g, X))
    text = (
        "Inverse kinematics, Jacobian and Newton-Raphson forward kinematics of the assumed geometry. "
        f"Forward kinematics over {X.shape[0]} random workspace poses: max leg-length residual "
        f"{fk.residual_m.max():.1e} m, max pose error {np.abs(fk.pose - X).max():.1e}, at most {fk.iterations} "
        "Newton iterations."
    )
    return Section(
        "Kinematics and workspace (paper Sec. 3.1, Fig. 5)",
        text,
        [legs, reach_t],
        {"fig05_motion_forms": plot_motion_forms(g), "workspace_roll_pitch": plot_workspace(g, count=31 if opt.short else 61)},
        {"reachable_roll_deg": reach[0][1:3], "reachable_pitch_deg": reach[1][1:3],
         "forward_kinematics_max_residual_m": float(fk.residual_m.max())},
    )


# Name -> study, in report order.
STUDIES = {
    "kinematics": study_kinematics,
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


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run(opt: ReproduceOptions) -> dict:
    """Run the studies and write everything into ``opt.out``; returns the summary."""
    from antenna_drake.io import atomic_write_json, atomic_write_text, prepare_output_dir
    from antenna_drake.metadata import run_metadata

    out = Path(opt.out)
    names = list(opt.only) if opt.only else list(STUDIES)
    unknown = [n for n in names if n not in STUDIES]
    if unknown:
        raise ValueError(f"--only: unknown studies {unknown}; choose from {list(STUDIES)}")
    # Refuse before any work is done.
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not opt.force:
        prepare_output_dir(out, force=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    t_start = time.perf_counter()
    summary = {"studies": {}, "files": []}
    try:
        sections = []
        for k, name in enumerate(names):
            t0 = time.perf_counter()
            _progress(f"[{k + 1}/{len(names)}] {name} ...")
            section = STUDIES[name](opt)
            paths = section.write(tmp)
            sections.append(section)
            dt = time.perf_counter() - t0
            summary["studies"][name] = {**section.summary, "wall_time_s": dt}
            summary["files"] += [p.name for p in paths]
            _progress(f"[{k + 1}/{len(names)}] {name} done in {dt:.1f} s ({len(paths)} files)")
        report = REPORT_HEADER + "\n" + "\n".join(s.to_markdown() for s in sections)
        atomic_write_text(tmp / "report.md", report)
        summary["files"].append("report.md")
        summary["wall_time_s"] = time.perf_counter() - t_start
        summary["metadata"] = run_metadata(extra={"studies": names, "short": opt.short})
        atomic_write_json(tmp / "summary.json", summary)
        summary["files"].append("summary.json")
        # Put the finished folder in place; an old one is removed only now.
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            old.rmdir()
            out.rename(old)
            tmp.rename(out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    summary["output_dir"] = str(out)
    _progress(f"wrote {len(summary['files'])} files to {out} in {summary['wall_time_s']:.1f} s")
    return summary
