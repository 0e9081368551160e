"""The studies of ``antenna-drake reproduce``: each ``study_*(options) -> report.Section``.

Every study runs on the paper scenarios, prints the paper's values beside
ours and says of every number whether it is given, assumed, fitted or
predicted. :mod:`antenna_drake.paper.reproduce` runs them and writes the folder.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake import motion
from antenna_drake.analysis.modal import ModalAnalyser, pose_from_angles
from antenna_drake.config.scenario import load_scenario
from antenna_drake.paper.calibration import calibrate_paper
from antenna_drake.paper.control_study import study_control as run
from antenna_drake.paper.forces import SHIPPED, run_setup
from antenna_drake.paper.tables import table2_report, table3, table4
from antenna_drake.paper.values import TABLE2_MAX_FORCE_N
from antenna_drake.plots.forces import plot_figures_7_8
from antenna_drake.plots.kinematics import plot_motion_forms, plot_workspace
from antenna_drake.plots.modal import plot_frf, plot_mode_shapes
from antenna_drake.report import Section, Table, percent_difference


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
    # Local worker processes of the uncertainty studies (sweep engine).
    workers: int = 2
    # Progress of the studies on stderr: None on a terminal only, True also on a file or pipe, False never.
    progress: bool | None = None
    # The calibration of this run, shared by the modal and harmonic studies (set by study_calibration).
    _calibration: Any = None
    # The hypotheses about Table 2 (antenna_drake.paper.hypotheses), computed once per run.
    _hypotheses: Any = None

    def hypotheses(self) -> dict:
        if self._hypotheses is None:
            from antenna_drake.paper.hypotheses import evaluate_hypotheses

            self._hypotheses = evaluate_hypotheses()
        return self._hypotheses


def study_kinematics(opt: ReproduceOptions) -> Section:
    """Paper Sec. 3.1 and Fig. 5: motion forms, leg lengths, workspace."""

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


def study_forces(opt: ReproduceOptions) -> Section:
    """Paper Sec. 3.2, Table 2, Figs. 7-8: actuator forces along roll and pitch, under hypotheses H1-H4."""

    hyp = opt.hypotheses()
    numbering = hyp["numbering"].ours
    results = run_setup(SHIPPED, 401 if opt.short else motion.DEFAULT_SAMPLES)
    table = table2_report(results, numbering, SHIPPED.label)
    static = [[f"{r.load_kg:g}", *r.static_force_n] for r in results if r.profile.motion == "roll"]
    static_t = Table("actuator_forces_static", "Static actuator forces at the initial position (N), our leg numbering",
                     ["load case (kg)", *[f"leg {i + 1}" for i in range(6)]], static,
                     note="Predicted: the modal payload (H1), with the 10 t added 0.1 m above C (H2). At rest, J^T "
                          "tau equals the weight wrench plus the share of the legs' weight.")
    worst = max(results, key=lambda r: float(np.max(r.max_abs_force_n)))
    paper_label = {i: next(k for k in range(6) if numbering[k] == i) for i in range(6)}
    labels = [f"ours {i + 1} = paper {paper_label[i] + 1}" for i in range(6)]
    text = (f"Largest actuator force over the four cases: {np.max(worst.max_abs_force_n):.0f} N "
            f"({worst.profile.motion}, {worst.load_kg:g} kg case) against the assumed force limit "
            f"{load_scenario(SHIPPED.scenario).legs.force_limit_n:.0f} N; the paper reports "
            f"{max(max(r) for r in _paper_rows()):.1f} N. "
            "The study runs under the hypotheses that the paper's numbers support (section 'What the paper's numbers "
            "tell us'): the 'no load' case carries the modal payload of Table 3, the 10 t are added near the platform "
            "centre, each motion is a one-way move to 20 deg, and the paper's legs are ours renumbered. Their 95 % "
            "bands are in 'Predictions with uncertainty'.")
    return Section("Actuator forces (paper Sec. 3.2, Table 2, Figs. 7-8)", text, [table, static_t],
                   {"fig07_08_actuator_forces": plot_figures_7_8(
                       results, leg_labels=labels, force_limit_n=load_scenario(SHIPPED.scenario).legs.force_limit_n)},
                   {"max_abs_force_n": {f"{r.profile.motion}_{r.load_kg:g}kg": r.max_abs_force_n for r in results},
                    "max_abs_force_n_paper_numbering": {f"{r.profile.motion}_{r.load_kg:g}kg":
                                                        r.max_abs_force_n[list(numbering)] for r in results},
                    "hypotheses": SHIPPED.label, "numbering_ours_for_paper_legs": [i + 1 for i in numbering]})


def _paper_rows():
    return list(TABLE2_MAX_FORCE_N.values())


def study_calibration(opt: ReproduceOptions) -> Section:
    """Model updating: the modal payload fitted to Table 3 (initial position, K1) only."""
    res = calibrate_paper()
    opt._calibration = res  # reused by the modal and harmonic studies
    rows = [[n, res.bounds[n][0], res.bounds[n][1], res.initial[n], res.fitted[n], float(np.expm1(res.log_std[j])),
             res.identifiable[n]] for j, n in enumerate(res.parameter_names)]
    params = Table("calibration_parameters", "Fitted parameters (FITTED to Table 3, initial position, K1)",
                   ["parameter", "lower bound", "upper bound", "start", "fitted", "rel. std (0.5 % freq. noise)",
                    "identifiable"], rows,
                   note="Identifiable: the sensitivity matrix has full rank and the linearised parameter standard "
                        "deviation for a 0.5 % frequency uncertainty is below 10 %.")
    fr = [[i + 1, t, f, 100 * (f - t) / t] for i, (t, f) in enumerate(zip(res.target_hz, res.fitted_hz))]
    freqs = Table("calibration_fit", "Calibration fit: Table 3 initial position, K1 (given) vs fitted model",
                  ["mode", "paper (Hz)", "fitted model (Hz)", "error (%)"], fr,
                  note="Rigid-loop modal model of the Drake plant. These five numbers are the only data fitted.")
    sens = Table("calibration_sensitivity", "Normalised sensitivities d ln f / d ln p at the fit",
                 ["mode", *res.parameter_names], [[i + 1, *row] for i, row in enumerate(res.sensitivity)])
    text = (f"The paper's modal model must have carried a payload it does not state. Least squares "
            f"over {', '.join(res.parameter_names)} matches the five given frequencies within "
            f"{100 * res.max_relative_error:.3f} % ({res.nfev} model evaluations, {res.message}). "
            "Everything the following sections compare with Table 3 (other rows) and Table 4 is a prediction of "
            "this calibrated model. The shipped scenario `paper_calibrated` holds these values.")
    return Section("Model updating (calibration to Table 3, initial position, K1)", text, [params, freqs, sens], {},
                   {"fitted": res.fitted, "max_relative_error": res.max_relative_error,
                    "identifiable": res.identifiable})


def study_control(opt: ReproduceOptions) -> Section:
    """Paper Sec. 5, Figs. 11-12: the closed loop (:func:`antenna_drake.paper.control_study.study_control`)."""
    return run(opt)


def _calibrated(opt: ReproduceOptions):
    """The calibrated paper scenario: from this run's calibration study, else fitted now."""
    res = getattr(opt, "_calibration", None)
    if res is None:
        from antenna_drake.paper.calibration import calibrate_paper

        res = calibrate_paper()
        opt._calibration = res
    import dataclasses as dc

    return dc.replace(res.scenario, name="paper_calibrated")


