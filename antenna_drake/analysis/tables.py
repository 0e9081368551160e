"""Table 3 / Table 4 analogues and Figs. 9-10 style plots, with the paper's values beside ours.

Nothing here is tuned to the paper: its numbers (antenna_drake.paper_values)
are printed next to ours for comparison only. Our values depend on the
scenario (the paper's modal mass and geometry are not given; PAPER_NOTES).
"""

from __future__ import annotations

import numpy as np

from antenna_drake import paper_values as pv
from antenna_drake.analysis.frf import harmonic_response
from antenna_drake.analysis.modal import ModalAnalyser, pose_from_angles

POSITIONS = {"initial": 0.0, "roll20": 20.0}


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
                                  num_frequencies=num_frequencies)
            rows.append({"position": pos, "stiffness": kname,
                         "peak_amplitude_mm": r.peak_amplitude_mm.tolist(),
                         "peak_frequency_hz": r.peak_frequency_hz.tolist(),
                         "grid_peak_amplitude_mm": r.grid_peak_amplitude_mm.tolist(),
                         "grid_peak_frequency_hz": r.grid_peak_frequency_hz.tolist(),
                         "paper_amplitude_mm": pv.TABLE4[(pos, kname)]["amplitude_mm"],
                         "paper_frequency_hz": pv.TABLE4[(pos, kname)]["frequency_hz"],
                         "frf": r})
    return rows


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


def plot_frf(rows, position: str = "initial"):
    """Figs. 9/10 analogue: displacement amplitude (mm) vs frequency for x, y, z, K1 and K2."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharex=True)
    sel = [r for r in rows if r["position"] == position]
    for r in sel:
        frf = r["frf"]
        for i, ax in enumerate(axes):
            line, = ax.semilogy(frf.frequencies_hz, frf.amplitude_mm[i], label=r["stiffness"])
            for p in frf.peaks[i]:
                ax.plot(p["frequency_hz"], p["amplitude_mm"], "o", color=line.get_color(), ms=4)
    for ax, d in zip(axes, "xyz"):
        ax.set_title(f"force and response along {d}")
        ax.set_xlabel("frequency (Hz)")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes:
        ax.set_ylabel("displacement amplitude (mm)")
    axes[0].legend()
    f0 = sel[0]["frf"] if sel else None
    load = (f"{f0.amplitude_n:g} N at the platform centre, damping ratio {f0.damping_ratio:g} ({f0.damping})"
            if f0 is not None else "")
    fig.suptitle(f"Harmonic response, {position}: {load} (exact peaks marked)")
    fig.tight_layout()
    return fig


def plot_mode_shapes(result, length_m: float, title: str = ""):
    """Bar chart of each mechanism mode's platform motion (rotations scaled by length_m)."""
    import matplotlib.pyplot as plt

    n = result.frequencies_hz.size
    fig, axes = plt.subplots(1, n, figsize=(2.2 * n, 2.8), sharey=True)
    w = np.array([1, 1, 1] + [length_m] * 3)
    names = ["x", "y", "z", "r*rx", "r*ry", "r*rz"]
    for j, ax in enumerate(np.atleast_1d(axes)):
        ax.bar(names, result.mode_shapes[:, j] * w)
        ax.set_title(f"{result.frequencies_hz[j]:.2f} Hz\n{result.labels[j]}", fontsize=9)
        ax.tick_params(axis="x", labelsize=7)
        ax.axhline(0, color="k", lw=0.5)
    np.atleast_1d(axes)[0].set_ylabel("normalised platform motion (1)")
    fig.suptitle((title + ": " if title else "") + f"mode shapes at C; x, y, z translations and rotations "
                 f"r*rx, r*ry, r*rz (rad times r = {length_m:.3g} m, the platform joint radius), unit norm",
                 fontsize=9)
    fig.tight_layout()
    return fig
