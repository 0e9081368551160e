"""The linear mode against the full simulation: accuracy of the boresight error, and speed; a 10-minute pass.

Run: ``.venv/bin/python benchmarks/bench_linear_mode.py`` (prints two tables; several minutes on 2 cores).
Options: ``--pass-s S`` (the long pass's length, default 600), ``--skip-long``.

Accuracy (``paper_calibrated``, cascade controller), each case run by both models from the same seeds:

* ``paper, wind 20``: the paper maneuver with 20 m/s wind; sensors without noise, actuators without Coulomb
  friction;
* ``paper, defaults``: the same with sensor noise and Coulomb friction on (the linear mode draws its own
  noise realisation, so only the maxima compare; friction enters it split at the commanded nut speed);
* ``ISS pass 5 s``: the first 5 s of the tracked part of a high ISS pass (the shipped sample, Tokyo,
  2023-09-05T20:40Z), 10 m/s wind, then with the defaults.

``departure`` = max |e_linear(t) - e_full(t)| / max e_full (e the boresight error); ``peak diff`` = the
difference of the two maxima over the full maximum; the validation asks for a departure below 5 %.
Speed: wall time of each model (the linear one split into its model build and its stepping), real-time
factors. The long pass: GOES 16 from a site under it (0.2 S, 75.2 W) for ``--pass-s`` seconds, linear model
only, through ``antenna-drake track``'s functions (pass search, attitude, model, stepping). The machine is
shared: the load average is printed; rerun on a quiet machine for the record.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time


def _cfg(defaults: bool, **kw):
    from antenna_drake.config.run import SimulationConfig
    from antenna_drake.config.sensors import SensorsConfig

    if defaults:
        return SimulationConfig(**kw)
    return SimulationConfig(sensors=dataclasses.replace(SensorsConfig(), noise=False), coulomb_friction=False, **kw)


def _iss_path(seconds: float, scenario):
    from antenna_drake.orbits.passes import find_passes
    from antenna_drake.orbits.tle import load_tle_file
    from antenna_drake.orbits.topocentric import Site, parse_utc
    from antenna_drake.orbits.tracking import TrackSetup, pass_track, path_of

    tle, site = load_tle_file("iss")[0], Site(35.0, 139.0, 200.0)
    p = find_passes(tle, site, parse_utc("2023-09-05T20:40:00Z"), 1200.0)[0]
    setup = TrackSetup(max_flown_s=seconds)
    return path_of(pass_track(tle, site, p, scenario.geometry(), setup), setup, "iss_pass")


def accuracy_rows(scenario):
    from antenna_drake.config.maneuver import get_maneuver
    from antenna_drake.config.wind import WindConfig
    from antenna_drake.control.simulate import simulate_closed_loop
    from antenna_drake.loop_analysis.linear_sim import compare_with_full, simulate_linear

    iss = _iss_path(5.0, scenario)
    cases = [("paper, wind 20", get_maneuver("paper"), False, 20.0),
             ("paper, defaults", get_maneuver("paper"), True, 20.0),
             ("ISS pass 5 s, wind 10", iss, False, 10.0),
             ("ISS pass 5 s, defaults", iss, True, 10.0)]
    rows = []
    for name, man, defaults, wind in cases:
        cfg = _cfg(defaults, wind=WindConfig(mean_speed_m_s=wind), duration_s=man.move_duration_s)
        w = time.perf_counter()
        full = simulate_closed_loop(scenario, man, cfg)
        t_full = time.perf_counter() - w
        lin = simulate_linear(scenario, man, cfg)
        c = compare_with_full(full.logs, lin.logs)
        s = lin.summary
        rows.append((name, c, t_full, s["wall_time_s"], s["model_build_s"], man.move_duration_s, os.getloadavg()[0]))
    return rows


def long_pass(seconds: float, scenario):
    from antenna_drake.config.wind import WindConfig
    from antenna_drake.loop_analysis.linear_sim import simulate_linear
    from antenna_drake.orbits.passes import find_passes
    from antenna_drake.orbits.tle import load_tle_file
    from antenna_drake.orbits.topocentric import Site, parse_utc
    from antenna_drake.orbits.tracking import TrackSetup, flown_figures, pass_track, path_of

    w = time.perf_counter()
    tle, site = load_tle_file("goes16")[0], Site(-0.2, -75.2, 2800.0)
    p = find_passes(tle, site, parse_utc("2023-12-25T12:00:00Z"), seconds)[0]
    setup = TrackSetup()
    path = path_of(pass_track(tle, site, p, scenario.geometry(), setup), setup, "goes16")
    t_pass = time.perf_counter() - w
    r = simulate_linear(scenario, path, _cfg(True, wind=WindConfig(mean_speed_m_s=10.0), duration_s=path.move_duration_s))
    f = flown_figures(r.logs["time_s"], r.logs["desired_pose"], r.logs["platform_pose"], r.logs["actuator_forces_n"],
                      r.logs["actuator_speed_m_s"])
    total = time.perf_counter() - w
    return {"flown_s": path.move_duration_s, "pass_and_attitude_s": t_pass, "model_build_s": r.summary["model_build_s"],
            "linear_wall_s": r.summary["wall_time_s"], "total_s": total, "max_boresight_error_deg":
            f["max_boresight_error_deg"], "nodes": r.summary["nodes"], "load": os.getloadavg()[0]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pass-s", type=float, default=600.0)
    ap.add_argument("--skip-long", action="store_true")
    a = ap.parse_args(argv)
    from antenna_drake.config.scenario import load_scenario

    sc = load_scenario("paper_calibrated")
    print("case                      | max e full | max e lin  | departure | peak diff | full wall | lin wall (build) "
          "| RTF full | RTF lin | load")
    for name, c, tf, tl, tb, dur, load in accuracy_rows(sc):
        print(f"{name:25s} | {c['max_boresight_full_deg']:.4e} | {c['max_boresight_linear_deg']:.4e} | "
              f"{100 * c['departure_fraction']:8.2f}% | {100 * c['max_relative_difference']:8.2f}% | {tf:8.2f}s | "
              f"{tl:6.2f}s ({tb:5.2f}s) | {dur / tf:8.3g} | {dur / tl:7.3g} | {load:.1f}")
        print(f"{'':25s}   largest difference {c['max_difference_deg']:.3e} deg at t = {c['max_difference_time_s']:.3f} s")
    if not a.skip_long:
        r = long_pass(a.pass_s, sc)
        print()
        print("long pass (GOES 16 overhead, linear) | flown    | pass+attitude | model build | linear total | "
              "command total | max boresight | nodes | load")
        print(f"{'':36s} | {r['flown_s']:6.0f} s | {r['pass_and_attitude_s']:11.2f} s | {r['model_build_s']:9.2f} s | "
              f"{r['linear_wall_s']:10.2f} s | {r['total_s']:11.2f} s | {r['max_boresight_error_deg']:.3e} deg | "
              f"{r['nodes']:5d} | {r['load']:.1f}")
        print(f"real-time factor of the whole track (pass search to figures): {r['flown_s'] / r['total_s']:.3g}; "
              f"target: {r['flown_s']:.0f} s in under 10 s")


if __name__ == "__main__":
    main()
