"""The report's sizing section: the legs against their limits for the readings of the paper's "10 t" load case.

The paper gives its heavy load case as "10 t" and nothing else. Three readings (:mod:`antenna_drake.sizing`):

* ``paper_10t``: the shipped scenario, 10 t as the *whole payload* (a rigid block, centre of mass 0.5 m above
  the platform centre, assumed), on the paper mechanism; the reading this report sizes by default;
* ``paper_calibrated`` with 10 t *added* to its fitted modal payload (``size --added-load-kg 10000``);
* ``paper_calibrated`` with its payload mass *replaced* by 10 t (``size --load-kg 10000``).

Each is sized in closed form along the shipped slews (``paper``, ``roll20``, ``pitch20``).
"""

from __future__ import annotations

import math

from antenna_drake import sizing
from antenna_drake.config.scenario import load_scenario
from antenna_drake.plots.sizing import plot_sizing
from antenna_drake.report import Section, Table

#: (label, scenario, added_load_kg, load_kg) of the readings, the report's own first.
READINGS = (("10 t as the whole payload (paper_10t)", "paper_10t", None, None),
            ("10 t added to the calibrated payload", "paper_calibrated", 10000.0, None),
            ("calibrated payload replaced by 10 t", "paper_calibrated", None, 10000.0))
MANEUVERS = ("paper", "roll20", "pitch20")


def sizing_rows(results) -> list[list]:
    """One row per sizing: the worst leg's figures and the smallest margins."""
    rows = []
    for label, maneuver, r in results:
        d = r.to_dict()
        legs = d["legs"]
        rows.append([label, maneuver, d["payload_mass_kg"], d["load_semantics"], d["peak_force_n"],
                     min(x["min_force_n"] for x in legs), ", ".join(str(i) for i in d["tension_legs"]) or "none",
                     d["peak_speed_m_s"], min(x["stroke_min_m"] for x in legs), max(x["stroke_max_m"] for x in legs),
                     d["peak_power_w"], max(x["motor_peak_torque_n_m"] for x in legs),
                     max(x["motor_peak_speed_rpm"] for x in legs), d["min_force_margin"], d["min_speed_margin"],
                     d["min_stroke_margin"], d["ok"], d["samples_beyond_limits"]])
    return rows


def study_sizing(opt) -> Section:
    """Actuator sizing (closed form) for the readings of the paper's 10 t (module docstring)."""

    samples = 401 if opt.short else 2001
    results = []
    for label, name, added, replaced in READINGS:
        s, load = sizing.apply_load(load_scenario(name), added, replaced)
        for m in MANEUVERS[:1] if opt.short else MANEUVERS:
            results.append((label, m, sizing.size_maneuver(s, m, samples=samples, load=load)))
    head = results[0][2]
    lim = head.limits
    act = load_scenario(READINGS[0][1]).actuator
    cols = ["load reading", "maneuver", "payload (kg)", "load definition", "peak force (N)", "min force (N)",
            "legs in tension", "peak speed (m/s)", "shortest leg (m)", "longest leg (m)", "peak power (W)",
            "motor peak torque (N m)", "motor peak speed (rpm)", "force margin", "speed margin", "stroke margin",
            "ok", "samples beyond a limit"]
    table = Table("actuator_sizing", "Actuator sizing against the limits (closed form, worst leg and smallest "
                                     "margins per case)", cols, sizing_rows(results),
                  note=f"Predicted (closed-form rigid-body model along the commanded slew; no controller, compliance "
                       f"or wind: antenna-drake size --closed-loop adds them). Margins are limit over used (force "
                       f"{lim.force_limit_n:g} N, nut speed {lim.speed_limit_m_s:g} m/s, leg length "
                       f"{lim.length_min_m:g}-{lim.length_max_m:g} m: assumed actuator); motor figures through the "
                       f"assumed screw ({1e3 * act.screw_lead_m:g} mm lead, gear ratio {act.gear_ratio:g}). Assumed: the load geometry of each reading (module "
                       f"antenna_drake.paper.sizing_study) and the minimum-jerk slews.", digits=4)
    legs = Table("actuator_sizing_legs", f"Per-leg sizing: {READINGS[0][0]}, {MANEUVERS[0]} maneuver",
                 list(sizing.LEG_KEYS), [[row[k] for k in sizing.LEG_KEYS] for row in head.legs()],
                 note="Predicted (closed form). tension: the leg pulls at some time. Margins: limit over used.",
                 digits=4)
    worst = min(results, key=lambda x: x[2].to_dict()["min_force_margin"])
    wd = worst[2].to_dict()
    text = (f"Which reading of the paper's 10 t this report sizes: {sizing.ten_tonne_reading(head.load)}. "
            f"The other two readings are sized beside it. Along the {MANEUVERS[0]} maneuver its worst leg needs "
            f"{head.to_dict()['peak_force_n']:.4g} N (force margin {head.to_dict()['min_force_margin']:.3g}); the "
            f"smallest force margin of all cases is {wd['min_force_margin']:.3g} ({worst[0]}, {worst[1]}). "
            + ("Every case stays inside the limits. " if all(r.to_dict()["ok"] for _, _, r in results) else
               "Some cases go beyond a limit (ok = False). ")
            + "antenna-drake size reproduces each row (--scenario, --maneuver, --added-load-kg / --load-kg).")
    keys = ("peak_force_n", "min_force_margin", "min_speed_margin", "min_stroke_margin", "ok", "load_semantics",
            "payload_mass_kg")
    cases: dict[str, dict] = {}
    for label, m, r in results:
        d = r.to_dict()
        cases[f"{label}: {m}"] = {k: None if isinstance(d[k], float) and not math.isfinite(d[k]) else d[k]
                                  for k in keys}
    summary = {"ten_tonne_reading": sizing.ten_tonne_reading(head.load), "cases": cases}
    return Section("Actuator sizing against the limits", text, [table, legs],
                   {"actuator_sizing": plot_sizing(head)}, summary)


__all__ = ["MANEUVERS", "READINGS", "sizing_rows", "study_sizing"]
