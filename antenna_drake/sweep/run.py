"""Running a sweep: outputs checked, chunks computed where they pay, the store verified and merged.

:func:`run_sweep` writes a result file (resumable); :func:`evaluate_samples`
evaluates an explicit table in memory on the same engine.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from antenna_drake.config.scenario import Scenario, validate_scenario
from antenna_drake.config.validation import ConfigError, in_range, integer
from antenna_drake.sweep import dask_client, executors, store
from antenna_drake.sweep.chunks import (
    STATUSES,
    ChunkResult,
    fingerprint,
    header_line,
    make_tasks,
    result_columns,
)
from antenna_drake.sweep.errors import SweepFailed, SweepSpecError
from antenna_drake.sweep.metrics import DEFAULT_METRICS, Metric, resolve_metrics
from antenna_drake.sweep.progress import Progress
from antenna_drake.sweep.spec import SweepSpec, TableSpec, table_spec

#: Longest ``timeout_s`` accepted (s).
MAX_TIMEOUT_S = 86_400.0
DEFAULT_TIMEOUT_S = 60.0
MAX_WORKERS = 256


@dataclasses.dataclass
class SweepResult:
    """Summary of a finished sweep (``num_samples``: rows written to ``output_path``)."""

    output_path: Path
    num_samples: int
    num_chunks: int
    chunks_computed: int
    chunks_reused: int
    status_counts: dict
    wall_time_s: float
    workers: int
    scheduler: str | None
    worker_processes: int = 0  # local worker processes started (besides this one)
    # ok samples beyond a limit a metric declares (within_limits = 0: a leg force, speed or length).
    samples_beyond_limits: int = 0

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["output_path"] = str(self.output_path)
        return d


def _check_int(value, field: str, lo: int, hi: int) -> int:
    try:
        return integer(value, field, lo, hi)
    except ConfigError as e:
        raise SweepSpecError(field, str(e)[len(field):]) from None


def _check_timeout(timeout_s) -> float:
    try:
        return in_range(timeout_s, "timeout_s", 0, MAX_TIMEOUT_S, "s", lo_open=True)
    except ConfigError as e:
        raise SweepSpecError("timeout_s", str(e)[len("timeout_s"):]) from None


class _Dask:
    """A client for the run: ours (closed at the end) or the caller's."""

    def __init__(self, scheduler, security, timeout_s: float):
        self.own = not hasattr(scheduler, "submit")
        if isinstance(scheduler, dask_client.SchedulerAddress):
            scheduler, security, timeout_s = scheduler.address, scheduler.security, scheduler.timeout_s
        if self.own:
            self.label, self.settings = dask_client.check_scheduler(scheduler, security)
            self.client = None
        else:
            self.client = scheduler
            self.label = str(getattr(getattr(scheduler, "scheduler", None), "address", scheduler))
        self.timeout_s = timeout_s

    def connect(self):
        if self.client is None:
            self.client = dask_client.connect(self.label, self.settings, self.timeout_s)
        return executors.DaskExecutor(self.client, self.label, self.timeout_s)

    def close(self) -> None:
        if self.own and self.client is not None:
            try:
                self.client.close(timeout=2)
            except Exception:
                pass
            self.client = None


