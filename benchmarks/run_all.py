"""Run every benchmark of the suite and print one combined table.

Run: ``.venv/bin/python benchmarks/run_all.py [--only NAME ...]`` (a few minutes).

Each script (``bench_forces.py``, ``bench_modal.py``, ``bench_closed_loop.py``,
``bench_sweep.py``; the ones present) runs as its own subprocess with no
arguments; its printed table is captured and shown under its name, with its
wall time, exit status and peak resident memory (``ru_maxrss`` of that
process). The machine (CPU, cores, RAM, Python, Drake) and the 1-minute load
average before and after each script head and close the report: the machine is
shared, so read every timing beside its load.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ["bench_forces.py", "bench_modal.py", "bench_closed_loop.py", "bench_sweep.py"]

# Runs a script as __main__ and reports its own peak RSS on stderr, even when it calls sys.exit.
_WRAPPER = r"""
import resource, runpy, sys
path = sys.argv[1]
sys.argv = [path]
try:
    runpy.run_path(path, run_name="__main__")
finally:
    sys.stdout.flush()
    print("\n__PEAK_RSS_KIB__ %d" % resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)
"""


def machine() -> dict:
    """CPU model, core count, RAM, Python and Drake versions of this machine."""
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    ram_gib = float("nan")
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                ram_gib = int(line.split()[1]) / 1024**2
    except OSError:
        pass
    try:
        from importlib.metadata import version

        drake = version("drake")
    except Exception:
        drake = "not installed"
    return {"cpu": cpu, "nproc": os.cpu_count(), "ram_gib": ram_gib, "python": platform.python_version(),
            "drake": drake, "platform": platform.platform()}


def run_script(path: Path, timeout_s: float = 1800.0) -> dict:
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-c", _WRAPPER, str(path)], cwd=HERE.parent, capture_output=True,
                           text=True, timeout=timeout_s)
        out, err, rc = p.stdout, p.stderr, p.returncode
    except subprocess.TimeoutExpired as e:
        out, err, rc = (e.stdout or ""), (e.stderr or "") + f"\ntimed out after {timeout_s:g} s", -1
        out = out.decode() if isinstance(out, bytes) else out
        err = err.decode() if isinstance(err, bytes) else err
    wall = time.perf_counter() - t0
    peak = None
    for line in err.splitlines():
        if line.startswith("__PEAK_RSS_KIB__"):
            peak = int(line.split()[1]) / 1024
    err_tail = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("__PEAK_RSS_KIB__")][-5:]
    return {"name": path.name, "rc": rc, "wall_s": wall, "peak_rss_mib": peak, "stdout": out.rstrip(),
            "stderr_tail": err_tail, "load_before": load0, "load_after": os.getloadavg()[0]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None, metavar="NAME",
                    help="run only these scripts (e.g. bench_sweep.py)")
    args = ap.parse_args(argv)
    names = SCRIPTS if not args.only else args.only
    unknown = [n for n in names if n not in SCRIPTS]
    if unknown:
        ap.error(f"--only: unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(SCRIPTS)}")
    m = machine()
    print(f"machine: {m['cpu']}, {m['nproc']} cores, {m['ram_gib']:.1f} GiB RAM, Python {m['python']}, "
          f"Drake {m['drake']}, {m['platform']}")
    print(f"load average (1/5/15 min) at start: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    results = []
    for name in names:
        path = HERE / name
        if not path.is_file():
            results.append({"name": name, "missing": True})
            continue
        print(f"\n== {name} ==", flush=True)
        r = run_script(path)
        results.append(r)
        print(r["stdout"] or "(printed nothing)")
        if r["rc"] != 0:
            print(f"[exit status {r['rc']}] " + " | ".join(r["stderr_tail"]))
        sys.stdout.flush()

    print("\n== summary ==")
    print(f"{'script':<22} {'status':<12} {'wall (s)':>9} {'peak RSS (MiB)':>15} {'load before/after':>18}")
    for r in results:
        if r.get("missing"):
            print(f"{r['name']:<22} {'not present':<12}")
            continue
        status = "ok" if r["rc"] == 0 else f"exit {r['rc']}"
        peak = "n/a" if r["peak_rss_mib"] is None else f"{r['peak_rss_mib']:.0f}"
        print(f"{r['name']:<22} {status:<12} {r['wall_s']:9.1f} {peak:>15} "
              f"{r['load_before']:8.2f} / {r['load_after']:<8.2f}")
    peaks = [r["peak_rss_mib"] for r in results if r.get("peak_rss_mib") is not None]
    if peaks:
        print(f"peak memory of any benchmark process: {max(peaks):.0f} MiB")
    print(f"load average (1/5/15 min) at end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    ran = [r for r in results if not r.get("missing")]
    return 0 if ran and all(r["rc"] == 0 for r in ran) else 1


if __name__ == "__main__":
    sys.exit(main())
