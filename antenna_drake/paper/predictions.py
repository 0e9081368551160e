"""The paper's predictions with uncertainty: Tables 2, 3, 4, the reachable workspace and the closed loop.

Each ``*_study()`` returns an :class:`antenna_drake.uncertainty.propagation.Study`:
a metric of :mod:`antenna_drake.uncertainty.metrics` evaluated at the paper's
poses, loads and settings, and named entries with the paper's value where it
reports one. :func:`predict` loads the uncertainty file (default
``scenarios/uncertainty/paper_uncertainty.yaml``) and the scenario's calibration
covariance (``NAME.covariance.yaml`` beside a given scenario file, in ``scenarios/uncertainty/`` for a shipped one)
and propagates them (``antenna-drake predict``).

Table 2 runs under the best-supported hypotheses of
:mod:`antenna_drake.paper.hypotheses` (H1-H4): the scenario's payload as the
"no load" case, the 10 t added near C, one-way moves to 20 deg, and the
paper's leg numbering chosen by the no-load rows. Its entries are predictions
under those hypotheses; H3 and H4 use Table 2's pattern and no-load rows, so
the no-load rows are not an independent test of the numbering.
"""

from __future__ import annotations

from pathlib import Path

from antenna_drake import kinematics as kin
from antenna_drake.calibration import check_fit_pair, covariance_path
from antenna_drake.config.scenario import DEFAULT_SCENARIO, load_scenario, resolve_scenario_path, scenario_dir
from antenna_drake.config.uncertainty import UncertaintyConfig, load_covariance, load_uncertainty
from antenna_drake.paper import values as pv
from antenna_drake.paper.forces import SHIPPED
from antenna_drake.paper.hypotheses import evaluate_hypotheses
from antenna_drake.uncertainty.inputs import StudyParameter, build_input_model
from antenna_drake.uncertainty.metrics import (
    ClosedLoopMetric,
    ModalCase,
    ModalCasesMetric,
    ReachableRangeMetric,
    SwingCase,
    SwingForcesMetric,
)
from antenna_drake.uncertainty.model_error import STUDY_PARAMETERS
from antenna_drake.uncertainty.propagation import Entry, Study, propagate

STUDIES = ("table2", "table3", "table4", "workspace", "control")
#: Harmonic settings of Table 4 (Sec. 4.2): 500 N, zeta 0.02, 0-100 Hz, the 50-per-decade grid.
TABLE4_HARMONIC = {"amplitude_n": pv.HARMONIC_FORCE_N, "damping_ratio": pv.STRUCTURAL_DAMPING_RATIO,
                   "f_min_hz": pv.TABLE4_FREQUENCY_RANGE_HZ[0], "f_max_hz": pv.TABLE4_FREQUENCY_RANGE_HZ[1],
                   "points_per_decade": pv.HARMONIC_GRID_POINTS_PER_DECADE}
LOAD_NAMES = {0.0: "no_load", pv.TABLE2_LOAD_KG: "10t"}
#: Half the last digit the paper prints in each table (Table 2 to 0.1 N, Tables 3 and 4 to 0.001).
PAPER_ROUNDING = {"table2": 0.05, "table3": 0.0005, "table4": 0.0005}


def _modal_cases(stiffnesses=tuple(pv.LEG_STIFFNESS_N_PER_M)):
    return [(pos, k, ModalCase(roll, 0.0, pv.LEG_STIFFNESS_N_PER_M[k]))
            for pos, roll in pv.TABLE3_POSITIONS_ROLL_DEG.items() for k in stiffnesses]


def _table3_entries(stiffnesses, fitted_case=("initial", "K1")) -> list[Entry]:
    out = []
    for c, (pos, k, _) in enumerate(_modal_cases(stiffnesses)):
        paper = pv.TABLE3_FREQUENCIES_HZ[(pos, k)]
        for j in range(6):
            fitted = (pos, k) == fitted_case and j < len(paper)
            out.append(Entry(f"table3.{pos}.{k}.f{j + 1}", f"c{c}_f{j + 1}_hz", "Hz",
                             paper[j] if j < len(paper) else None, "fitted" if fitted else "predicted",
                             paper_rounding=PAPER_ROUNDING["table3"]))
    return out


def _table4_entries(stiffnesses) -> list[Entry]:
    out = []
    for c, (pos, k, _) in enumerate(_modal_cases(stiffnesses)):
        t4 = pv.TABLE4[(pos, k)]
        for i, d in enumerate("xyz"):
            base = f"table4.{pos}.{k}.{d}"
            r = PAPER_ROUNDING["table4"]
            out += [Entry(f"{base}.grid_amplitude_mm", f"c{c}_{d}_grid_mm", "mm", t4["amplitude_mm"][i],
                          smooth=False, note="peak on the paper's 50/decade grid: jumps between grid points",
                          paper_rounding=r),
                    Entry(f"{base}.grid_frequency_hz", f"c{c}_{d}_grid_hz", "Hz", t4["frequency_hz"][i], smooth=False,
                          note="a grid point", paper_rounding=r),
                    Entry(f"{base}.peak_amplitude_mm", f"c{c}_{d}_peak_mm", "mm"),
                    Entry(f"{base}.peak_frequency_hz", f"c{c}_{d}_peak_hz", "Hz")]
    return out


