"""The uncertain inputs of a prediction: assumed quantities, study parameters and the calibration.

Three kinds of input, drawn jointly:

* **assumed scenario quantities** (registry parameters such as ``base_radius_m``),
  each with the distribution its :class:`UncertainQuantity` states (the prior);
* **study parameters** (``swing_period_s`` ...), quantities of a study that are
  not scenario fields, declared by the study, drawn as stated;
* **calibrated parameters** (``payload_mass_fixed_inertia_kg`` ...): normal in
  ``ln p`` with the covariance the fit left (``sigma^2 (S_p^T S_p)^-1``,
  :class:`~antenna_drake.config.uncertainty.CalibrationCovariance`).

With ``refit_calibration`` (the default) the calibration stays conditional on
the geometry it assumed, in the linear-Gaussian approximation of the fit: the
fitted frequencies ``f`` respond to the assumed quantities ``a`` and to
``ln p`` as ``d ln f = S_a da + S_p d ln p`` (``S_p`` from the covariance
file, ``S_a`` by central differences of the calibration's own frequency model
at the fit, step half a standard deviation), the data are the target
frequencies with relative noise sigma, the assumed quantities have their stated
means and variances as a normal prior, and a quantity of the uncertainty file
that names a *calibrated* parameter is that parameter's prior (standard
deviation ``std / value`` in ``ln p``; without one the prior is flat). Then

* ``ln p | a ~ N(ln p0 + G (a - a0), Sigma_p)`` with
  ``Sigma_p = (S_p^T S_p / sigma^2 + P)^-1`` and ``G = -Sigma_p S_p^T S_a / sigma^2``
  (the payload refitted to the moved geometry; ``P`` the prior precisions), and
* ``a ~ N(mu_a + shift, C_a)``, ``C_a = (C_0^-1 + S_a^T W S_a)^-1``,
  ``W = I / sigma^2 - S_p Sigma_p S_p^T / sigma^4``: the geometry that the
  payload cannot absorb is constrained by the data too (Table 3's frequency
  ratios, for the paper). The stated uniform or triangular ranges then enter
  with their mean and standard deviation (normal draws).

Without ``refit_calibration`` the three kinds are independent, drawn as stated.

Rows of a sample table hold one column per input, in the order of
:attr:`InputModel.columns`; registry columns are values in their units, ready
for :func:`antenna_drake.parameters.apply_parameters`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from antenna_drake.calibration import default_frequency_model
from antenna_drake.config.scenario import Scenario, scenario_to_yaml
from antenna_drake.config.uncertainty import CalibrationCovariance, UncertainQuantity, UncertaintyConfig
from antenna_drake.config.validation import ConfigError
from antenna_drake.parameters import PARAMETERS, apply_parameters, get_parameter


class InputError(ConfigError):
    """An uncertainty input that does not fit the scenario or study; the message names it."""


@dataclasses.dataclass(frozen=True)
class StudyParameter:
    """A quantity of a study that is not a scenario field (e.g. the swing period)."""

    name: str
    nominal: float
    meaning: str
    lo: float = -math.inf
    hi: float = math.inf


@dataclasses.dataclass
class CalibrationBlock:
    """The calibrated parameters and their coupling to the assumed quantities (module docstring)."""

    names: list[str]
    log_center: np.ndarray  # (k,) ln of the scenario's (fitted) values
    log_covariance: np.ndarray  # (k, k) Sigma_p: covariance of ln p given the assumed quantities
    refit: np.ndarray  # (k, n_a) G = d ln p* / d a for InputModel.assumed_names (zeros without refit)
    assumed_shift: np.ndarray  # (n_a,) posterior minus prior mean of the assumed quantities
    assumed_covariance: np.ndarray | None  # (n_a, n_a) C_a; None: the stated distributions, independent
    prior_log_std: np.ndarray  # (k,) prior standard deviation of ln p (inf: flat)
    source: str
    # The fit's data and model, for the Gauss-Newton correction of the refit (refit_step).
    covariance: CalibrationCovariance | None = None
    sigma: float = 0.0

    @property
    def refitting(self) -> bool:
        return self.assumed_covariance is not None and bool(np.any(self.refit))

    def refit_step(self, fitted_hz: np.ndarray, log_p: np.ndarray) -> np.ndarray:
        """One Gauss-Newton step of the conditional refit: ``d ln p`` (n, k) from the calibration's frequencies
        ``fitted_hz`` (n, targets) at the linearly refitted ``log_p`` (n, k); NaN rows give zero steps.

        The step minimises ``|ln f - ln f_target|^2 / sigma^2 + |ln p - ln p0|_P^2`` to first order:
        ``d ln p = -Sigma_p (S_p^T r / sigma^2 + P (ln p - ln p0))``.
        """
        cov = self.covariance
        if cov is None:
            return np.zeros_like(log_p)
        se = max(self.sigma, 1e-9)
        S = np.asarray(cov.sensitivity, float)
        r = np.log(fitted_hz) - np.log(np.asarray(cov.target_hz, float))
        P = np.where(np.isfinite(self.prior_log_std) & (self.prior_log_std > 0),
                     1.0 / np.where(self.prior_log_std > 0, self.prior_log_std, 1.0) ** 2, 0.0)
        Sig = np.linalg.inv(S.T @ S / se ** 2 + np.diag(P))
        grad = r @ S / se ** 2 + (log_p - self.log_center) * P
        step = -grad @ Sig.T
        return np.where(np.all(np.isfinite(step), axis=1, keepdims=True), step, 0.0)

    @property
    def log_std(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.log_covariance), 0.0, None))


@dataclasses.dataclass
class Block:
    """Inputs whose variance adds as ``g^T C g``: columns of the deviation vectors and their covariance."""

    kind: str  # "assumed", "study" or "calibrated"
    names: list[str]
    index: list[int]  # positions in the quantity deviations (assumed, study) or in ln p (calibrated)
    covariance: np.ndarray

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.covariance), 0.0, None))


@dataclasses.dataclass
class InputModel:
    """All uncertain inputs of one prediction (module docstring)."""

    quantities: list[UncertainQuantity]  # assumed scenario quantities and study parameters, as stated
    study: dict[str, StudyParameter]  # the study's parameters (nominal values for those not uncertain)
    calibration: CalibrationBlock | None
    reference: np.ndarray  # the scenario's values of assumed_names (where the fit was made)

    @property
    def assumed_names(self) -> list[str]:
        return [q.parameter for q in self.quantities if q.parameter in PARAMETERS]

    @property
    def study_names(self) -> list[str]:
        return list(self.study)

    @property
    def columns(self) -> list[str]:
        """Column names of a sample table: assumed registry quantities, calibrated parameters, study parameters."""
        cal = self.calibration.names if self.calibration else []
        return [*self.assumed_names, *cal, *self.study_names]

    def _assumed_index(self) -> list[int]:
        return [j for j, q in enumerate(self.quantities) if q.parameter in PARAMETERS]

    def _k(self) -> int:
        return len(self.calibration.names) if self.calibration else 0

    def centers(self) -> np.ndarray:
        """Centre of each quantity (n_Q,): the stated mean, moved by the posterior shift for assumed ones."""
        c = np.array([q.distribution_mean() for q in self.quantities])
        if self.calibration is not None and self.calibration.assumed_shift.size:
            c[self._assumed_index()] += self.calibration.assumed_shift
        return c

    def means(self) -> np.ndarray:
        """The row at the centre of every input (the linearisation point), with the refit applied."""
        return self.rows_from(np.zeros((1, len(self.quantities))), np.zeros((1, self._k())))[0]

    def blocks(self) -> list[Block]:
        """The inputs in groups of known covariance, for the linearised propagation."""
        aj = self._assumed_index()
        sj = [j for j, q in enumerate(self.quantities) if q.parameter not in PARAMETERS]
        var = np.array([q.distribution_std() ** 2 for q in self.quantities])
        Ca = np.diag(var[aj]) if self.calibration is None or self.calibration.assumed_covariance is None \
            else self.calibration.assumed_covariance
        out = [Block("assumed", [self.quantities[j].parameter for j in aj], aj, Ca),
               Block("study", [self.quantities[j].parameter for j in sj], sj, np.diag(var[sj]))]
        if self.calibration is not None:
            c = self.calibration
            out.append(Block("calibrated", list(c.names), list(range(len(c.names))), c.log_covariance))
        return [b for b in out if b.names]

    def rows_from(self, deviations: np.ndarray, calib_deviations: np.ndarray) -> np.ndarray:
        """Sample rows from deviations of the quantities from :meth:`centers` (n, Q, in their units) and
        of ``ln p`` from its conditional centre (n, k)."""
        n = deviations.shape[0]
        vals = self.centers() + deviations
        names = [q.parameter for q in self.quantities]
        assumed = self._assumed_index()
        cols = [vals[:, assumed]]
        if self.calibration is not None:
            c = self.calibration
            da = vals[:, assumed] - self.reference
            ln_p = c.log_center + da @ c.refit.T + calib_deviations
            cols.append(np.exp(ln_p))
        study = np.empty((n, len(self.study)))
        for j, (nm, sp) in enumerate(self.study.items()):
            study[:, j] = vals[:, names.index(nm)] if nm in names else sp.nominal
        cols.append(study)
        return np.concatenate(cols, axis=1)

    def draw(self, n: int, seed: int) -> np.ndarray:
        """``n`` seeded joint draws (rows of :attr:`columns`); the same seed gives the same rows."""
        return self.rows_from(*self.draw_deviations(n, seed))

    def draw_deviations(self, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
        """The deviations behind :meth:`draw`: of the quantities (n, Q) and of ``ln p`` from its refit (n, k)."""
        rng = np.random.default_rng(seed)
        dev = np.empty((n, len(self.quantities)))
        for j, q in enumerate(self.quantities):  # one column per quantity, in the file's order
            dev[:, j] = _draw(rng, q, n) - q.distribution_mean()
        cal = np.zeros((n, self._k()))
        if self.calibration is not None:
            c = self.calibration
            if c.assumed_covariance is not None and c.assumed_covariance.size:
                aj = self._assumed_index()
                dev[:, aj] = rng.standard_normal((n, len(aj))) @ _sqrt_psd(c.assumed_covariance).T
            cal = rng.standard_normal((n, self._k())) @ _sqrt_psd(c.log_covariance).T
        return dev, cal

    def calibration_columns(self) -> list[int]:
        """Positions of the calibrated parameters in :attr:`columns`."""
        n = len(self.assumed_names)
        return list(range(n, n + self._k()))


def _sqrt_psd(C: np.ndarray) -> np.ndarray:
    """A matrix L with L L^T = C for a symmetric positive semi-definite C (zero directions kept zero)."""
    w, V = np.linalg.eigh(0.5 * (C + C.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


def _draw(rng: np.random.Generator, q: UncertainQuantity, n: int) -> np.ndarray:
    if q.distribution == "normal":
        return q.distribution_mean() + q.distribution_std() * rng.standard_normal(n)
    lo, hi = float(q.lower), float(q.upper)  # type: ignore[arg-type]
    if hi == lo:
        rng.random(n)  # keep the stream aligned whatever the widths
        return np.full(n, lo)
    if q.distribution == "triangular":
        return rng.triangular(lo, float(q.mode), hi, n)  # type: ignore[arg-type]
    return rng.uniform(lo, hi, n)


def assumed_sensitivity(scenario: Scenario, cov: CalibrationCovariance, names: list[str],
                        steps: Mapping[str, float], frequency_model=None) -> np.ndarray:
    """``S_a = d ln f / d a`` (targets x len(names)) of the calibration's frequencies, the fit held.

    Central differences of the calibration's frequency model (default:
    rigid-loop modes ``cov.mode_indices`` at ``cov.pose_rpy_deg``), step
    ``steps[name]`` in the parameter's unit (a zero step gives a zero column).
    """

    key = None
    if frequency_model is None:  # the default model is deterministic: reuse a result of this process
        key = (scenario_to_yaml(scenario), tuple(cov.parameters), tuple(cov.values), tuple(cov.pose_rpy_deg),
               tuple(cov.mode_indices), tuple(names), tuple(float(steps[n]) for n in names))
        if key in _SENSITIVITY_CACHE:
            return _SENSITIVITY_CACHE[key].copy()
    idx = np.asarray(cov.mode_indices or range(len(cov.target_hz)), int)
    model = frequency_model or default_frequency_model(tuple(cov.pose_rpy_deg), int(idx.max()) + 1)
    S_a = np.zeros((idx.size, len(names)))
    for j, nm in enumerate(names):
        h = float(steps[nm])
        if h == 0.0:
            continue
        a0 = get_parameter(scenario, nm)
        f = [np.log(np.asarray(model(apply_parameters(scenario, {nm: a0 + s * h})), float)[idx]) for s in (1.0, -1.0)]
        S_a[:, j] = (f[0] - f[1]) / (2.0 * h)
    if key is not None:
        _SENSITIVITY_CACHE[key] = S_a.copy()
    return S_a


_SENSITIVITY_CACHE: dict[tuple, np.ndarray] = {}


def conditional_calibration(S_p: np.ndarray, S_a: np.ndarray, sigma: float, prior_precision: np.ndarray,
                            assumed_var: np.ndarray, residual: np.ndarray | None = None):
    """The linear-Gaussian update of the module docstring.

    Parameters
    ----------
    S_p : (m, k) d ln f / d ln p at the fit.   S_a : (m, n) d ln f / d a.
    sigma : relative 1-sigma noise of the target frequencies (0: exact data).
    prior_precision : (k,) prior precision of ln p (0: flat).
    assumed_var : (n,) prior variances of the assumed quantities.
    residual : (m,) predicted relative misfit at the prior means (default zero).

    Returns
    -------
    Sigma_p (k, k), G (k, n), C_a (n, n), shift (n,).
    """
    se = max(float(sigma), 1e-9)
    m = S_p.shape[0]
    Lam = S_p.T @ S_p / se ** 2 + np.diag(prior_precision)
    Sig = np.linalg.inv(Lam)
    G = -Sig @ S_p.T @ S_a / se ** 2
    W = np.eye(m) / se ** 2 - S_p @ Sig @ S_p.T / se ** 4
    R = np.diag(np.sqrt(np.clip(assumed_var, 0.0, None)))
    C_a = R @ np.linalg.inv(np.eye(len(assumed_var)) + R @ S_a.T @ W @ S_a @ R) @ R
    C_a = 0.5 * (C_a + C_a.T)
    shift = np.zeros(len(assumed_var)) if residual is None else -C_a @ S_a.T @ W @ residual
    if sigma == 0.0:
        Sig = np.zeros_like(Sig)
    return 0.5 * (Sig + Sig.T), G, C_a, shift


def build_input_model(scenario: Scenario, config: UncertaintyConfig, study: Mapping[str, StudyParameter],
                      covariance: CalibrationCovariance | None = None, covariance_source: str = "",
                      frequency_model=None, rel_tolerance: float = 1e-6) -> InputModel:
    """The :class:`InputModel` of ``scenario`` under ``config`` for a study with parameters ``study``.

    Raises :class:`InputError` naming the entry: a quantity that is neither a
    scenario parameter of the registry nor a study parameter, a pose parameter,
    or a covariance whose fitted values are not the scenario's (within
    ``rel_tolerance``). A quantity naming a calibrated parameter is its prior
    (module docstring).
    """
    fitted = set(covariance.parameters) if covariance is not None else set()
    quantities, priors = [], {}
    for q in config.quantities:
        nm = q.parameter
        if nm in study:
            quantities.append(q)
            continue
        p = PARAMETERS.get(nm)
        if p is None:
            import difflib

            known = [k for k, v in PARAMETERS.items() if v.kind == "scenario"] + list(study)
            close = difflib.get_close_matches(nm, known, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise InputError(f"uncertainty: unknown quantity '{nm}'{hint} (scenario parameters of the registry or "
                             f"this study's parameters: {', '.join(known)})")
        if p.kind != "scenario":
            raise InputError(f"uncertainty: '{nm}' is a pose offset, not an assumed quantity of the scenario")
        if nm in fitted:
            priors[nm] = q
            continue
        quantities.append(q)
    assumed = [q.parameter for q in quantities if q.parameter in PARAMETERS]
    model = InputModel(quantities, dict(study), None, np.array([get_parameter(scenario, n) for n in assumed]))
    if covariance is None:
        return model
    covariance.validate()
    current = np.array([get_parameter(scenario, n) for n in covariance.parameters])
    if np.any(np.abs(current - np.array(covariance.values)) > rel_tolerance * np.abs(covariance.values)):
        raise InputError(f"uncertainty: the covariance {covariance_source} belongs to a fit with "
                         f"{dict(zip(covariance.parameters, covariance.values))}; the scenario has "
                         f"{dict(zip(covariance.parameters, current.tolist()))}")
    S_p = np.asarray(covariance.sensitivity, float)
    sigma = covariance.frequency_uncertainty_rel if config.frequency_uncertainty_rel is None \
        else float(config.frequency_uncertainty_rel)
    prior_std = np.array([priors[n].distribution_std() / abs(v) if n in priors else np.inf
                          for n, v in zip(covariance.parameters, current)])
    prior_precision = np.where(np.isfinite(prior_std) & (prior_std > 0), 1.0 / np.where(prior_std > 0, prior_std, 1.0) ** 2,
                               0.0)
    k, n_a = len(current), len(assumed)
    var = np.array([q.distribution_std() ** 2 for q in quantities if q.parameter in PARAMETERS])
    if config.refit_calibration and n_a:
        steps = {q.parameter: 0.5 * q.distribution_std() for q in quantities if q.parameter in PARAMETERS}
        S_a = assumed_sensitivity(scenario, covariance, assumed, steps, frequency_model)
        mu = np.array([q.distribution_mean() for q in quantities if q.parameter in PARAMETERS])
        Sig, G, C_a, shift = conditional_calibration(S_p, S_a, sigma, prior_precision, var,
                                                     S_a @ (mu - model.reference))
        C: np.ndarray | None = C_a
    else:
        Sig, _, _, _ = conditional_calibration(S_p, np.zeros((S_p.shape[0], 0)), sigma, prior_precision, np.zeros(0))
        G, C, shift = np.zeros((k, n_a)), None, np.zeros(n_a)
    model.calibration = CalibrationBlock(list(covariance.parameters), np.log(current), Sig, G, shift, C, prior_std,
                                         covariance_source, covariance, float(sigma))
    return model
