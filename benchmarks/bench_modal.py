"""Speed of the modal and harmonic analyses (medians, this machine). Run:

    .venv/bin/python benchmarks/bench_modal.py [--scenario paper_10t] [--repeat 30]

Targets (issue 4): linearization <= 10 ms, rigid loop <= 1 ms, harmonic
response at 1000 frequencies x 3 directions <= 5 ms after the modal
analysis, 21 x 21 roll/pitch map of the first frequency <= 2 s (one core).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np


def median_s(fn, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return statistics.median(t)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper_10t")
    ap.add_argument("--repeat", type=int, default=30)
    args = ap.parse_args(argv)
    from antenna_drake.analysis.frf import harmonic_response
    from antenna_drake.analysis.modal import ModalAnalyser, frequency_map, pose_from_angles
    from antenna_drake.config.scenario import load_scenario

    an = ModalAnalyser(load_scenario(args.scenario))
    X = pose_from_angles(an, 20.0)
    an.analyse(X)
    an.analyse(X, method="rigid_loop")
    rows = []
    t_lin = median_s(lambda: an.analyse(X, method="linearize"), args.repeat)
    rows.append(("modal, linearize (equilibrium + Linearize + eig + labels)", t_lin, 10e-3))
    t_lin_nc = median_s(lambda: an.analyse(X, method="linearize", check_workspace=False), args.repeat)
    rows.append(("modal, linearize, no workspace check", t_lin_nc, 10e-3))
    t_rig = median_s(lambda: an.analyse(X, method="rigid_loop"), args.repeat * 5)
    rows.append(("modal, rigid loop (with workspace check)", t_rig, 1e-3))
    t_rig_nc = median_s(lambda: an.analyse(X, method="rigid_loop", check_workspace=False), args.repeat * 5)
    rows.append(("modal, rigid loop, no workspace check (sweep path)", t_rig_nc, 1e-3))
    for meth in ("rigid_loop", "linearize"):
        m = an.analyse(X, method=meth)
        t = median_s(lambda m=m: harmonic_response(m, num_frequencies=1000), args.repeat)
        rows.append((f"FRF 1000 freq x 3 dir incl. exact peaks ({meth} modes)", t, 5e-3))
    grid = np.linspace(-20, 20, 21)
    t0 = time.perf_counter()
    fmap = frequency_map(an, grid, grid)
    t_map = time.perf_counter() - t0
    rows.append((f"21 x 21 roll/pitch map of f1 (rigid loop, {np.isfinite(fmap).sum()} feasible)", t_map, 2.0))
    print(f"scenario {args.scenario}, pose roll 20 deg, {os.cpu_count()} cpus, load {os.getloadavg()[0]:.2f}")
    print(f"{'case':<66} {'median_ms':>10} {'target_ms':>10} {'ok':>4}")
    for name, t, target in rows:
        print(f"{name:<66} {t * 1e3:>10.3f} {target * 1e3:>10.1f} {'yes' if t <= target else 'NO':>4}")
    print(f"ratio linearize / rigid loop (same run): {t_lin_nc / t_rig_nc:.1f}")


if __name__ == "__main__":
    main()
