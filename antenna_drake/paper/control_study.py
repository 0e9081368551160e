"""The report's control section: the cascade on the series-elastic plant, loop margins, error budget, envelope.

:func:`study_control` (``antenna-drake reproduce``) runs

* the headline run (the requirement): ``simulate --maneuver paper --wind-speed-m-s 20
  --model-scale 1.2`` with sensor noise, cascade controller, series-elastic legs, for paper_calibrated
  and paper_10t; the idealised plant (ideal force legs, exact state) with the paper's Fig. 11 law
  in the same conditions as comparison rows;
* the closed-loop margins of ``antenna-drake loop`` for paper_k1, paper_k2, paper_calibrated and
  paper_10t (cascade), the paper's law and the leg PD law on the same plant (stability from the poles),
  Bode and disturbance-response plots;
* the pointing error budget (:mod:`antenna_drake.loop_analysis.pointing_budget`) and the operating envelope
  (:mod:`antenna_drake.loop_analysis.envelope`) of each payload.

The simulations go to ``opt.workers`` local processes while the linear analyses run here.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np

from antenna_drake.config.controllers import (
    CascadeControllerConfig,
    WorkspaceControllerConfig,
    default_controller_config,
)
from antenna_drake.config.maneuver import get_maneuver
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.scenario import load_scenario
from antenna_drake.control.simulate import scaled_model_scenario
from antenna_drake.loop_analysis import loop as L
from antenna_drake.loop_analysis.envelope import validate, wind_envelope
from antenna_drake.loop_analysis.loop_response import build_path_loop
from antenna_drake.loop_analysis.pointing_budget import BUDGET_RUNS, BudgetSetup, budget_runs, pointing_budget
from antenna_drake.loop_analysis.pose_margins import maneuver_poses, pose_margins, workspace_poses
from antenna_drake.loop_analysis.runs import RunSpec, run_batch
from antenna_drake.paper.values import TRACKING_ERROR_BOUND_DEG as BOUND
from antenna_drake.plots import control as plots
from antenna_drake.plots.common import load_text
from antenna_drake.report import Section, Table

#: Scenarios of the margins table.
MARGIN_SCENARIOS = ("paper_k1", "paper_k2", "paper_calibrated", "paper_10t")
#: Payloads of the budget and the envelope (the requirement's).
PAYLOADS = ("paper_calibrated", "paper_10t")
#: Laws shown on the series-elastic plant beside the cascade (stability from the loop only).
OTHER_LAWS = ("inverse_dynamics", "pd_legs")
#: Maneuver fractions of the frozen linear models in the study (1.2 % of the wind term's roll peak against
#: 0.3 % with five: antenna_drake.loop_analysis.loop_response).
STUDY_NODES = (0.0, 0.5, 1.0)
#: Poses of the pose-margin table: along the paper maneuver, and N of the N x N workspace grid.
POSE_SET_SIZES = {"maneuver": 5, "workspace": 3}
#: The margin requirement at every pose: balanced disk margin (dB, deg) and delay margin (control periods).
DISK_MARGIN_DB_REQUIRED, DISK_MARGIN_DEG_REQUIRED, DELAY_MARGIN_PERIODS_REQUIRED = 6.0, 40.0, 2.0
#: Speeds (m/s) printed in the envelope table.
TABLE_SPEEDS = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0)


def short_maneuver(duration_s: float = 0.3):
    """``--short``: the paper maneuver's rotations scaled to ``duration_s`` at the same peak accelerations."""
    m = get_maneuver("paper")
    k = (duration_s / m.move_duration_s) ** 2
    return dataclasses.replace(m, name="paper_short", move_duration_s=duration_s,
                               description=f"the paper maneuver scaled to {duration_s:g} s (same peak accelerations)",
                               rotation_deg=tuple(k * v for v in m.rotation_deg))


def _p_only():
    return CascadeControllerConfig(integral_action=False)


