"""Benchmark: the 2 s paper maneuver in closed loop, logging at 1 kHz (target: real-time factor >= 1).

Prints a table: wall time, real-time factor, integrator work and tracking error, for the simulated
bushing stiffness (1e9 N/m default override vs the scenarios' 1e10 N/m), with and without wind, and
the plain leg PD law, all measured in the same run.

    .venv/bin/python benchmarks/bench_closed_loop.py [--repeats N]
"""

import argparse
import dataclasses
import os

from antenna_drake.control.simulate import SimulationConfig, simulate_closed_loop
from antenna_drake.control.wind import WindConfig
from antenna_drake.scenario import load_scenario


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    cases = [
        ("paper_k1", "bushing 1e9 (default)", SimulationConfig(), None),
        ("paper_k1", "bushing 1e10 (scenario)", SimulationConfig(bushing_stiffness_n_per_m=None), None),
        ("paper_k1", "bushing 1e9 + wind", SimulationConfig(wind=WindConfig()), None),
        ("paper_10t", "bushing 1e9 (default)", SimulationConfig(), None),
        ("paper_k1", "pd_legs, bushing 1e9", SimulationConfig(), "pd_legs"),
    ]
    print(f"load average before: {os.getloadavg()[0]:.2f} (2-core machine shared with others)")
    print(f"{'scenario':10s} {'case':26s} {'wall_s':>7s} {'RTF':>6s} {'steps':>6s} {'derivs':>7s} "
          f"{'max_err_deg':>11s} {'max_pos_m':>10s}")
    base = None
    for name, label, cfg, law in cases:
        s = load_scenario(name)
        if law:
            s = dataclasses.replace(s, controller=dataclasses.replace(s.controller, law=law))
        best = None
        for _ in range(args.repeats):
            r = simulate_closed_loop(s, "paper", cfg)
            if best is None or r.summary["wall_time_s"] < best.summary["wall_time_s"]:
                best = r
        m = best.summary
        st = best.integrator_statistics
        base = base or m["wall_time_s"]
        print(f"{name:10s} {label:26s} {m['wall_time_s']:7.2f} {m['real_time_factor']:6.2f} "
              f"{st['integrator_num_steps_taken']:6d} {st['integrator_num_derivative_evaluations']:7d} "
              f"{m['max_tracking_error_deg']:11.3e} {m['max_position_error_m']:10.3e}   "
              f"(wall / first row {m['wall_time_s'] / base:.2f})")
    print(f"load average after: {os.getloadavg()[0]:.2f}; best of {args.repeats} repeats per row")


if __name__ == "__main__":
    main()