def table3_study(method: str = "linearize", stiffnesses=("K1", "K2")) -> Study:
    """Table 3: the first six natural frequencies at the initial position and roll 20 deg, K1 and K2."""
    cases = [c for _, _, c in _modal_cases(stiffnesses)]
    return Study("table3", "Table 3: natural frequencies (Hz)", ModalCasesMetric(cases, method=method),
                 _table3_entries(stiffnesses))


def table4_study(method: str = "linearize", include_table3: bool = False, stiffnesses=("K1", "K2")) -> Study:
    """Table 4: harmonic-response peaks (500 N at C, zeta 0.02); with ``include_table3`` also Table 3's entries.

    ``stiffnesses``: the leg stiffness cases (K1, K2) to include.
    """
    cases = [c for _, _, c in _modal_cases(stiffnesses)]
    entries = (_table3_entries(stiffnesses) if include_table3 else []) + _table4_entries(stiffnesses)
    return Study("table4", "Table 4: peak harmonic response (mm) and its frequency (Hz)",
                 ModalCasesMetric(cases, method=method, harmonic=TABLE4_HARMONIC), entries,
                 notes=["grid_* entries are the response sampled on the paper's 50-per-decade grid (what the paper "
                        "reports); peak_* entries locate each resonance exactly (no paper value)"])


def table2_study(numbering: tuple[int, ...] | None = None, num_samples: int = 101) -> Study:
    """Table 2 under hypotheses H1-H4 (module docstring); ``numbering[k]`` our leg for the paper's leg k (0-based).

    ``None`` takes the numbering :func:`antenna_drake.paper.hypotheses.evaluate_hypotheses` chooses.
    """

    signs = (1.0, 1.0)
    if numbering is None:
        best = evaluate_hypotheses(num_samples)["numbering"]
        numbering, signs = best.ours, best.signs
    if any(s < 0 for s in signs):  # the metric moves each motion in its positive sense
        raise ValueError(f"numbering senses {signs}: the Table 2 study supports positive senses only")
    cases: list[SwingCase] = []
    entries: list[Entry] = []
    for motion in ("roll", "pitch"):
        for load, lname in LOAD_NAMES.items():
            k = len(cases)
            cases.append(SwingCase(motion, pv.TABLE2_SWING_AMPLITUDE_DEG, SHIPPED.shape, load, "add"))
            paper = pv.TABLE2_MAX_FORCE_N[(motion, load)]
            for i in range(kin.NUM_LEGS):
                entries.append(Entry(f"table2.{motion}.{lname}.leg{i + 1}", f"c{k}_leg{numbering[i] + 1}_n", "N",
                                     paper[i], paper_rounding=PAPER_ROUNDING["table2"]))
            entries.append(Entry(f"table2.{motion}.{lname}.max", f"c{k}_max_n", "N", max(paper),
                                 paper_rounding=PAPER_ROUNDING["table2"]))
    metric = SwingForcesMetric(cases, SHIPPED.period_s, SHIPPED.load_com_height_m or 0.0, num_samples)
    params = {"swing_period_s": StudyParameter("swing_period_s", SHIPPED.period_s, "period T of the swing, s", 0.0),
              "added_load_com_z_m": StudyParameter("added_load_com_z_m", SHIPPED.load_com_height_m or 0.0,
                                                   "centre-of-mass height of the added 10 t above C, m")}
    notes = [f"hypotheses {SHIPPED.label}; leg k of the paper = our leg {[i + 1 for i in numbering]}[k] (H4, "
             "chosen with the no-load rows)", "predicted under hypotheses chosen with Table 2's pattern: see "
             "antenna_drake.paper.hypotheses"]
    return Study("table2", "Table 2: maximum actuator force per leg (N), paper numbering", metric, entries, params,
                 notes)


def workspace_study() -> Study:
    """The reachable roll and pitch from the initial position (the paper requires +-20 deg)."""
    entries = [Entry(f"workspace.{c}", c, "deg", note=f"the paper requires +-{pv.MOTION_RANGE_DEG:g} deg")
               for c in ReachableRangeMetric.columns]
    return Study("workspace", "Reachable roll and pitch from the initial position (deg)", ReachableRangeMetric(),
                 entries, uses_calibration=False)