def _run_specs(short: bool, setup):
    """Every simulation of the study: the budget chains, the P-only runs, the idealised plant."""

    payloads = PAYLOADS[:1] if short else PAYLOADS
    specs = []
    for name in payloads:
        s = load_scenario(name)
        specs += [dataclasses.replace(r, name=f"{name}:{r.name}") for r in budget_runs(s, setup)]
        model = scaled_model_scenario(s, setup.model_scale)
        base = SimulationConfig(duration_s=setup.duration_s, controller=_p_only(), sensors=setup.sensors)
        if short:
            continue
        specs.append(RunSpec(f"{name}:p_only_no_wind", s, base, model, setup.maneuver, "P-only, no wind"))
    for name in ("paper_k1",) if short else ("paper_k1", "paper_calibrated"):
        s = load_scenario(name)
        cfg = SimulationConfig(duration_s=setup.duration_s, leg_model="ideal_force", exact_state_feedback=True,
                               controller=WorkspaceControllerConfig(), bushing_stiffness_n_per_m=1e9, wind=setup.wind)
        specs.append(RunSpec(f"{name}:first_round", s, cfg, scaled_model_scenario(s, setup.model_scale),
                             setup.maneuver, "idealised plant: ideal force legs, exact state, Fig. 11 law"))
    return specs


def loop_entry(name: str, law: str) -> dict:
    """Linear analysis of ``law`` on scenario ``name`` (as ``antenna-drake loop``): a table row and plot data."""

    cl, ctx, _ = L.build_loop_model(load_scenario(name), default_controller_config(law))
    lp = L.discrete_loop(cl, ctx)
    poles = L.poles(lp)
    worst = max(poles, key=lambda p: p["magnitude_z"])
    stable = worst["magnitude_z"] < 1.0
    g = cl.controller.gains() if hasattr(cl.controller, "gains") else {}
    f1, ki = g.get("first_mode_hz", math.nan), g.get("integral_gain_1_per_s", math.nan)
    entry: dict = {"stable": stable, "max_abs_z": worst["magnitude_z"]}
    out: dict = {"entry": entry}
    if not stable:
        entry["unstable_pole"] = worst
        out["row"] = [name, law, False, worst["magnitude_z"], *[math.nan] * 6, worst["frequency_hz"],
                      worst["damping_ratio"], f1, ki, *[math.nan] * 7]
        return out
    f = np.geomspace(0.01, 0.49 / lp.T, 200)
    a = L.analyse(cl, ctx, f_hz=f)
    per = a["per_leg"][a["worst_leg"] - 1]
    light = a["lightest_pole"]
    gi = a["gain_margin_interval_db"] or [math.nan, math.nan]
    out["row"] = [name, law, True, worst["magnitude_z"], a["worst_leg"], a["gain_margin_db"], per["gain_margin_hz"],
                  a["phase_margin_deg"], per["phase_margin_hz"], a["sensitivity_peak_db"], light["frequency_hz"],
                  light["damping_ratio"], f1, ki, _num(a["disk_margin_db"]), _num(a["disk_margin_deg"]),
                  _num(a["disk_margin_hz"]), _num(a["delay_margin_ms"]), _num(gi[0]), _num(gi[1]),
                  a["open_loop_unstable_poles"]]
    entry.update({k: a[k] for k in ("gain_margin_db", "phase_margin_deg", "sensitivity_peak_db", "worst_leg",
                                    "disk_margin_db", "disk_margin_deg", "delay_margin_ms", "gain_margin_interval_db",
                                    "open_loop_unstable_poles")},
                 lightest_pole=light)
    out.update(bode=L.bode_table(lp, a["worst_leg"] - 1, f), marks=per, disturbance=a["disturbance_response"])
    return out


def _num(x) -> float:
    return math.nan if x is None else float(x)


def pose_entry(name: str, pose_set: str) -> dict:
    """The cascade's margins over ``pose_set`` (``maneuver``: the paper move; ``workspace``: the roll/pitch grid)."""

    s = load_scenario(name)
    poses = (maneuver_poses(get_maneuver("paper"), s.home_pose, POSE_SET_SIZES["maneuver"]) if pose_set == "maneuver"
             else workspace_poses(s.home_pose, POSE_SET_SIZES["workspace"]))
    r = pose_margins(s, default_controller_config("cascade"), poses, f_hz=np.geomspace(0.01, 490.0, 20))
    r.pop("analysis")
    return r


