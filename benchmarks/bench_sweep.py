"""Sweep benchmarks: 2-worker efficiency, small sweeps, Dask against local, worker start-up, columnar output.

Run: ``.venv/bin/python benchmarks/bench_sweep.py`` (prints a table; about 2 minutes on 2 cores).
Options: ``--repeats N`` (default 2; medians), ``--columnar N`` (also measure CSV against Parquet at N
samples, e.g. 1000000; needs pyarrow; several minutes).

Measured through :func:`antenna_drake.sweep.run_sweep` in this process (imports loaded, as a second
sweep in a notebook or a long-lived tool would be; the plant builds, worker start-up, chunk files, the
checks and the merge are all inside the timings; the plant cache is cleared before every run):

* ``efficiency``: the 1681-sample roll/pitch sweep (``--grid roll_deg=-20:20:41 --grid
  pitch_deg=-20:20:41``, the command line's default metrics, ``paper_calibrated``) with ``workers=1``
  and ``workers=2``, alternating so a change of background load hits both alike; efficiency =
  t1 / (2 t2), target >= 90 %.
* ``small sweep``: 81 samples (9 x 9) with 1 and 2 workers; target: 2 workers never slower (t2 <= 1.05 t1,
  the 5 % for timing noise), because the engine measures the first chunk and starts no worker that
  cannot pay for its start-up.
* ``worker start-up``: time from starting a worker process to its first answer (fork and spawn); the
  engine's constants :data:`antenna_drake.sweep.executors.STARTUP_COST_S` must not be below these.
* ``dask``: the 1681 sweep on a 2-worker ``LocalCluster`` (processes, 1 thread each) on 127.0.0.1,
  after one untimed warm-up run (workers import antenna-drake once per cluster); target t_dask <= 1.10 t2.

The machine is shared: every row shows the 1-minute load average during its runs. On a busy machine
the ratios, not the times, are what to read; rerun on a quiet machine for the record.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

GRID = ["roll_deg=-20:20:41", "pitch_deg=-20:20:41"]
SMALL = ["roll_deg=-20:20:9", "pitch_deg=-20:20:9"]


def _load() -> float:
    return os.getloadavg()[0]


def _timed(spec, scenario, metrics, **kw):
    from antenna_drake import sweep as sw

    sw.clear_group_cache()
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        res = sw.run_sweep(spec, scenario, Path(d) / "out.csv", metrics=metrics, progress=False, **kw)
        return time.perf_counter() - t0, res


def _cpu_s() -> float:
    import resource

    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def _alternate(spec, scenario, metrics, repeats):
    """Medians of 1- and 2-worker runs, alternating; (t1, t2, runs1, runs2, loads, worker processes, cpu1, cpu2)."""
    t1s, t2s, loads, procs, cpu = [], [], [], 0, {1: [], 2: []}
    for _ in range(repeats):
        for workers, ts in ((1, t1s), (2, t2s)):
            loads.append(_load())
            c0 = _cpu_s()
            t, r = _timed(spec, scenario, metrics, workers=workers)
            cpu[workers].append(_cpu_s() - c0)
            ts.append(t)
            if workers == 2:
                procs = r.worker_processes
    return (statistics.median(t1s), statistics.median(t2s), t1s, t2s, loads, procs,
            statistics.median(cpu[1]), statistics.median(cpu[2]))


def _startup(method: str) -> float:
    """Seconds from starting a worker process to its first answer (minus the chunk's own compute time)."""
    import numpy as np

    from antenna_drake import sweep as sw
    from antenna_drake.config.scenario import load_scenario
    from antenna_drake.sweep import executors

    s = load_scenario("paper_k1")
    metrics = sw.resolve_metrics(["static_forces"])
    task = sw.make_tasks(np.zeros((1, 1)), ["roll_deg"], s, metrics, "0" * 64, 1)[0]
    t0 = time.perf_counter()
    p = executors._Proc(method, [], metrics)
    p.send(task)
    kind, r = p.receive()
    dt = time.perf_counter() - t0 - r.compute_time_s
    p.close(kill=False)
    return dt


def measure(repeats: int, columnar: int) -> list[dict]:
    from antenna_drake import sweep as sw
    from antenna_drake.config.scenario import load_scenario
    from antenna_drake.sweep import executors

    scenario = load_scenario("paper_calibrated")
    metrics = list(sw.CLI_DEFAULT_METRICS)
    rows: list[dict] = []
    spec = sw.make_spec(GRID)
    _timed(sw.make_spec(SMALL), scenario, metrics)  # imports and first-use costs outside the timings

    t1, t2, r1, r2, loads, procs, c1, c2 = _alternate(spec, scenario, metrics, repeats)
    eff = t1 / (2 * t2)
    lo = f"load {min(loads):.2f}-{max(loads):.2f}"
    rows.append(dict(benchmark="1681 samples, default metrics, 1 worker (in-process)", value=t1, unit="s",
                     detail=f"runs {', '.join(f'{x:.2f}' for x in r1)}; {1e3 * t1 / 1681:.2f} ms/sample; {lo}",
                     target="", ok=None))
    rows.append(dict(benchmark="1681 samples, default metrics, 2 local workers", value=t2, unit="s",
                     detail=f"runs {', '.join(f'{x:.2f}' for x in r2)}; {procs} worker process started; {lo}",
                     target="", ok=None))
    rows.append(dict(benchmark="scaling efficiency t1 / (2 t2), 2 local workers", value=100 * eff, unit="%",
                     detail=lo, target=">= 90 %", ok=eff >= 0.9))
    rows.append(dict(benchmark="CPU-work efficiency: CPU(1 worker) / CPU(2 workers)", value=100 * c1 / c2, unit="%",
                     detail=f"CPU {c1:.2f} s / {c2:.2f} s: the extra work of going parallel (load-independent; the "
                            "wall efficiency on an idle machine cannot exceed it)", target="", ok=None))

    small = sw.make_spec(SMALL)
    s1, s2, q1, q2, sl, sp, _, _ = _alternate(small, scenario, metrics, max(repeats, 3))
    rows.append(dict(benchmark="small sweep (81 samples): t(1 worker) / t(2 workers)", value=s1 / s2, unit="x",
                     detail=f"t1 {s1:.3f} s, t2 {s2:.3f} s; {sp} worker process started; load "
                            f"{min(sl):.2f}-{max(sl):.2f}", target=">= 0.95", ok=s2 <= 1.05 * s1))

    for method in ("fork", "spawn"):
        l0 = _load()
        ts = [_startup(method) for _ in range(2)]
        rows.append(dict(benchmark=f"worker start-up ({method}) to its first answer", value=min(ts), unit="s",
                         detail=f"runs {', '.join(f'{x:.3f}' for x in ts)}; engine assumes "
                                f"{executors.STARTUP_COST_S[method]} s; load {l0:.2f}",
                         target=f"<= {executors.STARTUP_COST_S[method]}",
                         ok=min(ts) <= executors.STARTUP_COST_S[method]))

    # The cluster lives in a child process: this process keeps a single thread between Dask runs (the
    # client's thread ends with the client), so its local runs fork their worker as the command line does.
    import subprocess

    t_c0 = time.perf_counter()
    code = ("from distributed import LocalCluster\n"
            "c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host='127.0.0.1', "
            "dashboard_address=None)\nprint(c.scheduler_address, flush=True)\ninput()\nc.close()\n")
    cl = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                          stderr=subprocess.DEVNULL, text=True)
    try:
        assert cl.stdout is not None
        address = cl.stdout.readline().strip()
        t_up = time.perf_counter() - t_c0
        _timed(small, scenario, metrics, scheduler=address)  # warm-up: the workers import antenna-drake once
        tds, dl, t2b = [], [], []
        for _ in range(repeats):
            dl.append(_load())
            tds.append(_timed(spec, scenario, metrics, scheduler=address)[0])
            t2b.append(_timed(spec, scenario, metrics, workers=2)[0])
    finally:
        if cl.stdin is not None:
            cl.stdin.close()
        cl.wait(timeout=60)
    td, t2d = statistics.median(tds), statistics.median(t2b)
    rows.append(dict(benchmark="1681 samples on a dask LocalCluster (2 processes)", value=td, unit="s",
                     detail=f"runs {', '.join(f'{x:.2f}' for x in tds)}; cluster start {t_up:.2f} s not included; "
                            f"load {min(dl):.2f}-{max(dl):.2f}", target="", ok=None))
    rows.append(dict(benchmark="dask / local (2 workers each, alternating runs)", value=td / t2d, unit="x",
                     detail=f"local 2 workers {t2d:.2f} s in the same loop", target="<= 1.10", ok=td <= 1.10 * t2d))
    if columnar:
        rows += _columnar(columnar)
    return rows


