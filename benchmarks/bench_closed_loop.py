"""Benchmark: closed-loop simulation speed and accuracy (issue 13), every ratio measured in this one run.

Tables printed:

1. The 2 s ``paper`` maneuver, 1 kHz control and logging, for paper_k1 and paper_calibrated (and
   paper_10t): the reference mode (the default step rule), ``--fast``, the integrator candidates, and
   the tight run (RK3 at 25 us with the stiff separation-rule bushing: the accuracy reference).
   Wall time, CPU time of the process, real-time factors (wall and CPU), derivative evaluations, the
   maximum pointing error and its deviation from the tight run.
2. The first round's plant (locked-actuator legs, exact state, the paper's law) in the same run.
3. Where the time of one control period goes (CPU per simulated millisecond): controller update,
   sensor sampling, health checks (Python), and the rest (Drake: plant derivatives, events, logging),
   with the plant's derivative cost measured alone.
4. The quick process: ``antenna-drake simulate --maneuver paper --out DIR`` from the shell, with and
   without ``--plots``, and the import time of the command.

    .venv/bin/python benchmarks/bench_closed_loop.py [--repeats N] [--quick] [--no-tight]

``--quick`` runs paper_calibrated only and skips the integrator candidates. Read every timing beside the
load average printed with it (a shared 2-core machine inflates wall times; CPU times much less).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from pydrake.systems.analysis import SimulatorConfig  # noqa: E402

from antenna_drake.config.run import SimulationConfig  # noqa: E402
from antenna_drake.config.scenario import load_scenario  # noqa: E402
from antenna_drake.control.simulate import simulate_closed_loop  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _sc(scheme: str, h: float) -> SimulatorConfig:
    return SimulatorConfig(integration_scheme=scheme, max_step_size=h, use_error_control=False)


def _run(name: str, cfg: SimulationConfig, repeats: int):
    """Best wall time of ``repeats`` runs: (result, wall_s, cpu_s of that run)."""
    s = load_scenario(name)
    best = None
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        r = simulate_closed_loop(s, "paper", cfg)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        if best is None or wall < best[1]:
            best = (r, wall, cpu)
    return best


def _load() -> str:
    return f"{os.getloadavg()[0]:.2f}"


def table_modes(names, repeats: int, tight: bool, candidates: bool) -> None:
    from antenna_drake.control.diagram import closed_loop_bushing_stiffness

    print("\n## 1. The 2 s paper maneuver (1 kHz control and logging)\n")
    print("| scenario | run | wall s | CPU s | RTF (wall) | RTF (CPU) | derivative evals | max error deg | "
          "vs tight | load |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in names:
        s = load_scenario(name)
        rows = [("reference (default)", SimulationConfig()), ("--fast", SimulationConfig(mode="fast"))]
        if candidates:
            rows += [("radau3 1 ms", SimulationConfig(simulator_config=_sc("radau3", 1e-3))),
                     ("radau1 1 ms", SimulationConfig(simulator_config=_sc("radau1", 1e-3))),
                     ("implicit_euler 1 ms", SimulationConfig(simulator_config=_sc("implicit_euler", 1e-3))),
                     ("semi_explicit_euler 1/8 ms", SimulationConfig(simulator_config=_sc("semi_explicit_euler",
                                                                                          1.25e-4)))]
        if tight:
            rows.append(("tight: RK3 25 us, stiff bushing", SimulationConfig(
                simulator_config=_sc("runge_kutta3", 2.5e-5),
                bushing_stiffness_n_per_m=max(closed_loop_bushing_stiffness(s, False),
                                              20 * s.legs.stiffness_n_per_m))))
        results = []
        for label, cfg in rows:
            r, wall, cpu = _run(name, cfg, 1 if label.startswith("tight") else repeats)
            results.append((label, r, wall, cpu, _load()))
        ref = results[-1][1] if tight else None
        for label, r, wall, cpu, load in results:
            e = np.degrees(r.logs["rpy_error_rad"])
            dev = ""
            if ref is not None:
                e_ref = np.degrees(ref.logs["rpy_error_rad"])
                m_ref = ref.summary["max_tracking_error_deg"]
                dev = (f"{abs(r.summary['max_tracking_error_deg'] - m_ref) / m_ref:.1%} (max), "
                       f"{np.max(np.abs(e - e_ref)) / m_ref:.1%} (series)")
            d = r.summary["simulated_time_s"]
            print(f"| {name} | {label} | {wall:.2f} | {cpu:.2f} | {d / wall:.2f} | {d / cpu:.2f} | "
                  f"{r.integrator_statistics['num_derivative_evaluations']} | "
                  f"{r.summary['max_tracking_error_deg']:.4e} | {dev} | {load} |")


def table_first_round(repeats: int) -> None:
    print("\n## 2. The first round's plant (locked-actuator legs, exact state, paper law, radau3 1 ms)\n")
    print("| scenario | wall s | CPU s | RTF (wall) | RTF (CPU) | max error deg | load |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    from antenna_drake.config.controllers import WorkspaceControllerConfig

    cfg = SimulationConfig(leg_model="ideal_force", exact_state_feedback=True,
                           controller=WorkspaceControllerConfig())
    r, wall, cpu = _run("paper_k1", cfg, repeats)
    d = r.summary["simulated_time_s"]
    print(f"| paper_k1 | {wall:.2f} | {cpu:.2f} | {d / wall:.2f} | {d / cpu:.2f} | "
          f"{r.summary['max_tracking_error_deg']:.3e} | {_load()} |")


def table_breakdown(name: str) -> None:
    """CPU per simulated ms by part, with the Python entry points wrapped in CPU timers."""
    import antenna_drake.control.controllers.base as base
    import antenna_drake.control.health as health
    import antenna_drake.control.sensors as sens

    acc: dict[str, float] = {}
    patched = []

    def wrap(cls, attr, label):
        f = getattr(cls, attr)
        patched.append((cls, attr, f))

        def g(*a, **k):
            t = time.process_time()
            try:
                return f(*a, **k)
            finally:
                acc[label] = acc.get(label, 0.0) + time.process_time() - t
        setattr(cls, attr, g)

    wrap(base.SampledController, "_do_update", "controller update (Python)")
    wrap(sens.SensorSuite, "_update_group", "sensor sampling (Python)")
    wrap(health.HealthMonitor, "_publish", "health checks (Python)")
    try:
        s = load_scenario(name)
        simulate_closed_loop(s, "paper", SimulationConfig(duration_s=0.2))  # warm caches
        acc.clear()
        r = simulate_closed_loop(s, "paper", SimulationConfig())
    finally:
        for cls, attr, f in patched:
            setattr(cls, attr, f)
    wall = r.summary["wall_time_s"]
    # the advance's CPU time is not separable from outside; its wall time at this load is the upper bound
    c0 = time.process_time()
    r2 = simulate_closed_loop(s, "paper", SimulationConfig())
    cpu_total = time.process_time() - c0
    ms = 1e3 * r.summary["simulated_time_s"]
    evals = r2.integrator_statistics["num_derivative_evaluations"]
    deriv = _derivative_cost(s)
    py = sum(acc.values())
    print(f"\n## 3. CPU per simulated millisecond, {name}, reference mode (load {_load()})\n")
    print("| part | us per ms | share |")
    print("| --- | --- | --- |")
    total_us = 1e6 * cpu_total / ms
    for k, v in acc.items():
        print(f"| {k} | {1e6 * v / ms:.0f} | {v / cpu_total:.0%} |")
    print(f"| plant derivative evaluations ({evals / ms:.0f} per ms x {1e6 * deriv:.0f} us, measured alone) | "
          f"{1e6 * evals * deriv / ms:.0f} | {evals * deriv / cpu_total:.0%} |")
    rest = cpu_total - py - evals * deriv
    print(f"| rest (Drake events, discrete updates, logging; build and initialisation) | {1e6 * rest / ms:.0f} | "
          f"{rest / cpu_total:.0%} |")
    print(f"| total (CPU of the whole call) | {total_us:.0f} | 100 % |")
    drake_us = 1e6 * (cpu_total - py) / ms
    print(f"\nDrake's part alone (total minus the Python parts): {drake_us:.0f} us per simulated ms, a ceiling of "
          f"real-time factor {1e3 / drake_us:.2f} even with Python free")
    print(f"\nwall time of that run: {wall:.2f} s (real-time factor {r.summary['real_time_factor']:.2f})")


def _derivative_cost(s) -> float:
    from antenna_drake.control.diagram import build_closed_loop, with_closed_loop_bushing, with_structural_damping
    from antenna_drake.control.trajectory import get_maneuver

    ps, _ = with_closed_loop_bushing(s)
    ps, _ = with_structural_damping(ps, 0.02)
    cl = build_closed_loop(ps, get_maneuver("paper"))
    d = cl.diagram
    ctx = d.CreateDefaultContext()
    cl.initialize(ctx)
    x0 = ctx.get_continuous_state_vector().CopyToVector()
    der = d.AllocateTimeDerivatives()
    n = 3000
    t = time.process_time()
    for k in range(n):
        ctx.SetContinuousState(x0 + 1e-12 * k)
        d.CalcTimeDerivatives(ctx, der)
    return (time.process_time() - t) / n


def table_process(repeats: int) -> None:
    exe = str(Path(sys.executable).with_name("antenna-drake"))
    print("\n## 4. The quick process: `antenna-drake simulate --maneuver paper --out DIR` from the shell\n")
    print("| command | wall s (best of runs) | runs | load |")
    print("| --- | --- | --- | --- |")
    rows = [("simulate --maneuver paper --out DIR", ["simulate", "--maneuver", "paper"]),
            ("simulate --maneuver paper --out DIR --plots", ["simulate", "--maneuver", "paper", "--plots"]),
            ("simulate --maneuver paper --out DIR --fast", ["simulate", "--maneuver", "paper", "--fast"])]
    for label, argv in rows:
        best = np.inf
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as tmp:
                t = time.perf_counter()
                subprocess.run([exe, *argv, "--out", str(Path(tmp) / "run")], check=True, capture_output=True)
                best = min(best, time.perf_counter() - t)
        print(f"| `{label}` | {best:.2f} | {repeats} | {_load()} |")
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import antenna_drake.cli.simulate, antenna_drake.control.simulate"],
                       check=True)
        best = min(best, time.perf_counter() - t)
    print(f"| imports of the simulate command (python -c) | {best:.2f} | {repeats} | {_load()} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="paper_calibrated only, no integrator candidates")
    ap.add_argument("--no-tight", action="store_true", help="skip the tight reference runs (about 30 s each)")
    args = ap.parse_args()
    print(f"# bench_closed_loop ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}), load {_load()} at start, "
          f"{os.cpu_count()} CPUs")
    names = ["paper_calibrated"] if args.quick else ["paper_k1", "paper_calibrated", "paper_10t"]
    table_modes(names, args.repeats, not args.no_tight, not args.quick)
    table_first_round(args.repeats)
    table_breakdown("paper_calibrated")
    table_process(args.repeats)
    print(f"\nload average at the end: {_load()}")


if __name__ == "__main__":
    main()