def _pose_rows(entries: dict) -> list:
    rows = []
    for (name, pose_set), r in entries.items():
        w = r["worst_pose"]
        gi = r["gain_margin_interval_db"] or [math.nan, math.nan]
        dm, deg = _num(r["disk_margin_db"]), _num(r["disk_margin_deg"])
        period_ms = 1e3 * r["control_period_s"]
        de = _num(r["delay_margin_ms"])
        ok = bool(dm >= DISK_MARGIN_DB_REQUIRED and deg >= DISK_MARGIN_DEG_REQUIRED
                  and de >= DELAY_MARGIN_PERIODS_REQUIRED * period_ms and not r["unholdable_poses"])
        where = (f"roll {w['roll_deg']:.3g}, pitch {w['pitch_deg']:.3g}, yaw {w['yaw_deg']:.3g} deg"
                 + ("" if w["t_s"] is None else f", t {w['t_s']:.3g} s"))
        rows.append([name, pose_set, len(r["poses"]), dm, deg, where, de, de / period_ms, gi[0], gi[1],
                     r["open_loop_unstable_poles"], len(r["unholdable_poses"]), ok])
    return rows


def _pose_table(rows) -> Table:
    return Table(
        "control_pose_margins",
        "Margins of all six drives at once over the paper maneuver and the roll/pitch workspace grid "
        "(antenna-drake loop --maneuver paper / --workspace-grid N): the worst value over the poses",
        ["scenario", "pose set", "poses", "disk margin (+-dB)", "disk margin (+-deg)", "worst disk-margin pose",
         "delay margin (ms)", "delay margin (periods)", "gain interval low (dB)", "gain interval high (dB)",
         "open-loop unstable poles", "poses beyond the drive force limit", "meets the margin requirement"],
        rows,
        note=f"Predicted: the loop frozen at rest at each pose (maneuver: {POSE_SET_SIZES['maneuver']} poses at equal "
             f"times over the move; workspace: {POSE_SET_SIZES['workspace']} x {POSE_SET_SIZES['workspace']} grid "
             f"over +-20 deg roll and pitch, yaw 0). Requirement: balanced disk margin >= "
             f"{DISK_MARGIN_DB_REQUIRED:g} dB and >= {DISK_MARGIN_DEG_REQUIRED:g} deg, delay margin >= "
             f"{DELAY_MARGIN_PERIODS_REQUIRED:g} control periods at every pose. A pose whose static drive forces "
             "exceed the drive limit cannot be held and is counted apart (docs/loop_margins.md).",
        digits=4)


def _margins_table(rows) -> Table:
    return Table(
        "control_margins",
        "Closed-loop linear analysis on the series-elastic plant (antenna-drake loop): margins of the worst leg "
        "broken at its drive command",
        ["scenario", "controller", "stable", "max abs(z)", "worst leg", "gain margin (dB)", "at (Hz)",
         "phase margin (deg)",
         "at (Hz)", "sensitivity peak (dB)", "lightest / unstable pole (Hz)", "its damping ratio",
         "first locked-actuator mode (Hz)", "pointing integral gain (1/s)", "all drives: disk margin (+-dB)",
         "disk margin (+-deg)", "at (Hz)", "delay margin (ms)", "gain interval low (dB)", "gain interval high (dB)",
         "open-loop unstable poles"],
        rows,
        note="Predicted: the exact linear sampled loop (Drake linearization of plant and drives, the controller's "
             "update linearised, 1 kHz hold, one sample of sensor latency) at the initial position, the "
             "controller's model exact. The requirement: stable, |gain margin| >= 6 dB and phase margin >= 40 deg "
             "(a negative gain margin: a gain reduction by that much destabilises, the loop is conditionally "
             "stable). For an unstable loop the pole of largest abs(z) is given instead of the lightest. Assumed: the "
             "actuator (reflected mass, friction, drive lag), the sensors and the cascade's gain fractions.",
        digits=4)


