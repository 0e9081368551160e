"""The report's sections on the paper's unstated assumptions and on predictions with uncertainty.

``study_hypotheses``: "What the paper's numbers tell us": the hypotheses of
:mod:`antenna_drake.paper.hypotheses` with their residuals, and the
identifiability of the calibration (payload) and of the assumed geometry
given Table 3.

``study_uncertainty``: Tables 2, 3, 4 and the reachable workspace with their
95 % bands (:func:`antenna_drake.paper.predictions.predict`): the linearised
band and a modest seeded Monte Carlo (:data:`SAMPLES`), and whether the
paper's value lies inside.

``study_control_uncertainty`` (not in the default run: seconds per
simulation): the closed loop's band.
"""

from __future__ import annotations

import math

import numpy as np

from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.uncertainty import load_uncertainty
from antenna_drake.paper.hypotheses import height_table, hypotheses_table
from antenna_drake.paper.predictions import (
    config_for_study,
    default_uncertainty_path,
    predict,
    scenario_covariance,
    table2_study,
    table4_study,
)
from antenna_drake.plots.uncertainty import plot_bands
from antenna_drake.report import Section, Table
from antenna_drake.uncertainty.inputs import build_input_model

#: Monte Carlo draws per study in the default run and in ``--short`` (tests).
SAMPLES = {"table2": 48, "table34": 24, "workspace": 64, "control": 8}
SHORT_SAMPLES = {"table2": 16, "table34": 6, "workspace": 16, "control": 2}
SEED = 2022


def _samples(opt, key: str) -> int:
    return (SHORT_SAMPLES if opt.short else SAMPLES)[key]


def prediction_table(prediction, name: str, title: str, note: str = "", digits: int = 5) -> Table:
    """One row per entry: nominal, Monte Carlo and linearised bands, the paper's value, inside or not."""
    d = prediction.to_dict()
    rows = []
    for r, e in zip(prediction.results, d["entries"]):
        lin = r.linearized
        mc = r.montecarlo
        top = r.contributions[0].parameter if r.contributions else ""
        rows.append([e["name"], e["unit"], e["status"], r.nominal,
                     *((mc.mean, mc.p2_5, mc.p97_5) if mc else (math.nan,) * 3),
                     *((lin.std, lin.p2_5, lin.p97_5) if lin else (math.nan,) * 3),
                     "" if e["paper"] is None else e["paper"],
                     "" if mc is None or e["paper"] is None else mc.inside(e["paper"], r.entry.paper_rounding),
                     "" if lin is None or e["paper"] is None else lin.inside(e["paper"], r.entry.paper_rounding), top])
    fails = ", ".join(f"{k}: {v}" for k, v in d["failures"].items()) or "none"
    note = note + " Inside: the band widened by half the last digit the paper prints contains its value."
    text = (f"{d['samples']} seeded draws (seed {d['seed']}), {d['num_ok']} evaluated (not evaluated: {fails}); "
            f"engine: {d['engine']}. " + note)
    return Table(name, title, ["entry", "unit", "status", "nominal", "MC mean", "MC 2.5 %", "MC 97.5 %", "lin. std",
                               "lin. 2.5 %", "lin. 97.5 %", "paper", "paper in MC 95 %", "paper in lin. 95 %",
                               "largest contributor"], rows, note=text, digits=digits)


def inside_counts(prediction) -> dict:
    """How many of the entries with a paper value have it inside the Monte Carlo / linearised 95 % band."""
    out = {"with_paper_value": 0, "inside_montecarlo": 0, "inside_linearized": 0}
    for r in prediction.results:
        if r.entry.paper is None:
            continue
        out["with_paper_value"] += 1
        rnd = r.entry.paper_rounding
        out["inside_montecarlo"] += bool(r.montecarlo and r.montecarlo.inside(r.entry.paper, rnd))
        out["inside_linearized"] += bool(r.linearized and r.linearized.inside(r.entry.paper, rnd))
    return out


