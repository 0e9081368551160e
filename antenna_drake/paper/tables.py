"""Layouts of the paper's Tables 2, 3 and 4: our values computed at the paper's poses, the paper's beside them.

Nothing here is tuned to the paper: its numbers (:mod:`antenna_drake.paper.values`)
are printed next to ours for comparison only. Our values depend on the
scenario (the paper's modal mass and geometry are not given).
"""

from __future__ import annotations

import numpy as np

from antenna_drake.analysis.frf import harmonic_response
from antenna_drake.analysis.modal import ModalAnalyser, pose_from_angles
from antenna_drake.paper import values as pv
from antenna_drake.report import Table, percent_difference

POSITIONS = pv.TABLE3_POSITIONS_ROLL_DEG


def table3(analyser: ModalAnalyser, method: str = "linearize") -> list[dict]:
    """Rows (position, K1/K2): our first six frequencies (Hz) and labels, and the paper's five."""
    rows = []
    for pos, roll in POSITIONS.items():
        X = pose_from_angles(analyser, roll)
        for kname, k in pv.LEG_STIFFNESS_N_PER_M.items():
            r = analyser.analyse(X, leg_stiffness=k, method=method)
            rows.append({"position": pos, "stiffness": kname, "leg_stiffness_n_per_m": k,
                         "frequencies_hz": r.frequencies_hz.tolist(), "labels": list(r.labels),
                         "paper_frequencies_hz": pv.TABLE3_FREQUENCIES_HZ[(pos, kname)]})
    return rows


def table4(analyser: ModalAnalyser, method: str = "linearize", damping_ratio: float = pv.STRUCTURAL_DAMPING_RATIO,
           amplitude_n: float = pv.HARMONIC_FORCE_N, num_frequencies: int = 1001) -> list[dict]:
    """Rows: exact peak amplitude (mm) and frequency (Hz) per direction, the 50/decade grid result, the paper's."""
    rows = []
    for pos, roll in POSITIONS.items():
        X = pose_from_angles(analyser, roll)
        for kname, k in pv.LEG_STIFFNESS_N_PER_M.items():
            m = analyser.analyse(X, leg_stiffness=k, method=method)
            r = harmonic_response(m, amplitude_n=amplitude_n, damping_ratio=damping_ratio,
                                  f_min_hz=pv.TABLE4_FREQUENCY_RANGE_HZ[0], f_max_hz=pv.TABLE4_FREQUENCY_RANGE_HZ[1],
                                  num_frequencies=num_frequencies,
                                  points_per_decade=pv.HARMONIC_GRID_POINTS_PER_DECADE)
            rows.append({"position": pos, "stiffness": kname,
                         "peak_amplitude_mm": r.peak_amplitude_mm.tolist(),
                         "peak_frequency_hz": r.peak_frequency_hz.tolist(),
                         "grid_peak_amplitude_mm": r.grid_peak_amplitude_mm.tolist(),
                         "grid_peak_frequency_hz": r.grid_peak_frequency_hz.tolist(),
                         "paper_amplitude_mm": pv.TABLE4[(pos, kname)]["amplitude_mm"],
                         "paper_frequency_hz": pv.TABLE4[(pos, kname)]["frequency_hz"],
                         "frf": r})
    return rows


def format_table2(results) -> str:
    """Maximum absolute force per leg per case (``ForceStudyResult`` list), the reference row beside ours."""
    head = f"{'movement':<14}{'load':>10}  {'':<6}" + "".join(f"{'leg ' + str(i + 1):>10}" for i in range(6))
    lines = [head, "-" * len(head)]
    for r in results:
        p = r.profile
        label = f"{p.motion} ({p.amplitude_deg:g} deg)"
        lines.append(f"{label:<14}{r.load_kg:>8.0f}kg  {'ours':<6}" +
                     "".join(f"{v:>10.1f}" for v in r.max_abs_force_n))
        if r.paper_max_force_n is not None:
            lines.append(f"{'':<14}{'':>10}  {'paper':<6}" + "".join(f"{v:>10.1f}" for v in r.paper_max_force_n))
    lines.append("")
    lines.append(f"forces in N (maximum of |tau_i| over the motion); profile {results[0].profile.formula}, "
                 f"T = {results[0].profile.period_s:g} s; paper values (Table 2) printed for comparison only, "
                 "with an unstated profile, geometry and leg numbering (antenna-drake predict --study table2 maps the "
                 "legs, hypothesis H4)")
    return "\n".join(lines)