def _tracking_rows(runs, budgets, loops, bound, setup):
    w = setup.wind.mean_speed_m_s
    man = getattr(setup.maneuver, "name", setup.maneuver)
    case = f"{man} maneuver, wind {w:g} m/s, model x{setup.model_scale:g}, sensor noise"
    out = []

    def row(scenario, plant, ctrl, r):
        sm = r.summary
        out.append([scenario, plant, ctrl, case, *sm["max_tracking_error_rpy_deg"], sm["max_tracking_error_deg"],
                    sm["max_boresight_error_deg"], sm["final_boresight_error_deg"], sm["max_polarization_error_deg"],
                    sm["final_tracking_error_deg"], sm.get("max_estimation_error_deg", math.nan),
                    sm["max_actuator_force_n"], sm["saturated"], bound, sm["max_boresight_error_deg"] <= bound,
                    sm["real_time_factor"]])

    for name in budgets:
        row(name, "series-elastic legs, sensors", "cascade", runs[f"{name}:total"])
        if f"{name}:p_only_total" in runs:
            row(name, "series-elastic legs, sensors", "cascade without integral action", runs[f"{name}:p_only_total"])
    for name in budgets:
        for law in OTHER_LAWS:
            e = loops.get(name, {}).get(law)
            if e is not None and not e["stable"]:
                p = e["unstable_pole"]
                out.append([name, "series-elastic legs, sensors", law,
                            f"not simulated: the linear loop is unstable (pole {p['frequency_hz']:.3g} Hz, "
                            f"damping {p['damping_ratio']:.2g}, abs(z) = {p['magnitude_z']:.4f})", *[math.nan] * 8,
                            math.nan, math.nan, None, bound, False, math.nan])
    for key in (k for k in runs if k.endswith(":first_round")):
        row(key.split(":")[0], "idealised plant: ideal force legs, exact state", "inverse_dynamics (Fig. 11)", runs[key])
    return out


def _tracking_table(rows) -> Table:
    return Table(
        "tracking_error",
        "Pointing error of the paper maneuver (true pose; max over the run)",
        ["scenario", "plant", "controller", "case", "roll (deg)", "pitch (deg)", "yaw (deg)", "max (deg)",
         "max boresight (deg)", "final boresight (deg)", "max polarization (deg)",
         "final (deg)", "max estimation error (deg)", "max actuator force (N)", "saturated", "paper bound (deg)",
         "meets bound", "real-time factor"],
        rows,
        note="Predicted (Drake simulation; the pointing error always on the true platform pose). Roll, pitch, yaw: "
             "the largest error of each rotation; max: the largest of the three components; boresight: the angle "
             "between the commanded and the actual dish axis (the platform z axis), what the beam sees and what "
             "the bound judges; final boresight: its mean over the last 0.2 s; polarization: the rotation about "
             "the dish axis; final: the largest component at the last sample. Given: the paper's "
             "+-0.05 deg bound. Assumed: the `paper` maneuver (roll 5, pitch 10, yaw 10 deg, minimum-jerk in 2 s), "
             "the wind model (mean speed, Kaimal gusts, seed 0, aerodynamic coefficients), the sensors (noise, "
             "quantisation, latency), the actuators, the controller's 20 % heavy platform/payload model. The "
             "ideal-force plant is an ideal force source on rigid legs read by an exact state (kept for comparison, "
             "not for sizing).",
        digits=4)


