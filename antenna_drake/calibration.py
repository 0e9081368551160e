"""Model updating: fit scenario parameters to measured natural frequencies.

:func:`calibrate` adjusts chosen scenario parameters (payload mass, inertia,
centre-of-mass height, and any scenario parameter of :data:`antenna_drake.parameters.PARAMETERS`
such as leg stiffness or geometry) so that the model's lowest natural
frequencies match measured ones, by bounded nonlinear least squares on the
relative frequency errors. Parameters are fitted in log space (all are
positive scales) so that sensitivities are dimensionless.

Besides the fit it reports what an engineer needs to trust it:

* residuals per frequency (Hz and relative);
* the normalised sensitivity matrix ``S_ij = d ln f_i / d ln p_j`` at the
  solution;
* identifiability: the singular values of S, and for each parameter the
  standard deviation of ``ln p`` implied by a stated relative measurement
  uncertainty of the frequencies (linearised covariance
  ``Cov(ln p) = sigma^2 (S^T S)^-1``, kept whole in
  :attr:`CalibrationResult.log_covariance`). A parameter is called identifiable
  when S has full column rank and that standard deviation is below
  ``identifiable_rel_std`` (default 10 %).

:func:`covariance_record` turns a result into the
:class:`~antenna_drake.config.uncertainty.CalibrationCovariance` that
``antenna-drake calibrate --out FILE.yaml`` writes beside the fitted scenario
as ``FILE.covariance.yaml`` (:func:`covariance_path`), for the uncertainty
propagation of :mod:`antenna_drake.uncertainty`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np

from antenna_drake.analysis.modal import modal_analysis
from antenna_drake.config.scenario import Scenario, ScenarioError, scenario_dir
from antenna_drake.config.uncertainty import CalibrationCovariance
from antenna_drake.kinematics import pose_from_rpy_deg
from antenna_drake.outputs.files import read_regular_prefix
from antenna_drake.parameters import ParameterError, apply_parameters, scenario_parameters
from antenna_drake.parameters import get_parameter as _get


class CalibrationError(ValueError):
    """Bad calibration input; the message names the argument and the allowed range."""


def known_parameters() -> dict[str, str]:
    """Every parameter name :func:`calibrate` accepts (the scenario parameters of the registry), with its meaning."""
    return {k: p.meaning for k, p in scenario_parameters().items()}


def get_parameter(s: Scenario, name: str) -> float:
    """The scenario's value of registry parameter ``name`` (CalibrationError for an unknown name)."""

    if name not in known_parameters():
        raise CalibrationError(f"parameters: unknown parameter '{name}'; known: {', '.join(known_parameters())}")
    try:
        return _get(s, name)
    except ParameterError as e:
        raise CalibrationError(f"parameters: {e}") from None


def set_parameters(s: Scenario, values: dict[str, float]) -> Scenario:
    """A validated copy of ``s`` with registry ``values`` applied (see :func:`antenna_drake.parameters.apply_parameters`)."""
    for k in values:
        if k not in known_parameters():
            raise CalibrationError(f"parameters: unknown parameter '{k}'; known: {', '.join(known_parameters())}")
    try:
        return apply_parameters(s, values)
    except ParameterError as e:
        raise CalibrationError(f"parameters: {e}") from None


def default_frequency_model(pose_rpy_deg=(0.0, 0.0, 0.0), num_modes: int = 6) -> Callable[[Scenario], np.ndarray]:
    """Lowest mechanism frequencies (Hz) at a pose, by the rigid-loop modal model of the Drake plant."""

    def model(s: Scenario) -> np.ndarray:

        roll, pitch, yaw = pose_rpy_deg
        X = pose_from_rpy_deg(roll, pitch, yaw, home_pose=s.home_pose)
        return np.asarray(modal_analysis(s, X, method="rigid_loop").frequencies_hz[:num_modes], float)

    return model


@dataclasses.dataclass
class CalibrationResult:
    parameter_names: list[str]
    initial: dict
    fitted: dict
    bounds: dict
    target_hz: np.ndarray
    initial_hz: np.ndarray
    fitted_hz: np.ndarray
    residual_hz: np.ndarray
    relative_error: np.ndarray
    sensitivity: np.ndarray  # (n_targets, n_params), d ln f / d ln p
    singular_values: np.ndarray
    log_std: np.ndarray  # (n_params,) standard deviation of ln p
    log_covariance: np.ndarray  # (n_params, n_params) covariance of ln p, sigma^2 (S^T S)^-1 (inf without full rank)
    mode_indices: np.ndarray  # (n_targets,) model modes matched to the targets
    identifiable: dict
    frequency_uncertainty_rel: float
    success: bool
    message: str
    nfev: int
    scenario: Scenario

    @property
    def max_relative_error(self) -> float:
        return float(np.max(np.abs(self.relative_error)))

    def summary(self) -> dict:
        return {
            "parameters": self.parameter_names,
            "initial": self.initial,
            "fitted": self.fitted,
            "bounds": self.bounds,
            "target_hz": self.target_hz,
            "fitted_hz": self.fitted_hz,
            "relative_error": self.relative_error,
            "max_relative_error": self.max_relative_error,
            "sensitivity_dlnf_dlnp": self.sensitivity,
            "singular_values": self.singular_values,
            "parameter_rel_std": np.expm1(self.log_std),
            "log_covariance": self.log_covariance,
            "identifiable": self.identifiable,
            "frequency_uncertainty_rel": self.frequency_uncertainty_rel,
            "success": self.success,
            "message": self.message,
            "model_evaluations": self.nfev,
        }


