"""Chunks: the unit of work, of distribution and of resuming.

The sample table is cut into chunks of ``chunk_size`` rows (:func:`make_chunks`).
A chunk is a picklable :class:`ChunkTask` (base scenario, parameter rows,
metrics); :func:`run_chunk` evaluates it on whichever process gets it and
returns CSV rows (:class:`ChunkResult`). A worker keeps one
:class:`~antenna_drake.sweep.metrics.GroupContext` per scenario group in a
small per-process cache, so it builds each scenario's plant once.

Floats are written with ``repr`` (shortest round-trip form): a CSV read back
gives the computed doubles exactly, and two runs compare byte for byte. Every
row is one line (reasons never hold line breaks).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import time
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np

from antenna_drake import __version__
from antenna_drake import kinematics as kin
from antenna_drake.config.scenario import Scenario, ScenarioError, scenario_to_yaml
from antenna_drake.parameters import PARAMETERS, apply_parameters, sample_poses
from antenna_drake.sweep.errors import SweepSpecError
from antenna_drake.sweep.metrics import GroupContext, Metric

#: The statuses a sample can have, in the order of ``status_counts``.
STATUSES = ("ok", "infeasible", "invalid", "error")


@dataclasses.dataclass
class ChunkTask:
    """Everything a worker needs for one chunk (picklable)."""

    index: int
    chunk_id: str
    scenario: Scenario
    names: tuple[str, ...]
    sample_index: np.ndarray  # (n,) int
    rows: np.ndarray  # (n, P)
    metrics: tuple  # Metric objects


@dataclasses.dataclass
class ChunkResult:
    """What a worker returns for one chunk."""

    index: int
    chunk_id: str
    csv_rows: str  # CSV text without header, one line per sample
    status_counts: dict
    compute_time_s: float
    group_builds: int = 0  # scenario groups (plants) this chunk had to build on its worker
    build_time_s: float = 0.0  # time spent building them (s), part of compute_time_s


#: The last column: 1 where every limit a metric declares (:attr:`Metric.limits`) holds, 0 where a sample is
#: beyond one, empty (NaN) where the sample is not ``ok``.
WITHIN_LIMITS = "within_limits"


def result_columns(names: Sequence[str], metrics: Sequence[Metric]) -> list[str]:
    """The CSV header: ``sample_index``, the parameters, ``status``, ``reason``, the metric columns and last
    ``within_limits`` (after the columns it judges, so that they keep their places)."""
    cols = ["sample_index", *names, "status", "reason"]
    for m in metrics:
        cols.extend(m.columns)
    return [*cols, WITHIN_LIMITS]


def _field(scenario: Scenario, path: str) -> float:
    """A scenario's numeric field by dotted path; ``legs.force_limit_n`` as the drive's peak force (at most the
    leg's limit: the torque-speed envelope's ``n T_pk`` where ``actuator.drive_envelope`` is ``torque_speed``)."""
    if path == "legs.force_limit_n":
        from antenna_drake.drive_envelope import peak_force_n

        return float(peak_force_n(scenario.actuator, scenario.legs.force_limit_n))
    obj: object = scenario
    for part in path.split("."):
        obj = getattr(obj, part)
    return float(obj)  # type: ignore[arg-type]  # a numeric field (checked by register_metric)


def within_limits(scenario: Scenario, metrics: Sequence[Metric], values: dict, rows) -> np.ndarray:
    """1.0 where each of ``rows`` is inside every limit the metrics declare (NaN values do not count), else 0.0."""
    ok = np.ones(len(rows), dtype=bool)
    for m in metrics:
        for column, sense, path in m.limits:
            v = values[column][rows]
            lim = _field(scenario, path)
            beyond = v > lim if sense == "<=" else v < lim
            ok &= ~(np.isfinite(v) & beyond)
    return ok.astype(float)


def header_line(names: Sequence[str], metrics: Sequence[Metric]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(result_columns(names, metrics))
    return buf.getvalue()


def _fmt(v) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


def _one_line(msg: str) -> str:
    return " ".join(str(msg).split())


_GROUP_CACHE: OrderedDict[str, GroupContext] = OrderedDict()
_GROUP_CACHE_SIZE = 4
#: Counts scenario groups built in this process (for tests and benchmarks).
GROUP_BUILDS = {"count": 0}


def clear_group_cache() -> None:
    """Forget the scenario groups built in this process (benchmarks measure the builds)."""
    _GROUP_CACHE.clear()


def _group_context(scenario: Scenario, key: str) -> GroupContext:
    ctx = _GROUP_CACHE.get(key)
    if ctx is None:
        ctx = GroupContext(scenario)
        GROUP_BUILDS["count"] += 1
        _GROUP_CACHE[key] = ctx
        while len(_GROUP_CACHE) > _GROUP_CACHE_SIZE:
            _GROUP_CACHE.popitem(last=False)
    else:
        _GROUP_CACHE.move_to_end(key)
    return ctx


def run_chunk(task: ChunkTask) -> ChunkResult:
    """Evaluate one chunk (runs on a worker). Never raises for a bad sample."""
    t0 = time.perf_counter()
    builds0, build_s = GROUP_BUILDS["count"], 0.0
    names = list(task.names)
    n = task.rows.shape[0]
    cols = result_columns(names, task.metrics)
    metric_cols = cols[len(names) + 3:-1]
    values = {c: np.full(n, np.nan) for c in metric_cols}
    status = np.array(["ok"] * n, dtype=object)
    reason = np.array([""] * n, dtype=object)
    inside = np.full(n, np.nan)
    scen_j = [j for j, nm in enumerate(names) if PARAMETERS[nm].kind == "scenario"]
    keys = [tuple(task.rows[i, scen_j]) for i in range(n)]

    def fail(i, msg):
        status[i] = "error"
        msg = _one_line(msg)
        reason[i] = msg if not reason[i] else f"{reason[i]}; {msg}"

    for key in dict.fromkeys(keys):
        rows_i = np.array([i for i in range(n) if keys[i] == key])
        params = {names[j]: key[k] for k, j in enumerate(scen_j)}
        try:
            scenario = apply_parameters(task.scenario, params)
            ctx = _group_context(scenario, task.chunk_id.split("-")[0] + repr(sorted(params.items())))
        except (ScenarioError, ValueError) as e:
            status[rows_i] = "invalid"
            reason[rows_i] = _one_line(f"scenario: {e}")
            continue
        b0 = ctx.build_time_s
        X = sample_poses(scenario, names, task.rows[rows_i])
        rep = kin.check_workspace(ctx.geometry, X)
        for k in np.flatnonzero(~rep.feasible):
            status[rows_i[k]] = "infeasible"
            reason[rows_i[k]] = _one_line(rep.describe(int(k)))
        for m in task.metrics:
            live = rows_i[status[rows_i] == "ok"] if m.name != "kinematics" else rows_i
            if live.size == 0:
                continue
            Xl = X[np.searchsorted(rows_i, live)]
            try:
                out = m.evaluate(ctx, Xl)
                for c in m.columns:
                    values[c][live] = np.broadcast_to(np.asarray(out[c], float), (live.size,))
                for k, msg in out.get("_errors", {}).items():  # per-sample failures
                    fail(live[k], f"{m.name}: {msg}")
            except Exception as e:  # one metric failing must not stop the sweep
                for i in live:
                    fail(i, f"{m.name}: {type(e).__name__}: {e}")
        judged = rows_i[status[rows_i] == "ok"]
        inside[judged] = within_limits(scenario, task.metrics, values, judged)
        build_s += ctx.build_time_s - b0
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for i in range(n):
        w.writerow([_fmt(int(task.sample_index[i])), *[_fmt(x) for x in task.rows[i]], status[i], reason[i],
                    *[_fmt(values[c][i]) for c in metric_cols], _fmt(inside[i])])
    counts = {s: int(np.sum(status == s)) for s in STATUSES}
    counts["beyond_limits"] = int(np.sum(inside == 0.0))
    return ChunkResult(task.index, task.chunk_id, buf.getvalue(), counts, time.perf_counter() - t0,
                       GROUP_BUILDS["count"] - builds0, build_s)


def fingerprint(scenario: Scenario, names: Sequence[str], metrics: Sequence[Metric]) -> str:
    """SHA-256 (hex) of what decides a sweep's results: version, scenario, parameter names, metric settings."""

    doc = json.dumps({
        "version": __version__,
        "scenario": scenario_to_yaml(scenario),
        "names": list(names),
        "metrics": [[type(m).__module__, type(m).__qualname__, m.config()] for m in metrics],
    }, sort_keys=True, default=repr)
    return hashlib.sha256(doc.encode()).hexdigest()