def _budget_table(budgets, bound) -> Table:
    names = list(budgets)
    cols = ["contribution", "how it is obtained"]
    for n in names:
        cols += [f"{n} max (deg)", f"{n} RMS (deg)", f"{n} linear max (deg)", f"{n} linear RMS (deg)",
                 f"{n} boresight max (deg)", f"{n} boresight RMS (deg)"]
    first = budgets[names[0]]
    rows = []
    for k, c in enumerate(first.contributions):
        how = [] if c.source == "linear only" else [c.source]
        how += [f"linear: {c.linear_source}"] if c.linear_source else []
        r = [c.label, "; ".join(how)]
        for n in names:
            d = budgets[n].contributions[k]
            r += [d.max_deg, d.rms_deg, d.linear_max_deg, d.linear_rms_deg, d.boresight_max_deg, d.boresight_rms_deg]
        rows.append(r)

    def comb(label, how, get, beam=lambda b: (math.nan, math.nan)):
        r = [label, how]
        for n in names:
            mx, rms = get(budgets[n])
            r += [mx, rms, math.nan, math.nan, *beam(budgets[n])]
        rows.append(r)

    nan = math.nan
    comb("sum of the five maxima", "a bound (peaks aligned)", lambda b: (b.sum_of_max_deg, nan),
         lambda b: (b.sum_of_boresight_max_deg, nan))
    comb("root sum of squares", "of the maxima; of the RMS values (independent contributions)",
         lambda b: (b.rss_of_max_deg, b.rss_of_rms_deg), lambda b: (b.rss_of_boresight_max_deg, nan))
    comb("no-wind run + linear wind", "the envelope's superposition at this wind", lambda b: (b.predicted_max_deg, nan),
         lambda b: (b.predicted_boresight_max_deg, nan))
    comb("wind term: simulation minus linear", "largest gap between the two signals (time in the note)",
         lambda b: (b.wind_interaction_max_deg, nan))
    comb("measured total", "the requirement run (simulation)", lambda b: (b.measured_max_deg, b.measured_rms_deg),
         lambda b: (b.measured_boresight_max_deg, b.measured_boresight_rms_deg))
    comb("requirement (given)", "the paper's bound, judged at the beam (boresight)", lambda b: (nan, nan),
         lambda b: (bound, nan))
    F = first.setup.stiffness_factor
    gaps = "; ".join(f"t = {b.wind_interaction_time_s:.3g} s ({n})" for n, b in budgets.items())
    early = all(b.wind_interaction_time_s < 0.15 * b.time_s[-1] for b in budgets.values())
    return Table(
        "pointing_budget",
        f"Pointing error budget of the requirement run (paper maneuver, wind {first.setup.wind.mean_speed_m_s:g} m/s, "
        f"model x{first.setup.model_scale:g}, sensor noise; cascade, series-elastic legs)",
        cols, rows,
        note="Predicted. Five simulations from the same seeds switch the effects on one after the other (servo: "
             "maneuver alone, exact model, ideal sensors, no wind; + model error; + sensor noise and quantisation; "
             f"+ wind); a sixth with leg and bushing stiffness x{F:g} (gains held) separates the structural "
             "deflection, the servo run's error being taken as linear in the compliance (assumed). The five signals "
             "add up to the total exactly; their maxima (over the run and the three rotations) and RMS values (worst "
             f"rotation) do not. Linear: the exact sampled loop frozen at {len(first.setup.nodes)} poses along the "
             "maneuver and "
             "interpolated, driven by the wind model's wrench (mean and gusts split) or by white reading errors of "
             "the sensors' noise and quantisation (quantisation as uniform white noise: assumed). The servo and the "
             "model error enter through the feed-forward, which the linear loop does not contain. The simulated and "
             f"linear wind terms differ most at {gaps}" + (
                 ": early in the move, where the actuators start from rest and their Coulomb friction (left out of "
                 "the linear loop) is in its stiction band (measured once for paper_calibrated: without friction the "
                 "gap falls to 0.3 % of the peak)." if early else ".")
             + " Boresight columns: each line's roll/pitch/yaw signal mapped to the small-angle boresight error "
               "vector along the commanded path (linear, so the lines still add up); the measured total is the "
               "run's own boresight error, which the bound judges. Assumed: as in the tracking table.",
        digits=3)