def calibrate(
    scenario: Scenario,
    target_hz,
    parameters: dict[str, tuple[float, float]],
    *,
    initial: dict[str, float] | None = None,
    frequency_model: Callable[[Scenario], np.ndarray] | None = None,
    mode_indices=None,
    frequency_uncertainty_rel: float = 0.005,
    identifiable_rel_std: float = 0.10,
    max_evaluations: int = 400,
) -> CalibrationResult:
    """Fit ``parameters`` (name -> (lower, upper) bounds) so that the model matches ``target_hz``.

    Parameters
    ----------
    target_hz : measured natural frequencies (Hz), matched in ascending order to
        the model's modes ``mode_indices`` (default: the lowest ``len(target_hz)``).
    parameters : names from :func:`known_parameters` with positive bounds.
    initial : starting values (default: the scenario's values, clipped into the bounds).
    frequency_model : ``f(scenario) -> frequencies_hz`` (default: rigid-loop modal
        analysis at the initial position).
    frequency_uncertainty_rel : 1-sigma relative uncertainty of each measured
        frequency, used for the identifiability report.
    """
    from scipy.optimize import least_squares

    target = np.asarray(target_hz, dtype=float).ravel()
    if target.size == 0 or not np.all(np.isfinite(target)) or np.any(target <= 0):
        raise CalibrationError(f"target_hz = {target.tolist()} must be a non-empty list of finite frequencies > 0 Hz")
    if not parameters:
        raise CalibrationError("parameters: give at least one parameter to fit")
    if not (0 < frequency_uncertainty_rel < 1):
        raise CalibrationError(f"frequency_uncertainty_rel = {frequency_uncertainty_rel} is outside (0, 1)")
    names = list(parameters)
    for n in names:
        get_parameter(scenario, n)  # name check
        lo, hi = parameters[n]
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise CalibrationError(f"parameters['{n}'] bounds ({lo}, {hi}) must satisfy 0 < lower < upper < inf")
    idx = np.arange(target.size) if mode_indices is None else np.asarray(mode_indices, int)
    if idx.size != target.size:
        raise CalibrationError(f"mode_indices has {idx.size} entries for {target.size} target frequencies")
    model = frequency_model or default_frequency_model()
    x0 = []
    for n in names:
        lo, hi = parameters[n]
        v = (initial or {}).get(n, get_parameter(scenario, n))
        if not np.isfinite(v) or v <= 0:
            v = np.sqrt(lo * hi)
        x0.append(np.log(np.clip(v, lo, hi)))
    x0 = np.array(x0)
    lb = np.log([parameters[n][0] for n in names])
    ub = np.log([parameters[n][1] for n in names])
    try:
        set_parameters(scenario, dict(zip(names, np.exp(x0))))
    except ScenarioError as e:
        raise CalibrationError(
            f"parameters {names} at their start values {np.round(np.exp(x0), 6).tolist()} give an invalid "
            f"scenario ({e}); fit the missing components too (e.g. payload_transverse_inertia_kg_m2 with "
            f"payload_izz_kg_m2) or start from a scenario that has them") from None
    cache: dict = {}

    def freqs(x):
        key = tuple(np.round(x, 14))
        if key not in cache:
            s = set_parameters(scenario, dict(zip(names, np.exp(x))))
            f = np.asarray(model(s), float)
            if f.size <= idx.max():
                raise CalibrationError(f"the model gives {f.size} frequencies; mode index {idx.max()} requested")
            cache[key] = f[idx]
        return cache[key]

    def residual(x):
        return (freqs(x) - target) / target

    f_init = freqs(x0)
    sol = least_squares(residual, x0, bounds=(lb, ub), x_scale=1.0, diff_step=1e-6, max_nfev=max_evaluations,
                        xtol=1e-12, ftol=1e-12, gtol=1e-12)
    x = sol.x
    f_fit = freqs(x)
    # Normalised sensitivities d ln f / d ln p by central differences.
    h = 1e-4
    S = np.zeros((target.size, len(names)))
    for j in range(len(names)):
        step = np.zeros(len(names))
        step[j] = h
        S[:, j] = (np.log(freqs(x + step)) - np.log(freqs(x - step))) / (2 * h)
    sv = np.linalg.svd(S, compute_uv=False)
    full_rank = sv.size == len(names) and sv[-1] > 1e-8 * max(sv[0], 1e-300)
    if full_rank:
        cov = frequency_uncertainty_rel ** 2 * np.linalg.inv(S.T @ S)
        cov = 0.5 * (cov + cov.T)
        log_std = np.sqrt(np.clip(np.diag(cov), 0, None))
    else:
        cov = np.full((len(names), len(names)), np.inf)
        log_std = np.full(len(names), np.inf)
    at_bound = (np.abs(x - lb) < 1e-9) | (np.abs(x - ub) < 1e-9)
    identifiable = {n: bool(full_rank and log_std[j] < np.log1p(identifiable_rel_std) and not at_bound[j])
                    for j, n in enumerate(names)}
    fitted_scenario = set_parameters(scenario, dict(zip(names, np.exp(x))))
    return CalibrationResult(
        parameter_names=names,
        initial=dict(zip(names, np.exp(x0).tolist())),
        fitted=dict(zip(names, np.exp(x).tolist())),
        bounds={n: list(parameters[n]) for n in names},
        target_hz=target,
        initial_hz=f_init,
        fitted_hz=f_fit,
        residual_hz=f_fit - target,
        relative_error=(f_fit - target) / target,
        sensitivity=S,
        singular_values=sv,
        log_std=log_std,
        log_covariance=cov,
        mode_indices=idx,
        identifiable=identifiable,
        frequency_uncertainty_rel=frequency_uncertainty_rel,
        success=bool(sol.success),
        message=str(sol.message),
        nfev=int(sol.nfev),
        scenario=fitted_scenario,
    )


