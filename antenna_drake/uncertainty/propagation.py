"""Propagating input uncertainty to a study's entries: linearised and by seeded Monte Carlo.

Linearised (``method="linearized"``)
    Central differences about the inputs' means, one input at a time, step a
    quarter of its standard deviation (:data:`FD_STEP_STD`):
    ``c_j = sigma_j (y(mu + h_j e_j) - y(mu - h_j e_j)) / (2 h_j)`` is input j's
    contribution to the standard deviation. An assumed quantity's step moves
    the calibrated parameters with it (the refit of
    :mod:`antenna_drake.uncertainty.inputs`), so ``c_j`` is the total effect.
    Each block of inputs (assumed quantities, study parameters, calibrated
    parameters in ``ln p``; see :meth:`InputModel.blocks`) adds ``g^T C g``
    (``g`` the derivatives, ``C`` the block's covariance), attributed to input
    j as ``g_j (C g)_j`` (the shares sum to the variance and can be negative
    for anti-correlated inputs).
    The band is ``y(mu) +- 1.96 std`` (normal).
Monte Carlo (``method="montecarlo"``)
    ``samples`` seeded joint draws (:meth:`InputModel.draw`; with a conditional
    calibration the refit of each draw takes one Gauss-Newton step on the
    calibration's own frequencies, :func:`_corrected_refit`), evaluated on the
    sweep engine; mean, standard deviation (ddof 1) and the 2.5 and 97.5
    percentiles (linear interpolation) over the draws that evaluated (draws
    outside the registry ranges or the workspace are counted, not used).
    Sensitivities then come from a linear regression of each entry on the
    standardised inputs: input j's share is ``beta_j r_j`` (standardised
    coefficient times correlation), which sums to the regression's R^2.

``method="both"`` reports the Monte Carlo band and the linearised one beside it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from antenna_drake.parameters import PARAMETERS
from antenna_drake.progress import Progress
from antenna_drake.uncertainty.engine import evaluate_rows
from antenna_drake.uncertainty.inputs import Block, InputModel, StudyParameter
from antenna_drake.uncertainty.metrics import ModalCase, ModalCasesMetric, StudyMetric

METHODS = ("linearized", "montecarlo", "both")
Z95 = 1.959963984540054  # two-sided 95 % of the standard normal
#: Finite-difference step of the linearisation, in standard deviations of each input.
FD_STEP_STD = 0.25


@dataclasses.dataclass(frozen=True)
class Entry:
    """One predicted number: ``name``, the metric ``column`` it reads, its ``unit``, the paper's value (or None).

    ``status``: "predicted" or "fitted"; ``smooth``: False for quantities that
    jump (a peak picked on a frequency grid), which get no linearised band;
    ``paper_rounding``: half the last digit of the paper's printed value.
    """

    name: str
    column: str
    unit: str
    paper: float | None = None
    status: str = "predicted"
    smooth: bool = True
    note: str = ""
    # Half the last digit the paper prints (its value is rounded): the band is widened by this for inside_95.
    paper_rounding: float = 0.0


@dataclasses.dataclass
class Study:
    """A named set of entries computed by one metric, with the study's own parameters."""

    name: str
    title: str
    metric: StudyMetric
    entries: list[Entry]
    parameters: dict[str, StudyParameter] = dataclasses.field(default_factory=dict)
    notes: list[str] = dataclasses.field(default_factory=list)
    # False: the entries do not depend on the calibrated parameters (they are left out of the inputs).
    uses_calibration: bool = True


@dataclasses.dataclass
class Band:
    mean: float
    std: float
    p2_5: float
    p97_5: float

    def inside(self, value, rounding: float = 0.0) -> bool | None:
        """Whether ``value`` (given to +-``rounding``) lies in [p2_5, p97_5]; None without a value or a band."""
        if value is None or not all(math.isfinite(x) for x in (self.p2_5, self.p97_5)):
            return None
        return bool(self.p2_5 - rounding <= value <= self.p97_5 + rounding)

    def to_dict(self, paper=None, rounding: float = 0.0) -> dict:
        return {"mean": _f(self.mean), "std": _f(self.std), "p2_5": _f(self.p2_5), "p97_5": _f(self.p97_5),
                "inside_95": self.inside(paper, rounding)}


