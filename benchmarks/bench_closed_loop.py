"""Benchmark: closed-loop simulation speed and accuracy, every ratio measured in this one run.

Tables printed:

1. The 2 s ``paper`` maneuver, 1 kHz control and logging, for paper_k1 and paper_calibrated (and
   paper_10t): the reference mode (the default step rule), ``--fast``, the integrator candidates, and
   the tight run (RK3 at 25 us with the stiff separation-rule bushing: the accuracy reference).
   Wall time, CPU time of the process, real-time factors (wall and CPU), derivative evaluations, the
   maximum pointing error and its deviation from the tight run.
2. The first round's plant (locked-actuator legs, exact state, the paper's law) in the same run.
3. Where the time of one control period goes (CPU per simulated millisecond), per scenario: physics
   (the diagram's derivative evaluations, measured alone), Python (controller update, sensor
   sampling, wind, health checks), set-up (build, equilibrium, step rule: a 1 ms run), and the rest
   (Drake's diagram machinery: events, discrete updates, logging); with the real-time ceilings of
   physics alone and of Python alone.
4. The whole process from the shell: ``antenna-drake simulate --config requirement_paper_calibrated
   --out DIR`` and ``--maneuver paper`` (with and without ``--plots``, ``--fast``), after one warm-up run
   with bytecode caching allowed (as an installed package has it), and the import time of the command.
5. The targets against what this run measured.

    .venv/bin/python benchmarks/bench_closed_loop.py [--repeats N] [--quick] [--no-tight] [--scenarios A,B]

``--quick`` skips the integrator candidates and the first round's plant and runs each row once
(``--scenarios`` still chooses the scenarios; default paper_k1, paper_calibrated, paper_10t). Read every
timing beside the load average printed with it (a shared 2-core machine inflates wall times; CPU times less).
"""

from __future__ import annotations

import argparse
import dataclasses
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


def table_modes(names, repeats: int, tight: bool, candidates: bool) -> dict:
    from antenna_drake.control.diagram import closed_loop_bushing_stiffness

    print("\n## 1. The 2 s paper maneuver (1 kHz control and logging)\n")
    print("| scenario | run | wall s | CPU s | RTF (wall) | RTF (CPU) | steps per ms | bushing N/m | derivative evals | "
          "max error deg | vs tight | load |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    out = {}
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
            dev, series = "", float("nan")
            if ref is not None:
                e_ref = np.degrees(ref.logs["rpy_error_rad"])
                m_ref = ref.summary["max_tracking_error_deg"]
                series = float(np.max(np.abs(e - e_ref)) / m_ref)
                dev = f"{abs(r.summary['max_tracking_error_deg'] - m_ref) / m_ref:.1%} (max), {series:.1%} (series)"
            d = r.summary["simulated_time_s"]
            steps = r.integrator_statistics["num_steps_taken"] / (1e3 * d)
            print(f"| {name} | {label} | {wall:.2f} | {cpu:.2f} | {d / wall:.2f} | {d / cpu:.2f} | {steps:.1f} | "
                  f"{r.summary['bushing_stiffness_n_per_m']:.3g} | "
                  f"{r.integrator_statistics['num_derivative_evaluations']} | "
                  f"{r.summary['max_tracking_error_deg']:.4e} | {dev} | {load} |")
            out[(name, label)] = {"rtf_wall": d / wall, "rtf_cpu": d / cpu, "series": series}
    return out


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


def table_breakdown(names) -> dict:
    """CPU per simulated ms by part, with the Python entry points wrapped in CPU timers; per scenario."""
    import antenna_drake.control.controllers.base as base
    import antenna_drake.control.health as health
    import antenna_drake.control.sensors as sens
    import antenna_drake.control.wind as wind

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
    if hasattr(wind.WindLoad, "_update"):
        wrap(wind.WindLoad, "_update", "wind (Python)")
    out = {}
    try:
        for name in names:
            s = load_scenario(name)
            cfg = SimulationConfig(wind=wind.WindConfig(mean_speed_m_s=10.0))
            simulate_closed_loop(s, "paper", dataclasses.replace(cfg, duration_s=0.2))  # warm caches
            c0 = time.process_time()
            simulate_closed_loop(s, "paper", dataclasses.replace(cfg, duration_s=1e-3))
            setup = time.process_time() - c0
            acc.clear()
            c0 = time.process_time()
            r = simulate_closed_loop(s, "paper", cfg)
            cpu_total = time.process_time() - c0
            ms = 1e3 * r.summary["simulated_time_s"]
            evals = r.integrator_statistics["num_derivative_evaluations"]
            deriv = _derivative_cost(s)
            py = sum(acc.values())
            phys = evals * deriv
            rest = cpu_total - py - phys - setup
            print(f"\n## 3. CPU per simulated millisecond, {name}, reference mode, wind 10 m/s (load {_load()})\n")
            print("| part | us per ms | share |")
            print("| --- | --- | --- |")
            print(f"| physics: derivative evaluations ({evals / ms:.1f} per ms x {1e6 * deriv:.0f} us, measured "
                  f"alone) | {1e6 * phys / ms:.0f} | {phys / cpu_total:.0%} |")
            for k, v in acc.items():
                print(f"| {k} | {1e6 * v / ms:.0f} | {v / cpu_total:.0%} |")
            print(f"| set-up (build, equilibrium, step rule; a 1 ms run) | {1e6 * setup / ms:.0f} | "
                  f"{setup / cpu_total:.0%} |")
            print(f"| rest: Drake's diagram machinery (events, discrete updates, logging) | {1e6 * rest / ms:.0f} | "
                  f"{rest / cpu_total:.0%} |")
            print(f"| total (CPU of the whole call) | {1e6 * cpu_total / ms:.0f} | 100 % |")
            print(f"\nceilings of the real-time factor: physics alone {1e-3 * ms / phys:.2f}, Python alone "
                  f"{1e-3 * ms / py:.2f}, physics + Python + diagram without set-up "
                  f"{1e-3 * ms / (cpu_total - setup):.2f}; wall time {r.summary['wall_time_s']:.2f} s "
                  f"(real-time factor {r.summary['real_time_factor']:.2f})")
            out[name] = {"physics_rtf": 1e-3 * ms / phys, "python_rtf": 1e-3 * ms / py}
    finally:
        for cls, attr, f in patched:
            setattr(cls, attr, f)
    return out


def _derivative_cost(s) -> float:
    from antenna_drake.control.diagram import build_closed_loop, with_closed_loop_bushing, with_structural_damping
    from antenna_drake.control.trajectory import get_maneuver
    from antenna_drake.control.wind import WindConfig

    ps, _ = with_closed_loop_bushing(s)
    ps, _ = with_structural_damping(ps, 0.02)
    cl = build_closed_loop(ps, get_maneuver("paper"), wind=WindConfig(mean_speed_m_s=10.0))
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


def table_process(repeats: int) -> float:
    exe = str(Path(sys.executable).with_name("antenna-drake"))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    print("\n## 4. The whole process from the shell (after one warm-up run that leaves the bytecode cache)\n")
    print("| command | wall s (best of runs) | CPU s | runs | load |")
    print("| --- | --- | --- | --- | --- |")
    rows = [("simulate --config requirement_paper_calibrated --out DIR",
             ["simulate", "--config", "requirement_paper_calibrated"]),
            ("simulate --maneuver paper --out DIR", ["simulate", "--maneuver", "paper"]),
            ("simulate --maneuver paper --out DIR --plots", ["simulate", "--maneuver", "paper", "--plots"]),
            ("simulate --maneuver paper --out DIR --fast", ["simulate", "--maneuver", "paper", "--fast"])]
    first = None
    for i, (label, argv) in enumerate(rows):
        best, best_cpu = np.inf, np.inf
        for k in range(repeats + (1 if i == 0 else 0)):
            with tempfile.TemporaryDirectory() as tmp:
                r0 = os.times()
                t = time.perf_counter()
                subprocess.run([exe, *argv, "--out", str(Path(tmp) / "run")], check=True, capture_output=True,
                               env=env)
                wall = time.perf_counter() - t
                r1 = os.times()
                if i == 0 and k == 0:
                    continue  # the warm-up
                best = min(best, wall)
                best_cpu = min(best_cpu, (r1.children_user - r0.children_user) + (r1.children_system
                                                                                  - r0.children_system))
        if first is None:
            first = best
        print(f"| `{label}` | {best:.2f} | {best_cpu:.2f} | {repeats} | {_load()} |")
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import antenna_drake.cli.simulate, antenna_drake.control.simulate"],
                       check=True, env=env)
        best = min(best, time.perf_counter() - t)
    print(f"| imports of the simulate command (python -c) | {best:.2f} | | {repeats} | {_load()} |")
    return float(first)