def identifiability_table(opt) -> Table:
    """The calibrated payload and the assumed geometry: their spread before and after Table 3 (linear-Gaussian)."""

    cfg = config_for_study(load_uncertainty(default_uncertainty_path()), {})
    cov, source = scenario_covariance("paper_calibrated", cfg)
    s = load_scenario("paper_calibrated")
    inputs = build_input_model(s, cfg, {}, cov, source)
    c = inputs.calibration
    if c is None or c.assumed_covariance is None:
        raise RuntimeError(f"paper_calibrated has no calibration covariance ({source})")
    rows = []
    S = np.asarray(cov.sensitivity)
    fit_only = np.sqrt(np.diag(cov.frequency_uncertainty_rel ** 2 * np.linalg.inv(S.T @ S)))
    total = np.sqrt(np.diag(c.log_covariance + c.refit @ c.assumed_covariance @ c.refit.T))
    limit = math.log1p(0.10)
    for k, n in enumerate(c.names):
        prior = "flat" if not np.isfinite(c.prior_log_std[k]) else f"{100 * c.prior_log_std[k]:.3g}"
        rows.append([n, "fitted", "%", float(np.exp(c.log_center[k])), prior, 100 * fit_only[k], 100 * total[k],
                     bool(fit_only[k] < limit), bool(total[k] < limit)])
    post = np.sqrt(np.diag(c.assumed_covariance))
    for j, n in enumerate(inputs.assumed_names):
        q = inputs.quantities[j]
        unit = n.rsplit("_", 1)[-1]
        rows.append([n, "assumed", unit, q.distribution_mean(), f"{q.distribution_std():.3g}", math.nan, post[j], "",
                     bool(post[j] < 0.5 * q.distribution_std())])
    return Table("identifiability", "Identifiability: what Table 3 (initial position, K1) determines",
                 ["parameter", "kind", "std unit", "value", "prior std", "std, fit alone", "std, geometry's range "
                  "included", "identifiable (fit alone)", "determined with the geometry's range"], rows,
                 note="Fitted payload: relative standard deviation (%) of the fitted value for a 0.5 % frequency "
                      "uncertainty, from the fit alone (geometry fixed: the calibration's own report, identifiable "
                      "below 10 %) and with the assumed geometry's ranges propagated through the refit "
                      "(linear-Gaussian, antenna_drake.uncertainty.inputs). Assumed geometry: the stated standard "
                      "deviation (prior) and the one left once the payload is refitted to Table 3 (posterior); "
                      "'determined' when Table 3 at least halves it. A payload identifiable with the geometry fixed "
                      "need not be once the geometry is uncertain; the centre-of-mass height is not identifiable "
                      "either way (its stated prior, uniform 0-0.25 m, carries it).",
                 digits=4)


def study_hypotheses(opt) -> Section:
    """What the paper's numbers tell us: hypotheses about its unstated assumptions, and identifiability."""
    hyp = opt.hypotheses()
    h = {x.key: x for x in hyp["hypotheses"]}
    text = (
        "The paper states neither the load geometry, the mass of its 'no load' case, the swing profile nor the leg "
        "numbering of Table 2. Each hypothesis below predicts Table 2 numbers from data it does not fit, and is tested "
        "on the numbers it did not use. The first reading (H0: the Table 1 masses alone, 10 t replacing them 0.5 m "
        f"above C, +-20 deg swings) misses the no-load rows by a factor of about "
        f"{h['H0'].detail['no_load_level_ratio']:.0f}; the modal payload of Table 3 "
        f"(H1) brings the level within a sorted residual of {h['H1'].residual_unused:.2f}, the 10 t added near C (H2) "
        f"reproduces the near-uniform rise of the legs that keep their start force "
        f"({', '.join(f'{x:.0f}' for x in h['H2'].detail['paper_increments_legs_4_5_n'])} N against our "
        f"{h['H2'].detail['increment_n']:.0f} N), and one-way moves (H3) fit better than +-20 deg swings. The leg "
        "numbering (H4) is only weakly determined. The shipped Table 2 study uses H1-H4 and says so; none of its "
        "numbers is fitted to Table 2, but H3 and H4 were chosen with Table 2's pattern and no-load rows.")
    return Section("What the paper's numbers tell us", text,
                   [hypotheses_table(hyp), height_table(hyp), identifiability_table(opt)], {},
                   {k: {"residual_unused": v.residual_unused, "residual_used": v.residual_used, "verdict": v.verdict}
                    for k, v in h.items()})