def study_modal(opt: ReproduceOptions) -> Section:
    """Paper Sec. 4.1, Table 3: natural frequencies and mode shapes, initial position and roll 20 deg, K1 and K2."""

    s = _calibrated(opt)
    an = ModalAnalyser(s)
    rows3 = table3(an, method="linearize")
    rows = []
    for r in rows3:
        status = "fitted" if (r["position"], r["stiffness"]) == ("initial", "K1") else "predicted"
        paper = list(r["paper_frequencies_hz"]) + [float("nan")]
        rows.append([r["position"], r["stiffness"], f"ours ({status})", *r["frequencies_hz"]])
        rows.append(["", "", "paper (given)", *paper])
        rows.append(["", "", "difference (%)", *[percent_difference(a, b) for a, b in zip(r["frequencies_hz"], paper)]])
        rows.append(["", "", "mode labels", *r["labels"]])
    table = Table(
        "table3_natural_frequencies",
        "Table 3 counterpart: natural frequencies (Hz), calibrated paper scenario",
        ["position", "leg stiffness", "source", *[f"mode {i + 1}" for i in range(6)]],
        rows,
        note="Drake Linearize of the bushing plant at static equilibrium. Only the initial-position K1 row was used "
             "for fitting (rigid-loop model; the bushing plant is 0.07-0.1 % lower); the other rows are predictions. "
             "The paper's sixth frequency did not survive extraction (n/a).",
        digits=5,
    )
    k_ratio = [[r["position"], *(np.array(rows3[i + 1]["frequencies_hz"]) / np.array(r["frequencies_hz"]))]
               for i, r in enumerate(rows3) if r["stiffness"] == "K1"]
    ratio = Table("modal_k2_k1_ratio", "K2/K1 frequency ratio per mode (sqrt(1.5) = 1.22474)",
                  ["position", *[f"mode {i + 1}" for i in range(6)]], k_ratio,
                  note="Predicted. Deviations from sqrt(1.5) come from the gravity/preload geometric stiffness, "
                       "which does not scale with the leg stiffness. The paper's ratio is 1.2249.", digits=6)
    home = an.analyse(pose_from_angles(an, 0.0), method="linearize")
    roll = an.analyse(pose_from_angles(an, 20.0), method="linearize")
    r_m = s.geometry().characteristic_length_m
    from antenna_drake.plots.common import load_text

    who = f"{s.name} ({load_text(s)}), K1"
    figs = {"mode_shapes_initial": plot_mode_shapes(home, r_m, f"{who}, initial position"),
            "mode_shapes_roll20": plot_mode_shapes(roll, r_m, f"{who}, roll 20 deg")}
    text = (f"Lowest closure (bushing) mode {home.lowest_closure_mode_hz:.0f} Hz, {home.separation_ratio:.0f} times "
            f"the highest mechanism mode. The near-degenerate first pair at the initial position "
            f"({home.frequencies_hz[0]:.3f} / {home.frequencies_hz[1]:.3f} Hz) splits at roll 20 deg "
            f"({roll.frequencies_hz[0]:.3f} / {roll.frequencies_hz[1]:.3f} Hz), as in the paper.")
    return Section("Modal analysis (paper Sec. 4.1, Table 3)", text, [table, ratio], figs,
                   {"frequencies_hz": {f"{r['position']}_{r['stiffness']}": r["frequencies_hz"] for r in rows3},
                    "lowest_closure_mode_hz": home.lowest_closure_mode_hz})