def _envelope_tables(envelopes, loops, path, bound):
    rows, vrows = [], []
    for (name, ctrl), env in envelopes.items():
        idx = [int(np.argmin(np.abs(env.speeds_m_s - v))) for v in TABLE_SPEEDS]
        ex = env.exceeds_at_m_s
        where = ("exceeded already at 0 m/s (no wind)" if ex is not None and ex <= env.speeds_m_s[0] else
                 f"{ex:.3g} m/s" if ex is not None else
                 f"not in 0-{env.speeds_m_s[-1]:g} m/s (V^2 extrapolation: >= {env.bound_speed_lower_estimate_m_s:.3g}"
                 " m/s)")
        rho, ones = path[(name, ctrl)].stability()
        stable = (f"yes (max abs(z) {rho:.4f}" + (f"; {ones} undriven integrator states at z = 1)" if ones else ")")
                  if rho < 1 else f"no (max abs(z) {rho:.4f})")
        beam = getattr(env, "max_boresight_error_deg", None)
        beam = np.full(env.speeds_m_s.shape, math.nan) if beam is None else beam
        rows.append([name, ctrl, stable, *beam[idx], *env.max_error_deg[idx], env.steady_error_deg[idx[4]],
                     env.gust_rms_deg[idx[4]], where])
        for v in env.validation:
            vrows.append([name, ctrl, v["speed_m_s"], v["simulated_max_deg"], v["predicted_max_deg"],
                          v["difference_percent"], v["simulated_wind_max_deg"], v["linear_wind_max_deg"],
                          v.get("simulated_boresight_max_deg", math.nan),
                          v.get("predicted_boresight_max_deg", math.nan)])
    for name in dict.fromkeys(n for n, _ in envelopes):  # in study order (a set would follow the string hash)
        for law in OTHER_LAWS:
            e = loops.get(name, {}).get(law)
            if e is not None and not e["stable"]:
                rows.append([name, law, f"no (max abs(z) {e['max_abs_z']:.4f})", *[math.nan] * (2 * len(TABLE_SPEEDS)),
                             math.nan, math.nan,
                             "everywhere: the loop is unstable (not simulated)"])
    cols = ["scenario", "controller", "stable", *[f"max boresight at {v:g} m/s (deg)" for v in TABLE_SPEEDS],
            *[f"max at {v:g} m/s (deg)" for v in TABLE_SPEEDS],
            "steady error at 20 m/s, hold (deg)", "gust RMS at 20 m/s, stationary (deg)",
            f"reaches {bound:g} deg at"]
    env_t = Table("operating_envelope", "Operating envelope: maximum pointing error of the paper maneuver against "
                  "the mean wind speed (model x1.2, sensor noise)", cols, rows,
                  note="Boresight: the angle between the commanded and the actual dish axis (what the bound judges; "
                       "'reaches' is read on it); max: the largest roll/pitch/yaw component. "
                       "Predicted by superposition: the simulated run without wind plus the linear loop's response to "
                       "the wind model's wrench at each speed (mean wind scaling with V^2, the same seeded gusts; the "
                       "loop frozen along the maneuver). Steady error: the mean wind's error left while holding the "
                       "final pose (linear, after 4 s). Gust RMS: stationary, from the loop's frequency response and "
                       "the longitudinal Kaimal spectrum at the initial pose. The V^2 extrapolation is a lower "
                       "estimate (max of a sum <= sum of maxima) outside the range computed. Given: the bound.",
                  digits=3)
    val_t = Table("envelope_validation", "Operating envelope: time simulations against the superposition",
                  ["scenario", "controller", "wind (m/s)", "simulated max (deg)", "predicted max (deg)",
                   "difference (%)", "simulated wind term max (deg)", "linear wind term max (deg)",
                   "simulated boresight max (deg)", "predicted boresight max (deg)"], vrows,
                  note="Simulated wind term: the run minus the same run without wind (same seeds).", digits=4)
    return env_t, val_t