def _f(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


@dataclasses.dataclass
class Contribution:
    """Input ``parameter``'s share of an entry's variance."""

    parameter: str
    kind: str  # "assumed", "study" or "calibrated"
    derivative: float  # d entry / d input (per unit of the input; calibrated: per unit of ln p)
    input_std: float  # the input's standard deviation (calibrated: of ln p)
    std_contribution: float  # derivative * input_std (entry's unit)
    variance_share: float  # of the entry's (linearised or regression) variance

    def to_dict(self) -> dict:
        return {k: (_f(v) if isinstance(v, float) else v) for k, v in dataclasses.asdict(self).items()}


@dataclasses.dataclass
class EntryResult:
    entry: Entry
    nominal: float
    montecarlo: Band | None
    linearized: Band | None
    contributions: list[Contribution]

    @property
    def band(self) -> Band | None:
        return self.montecarlo if self.montecarlo is not None else self.linearized

    def to_dict(self) -> dict:
        e = self.entry
        b = self.band
        d = {"name": e.name, "unit": e.unit, "status": e.status, "nominal": _f(self.nominal),
             **(b.to_dict(e.paper, e.paper_rounding) if b is not None else
                {"mean": None, "std": None, "p2_5": None, "p97_5": None, "inside_95": None}),
             "paper": e.paper, "paper_rounding": e.paper_rounding,
             "method": "montecarlo" if self.montecarlo is not None else "linearized"}
        if self.montecarlo is not None and self.linearized is not None:
            d["linearized"] = self.linearized.to_dict(e.paper, e.paper_rounding)
        if e.note:
            d["note"] = e.note
        return d


@dataclasses.dataclass
class Prediction:
    study: Study
    inputs: InputModel
    method: str
    samples: int
    seed: int
    results: list[EntryResult]
    num_ok: int
    failures: dict[str, int]
    engine: str
    wall_time_s: float

    def entry(self, name: str) -> EntryResult:
        return next(r for r in self.results if r.entry.name == name)

    def ranking(self) -> list[dict]:
        """Inputs ranked by their mean variance share over the entries."""
        acc: dict[str, list] = {}
        for r in self.results:
            for c in r.contributions:
                acc.setdefault(c.parameter, [c.kind, []])[1].append(c.variance_share)
        rows = [{"parameter": k, "kind": v[0], "mean_variance_share": float(np.mean(v[1]))} for k, v in acc.items()]
        return sorted(rows, key=lambda d: -d["mean_variance_share"])

    def to_dict(self) -> dict:
        q = self.inputs
        inputs = [{"parameter": x.parameter, "kind": "study" if x.parameter in q.study else "assumed",
                   "distribution": x.describe(), "mean": x.distribution_mean(), "std": x.distribution_std(),
                   "source": x.source} for x in q.quantities]
        if q.calibration is not None:
            c = q.calibration
            inputs += [{"parameter": n, "kind": "calibrated", "distribution": "normal in ln p (covariance)",
                        "mean": float(np.exp(c.log_center[k])), "std_ln": float(c.log_std[k]), "source": c.source}
                       for k, n in enumerate(c.names)]
        return {
            "study": self.study.name, "title": self.study.title, "method": self.method,
            "samples": self.samples, "seed": self.seed, "num_ok": self.num_ok, "failures": self.failures,
            "engine": self.engine, "wall_time_s": self.wall_time_s,
            "refit_calibration": bool(q.calibration is not None and np.any(q.calibration.refit)),
            "inputs": inputs,
            "entries": [r.to_dict() for r in self.results],
            "sensitivities": {r.entry.name: [c.to_dict() for c in r.contributions] for r in self.results},
            "ranking": self.ranking(),
            "notes": list(self.study.notes),
        }


def failure_kind(status: str, reason: str) -> str:
    """A short category for a draw that did not evaluate (counted in :attr:`Prediction.failures`)."""
    if "triangle inequality" in reason:
        return "unphysical payload inertia (Izz > Ixx + Iyy)"
    if "outside the workspace" in reason or status == "infeasible":
        return "pose outside the workspace"
    if "outside the allowed range" in reason:
        return "parameter outside its allowed range"
    return f"{status}: {reason[:80]}"


def _fd_rows(inputs: InputModel):
    """Rows at the centre and at +- FD_STEP_STD standard deviations of each input; one label per input pair."""
    Q = len(inputs.quantities)
    K = len(inputs.calibration.names) if inputs.calibration else 0
    base_dev, base_cal = np.zeros((1, Q)), np.zeros((1, K))
    labels: list[tuple[Block, int]] = []  # (block, position in the block)
    devs, cals = [], []
    for b in inputs.blocks():
        for m, (idx, s) in enumerate(zip(b.index, b.std)):
            if s <= 0:
                continue
            for sign in (1.0, -1.0):
                d, c = base_dev.copy(), base_cal.copy()
                (c if b.kind == "calibrated" else d)[0, idx] = sign * FD_STEP_STD * s
                devs.append(d)
                cals.append(c)
            labels.append((b, m))
    rows = [inputs.rows_from(base_dev, base_cal)]
    if devs:
        rows.append(inputs.rows_from(np.vstack(devs), np.vstack(cals)))
    return np.vstack(rows), labels


def _linearized(y0: float, pairs: np.ndarray, labels):
    """Band and contributions of one entry from its +- rows (pairs (L, 2)) and the labels of :func:`_fd_rows`.

    Per block of inputs with covariance C, the derivative vector g gives the
    variance ``g^T C g``, attributed to input j as ``g_j (C g)_j``.
    """
    if not math.isfinite(y0) or not np.all(np.isfinite(pairs)):
        return None, []
    contribs, var = [], 0.0
    blocks: dict[int, list] = {}
    for i, (b, m) in enumerate(labels):
        blocks.setdefault(id(b), [b, []])[1].append((m, i))
    for b, items in blocks.values():
        ms = [m for m, _ in items]
        std = b.std[ms]
        g = np.array([(pairs[i, 0] - pairs[i, 1]) / (2 * FD_STEP_STD * std[k]) for k, (_, i) in enumerate(items)])
        C = b.covariance[np.ix_(ms, ms)]
        Cg = C @ g
        var += float(g @ Cg)
        for k, m in enumerate(ms):
            contribs.append((b.names[m], b.kind, float(g[k]), float(std[k]), float(g[k] * std[k]), float(g[k] * Cg[k])))
    std_y = math.sqrt(max(var, 0.0))
    out = [Contribution(n, kd, d, s, c, v / var if var > 0 else 0.0) for n, kd, d, s, c, v in contribs]
    out.sort(key=lambda c: -abs(c.variance_share))
    return Band(y0, std_y, y0 - Z95 * std_y, y0 + Z95 * std_y), out


def _regression_contributions(y: np.ndarray, X: np.ndarray, names, kinds) -> list[Contribution]:
    """Standardised regression coefficients of y on the inputs X (n, P), squared, as variance shares."""
    sx = X.std(axis=0)
    use = sx > 0
    if y.size < use.sum() + 2 or not np.any(use):
        return []
    Z = (X[:, use] - X[:, use].mean(axis=0)) / sx[use]
    sy = y.std()
    if sy == 0:
        return []
    yz = (y - y.mean()) / sy
    beta, *_ = np.linalg.lstsq(np.c_[np.ones(len(y)), Z], yz, rcond=None)
    b = beta[1:]
    r = Z.T @ yz / len(y)  # correlations of each standardised input with the entry
    sel = np.flatnonzero(use)
    out = [Contribution(str(names[j]), str(kinds[j]), float(bj * sy / sx[j]), float(sx[j]), float(bj * sy),
                        float(bj * rj)) for j, bj, rj in zip(sel, b, r)]
    return sorted(out, key=lambda c: -c.variance_share)


def _mc_band(v: np.ndarray) -> Band | None:
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    return Band(float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0,
                float(np.percentile(v, 2.5)), float(np.percentile(v, 97.5)))


def _corrected_refit(scenario, inputs: InputModel, dev, cal, workers, scheduler, on_rows_done=None) -> np.ndarray:
    """Monte Carlo rows whose calibrated parameters take one Gauss-Newton step from the linear refit.

    The linear refit keeps the calibration's frequencies to first order only; the
    frequencies are evaluated at each draw's linearly refitted payload (on the
    sweep engine) and :meth:`CalibrationBlock.refit_step` moves it to the fit of
    that geometry, before the draw's own calibration deviation is added back.
    """
    c = inputs.calibration
    cov = c.covariance  # type: ignore[union-attr]
    idx = np.asarray(cov.mode_indices or range(len(cov.target_hz)), int)  # type: ignore[union-attr]
    roll, pitch, _ = cov.pose_rpy_deg  # type: ignore[union-attr]
    metric = ModalCasesMetric([ModalCase(roll, pitch)], num_modes=int(idx.max()) + 1, method="rigid_loop")
    centre = inputs.rows_from(dev, np.zeros_like(cal))
    reg = [j for j, n in enumerate(inputs.columns) if n in PARAMETERS]  # the study's own parameters do not enter
    res = evaluate_rows(scenario, metric, [inputs.columns[j] for j in reg], centre[:, reg], workers=workers,
                        scheduler=scheduler, on_rows_done=on_rows_done)
    f = np.column_stack([res.values[f"c0_f{i + 1}_hz"] for i in idx])
    kc = inputs.calibration_columns()
    log_p = np.log(centre[:, kc])
    rows = centre.copy()
    rows[:, kc] = np.exp(log_p + c.refit_step(f, log_p) + cal)  # type: ignore[union-attr]
    return rows


def propagate(scenario, study: Study, inputs: InputModel, *, method: str = "both", samples: int = 64, seed: int = 0,
              workers: int = 1, scheduler=None, progress: bool | None = False) -> Prediction:
    """The entries of ``study`` with their uncertainty (module docstring). Seeded: the same call gives the same numbers.

    ``progress``: a bar of the evaluations on stderr (None: on a terminal only; see :mod:`antenna_drake.progress`).
    """
    import time

    if method not in METHODS:
        raise ValueError(f"method = {method!r}: allowed values are {', '.join(METHODS)}")
    t0 = time.perf_counter()
    use_mc = method in ("montecarlo", "both")
    use_lin = method in ("linearized", "both")
    fd, labels = _fd_rows(inputs)
    if not use_lin:
        fd = fd[:1]
    mc = np.zeros((0, fd.shape[1]))
    refit = use_mc and inputs.calibration is not None and inputs.calibration.refitting
    n_eval = fd.shape[0] + (2 if refit else 1) * (int(samples) if use_mc else 0)
    with Progress(n_eval, f"predict {study.name}", enabled=progress, unit="evaluations") as bar:
        if use_mc:
            dev, cal = inputs.draw_deviations(int(samples), int(seed))
            mc = inputs.rows_from(dev, cal)
            if refit:
                mc = _corrected_refit(scenario, inputs, dev, cal, workers, scheduler, bar.update)
        rows = np.vstack([fd, mc])
        res = evaluate_rows(scenario, study.metric, inputs.columns, rows, workers=workers, scheduler=scheduler,
                            on_rows_done=bar.update)
    n_fd = fd.shape[0]
    ok_mc = res.ok[n_fd:]
    failures: dict[str, int] = {}
    for st, why in zip(res.status[n_fd:][~ok_mc], res.reason[n_fd:][~ok_mc]):
        kind = failure_kind(str(st), str(why))
        failures[kind] = failures.get(kind, 0) + 1
    names = inputs.columns
    kinds = ["study" if n in inputs.study else "calibrated" if inputs.calibration and n in inputs.calibration.names
             else "assumed" for n in names]
    Xmc = mc.copy()  # inputs in their own units; calibrated ones in ln p, as they are drawn
    for j, k in enumerate(kinds):
        if k == "calibrated":
            Xmc[:, j] = np.log(mc[:, j])
    results = []
    for e in study.entries:
        col = res.values[e.column]
        y0 = float(col[0]) if res.ok[0] else math.nan
        lin, contribs = (None, [])
        if use_lin and e.smooth and labels:
            lin, contribs = _linearized(y0, col[1:n_fd].reshape(-1, 2), labels)
        elif use_lin and e.smooth and math.isfinite(y0):
            lin = Band(y0, 0.0, y0, y0)
        mcb = _mc_band(col[n_fd:][ok_mc]) if use_mc else None
        if use_mc and not contribs and mcb is not None:
            yy = col[n_fd:][ok_mc]
            fin = np.isfinite(yy)
            contribs = _regression_contributions(yy[fin], Xmc[ok_mc][fin], names, kinds)
        results.append(EntryResult(e, y0, mcb, lin, contribs))
    return Prediction(study, inputs, method, int(samples) if use_mc else 0, int(seed), results,
                      int(ok_mc.sum()), failures, res.engine, time.perf_counter() - t0)
