"""Evaluating a metric on a table of input rows: on the sweep engine, or in this process when it must.

:func:`evaluate_rows` splits the columns of the rows into registry
parameters (applied to the scenario by
:func:`antenna_drake.sweep.evaluate_samples`, local processes or Dask) and
study parameters (shipped to the workers in the metric's study table, keyed by
each row's registry values). When the registry values do not tell the rows
apart while their study values differ (no registry column varies), the rows
(the finite-difference rows of a study parameter) are evaluated here, one
after the other, with the same metric code.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antenna_drake.parameters import PARAMETERS, apply_parameters, get_parameter
from antenna_drake.sweep import evaluate_samples
from antenna_drake.uncertainty.metrics import StudyMetric, scenario_key


@dataclasses.dataclass
class RowResults:
    """Metric columns (n,) per column name, NaN where a row failed; ``status`` and ``reason`` per row."""

    values: dict[str, np.ndarray]
    status: np.ndarray
    reason: np.ndarray
    engine: str  # "sweep" or "in-process"

    @property
    def ok(self) -> np.ndarray:
        return self.status == "ok"


def _round_trip_names(scenario, names) -> list[str]:
    """Registry names whose value reads back exactly after it is set (usable as study-table keys)."""
    out = []
    for n in names:
        try:
            v = get_parameter(scenario, n)
            probe = v * (1.0 + 2.0 ** -20) if v != 0 else 2.0 ** -20
            if get_parameter(apply_parameters(scenario, {n: probe}), n) == probe:
                out.append(n)
        except Exception:  # noqa: BLE001 - a parameter that cannot be probed is just not a key
            continue
    return out


def _in_process(scenario, metric: StudyMetric, reg, rows_reg, study_rows, on_rows_done=None) -> RowResults:
    n = rows_reg.shape[0]
    values = {c: np.full(n, np.nan) for c in metric.columns}
    status = np.array(["ok"] * n, dtype=object)
    reason = np.array([""] * n, dtype=object)
    study_names = list(metric.study_parameters)
    for i in range(n):
        if on_rows_done is not None and i > 0:
            on_rows_done(1)
        try:
            sc = apply_parameters(scenario, dict(zip(reg, rows_reg[i])))
            vals = dict(metric.study_parameters)
            vals.update(zip(study_names, study_rows[i]))
            out = metric.compute(sc, vals)
        except Exception as e:  # noqa: BLE001 - a failed draw is recorded, not fatal
            status[i], reason[i] = "error", f"{type(e).__name__}: {e}"
            continue
        for c in metric.columns:
            values[c][i] = float(out.get(c, np.nan))
    if on_rows_done is not None and n > 0:
        on_rows_done(1)
    return RowResults(values, status.astype(str), reason.astype(str), "in-process")


def evaluate_rows(scenario, metric: StudyMetric, columns, rows, *, workers: int = 1, scheduler=None,
                  chunk_size: int = 4, on_rows_done=None) -> RowResults:
    """``metric`` for every row of ``rows`` (n, len(columns)); see the module docstring.

    ``on_rows_done(n)`` (optional) is called in this process as rows are finished (a progress display).

    ``columns`` are registry parameter names and names of ``metric.study_parameters``.
    """
    columns = list(columns)
    rows = np.atleast_2d(np.asarray(rows, float))
    study_names = list(metric.study_parameters)
    unknown = [c for c in columns if c not in PARAMETERS and c not in study_names]
    if unknown:
        raise ValueError(f"columns {unknown} are neither registry parameters nor parameters of {metric.name}")
    reg = [c for c in columns if c in PARAMETERS]
    reg_j = [columns.index(c) for c in reg]
    rows_reg = rows[:, reg_j]
    study_rows = np.empty((rows.shape[0], len(study_names)))
    for j, nm in enumerate(study_names):
        study_rows[:, j] = rows[:, columns.index(nm)] if nm in columns else metric.study_parameters[nm]
    m = metric
    local = np.zeros(rows.shape[0], bool)  # rows the sweep engine cannot tell apart from an earlier one
    if study_names:
        keys = _round_trip_names(scenario, reg)
        table: dict[tuple, tuple] = {}
        for i in range(rows.shape[0]):
            try:  # the key as the worker will read it back from the row's scenario
                key = scenario_key(apply_parameters(scenario, dict(zip(reg, rows_reg[i]))), keys)
            except Exception:  # noqa: BLE001 - an invalid row is reported by the sweep engine
                continue
            val = tuple(float(x) for x in study_rows[i])
            local[i] = table.setdefault(key, val) != val
        m = metric.with_study_table(keys, table)
    if not reg:  # only study parameters vary (e.g. the controller's model error): nothing for the sweep engine
        local[:] = True
    out = RowResults({c: np.full(rows.shape[0], np.nan) for c in metric.columns},
                     np.array(["ok"] * rows.shape[0], dtype=object), np.array([""] * rows.shape[0], dtype=object),
                     "sweep" if not local.all() else "in-process")
    parts = []
    if not local.all():
        cols = evaluate_samples(scenario, reg, rows_reg[~local], metrics=[m], workers=workers, scheduler=scheduler,
                                chunk_size=chunk_size, on_rows_done=on_rows_done)
        parts.append((~local, RowResults({c: cols[c] for c in metric.columns}, cols["status"], cols["reason"], "")))
    if local.any():
        parts.append((local, _in_process(scenario, metric, reg, rows_reg[local], study_rows[local],
                                             on_rows_done)))
    for mask, r in parts:
        for c in metric.columns:
            out.values[c][mask] = r.values[c]
        out.status[mask], out.reason[mask] = r.status, r.reason
    out.status, out.reason = out.status.astype(str), out.reason.astype(str)
    return out


__all__ = ["RowResults", "evaluate_rows", "scenario_key"]