def study_control(opt) -> Section:
    """Closed-loop pointing control (paper Sec. 5, Figs. 11-12) on the series-elastic plant (module docstring)."""

    short = bool(opt.short)
    setup = BudgetSetup(maneuver=short_maneuver(), nodes=(0.0, 1.0)) if short else BudgetSetup(nodes=STUDY_NODES)
    payloads = PAYLOADS[:1] if short else PAYLOADS
    margin_names = ("paper_calibrated",) if short else MARGIN_SCENARIOS
    laws = ("cascade",) + (OTHER_LAWS[:1] if short else OTHER_LAWS)
    linear: dict[str, Any] = {f"loop:{n}:{law}": functools.partial(loop_entry, n, law) for n in margin_names
                              for law in laws}
    for name in payloads:
        for pose_set in ("maneuver",) if short else ("maneuver", "workspace"):
            linear[f"poses:{name}:{pose_set}"] = functools.partial(pose_entry, name, pose_set)
        for label, ctrl in (("cascade", None), ("cascade without integral action", _p_only()))[:1 if short else 2]:
            linear[f"path:{name}:{label}"] = functools.partial(
                build_path_loop, load_scenario(name), setup.maneuver, ctrl, sensors=setup.sensors,
                model_scale=setup.model_scale, nodes=setup.nodes)
    # Simulations first (the longest tasks), then the linear analyses, on opt.workers processes.
    done = run_batch(_run_specs(short, setup), opt.workers, linear).results()
    runs = {k: v for k, v in done.items() if not k.startswith(("loop:", "path:", "poses:"))}
    pose_sets = {tuple(k.split(":")[1:]): v for k, v in done.items() if k.startswith("poses:")}
    entries = {tuple(k.split(":")[1:]): v for k, v in done.items() if k.startswith("loop:")}
    path = {tuple(k.split(":")[1:]): v for k, v in done.items() if k.startswith("path:")}
    loop_rows = [e["row"] for e in entries.values()]
    loops: dict = {}
    for (n, law), e in entries.items():
        loops.setdefault(n, {})[law] = e["entry"]

    loads = {n: load_text(load_scenario(n)) for n in {*margin_names, *payloads, "paper_k1"}}
    named = lambda n: f"{n} ({loads[n]})"  # noqa: E731 - every legend entry and title states the load
    bodes = {named(n): e["bode"] for (n, law), e in entries.items() if law == "cascade" and "bode" in e}
    marks = {named(n): e["marks"] for (n, law), e in entries.items() if law == "cascade" and "marks" in e}
    dists = {named(n): e["disturbance"] for (n, law), e in entries.items() if law == "cascade" and "disturbance" in e}
    budgets, envelopes = {}, {}
    for name in payloads:
        s = load_scenario(name)
        chain = {k: runs[f"{name}:{k}"] for k in BUDGET_RUNS}
        budgets[name] = pointing_budget(s, setup, runs=chain, path_loop=path[(name, "cascade")])
        for label, no_wind, total in (("cascade", f"{name}:no_wind", f"{name}:total"),
                                      ("cascade without integral action", f"{name}:p_only_no_wind",
                                       f"{name}:p_only_total")):
            if (name, label) not in path:
                continue
            env = wind_envelope(path[(name, label)], runs[no_wind], setup.wind, bound_deg=BOUND, controller=label,
                                scenario_name=name)
            if total in runs:
                validate(env, path[(name, label)], runs[no_wind], {setup.wind.mean_speed_m_s: runs[total]},
                         setup.wind)
            envelopes[(name, label)] = env

    tracking = _tracking_table(_tracking_rows(runs, budgets, loops, BOUND, setup))
    env_t, val_t = _envelope_tables(envelopes, loops, path, BOUND)
    tables = [tracking, _margins_table(loop_rows), _pose_table(_pose_rows(pose_sets)), _budget_table(budgets, BOUND),
              env_t, val_t]
    heads = [runs[f"{n}:total"] for n in payloads] + [runs[k] for k in runs if k.startswith("paper_k1:first")]
    titles = [f"{named(n)}: cascade, series-elastic legs" for n in payloads] + [
        f"{named('paper_k1')}: ideal legs, exact state, Fig. 11 law"]
    figs = {"fig12_tracking_error": plots.plot_pointing_errors(heads, titles, BOUND),
            "control_loop_bode": plots.plot_loop_bode(
                bodes, marks, "Leg loop L broken at the drive command (worst leg), cascade controller; dots: "
                              "crossovers; the load of each mount in the legend"),
            "control_disturbance_response": plots.plot_disturbance_response(
                dists, "Wind disturbance response at the initial position (closed loop, cascade); the load of each "
                       "mount in the legend"),
            "pointing_budget": plots.plot_pointing_budget(
                list(budgets.values()), BOUND, [f"{named(n)}: pointing error budget" for n in budgets]),
            "operating_envelope": plots.plot_envelope(
                list(envelopes.values()), BOUND, [f"{named(n)}, {c}" for (n, c) in envelopes],
                "Operating envelope (lines: linear superposition; dots: time simulations); the load of each mount "
                "in the legend")}
    text = _text(runs, budgets, envelopes, loops, BOUND, setup)
    summary = {"max_tracking_error_deg": {f"{r[0]}: {r[2]}": r[7] for r in tracking.rows if np.isfinite(r[7])},
               "max_boresight_error_deg": {f"{r[0]}: {r[2]}": r[8] for r in tracking.rows if np.isfinite(r[8])},
               "budget": {n: b.summary() for n, b in budgets.items()},
               "envelope": {f"{n}: {c}": e.summary() for (n, c), e in envelopes.items()},
               "loop": loops, "pose_margins": {f"{n}: {p}": {k: v for k, v in r.items() if k != "poses"}
                                                for (n, p), r in pose_sets.items()},
               "simulation_wall_time_s": {k: r.wall_time_s for k, r in runs.items()}}
    return Section("Closed-loop pointing control (paper Sec. 5, Figs. 11-12)", text, tables, figs, summary)


