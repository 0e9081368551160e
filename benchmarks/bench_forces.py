"""Benchmark: closed-form actuator forces (1e5 samples) against the Drake per-sample path.

Run: .venv/bin/python benchmarks/bench_forces.py [--samples N] [--drake-samples N]
Prints a table; the ratio is measured in this run. Targets: >= 2e5 samples/s
and >= 50x the Drake path; single-pose task_space_terms well under 1 ms;
actuator_forces_single (the 1 kHz controller's call) <= 60 us.
"""

import argparse
import time

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.scenario import load_scenario
from antenna_drake.drake_dynamics import DrakeInverseDynamics


def best_of(fn, repeats):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--drake-samples", type=int, default=300)
    ap.add_argument("--scenario", default="paper_10t")
    a = ap.parse_args()
    s = load_scenario(a.scenario)
    cf = ClosedFormModel(s)
    dk = DrakeInverseDynamics(s)
    rng = np.random.default_rng(1)
    base = kin.sample_workspace_poses(cf.geometry, 1000, rng)
    X = base[rng.integers(0, 1000, a.samples)]
    V = rng.normal(0, 0.5, (a.samples, 6))
    A = rng.normal(0, 2.0, (a.samples, 6))
    t_cf = best_of(lambda: cf.actuator_forces(X, V, A), 3)
    n_d = a.drake_samples
    t_dk = best_of(lambda: dk.actuator_forces(X[:n_d], V[:n_d], A[:n_d]), 1)
    reps = 2000
    t_tst = best_of(lambda: [cf.task_space_terms(X[0], V[0]) for _ in range(reps)], 3) / reps
    t_one = best_of(lambda: [cf.actuator_forces(X[0], V[0], A[0]) for _ in range(reps)], 3) / reps
    W0 = np.array([500.0, -300.0, 200.0, 80.0, -60.0, 40.0])
    t_one_s = best_of(lambda: [cf.actuator_forces_single(X[0], V[0], A[0], W0) for _ in range(reps)], 3) / reps
    t_tst_s = best_of(lambda: [cf.task_space_terms_single(X[0], V[0]) for _ in range(reps)], 3) / reps
    k = 200
    one = np.array([cf.actuator_forces_single(X[i], V[i], A[i]) for i in range(k)])
    ref = cf.actuator_forces(X[:k], V[:k], A[:k])
    dev_single = np.max(np.abs(one - ref) / np.abs(ref).max(axis=1, keepdims=True))
    err = np.max(np.abs(cf.actuator_forces(X[:n_d], V[:n_d], A[:n_d]) - dk.actuator_forces(X[:n_d], V[:n_d], A[:n_d])))
    rate_cf, rate_dk = a.samples / t_cf, n_d / t_dk
    print(f"scenario {a.scenario}")
    print(f"{'path':<42}{'samples':>10}{'time (s)':>12}{'samples/s':>14}")
    print(f"{'closed-form actuator_forces (batched)':<42}{a.samples:>10}{t_cf:>12.4f}{rate_cf:>14.4g}")
    print(f"{'Drake inverse dynamics + closures':<42}{n_d:>10}{t_dk:>12.4f}{rate_dk:>14.4g}")
    print(f"ratio closed-form / Drake: {rate_cf / rate_dk:.1f}x   (targets: >= 2e5 samples/s, >= 50x)")
    print(f"single pose, batched code (N = 1): task_space_terms {t_tst * 1e6:.0f} us, "
          f"actuator_forces {t_one * 1e6:.0f} us")
    print(f"single pose, single-pose path: task_space_terms_single {t_tst_s * 1e6:.0f} us, "
          f"actuator_forces_single (with wrench) {t_one_s * 1e6:.1f} us   "
          f"({t_one / t_one_s:.1f}x; target <= 60 us)")
    print(f"max relative |single - batched| on {k} samples: {dev_single:.2g}")
    print(f"max |closed-form - Drake| on the Drake samples: {err:.3g} N")


if __name__ == "__main__":
    main()