def covariance_path(scenario_path: str | Path) -> Path:
    """Where the covariance of a fitted scenario file lives: ``NAME.covariance.yaml`` beside ``NAME.yaml``.

    For a shipped scenario (in the package's scenario folder, where every ``*.yaml`` is a scenario) it is
    ``scenarios/uncertainty/NAME.covariance.yaml``.
    """
    p = Path(scenario_path)
    stem = p.name[:-len(p.suffix)] if p.suffix in (".yaml", ".yml") else p.name
    folder = p.parent
    if folder.resolve() == scenario_dir().resolve():
        folder = folder / "uncertainty"
    return folder / f"{stem}.covariance.yaml"


#: The comment line that pairs a fitted scenario file with its covariance file.
FIT_ID_PREFIX = "# fit id: "


def fit_id_line(scenario_text: str) -> str:
    """The last line of a fitted scenario file and of its covariance: an id derived from the scenario's text."""
    import hashlib

    return f"{FIT_ID_PREFIX}{hashlib.sha256(scenario_text.encode()).hexdigest()[:16]}\n"


def fit_id(path: str | Path) -> str | None:
    """The fit id a scenario or covariance file written by ``calibrate --out`` ends with (None without one)."""
    data = read_regular_prefix(path, 1 << 24) or b""
    last = data.rstrip(b"\n").rsplit(b"\n", 1)[-1].decode("utf-8", errors="replace")
    return last[len(FIT_ID_PREFIX):].strip() if last.startswith(FIT_ID_PREFIX) else None


def check_fit_pair(scenario_path: str | Path, cov_path: str | Path) -> None:
    """CalibrationError when both files carry fit ids and they differ (a pair from two different fits)."""
    a, b = fit_id(scenario_path), fit_id(cov_path)
    if a is not None and b is not None and a != b:
        raise CalibrationError(f"{cov_path} belongs to another fit than {scenario_path} (fit id {b}, the scenario's "
                               f"is {a}); run antenna-drake calibrate --out again, or give --covariance")


def covariance_record(result: CalibrationResult, scenario_name: str, pose_rpy_deg=(0.0, 0.0, 0.0),
                      description: str = ""):
    """The :class:`~antenna_drake.config.uncertainty.CalibrationCovariance` of a fit (CalibrationError without full rank)."""
    if not np.all(np.isfinite(result.log_covariance)):
        raise CalibrationError(f"the fit of {result.parameter_names} does not determine every parameter (the "
                               f"sensitivity matrix is rank deficient): no covariance")
    return CalibrationCovariance(
        scenario=scenario_name,
        description=description or (f"linearised covariance of ln p = sigma^2 (S^T S)^-1 at the fit, sigma = "
                                    f"{result.frequency_uncertainty_rel:g} relative per target frequency"),
        parameters=list(result.parameter_names),
        # as the fitted scenario reports them: a relative parameter (mass_scale) reads 1 there, its fit baked in
        values=[float(get_parameter(result.scenario, n)) for n in result.parameter_names],
        target_hz=[float(x) for x in result.target_hz],
        fitted_hz=[float(x) for x in result.fitted_hz],
        pose_rpy_deg=[float(x) for x in pose_rpy_deg],
        mode_indices=[int(i) for i in result.mode_indices],
        frequency_uncertainty_rel=float(result.frequency_uncertainty_rel),
        sensitivity=[[float(x) for x in row] for row in result.sensitivity],
        log_covariance=[[float(x) for x in row] for row in result.log_covariance],
    )


__all__ = ["calibrate", "CalibrationResult", "CalibrationError", "known_parameters", "set_parameters",
           "get_parameter", "default_frequency_model", "ScenarioError", "covariance_path", "covariance_record",
           "fit_id", "fit_id_line", "check_fit_pair"]