def _columnar(n: int) -> list[dict]:
    """CSV merge against a Parquet file written from the same chunk files (pyarrow, streaming)."""
    import resource

    try:
        import pyarrow as pa
        import pyarrow.csv as pc
        import pyarrow.parquet as pq
    except ImportError:
        return [dict(benchmark="csv vs parquet", value=0.0, unit="", detail="pyarrow is not installed",
                     target="", ok=None)]
    from antenna_drake import sweep as sw
    from antenna_drake.config.scenario import load_scenario

    s = load_scenario("paper_calibrated")
    spec = sw.make_spec(["roll_deg=-20:20:1000", f"pitch_deg=-20:20:{max(n // 1000, 1)}"])
    rows = []
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "big.csv"
        l0 = _load()
        t0 = time.perf_counter()
        r = sw.run_sweep(spec, s, out, metrics=["static_forces"], chunk_size=10000, progress=False, keep_parts=True)
        t_sweep = time.perf_counter() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        t0 = time.perf_counter()
        sw.run_sweep(spec, s, out, metrics=["static_forces"], chunk_size=10000, progress=False, keep_parts=True)
        t_merge = time.perf_counter() - t0
        names = out.open().readline().strip().split(",")
        t0 = time.perf_counter()
        writer = None
        for p in sorted(sw.parts_dir(out).glob("chunk-*.csv")):
            t = pc.read_csv(p, read_options=pc.ReadOptions(column_names=names),
                            convert_options=pc.ConvertOptions(column_types={"status": pa.string(),
                                                                             "reason": pa.string()}))
            writer = writer or pq.ParquetWriter(Path(d) / "big.parquet", t.schema, compression="zstd")
            writer.write_table(t)
        assert writer is not None
        writer.close()
        t_pq = time.perf_counter() - t0
        size_csv, size_pq = out.stat().st_size, (Path(d) / "big.parquet").stat().st_size
        t0 = time.perf_counter()
        pq.read_table(Path(d) / "big.parquet", columns=["static_force_max_abs_n"])
        t_rpq = time.perf_counter() - t0
        t0 = time.perf_counter()
        pc.read_csv(out, convert_options=pc.ConvertOptions(include_columns=["static_force_max_abs_n"]))
        t_rcsv = time.perf_counter() - t0
    rows.append(dict(benchmark=f"{r.num_samples} samples (kinematics + static forces) to CSV", value=t_sweep,
                     unit="s", detail=f"{size_csv / 1e6:.0f} MB; peak RSS {rss:.0f} MiB; load {l0:.2f}", target="",
                     ok=None))
    rows.append(dict(benchmark="  CSV merge (every chunk reused and verified)", value=t_merge, unit="s",
                     detail=f"{100 * t_merge / t_sweep:.1f} % of the sweep", target="", ok=None))
    rows.append(dict(benchmark="  Parquet (zstd) from the same chunk files", value=t_pq, unit="s",
                     detail=f"{size_pq / 1e6:.0f} MB ({size_csv / size_pq:.1f}x smaller); {t_pq / t_merge:.1f}x the "
                            "CSV merge", target="", ok=None))
    rows.append(dict(benchmark="  read one column back: Parquet / CSV (pyarrow)", value=t_rpq, unit="s",
                     detail=f"CSV {t_rcsv:.2f} s", target="", ok=None))
    return rows


def format_table(rows: list[dict]) -> str:
    w = max(len(r["benchmark"]) for r in rows)
    lines = [f"{'benchmark':<{w}}  {'value':>10}  {'unit':<5}  {'target':<8}  {'ok':<4}  detail", "-" * (w + 60)]
    for r in rows:
        ok = "" if r["ok"] is None else ("yes" if r["ok"] else "NO")
        lines.append(f"{r['benchmark']:<{w}}  {r['value']:10.3f}  {r['unit']:<5}  {r['target']:<8}  {ok:<4}  "
                     f"{r['detail']}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--columnar", type=int, default=0, metavar="N")
    args = ap.parse_args(argv)
    l0 = _load()
    rows = measure(max(1, args.repeats), args.columnar)
    rows.append(dict(benchmark="load average (1 min) before / after", value=l0, unit="", target="", ok=None,
                     detail=f"after {_load():.2f} on {os.cpu_count()} cores"))
    print(format_table(rows))
    sys.stdout.flush()
    return 0 if all(r["ok"] is not False for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