def run_sweep(
    spec: SweepSpec | TableSpec,
    scenario: Scenario,
    out: str | Path,
    *,
    metrics: Sequence[Metric] | Sequence[str] = DEFAULT_METRICS,
    workers: int = 1,
    scheduler=None,
    chunk_size: int = 32,
    progress: bool | None = True,
    force: bool = False,
    keep_parts: bool = False,
    on_chunk_done: Callable[[ChunkResult], None] | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    security=None,
) -> SweepResult:
    """Run (or resume) a sweep and write its CSV.

    Parameters
    ----------
    spec : the samples (:class:`SweepSpec` or an explicit :class:`TableSpec`).
    scenario : the base scenario; scenario parameters are applied to it per sample.
    out : the CSV file to write (atomically). Per-chunk files go to ``<out>.parts/``.
    metrics : metric names (see :data:`METRICS`) or :class:`Metric` objects;
        ``kinematics`` is always included.
    workers : 1 runs the chunks in this process; N > 1 adds up to N - 1 local
        worker processes when the sweep is large enough to gain from them.
    scheduler : address of a running ``dask.distributed`` scheduler
        (``"tcp://host:port"``, ``"tls://host:port"``) or a ``distributed.Client``;
        the chunks then run on that cluster (``workers`` is ignored).
    chunk_size : samples per chunk (fixes the chunk ids: resume with the same value).
    progress : a progress bar on stderr: True (also as lines on a file or pipe), None (on a terminal only),
        False (none); notes about the run (resumed, damaged chunks, lost workers) are shown in any case.
    force : replace an existing ``out`` that antenna-drake wrote, and discard a
        parts folder that cannot be resumed; other files are never replaced.
    keep_parts : keep ``<out>.parts/`` after the merge.
    on_chunk_done : called in this process after each chunk file is written.
    timeout_s : Dask: how long to wait with no worker connected, or with a
        scheduler that does not answer, before stopping (:class:`SweepFailed`), s.
    security : Dask TLS settings for a ``tls://`` scheduler: a YAML file path
        (see :mod:`antenna_drake.sweep.dask_client`) or a dict of them.

    Returns
    -------
    SweepResult

    Raises
    ------
    SweepSpecError, SweepOutputError : bad input or output path, before any work.
    SweepFailed : the Dask cluster lost every worker or its scheduler; finished chunks are kept.
    SweepWriteError : a file could not be written mid-run (full disk); finished chunks are kept.
    """
    t0 = time.perf_counter()
    workers = _check_int(workers, "workers", 1, MAX_WORKERS)
    timeout_s = _check_timeout(timeout_s)
    out = Path(out)
    metric_objs = resolve_metrics(metrics)
    validate_scenario(scenario)
    names = list(spec.names)
    table = spec.table()
    fp = fingerprint(scenario, names, metric_objs)
    tasks = make_tasks(table, names, scenario, metric_objs, fp, chunk_size)
    columns = result_columns(names, metric_objs)
    dask = _Dask(scheduler, security, timeout_s) if scheduler is not None else None
    bar = Progress(len(tasks), int(table.shape[0]), enabled=progress)

    header = {"fingerprint": fp, "columns": columns, "num_samples": int(table.shape[0]),
              "chunk_size": int(chunk_size), "num_chunks": len(tasks)}
    resumable = _same_sweep_parts(out, header)
    store.check_output(out, force or resumable)
    store.make_parent(out)
    store.check_free_space(out, int(table.shape[0]), len(columns))
    lock = store.OutputLock(out)
    parts = None
    try:
        if lock.stale_pid is not None:
            bar.note(f"a previous sweep (pid {lock.stale_pid}) on {out} ended without finishing; "
                     "its finished chunks are checked and reused")
        removed = lock.remove_stale()
        if removed:
            bar.note(f"removed {len(removed)} temporary file(s) left by an interrupted run")
        store.check_output(out, force or resumable)
        executor = dask.connect() if dask is not None else None
        parts = store.PartsStore(out, header, force, bar.note, lock=lock)
        computed = 0
        for _ in range(3):  # a chunk damaged during the run is recomputed (at most twice)
            pending = [t for t in tasks if not parts.usable(t.index, t.chunk_id, len(t.rows))]
            if computed == 0:
                bar.start(len(tasks) - len(pending), int(sum(len(t.rows) for t in tasks)) -
                          int(sum(len(t.rows) for t in pending)))
            computed += len(pending)
            local = executors.LocalProcesses(workers, notify=bar.note)
            if executor is not None:
                results = executor.results(pending)
            else:
                results = local.results(pending, close_in_child=[lock.fd, parts.journal_fileno()])
            try:
                for r in results:
                    parts.add(r.index, r.chunk_id, r.csv_rows, r.status_counts)
                    bar.update(len(tasks[r.index].rows))
                    if on_chunk_done is not None:
                        on_chunk_done(r)
            finally:
                close = getattr(results, "close", None)
                if close is not None:
                    close()
            bad, rows, counts = parts.merge(header_line(names, metric_objs),
                                            ((t.index, t.chunk_id, len(t.rows)) for t in tasks))
            if not bad:
                break
        else:
            raise SweepFailed(f"chunk files in {parts.dir} kept changing during the run; nothing was merged")
        if not keep_parts:
            parts.remove()
    finally:
        bar.close()
        if parts is not None:
            parts.close()
        if dask is not None:
            dask.close()
        lock.release()
    status_counts = {s: int(counts.get(s, 0)) for s in STATUSES}
    return SweepResult(out, rows, len(tasks), min(computed, len(tasks)), len(tasks) - min(computed, len(tasks)),
                       status_counts, time.perf_counter() - t0, workers if scheduler is None else 0,
                       None if dask is None else dask.label, local.started if executor is None else 0,
                       int(counts.get("beyond_limits", 0)))