def table_targets(modes: dict, floors: dict, process_s: float) -> None:
    print("\n## 5. Targets against this run (wall-clock real-time factors; the load column above qualifies them)\n")
    print("| target | scenario | measured | met |")
    print("| --- | --- | --- | --- |")
    for (name, label), m in modes.items():
        if label.startswith("reference"):
            ok = m["rtf_wall"] >= 3 and m["series"] <= 0.012
            print(f"| reference RTF >= 3, series error <= 1.2 % | {name} | RTF {m['rtf_wall']:.2f}, series "
                  f"{m['series']:.2%} | {'yes' if ok else 'no'} |")
        elif label == "--fast":
            ok = m["rtf_wall"] >= 5 and m["series"] <= 0.02
            print(f"| --fast RTF >= 5, series error <= 2 % | {name} | RTF {m['rtf_wall']:.2f}, series "
                  f"{m['series']:.2%} | {'yes' if ok else 'no'} |")
    print(f"| requirement_paper_calibrated process <= 2.5 s | paper_calibrated | {process_s:.2f} s | "
          f"{'yes' if process_s <= 2.5 else 'no'} |")
    for name, f in floors.items():
        print(f"| (floor) real-time factor of the physics alone / the Python alone | {name} | "
              f"{f['physics_rtf']:.2f} / {f['python_rtf']:.2f} | |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="no integrator candidates, no first-round plant, one run each")
    ap.add_argument("--scenarios", default="paper_k1,paper_calibrated,paper_10t", help="comma-separated scenarios")
    ap.add_argument("--no-tight", action="store_true", help="skip the tight reference runs (about 30 s each)")
    args = ap.parse_args()
    print(f"# bench_closed_loop ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}), load {_load()} at start, "
          f"{os.cpu_count()} CPUs")
    names = [n for n in args.scenarios.split(",") if n]
    repeats = 1 if args.quick else args.repeats
    modes = table_modes(names, repeats, not args.no_tight, not args.quick)
    if not args.quick:
        table_first_round(repeats)
    floors = table_breakdown(names)
    process_s = table_process(max(repeats, 2))
    table_targets(modes, floors, process_s)
    print(f"\nload average at the end: {_load()}")


if __name__ == "__main__":
    main()