def _text(runs, budgets, envelopes, loops, bound, setup) -> str:
    w = setup.wind.mean_speed_m_s
    man = getattr(setup.maneuver, "name", setup.maneuver)
    parts = [f"**Headline** (predicted): the cascade controller (motor servos, the paper's Fig. 11 inverse dynamics "
             f"as feed-forward, task-space integral action, integral force feedback) on the series-elastic legs, "
             f"reading only its sensors, flies the {man} maneuver (assumed) in a {w:g} m/s wind (assumed model) with "
             f"the controller's platform/payload model {100 * (setup.model_scale - 1):.0f} % heavy and sensor noise "
             f"with a maximum boresight error (the angle between the commanded and the actual dish axis) of "]
    parts.append(", ".join(f"{b.measured_boresight_max_deg:.2g} deg ({n}; largest roll/pitch/yaw component "
                           f"{b.measured_max_deg:.2g} deg)" for n, b in budgets.items()))
    parts.append(f", against the paper's +-{bound:g} deg (given). ")
    for n, b in budgets.items():
        big = sorted(b.chain, key=lambda c: -c.max_deg)[:2]
        wind = b.contribution("wind")
        parts.append(f"{n}: the largest budget lines are {big[0].label.split(' (')[0]} ({big[0].max_deg:.2g} deg) "
                     f"and {big[1].label.split(' (')[0]} ({big[1].max_deg:.2g} deg); the wind term is "
                     f"{wind.max_deg:.2g} deg simulated, {wind.linear_max_deg:.2g} deg by the linear loop. ")
    bad = [(n, law, e["unstable_pole"]) for n in loops for law, e in loops[n].items() if not e["stable"]]
    if bad:
        parts.append("Acting through the series-elastic legs, " + "; ".join(
            f"{law} on {n} is unstable (pole {p['frequency_hz']:.3g} Hz, |z| = {p['magnitude_z']:.4f})"
            for n, law, p in bad) + " (the linear loop; not simulated). ")
    light = loops.get("paper_k1", {}).get("inverse_dynamics")
    if light is not None and light["stable"]:
        parts.append(f"On the light paper_k1 platform the paper's law is stable, with a phase margin of "
                     f"{light['phase_margin_deg']:.3g} deg (the requirement asks 40) and its lightest pole damped "
                     f"{light['lightest_pole']['damping_ratio']:.2g}. ")
    first = [(k.split(":")[0], r) for k, r in runs.items() if k.endswith(":first_round")]
    if first:
        parts.append("The idealised plant (ideal force legs, exact state) with the paper's law in the same "
                     "conditions: " + ", ".join(f"{r.summary['max_tracking_error_deg']:.2g} deg ({n})"
                                                 for n, r in first) + " (a proportional offset). ")
    for (n, c), env in envelopes.items():
        ex = env.exceeds_at_m_s
        v0, v1 = env.speeds_m_s[0], env.speeds_m_s[-1]
        e_v = env.max_boresight_error_deg if env.max_boresight_error_deg is not None else env.max_error_deg
        parts.append(f"Envelope, {n}, {c}: boresight {e_v[0]:.3g} deg at {v0:g} m/s, {e_v[-1]:.3g} "
                     f"deg at {v1:g} m/s; " + (
                         "above the bound already without wind. " if ex is not None and ex <= v0 else
                         f"the bound is reached at {ex:.3g} m/s. " if ex is not None else
                                              f"below the bound throughout (the V^2 extrapolation of the wind term "
                                              f"reaches it at no less than "
                                              f"{env.bound_speed_lower_estimate_m_s:.3g} m/s). "))
    return "".join(parts)