def study_harmonic(opt: ReproduceOptions) -> Section:
    """Paper Sec. 4.2, Table 4, Figs. 9-10: harmonic response to 500 N at the platform centre, zeta 0.02."""

    s = _calibrated(opt)
    rows4 = table4(ModalAnalyser(s), method="linearize", num_frequencies=501 if opt.short else 2001)
    rows = []
    for r in rows4:
        rows.append([r["position"], r["stiffness"], "ours, exact peak (predicted)",
                     *r["peak_amplitude_mm"], *r["peak_frequency_hz"]])
        rows.append(["", "", "ours, 50/decade grid (predicted)", *r["grid_peak_amplitude_mm"],
                     *r["grid_peak_frequency_hz"]])
        rows.append(["", "", "paper (given)", *r["paper_amplitude_mm"], *r["paper_frequency_hz"]])
        rows.append(["", "", "grid vs paper (%)",
                     *[percent_difference(a, b) for a, b in zip(r["grid_peak_amplitude_mm"], r["paper_amplitude_mm"])],
                     *[percent_difference(a, b) for a, b in zip(r["grid_peak_frequency_hz"], r["paper_frequency_hz"])]])
    table = Table(
        "table4_harmonic_response",
        "Table 4 counterpart: peak displacement amplitude (mm) and its frequency (Hz), 500 N at C, zeta = 0.02",
        ["position", "leg stiffness", "source", "x (mm)", "y (mm)", "z (mm)", "f_x (Hz)", "f_y (Hz)", "f_z (Hz)"],
        rows,
        note="Modal superposition on the calibrated Drake linearization, structural damping ratio 0.02 per mode "
             "(given). 'Exact peak': each resonance located to machine precision. '50/decade grid': the same "
             "response sampled on the paper's logarithmic grid, which under-samples resonances narrower than its "
             "4.7 % spacing.",
    )
    from antenna_drake.plots.common import load_text

    figs = {"fig09_harmonic_initial": plot_frf(rows4, "initial", f"{s.name} ({load_text(s)})"),
            "fig10_harmonic_roll20": plot_frf(rows4, "roll20", f"{s.name} ({load_text(s)})")}
    return Section("Harmonic response (paper Sec. 4.2, Table 4, Figs. 9-10)", "", [table], figs,
                   {"peak_amplitude_mm": {f"{r['position']}_{r['stiffness']}": r["peak_amplitude_mm"] for r in rows4}})