def format_table3(rows) -> str:
    out = ["Table 3 analogue: natural frequencies (Hz), ours (first six) | paper (five survived)"]
    for r in rows:
        ours = " ".join(f"{f:8.3f}" for f in r["frequencies_hz"])
        paper = " ".join(f"{f:8.3f}" for f in r["paper_frequencies_hz"])
        out.append(f"{r['position']:<8} {r['stiffness']}  ours {ours} | paper {paper}")
        out.append(f"{'':<12}labels {' '.join(f'{lab:>8}' for lab in r['labels'])}")
    return "\n".join(out)


def format_table4(rows) -> str:
    out = ["Table 4 analogue: peak displacement (mm) and frequency (Hz) for x, y, z; exact | 50/decade grid | paper"]
    for r in rows:
        def trip(a, f):
            return ", ".join(f"{x:.4g} @ {y:.4g}" for x, y in zip(a, f))

        out.append(f"{r['position']:<8} {r['stiffness']}  exact [{trip(r['peak_amplitude_mm'], r['peak_frequency_hz'])}]"
                   f" | grid [{trip(r['grid_peak_amplitude_mm'], r['grid_peak_frequency_hz'])}]"
                   f" | paper [{trip(r['paper_amplitude_mm'], r['paper_frequency_hz'])}]")
    return "\n".join(out)


def k2_k1_ratios(rows3) -> list[list]:
    """Per position: the K2/K1 frequency ratio of each mode (rows of :func:`table3`)."""
    return [[r["position"], *(np.array(rows3[i + 1]["frequencies_hz"]) / np.array(r["frequencies_hz"]))]
            for i, r in enumerate(rows3) if r["stiffness"] == "K1"]


def table2_report(results, numbering, label: str):
    """Table 2 counterpart (report table): ours in the paper's leg numbering beside the paper's rows.

    ``numbering[k]`` is our leg (0-based) for the paper's leg k (hypothesis H4).
    """
    idx = list(numbering)
    rows = []
    for r in results:
        ours = np.asarray(r.max_abs_force_n)[idx]
        paper = r.paper_max_force_n
        rows.append([f"{r.profile.motion} {r.profile.amplitude_deg:g} deg", r.load_kg, "ours (predicted, H1-H4)",
                     *ours, float(np.max(ours))])
        if paper is not None:
            rows.append(["", r.load_kg, "paper (given)", *paper, max(paper)])
            rows.append(["", r.load_kg, "difference (%)", *[percent_difference(a, b) for a, b in zip(ours, paper)],
                         percent_difference(np.max(ours), max(paper))])
    p = results[0].profile
    return Table(
        "table2_actuator_forces",
        "Table 2 counterpart: maximum absolute actuator force per leg (N), the paper's leg numbering",
        ["motion", "load case (kg)", "source", *[f"leg {i + 1}" for i in range(6)], "max"], rows,
        note=(f"Predicted by the closed-form Newton-Euler model (cross-checked against Drake to ~1e-12) for the "
              f"assumed geometry, under hypotheses {label}. Profile: {p.formula}, T = {p.period_s:g} s. Leg k of the "
              f"paper is our leg {[i + 1 for i in idx]}[k] (H4: chosen among the 12 circular numberings by the "
              "no-load rows, so the no-load per-leg differences are not an independent test; the 10 t rows are). "
              "The 95 % bands are in table2_bands."),
        digits=6)