def make_chunks(num_samples: int, chunk_size: int) -> list[tuple[int, int]]:
    """Row ranges [start, stop) of the chunks, ``chunk_size`` rows each (the last may be shorter).

    A chunk may hold several scenario groups; a worker builds each group's
    model once and keeps it for the next chunks (see :class:`GroupContext`).
    """
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or not 1 <= chunk_size <= 10**6:
        raise SweepSpecError("chunk_size", f" = {chunk_size!r} must be a whole number in [1, 1000000]")
    return [(s, min(s + chunk_size, num_samples)) for s in range(0, num_samples, chunk_size)]


def make_tasks(table: np.ndarray, names: Sequence[str], scenario: Scenario, metrics: Sequence[Metric],
               fp: str, chunk_size: int) -> list[ChunkTask]:
    """One :class:`ChunkTask` per chunk of ``table``; the chunk id hashes the fingerprint and the rows."""
    tasks = []
    for k, (a, b) in enumerate(make_chunks(int(table.shape[0]), chunk_size)):
        rows = np.ascontiguousarray(table[a:b])
        h = hashlib.sha256(fp.encode() + rows.tobytes()).hexdigest()[:12]
        tasks.append(ChunkTask(k, f"{fp[:8]}-{k:05d}-{h}", scenario, tuple(names), np.arange(a, b), rows,
                               tuple(metrics)))
    return tasks
