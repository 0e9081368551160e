"""The modal payload of the paper fitted to Table 3 (initial position, K1) and nothing else.

The paper's modal model must have carried a payload of the order of 2 t that
it does not state. :func:`calibrate_paper` fits its mass,
transverse and axial inertia and centre-of-mass height with
:func:`antenna_drake.calibration.calibrate`; the shipped scenario
``paper_calibrated`` and its covariance file are what it computes
(``antenna-drake calibrate --paper --out ...`` writes both; a test checks them).
"""

from __future__ import annotations

import numpy as np

from antenna_drake.calibration import CalibrationResult, calibrate, covariance_record
from antenna_drake.config.scenario import Scenario, load_scenario
from antenna_drake.config.uncertainty import covariance_to_yaml
from antenna_drake.paper.values import TABLE3_FREQUENCIES_HZ

#: Parameters fitted to the paper's Table 3 (initial position, K1) and their bounds.
PAPER_CALIBRATION_PARAMETERS = {
    "payload_mass_fixed_inertia_kg": (100.0, 20000.0),
    "payload_transverse_inertia_kg_m2": (10.0, 20000.0),
    "payload_izz_kg_m2": (10.0, 20000.0),
    "payload_com_z_m": (0.01, 2.0),
}


def calibrate_paper(scenario: Scenario | None = None, frequency_uncertainty_rel: float = 0.005) -> CalibrationResult:
    """Fit the modal payload to the initial-position K1 row of the paper's Table 3 (and nothing else).

    The paper's modal model must have carried a payload of the order of 2 t
    that it does not state; its mass, transverse and axial
    inertia and centre-of-mass height are fitted here, starting from the
    geometric means of the bounds. ``frequency_uncertainty_rel``: the 1-sigma
    relative uncertainty of each of the paper's frequencies behind the reported
    covariance (default 0.5 %, an assumption: the paper gives none).
    """

    s = load_scenario("paper_k1") if scenario is None else scenario
    return calibrate(s, TABLE3_FREQUENCIES_HZ[("initial", "K1")], PAPER_CALIBRATION_PARAMETERS,
                     initial={k: float(np.sqrt(lo * hi)) for k, (lo, hi) in PAPER_CALIBRATION_PARAMETERS.items()},
                     frequency_uncertainty_rel=frequency_uncertainty_rel)


def calibrated_scenario_yaml(result: CalibrationResult, name: str = "paper_calibrated",
                             base_scenario: str = "paper_k1") -> str:
    """A layered scenario file: ``base_scenario`` plus the fitted payload."""
    pl = result.scenario.payload
    fitted = ", ".join(f"{k} = {v:.6g}" for k, v in result.fitted.items())
    lines = [
        "# Calibrated by antenna_drake.paper.calibration.calibrate_paper (`antenna-drake calibrate --paper`).",
        f"# FITTED to the paper's Table 3, initial position, K1 only: {fitted}.",
        f"# Fitted frequencies {np.round(result.fitted_hz, 4).tolist()} Hz vs "
        f"{np.round(result.target_hz, 4).tolist()} Hz (max error {100 * result.max_relative_error:.3f} %).",
        f"# Identifiable (0.5 % frequency uncertainty, < 10 % parameter std): {result.identifiable}.",
        f"# The parameters' linearised covariance: {name}.covariance.yaml (antenna_drake.calibration.covariance_path).",
        f"name: {name}",
        f'description: "{base_scenario} with the modal payload fitted to Table 3 (initial position, K1)"',
        f"base_scenario: {base_scenario}",
        "payload:",
        f"  mass_kg: {pl.mass_kg:.10g}",
        f"  inertia_kg_m2: [{', '.join(f'{x:.10g}' for x in pl.inertia_kg_m2)}]",
        f"  com_m: [{', '.join(f'{x:.10g}' for x in pl.com_m)}]",
    ]
    return "\n".join(lines) + "\n"


#: Name of the shipped calibrated scenario.
CALIBRATED_SCENARIO = "paper_calibrated"


def paper_calibration_files(result: CalibrationResult | None = None,
                            name: str = CALIBRATED_SCENARIO) -> tuple[str, str]:
    """The texts of the calibrated scenario file and of its covariance file, from ``result`` (default: a fresh fit)."""

    res = calibrate_paper() if result is None else result
    cov = covariance_record(res, name, (0.0, 0.0, 0.0))
    header = (f"Written by antenna-drake calibrate --paper (antenna_drake.paper.calibration).\n"
              f"Covariance of the fit of {name}.yaml: FITTED to the paper's Table 3, initial position, K1 only.\n"
              f"Standard deviation of ln p per parameter: "
              + ", ".join(f"{n} {s:.3g}" for n, s in zip(res.parameter_names, res.log_std)))
    return calibrated_scenario_yaml(res, name), covariance_to_yaml(cov, header)