def _same_sweep_parts(out: Path, header: dict) -> bool:
    """True when ``out``'s parts folder belongs to this very sweep (a rerun may then replace ``out``)."""
    import json

    try:  # never blocks on a FIFO, never follows a link (the store refuses both later, naming them)
        data = store.read_store_file(store.parts_dir(out) / store.MANIFEST) or b""
        head = json.loads(data.split(b"\n", 1)[0].decode("utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(head, dict) and head.get("format") == store.FORMAT and all(
        head.get(k) == header[k] for k in ("fingerprint", "chunk_size", "num_samples", "columns"))


def evaluate_samples(
    scenario: Scenario,
    names: Sequence[str],
    rows,
    *,
    metrics: Sequence[Metric] | Sequence[str] = DEFAULT_METRICS,
    workers: int = 1,
    scheduler=None,
    chunk_size: int = 32,
    on_rows_done: Callable[[int], None] | None = None,
) -> dict:
    """Evaluate an explicit sample table in memory on the sweep engine (local processes or Dask).

    Parameters
    ----------
    scenario : the base scenario; scenario parameters of each row are applied to it.
    names : parameter names (registry) of the columns of ``rows``.
    rows : (n, len(names)) parameter values, e.g. Monte Carlo draws.
    metrics, workers, scheduler, chunk_size : as :func:`run_sweep`.
    on_rows_done : called in this process with the number of rows of each finished chunk (a progress display).

    Returns
    -------
    dict column -> (n,) array, in row order: ``sample_index``, the parameters,
    ``status`` and ``reason`` (str), and every metric column (float, NaN where
    a sample was not ``ok``). Nothing is written to disk.
    """
    spec = table_spec(names, rows, check_ranges=False)
    workers = _check_int(workers, "workers", 1, MAX_WORKERS)
    metric_objs = resolve_metrics(metrics)
    validate_scenario(scenario)
    fp = fingerprint(scenario, spec.names, metric_objs)
    tasks = make_tasks(spec.rows, spec.names, scenario, metric_objs, fp, chunk_size)
    dask = _Dask(scheduler, None, DEFAULT_TIMEOUT_S) if scheduler is not None else None
    try:
        if dask is not None:
            results = dask.connect().results(tasks)
        else:
            results = executors.LocalProcesses(workers).results(tasks)
        parts = {}
        for r in results:
            parts[r.index] = r.csv_rows
            if on_rows_done is not None:
                on_rows_done(len(tasks[r.index].rows))
    finally:
        if dask is not None:
            dask.close()
    body = "".join(parts[k] for k in range(len(tasks)))
    return store.columns_from_csv_text(header_line(spec.names, metric_objs) + body)