def control_study(controller_scenario=None, duration_s: float | None = None) -> Study:
    """The closed-loop pointing of the paper maneuver (:func:`antenna_drake.uncertainty.metrics.closed_loop_metrics`).

    The plant is each draw. The controller is designed for ``controller_scenario`` (None, as :func:`predict`
    sets it: for each drawn mount itself, the mount as built and surveyed) and is told it wrong by the draw's
    model error (the ``model_error_*`` quantities). A fixed ``controller_scenario`` instead makes every
    difference between it and the draw a model error too (the assumed geometry's ranges are centimetres).
    """
    metric = ClosedLoopMetric("paper", duration_s, controller_scenario)
    units = {"max_boresight_error_deg": "deg", "max_tracking_error_deg": "deg", "max_position_error_m": "m",
             "max_actuator_force_n": "N"}
    notes = {"max_boresight_error_deg": f"the requirement: at most {pv.TRACKING_ERROR_BOUND_DEG:g} deg (the paper's bound)",
             "max_tracking_error_deg": "the largest roll/pitch/yaw component"}
    entries = [Entry(f"control.{c}", c, units[c], note=notes.get(c, "")) for c in metric.columns]
    return Study("control", "Closed-loop pointing of the paper maneuver", metric, entries, dict(STUDY_PARAMETERS),
                 notes=["the controller is designed for each drawn mount and told it wrong by the drawn model error "
                        "(model_error_* quantities); joint displacements in the directions of seed 0"
                        if controller_scenario is None else
                        "the controller is designed for one fixed mount: every difference of a draw from it is a "
                        "model error, beside the model_error_* quantities"])


def make_study(name: str, **options) -> Study:
    """The study ``name`` (one of :data:`STUDIES`)."""
    if name not in STUDIES:
        raise ValueError(f"study = {name!r}: allowed values are {', '.join(STUDIES)}")
    if name == "table2":
        return table2_study(**options)
    if name == "table3":
        return table3_study(**options)
    if name == "table4":
        return table4_study(**options)
    if name == "workspace":
        return workspace_study(**options)
    return control_study(**options)


def default_uncertainty_path() -> Path:
    return scenario_dir() / "uncertainty" / "paper_uncertainty.yaml"


def scenario_covariance(scenario_name_or_path: str | None, config):
    """The calibration covariance of a scenario (or None) and where it came from, as ``config`` says."""

    choice = config.calibration_covariance
    if choice == "none":
        return None, "none"
    if choice:
        return load_covariance(choice), choice
    scenario_path = resolve_scenario_path(scenario_name_or_path or DEFAULT_SCENARIO)
    path = covariance_path(scenario_path)
    if not path.is_file():
        return None, "none (no covariance file)"
    check_fit_pair(scenario_path, path)
    return load_covariance(path), str(path)


def config_for_study(config, study_parameters):
    """``config`` without the study parameters another study has (an uncertainty file may list them all)."""
    import dataclasses

    return dataclasses.replace(config, quantities=[q for q in config.quantities if q.parameter in study_parameters
                                                   or q.parameter not in ALL_STUDY_PARAMETERS])


def predict(study: Study | str, scenario_name_or_path: str | None = "paper_calibrated", *, overrides=(),
            uncertainty=None, covariance: str | None = None, frequency_uncertainty_rel: float | None = None,
            refit: bool | None = None, method: str = "both", samples: int = 64, seed: int = 0, workers: int = 1,
            scheduler=None, progress: bool | None = False):
    """Propagate the paper uncertainty to ``study`` for a scenario (see the module docstring).

    ``uncertainty`` an UncertaintyConfig or a path (default the shipped file);
    ``covariance`` a path or "none" (default: as the uncertainty file says,
    normally the scenario's own); ``frequency_uncertainty_rel`` and ``refit``
    override the file; ``progress`` as :func:`~antenna_drake.uncertainty.propagation.propagate`. Returns a :class:`~antenna_drake.uncertainty.propagation.Prediction`.
    """
    import dataclasses


    scenario = load_scenario(scenario_name_or_path, overrides)
    if isinstance(study, str):
        st = make_study(study)
    else:
        st = study
    cfg = uncertainty if isinstance(uncertainty, UncertaintyConfig) else \
        load_uncertainty(uncertainty or default_uncertainty_path())
    changes: dict = {}
    if covariance is not None:
        changes["calibration_covariance"] = covariance
    if frequency_uncertainty_rel is not None:
        changes["frequency_uncertainty_rel"] = frequency_uncertainty_rel
    if refit is not None:
        changes["refit_calibration"] = bool(refit)
    cfg = dataclasses.replace(cfg, **changes)
    cfg.validate()
    cfg = config_for_study(cfg, st.parameters)
    cov, source = scenario_covariance(scenario_name_or_path, cfg) if st.uses_calibration else (None, "not used")
    inputs = build_input_model(scenario, cfg, st.parameters, cov, source)
    return propagate(scenario, st, inputs, method=method, samples=samples, seed=seed, workers=workers,
                     scheduler=scheduler, progress=progress)


#: Parameters of every study here (an uncertainty file may list them all; each study takes its own).
ALL_STUDY_PARAMETERS = ("swing_period_s", "added_load_com_z_m", "model_error_payload_mass", "model_error_leg_stiffness",
                        "model_error_reflected_mass", "model_error_friction", "model_error_encoder_scale",
                        "model_error_load_cell_scale", "model_error_joint_position_m",
                        "model_error_leg_temperature_difference_k")