def study_uncertainty(opt) -> Section:
    """Tables 2, 3, 4 and the workspace with 95 % bands, and whether the paper's values lie inside."""

    hyp = opt.hypotheses()
    w = opt.workers
    # The workspace costs milliseconds per draw (this process); Table 2 tens of milliseconds and the modal studies
    # tenths of a second (the local workers, except in a short run where spawning them costs more than it saves).
    t2 = predict(table2_study(hyp["numbering"].ours), samples=_samples(opt, "table2"), seed=SEED,
                 workers=1 if opt.short else w)
    stiff = ("K1",) if opt.short else ("K1", "K2")
    t34 = predict(table4_study(include_table3=True, stiffnesses=stiff), samples=_samples(opt, "table34"), seed=SEED,
                  workers=w, method="linearized" if opt.short else "both")
    ws = predict("workspace", samples=_samples(opt, "workspace"), seed=SEED)
    t3_names = [r.entry.name for r in t34.results if r.entry.name.startswith("table3.")]
    t3 = _subset(t34, t3_names)
    t4 = _subset(t34, [r.entry.name for r in t34.results if r.entry.name.startswith("table4.")])
    tables = [
        prediction_table(t2, "table2_bands", "Table 2 with 95 % bands (N), the paper's leg numbering, hypotheses H1-H4",
                         "Inputs: assumed geometry (uniform ranges), the calibrated payload (covariance, refitted to "
                         "the geometry), swing period 4-12 s, the added load's centre of mass 0-0.2 m above C."),
        prediction_table(t3, "table3_bands", "Table 3 with 95 % bands (Hz), calibrated paper scenario",
                         "The initial-position K1 row is the fitted one: its band is the data's own uncertainty."),
        prediction_table(t4, "table4_bands", "Table 4 with 95 % bands (mm, Hz), 500 N at C, zeta = 0.02",
                         "grid_* entries: the paper's 50/decade grid (they jump between grid points: Monte Carlo "
                         "only); peak_* entries: each resonance exactly (no paper value)."),
        prediction_table(ws, "workspace_bands", "Reachable roll and pitch from the initial position (deg), 95 % bands",
                         "The paper requires +-20 deg; the assumed geometry is drawn from its stated ranges."),
    ]
    groups3 = [(f"{pos}, {k}", [(f"f{j}", f"table3.{pos}.{k}.f{j}") for j in range(1, 6)])
               for pos in ("initial", "roll20") for k in stiff]
    from antenna_drake.config.scenario import load_scenario
    from antenna_drake.paper.forces import SHIPPED
    from antenna_drake.paper.values import TABLE2_LOAD_KG

    m0 = float(load_scenario(SHIPPED.scenario).payload.mass_kg)  # the 'no load' case carries the modal payload
    carried = {"no_load": f"no load ({m0 / 1e3:.4g} t on the platform)",
               "10t": f"{TABLE2_LOAD_KG / 1e3:g} t ({(m0 + TABLE2_LOAD_KG) / 1e3:.4g} t on the platform)"}
    groups2 = [(f"{m}, {carried[ld]}", [(f"{i}", f"table2.{m}.{ld}.leg{i}") for i in range(1, 7)] +
                [("max", f"table2.{m}.{ld}.max")]) for m in ("roll", "pitch") for ld in ("no_load", "10t")]
    figs = {"table3_bands": plot_bands(t3, groups3, relative=True, ylabel="ours vs paper (%)",
                                       title="Table 3: natural frequencies, 95 % band and nominal, relative to the "
                                             f"paper's value; {carried['no_load'].removeprefix('no load (')[:-1]}"),
            "table2_bands": plot_bands(t2, groups2, unit_scale=1e-3, ylabel="max |force| (kN)",
                                       title="Table 2: maximum actuator force per leg (paper numbering), 95 % band, "
                                             "hypotheses H1-H4")}
    counts = {n: inside_counts(p) for n, p in (("table2", t2), ("table3", t3), ("table4", t4))}
    text = ("(Short run: Monte Carlo of Tables 3-4 and the K2 cases left out.) " if opt.short else "") + (
            "Every assumed quantity has a stated range (antenna_drake/scenarios/uncertainty/paper_uncertainty.yaml) "
            "and the fitted payload its covariance (scenarios/uncertainty/paper_calibrated.covariance.yaml, 0.5 % "
            "frequency uncertainty), refitted to each geometry (linear-Gaussian, and one Gauss-Newton step on Table 3 per Monte Carlo draw; the geometry that "
            "the payload cannot absorb is constrained by Table 3 too, and draws whose refitted payload no rigid body "
            "has are not used). "
            "Linearised bands: central differences, one input at a time; Monte Carlo: seeded draws on the sweep "
            f"engine ({w} local workers). Paper values inside the Monte Carlo 95 % band: " +
            "; ".join(f"{n} {c['inside_montecarlo']} of {c['with_paper_value']}" for n, c in counts.items()) +
            " (linearised: " + "; ".join(f"{n} {c['inside_linearized']}" for n, c in counts.items()) + "). "
            "The closed-loop band is not in the default run (seconds per simulation): `antenna-drake predict --study "
            "control` or `antenna-drake reproduce --only control_uncertainty`.")
    summary = {"inside_95": counts, "samples": {"table2": t2.samples, "table34": t34.samples, "workspace": ws.samples},
               "failures": {"table2": t2.failures, "table34": t34.failures, "workspace": ws.failures},
               "ranking": {"table2": t2.ranking()[:5], "table3": t3.ranking()[:5], "workspace": ws.ranking()[:5]}}
    return Section("Predictions with uncertainty (Tables 2-4, workspace)", text, tables, figs, summary)


def _subset(prediction, names):
    import dataclasses

    keep = set(names)
    return dataclasses.replace(prediction, results=[r for r in prediction.results if r.entry.name in keep])


def study_control_uncertainty(opt) -> Section:
    """The closed loop's band: the paper maneuver on drawn plants, the controller's model the nominal scenario."""
    p = predict("control", samples=_samples(opt, "control"), seed=SEED, workers=opt.workers, method="montecarlo")
    t = prediction_table(p, "control_bands", "Closed-loop tracking of the paper maneuver, 95 % band",
                         "Plant drawn from the uncertainty of paper_calibrated; the controller's model is the nominal "
                         "scenario. The paper's bound is +-0.05 deg.", digits=4)
    return Section("Closed loop with uncertainty", "", [t], {}, {"entries": p.to_dict()["entries"]})
