"""The paper's unstated assumptions as hypotheses, each tested against paper data it does not use.

The paper gives Table 2 (maximum actuator force per leg, roll and pitch of
20 deg, "no load" and "10 t load") without the swing profile, the load
geometry, the mass of its "no load" case or its leg numbering. Each
hypothesis below states what it predicts, which paper data it uses, and its
residual against data it does not use. Residuals are relative RMS
differences, ``sqrt(mean(((ours - paper) / paper)^2))``; "sorted" compares the
six legs' maxima of each motion in ascending order, which needs no leg
numbering.

H0  The first reading: "no load" is the Table 1 masses alone, the 10 t
    replace it with their centre of mass 0.5 m above C, sinusoidal +-20 deg
    swings. Uses no paper data.
H1  The "no load" case carries the modal payload of Table 3 (fitted to Table
    3, initial position, K1 only). Uses Table 3; tested on Table 2's no-load rows.
H2  The 10 t are *added* to that payload with their centre of mass near the
    platform centre C (height 0 to 0.2 m). Predicts that the 10 t raise the
    legs whose maximum is their initial force by the static share of 10 t,
    ``m g / (6 cos beta)``, uniformly. Uses no paper data; tested on the 10 t
    rows (and the increments 10 t minus no load).
H3  The swing is a one-way move from the initial position to 20 deg (slow),
    not a +-20 deg swing. Uses the *pattern* of Table 2: legs 4 and 5 have the
    same maximum in roll and in pitch (3168.7 / 3168.4 N and 5771.6 / 5772.5
    N), which a one-way move from a common start gives (a leg whose force falls
    keeps its start value) and a +-20 deg swing does not (every maximum sits at
    an extreme). Tested on the magnitudes of both load rows.
H4  The paper numbers its legs around the circle like ours, from another
    start and possibly the other way: one of the 12 circular numberings, with
    each motion's sense (+-20 deg) open. Chosen by the no-load rows, tested on
    the 10 t rows.

:func:`evaluate_hypotheses` computes all of them (closed-form forces,
about a second); the report prints :func:`hypotheses_table`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antenna_drake import motion
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.scenario import load_scenario
from antenna_drake.kinematics import NUM_LEGS
from antenna_drake.paper import values as pv
from antenna_drake.paper.forces import load_case_scenario
from antenna_drake.report import Table

#: Heights of the added load's centre of mass above C tested for H2, m.
H2_HEIGHTS_M = (0.0, 0.1, 0.2, 0.5)
#: H2's range of the height (the shipped Table 2 study's distribution), m.
H2_HEIGHT_RANGE_M = (0.0, 0.2)


def relative_rms(ours, paper) -> float:
    """sqrt(mean(((ours - paper) / paper)^2)) over all entries."""
    o, p = np.asarray(ours, float), np.asarray(paper, float)
    return float(np.sqrt(np.mean(((o - p) / p) ** 2)))


def sorted_rms(ours, paper) -> float:
    """:func:`relative_rms` of each row's values in ascending order (independent of the leg numbering)."""
    return relative_rms(np.sort(ours, axis=-1), np.sort(paper, axis=-1))


def circular_numberings() -> list[tuple[int, ...]]:
    """The 12 numberings of six legs around a circle: ``ours[k] = (s k + o) mod 6`` for paper leg k (0-based)."""
    return [tuple((s * k + o) % NUM_LEGS for k in range(NUM_LEGS)) for s in (1, -1) for o in range(NUM_LEGS)]


def paper_rows(load_kg: float) -> np.ndarray:
    """Table 2's (roll, pitch) rows of one load case (2, 6), N, the paper's leg numbering."""
    return np.array([pv.TABLE2_MAX_FORCE_N[("roll", load_kg)], pv.TABLE2_MAX_FORCE_N[("pitch", load_kg)]])


def swing_maxima(scenario, shape: str, signs=(1.0, 1.0), load_kg: float = 0.0, semantics: str = "add",
                 com_height_m: float | None = None, period_s: float = 8.0, num_samples: int = 201) -> np.ndarray:
    """Our maximum |force| per leg (2, 6) for roll and pitch of 20 deg in the senses ``signs``, our numbering, N."""

    sc, _ = load_case_scenario(scenario, load_kg, semantics, com_height_m)
    model = ClosedFormModel(sc)
    out = []
    for (name, k), sign in zip(motion.AXES.items(), signs):
        prof = motion.SwingProfile(name, pv.TABLE2_SWING_AMPLITUDE_DEG, period_s, shape)
        t = np.linspace(0.0, prof.duration_s, num_samples)
        X, V, A = prof.trajectory(sc.home_pose, t)
        if sign < 0:  # the same motion in the other sense
            X = X.copy()
            X[:, 3 + k] = 2 * sc.home_pose[3 + k] - X[:, 3 + k]
            V, A = -V, -A
        out.append(np.abs(model.actuator_forces(X, V, A)).max(axis=0))
    return np.array(out)


@dataclasses.dataclass
class Numbering:
    """A candidate leg numbering: ``ours[k]`` is our leg (0-based) for the paper's leg k, and the motions' senses."""

    ours: tuple[int, ...]
    signs: tuple[float, float]
    no_load_rms: float
    ten_t_rms: float

    def describe(self) -> str:
        return (f"paper legs 1-6 = our legs {[i + 1 for i in self.ours]}, roll {'+' if self.signs[0] > 0 else '-'}20, "
                f"pitch {'+' if self.signs[1] > 0 else '-'}20 deg")


def rank_numberings(no_load: dict, ten_t: dict, paper_no_load=None, paper_ten_t=None) -> list[Numbering]:
    """Every numbering and sense, ranked by the no-load rows; ``no_load``/``ten_t`` map signs to our (2, 6) maxima.

    ``paper_no_load``, ``paper_ten_t``: the (2, 6) rows compared with (default Table 2's).
    """
    P0 = paper_rows(0.0) if paper_no_load is None else np.asarray(paper_no_load, float)
    P10 = paper_rows(pv.TABLE2_LOAD_KG) if paper_ten_t is None else np.asarray(paper_ten_t, float)
    cands = []
    for signs, O0 in no_load.items():
        for p in circular_numberings():
            idx = list(p)
            cands.append(Numbering(p, signs, relative_rms(O0[:, idx], P0), relative_rms(ten_t[signs][:, idx], P10)))
    cands.sort(key=lambda c: (round(c.no_load_rms, 12), round(c.ten_t_rms, 12)))
    return cands


@dataclasses.dataclass
class Hypothesis:
    key: str
    statement: str
    predicts: str
    uses: str
    tested_on: str
    residual_used: float | None  # against the data it uses (None: uses none)
    residual_unused: float  # against data it does not use
    verdict: str
    detail: dict = dataclasses.field(default_factory=dict)


def evaluate_hypotheses(num_samples: int = 201) -> dict:
    """All hypotheses with their residuals, and the chosen numbering (see the module docstring)."""
    k1, cal = load_scenario("paper_k1"), load_scenario("paper_calibrated")
    L = pv.TABLE2_LOAD_KG
    P0, P10 = paper_rows(0.0), paper_rows(L)
    h_mid = 0.5 * sum(H2_HEIGHT_RANGE_M)

    def maxima(sc, shape, load, sem, h, signs=(1.0, 1.0)):
        return swing_maxima(sc, shape, signs, load, sem, h, num_samples=num_samples)

    h0 = (maxima(k1, "sine", 0.0, "replace", None), maxima(k1, "sine", L, "replace", None))
    h1_sine = (maxima(cal, "sine", 0.0, "add", h_mid), maxima(cal, "sine", L, "add", h_mid))
    h1_ramp = (maxima(cal, "ramp", 0.0, "add", h_mid), maxima(cal, "ramp", L, "add", h_mid))
    heights = {h: maxima(cal, "ramp", L, "add", h) for h in H2_HEIGHTS_M}
    replaced = maxima(k1, "ramp", L, "replace", None)  # H0's 10 t case, one-way
    out: list[Hypothesis] = []
    out.append(Hypothesis(
        "H0", "no load = Table 1 masses; the 10 t replace them, centre of mass 0.5 m above C; +-20 deg sine swings",
        f"no-load maxima {h0[0].min() / 1e3:.2f}-{h0[0].max() / 1e3:.2f} kN", "none", "Table 2, both rows", None,
        relative_rms(np.r_[np.sort(h0[0], 1), np.sort(h0[1], 1)], np.r_[np.sort(P0, 1), np.sort(P10, 1)]),
        f"rejected: the no-load forces are {np.mean(P0) / np.mean(h0[0]):.0f} times too small on average",
        {"no_load_sorted_rms": sorted_rms(h0[0], P0), "ten_t_sorted_rms": sorted_rms(h0[1], P10),
         "no_load_level_ratio": float(np.mean(P0) / np.mean(h0[0]))}))
    # H1: the initial force of every leg is the payload's weight share; the paper's legs 4 and 5 keep theirs.

    static = ClosedFormModel(cal).actuator_forces(cal.home_pose, np.zeros(6), np.zeros(6))
    start_paper = float(np.mean(P0[:, 3:5]))
    out.append(Hypothesis(
        "H1", "the no-load case carries Table 3's modal payload (paper_calibrated, 2.25 t)",
        f"initial force {np.mean(static):.0f} N per leg; no-load maxima {h1_ramp[0].min():.0f}-"
        f"{h1_ramp[0].max():.0f} N (one-way, H3)",
        "Table 3, initial position, K1 (the fit)", "Table 2, no-load rows", None,
        sorted_rms(h1_ramp[0], P0),
        f"{_verdict(sorted_rms(h1_ramp[0], P0), sorted_rms(h0[0], P0), 'H0 (Table 1 masses)')}: the level matches "
        f"(paper's legs 4-5 start at {start_paper:.0f} N on average, ours "
        f"{np.mean(static):.0f} N); the paper's start forces differ between legs "
        f"({np.mean(P0[:, 3]) / 1e3:.1f} vs {np.mean(P0[:, 4]) / 1e3:.1f} kN), ours do not "
        "(a symmetric layout with a centred payload), which leaves a per-leg scatter",
        {"initial_force_n": float(np.mean(static)), "paper_start_force_legs_4_5_n": start_paper,
         "no_load_sorted_rms_sine": sorted_rms(h1_sine[0], P0), "no_load_sorted_rms_ramp": sorted_rms(h1_ramp[0], P0)}))
    inc_paper = (P10 - P0)[:, 3:5].ravel()
    share = float(np.mean(ClosedFormModel(_added(cal, L, 0.0)).actuator_forces(cal.home_pose, np.zeros(6),
                                                                               np.zeros(6)) - static))
    out.append(Hypothesis(
        "H2", "the 10 t are added to that payload, centre of mass near C (0-0.2 m above it)",
        f"legs whose maximum is their start force rise by m g / (6 cos beta) = {share:.0f} N",
        "none", "Table 2: increments of legs 4-5 (10 t minus no load); the 10 t rows", None,
        sorted_rms(heights[h_mid], P10),
        f"{_verdict(sorted_rms(heights[h_mid], P10), sorted_rms(replaced, P10), 'replacing the payload (H0)')}: "
        f"the paper's increments of legs 4-5 are {', '.join(f'{x:.0f}' for x in inc_paper)} N "
        f"(ours {share:.0f} N, {100 * (np.mean(inc_paper) / share - 1):+.1f} % on average); the 10 t rows prefer a "
        "low centre of mass (residual by height: table below)",
        {"increment_n": share, "paper_increments_legs_4_5_n": inc_paper.tolist(),
         "ten_t_sorted_rms_by_height_m": {f"{h:g}": sorted_rms(v, P10) for h, v in heights.items()},
         "ten_t_sorted_rms_replace": sorted_rms(replaced, P10)}))
    out.append(Hypothesis(
        "H3", "each motion is a one-way move from the initial position to 20 deg (slow), not a +-20 deg swing",
        "some legs' maxima equal their start force in both motions",
        "Table 2's pattern (legs 4 and 5: equal maxima in roll and pitch)", "Table 2 magnitudes, both rows",
        None, relative_rms(np.r_[np.sort(h1_ramp[0], 1), np.sort(h1_ramp[1], 1)], np.r_[np.sort(P0, 1),
                                                                                        np.sort(P10, 1)]),
        _verdict(relative_rms(np.r_[np.sort(h1_ramp[0], 1), np.sort(h1_ramp[1], 1)], np.r_[np.sort(P0, 1),
                                                                                         np.sort(P10, 1)]),
                 relative_rms(np.r_[np.sort(h1_sine[0], 1), np.sort(h1_sine[1], 1)], np.r_[np.sort(P0, 1),
                                                                                         np.sort(P10, 1)]),
                 "+-20 deg sine swings (same H1, H2)"),
        {"sorted_rms_sine": {"no_load": sorted_rms(h1_sine[0], P0), "ten_t": sorted_rms(h1_sine[1], P10)},
         "sorted_rms_ramp": {"no_load": sorted_rms(h1_ramp[0], P0), "ten_t": sorted_rms(h1_ramp[1], P10)}}))
    signs_all = [(a, b) for a in (1.0, -1.0) for b in (1.0, -1.0)]
    nl = {s: maxima(cal, "ramp", 0.0, "add", h_mid, s) for s in signs_all}
    tt = {s: maxima(cal, "ramp", L, "add", h_mid, s) for s in signs_all}
    ranked = rank_numberings(nl, tt)
    best = ranked[0]
    distinct = sorted({round(c.ten_t_rms, 9) for c in ranked})
    rank = 1 + sum(1 for x in distinct if x < round(best.ten_t_rms, 9))
    out.append(Hypothesis(
        "H4", "the paper numbers the legs around the circle like ours, from another start or the other way",
        best.describe(), "Table 2, no-load rows (choice among 12 numberings x 4 senses)", "Table 2, 10 t rows",
        best.no_load_rms, best.ten_t_rms,
        f"weakly identified: on the 10 t rows the chosen numbering ranks {rank} of {len(distinct)} distinct "
        f"candidates (best {distinct[0]:.3f}, median {float(np.median(distinct)):.3f}); the next distinct "
        f"numbering scores {_next_distinct(ranked).no_load_rms:.3f} on the no-load rows",
        {"ours": list(best.ours), "signs": list(best.signs), "rank_on_10t": rank, "distinct_candidates": len(distinct)}))
    return {"hypotheses": out, "numbering": best, "shipped_height_m": h_mid,
            "maxima": {"no_load": h1_ramp[0], "ten_t": h1_ramp[1]}}


def _verdict(residual: float, alternative: float, name: str) -> str:
    """'supported over NAME (a vs b)' when the hypothesis fits the unused data better than the alternative."""
    word = "supported over" if residual < alternative else "not supported against"
    return f"{word} {name} ({residual:.3f} vs {alternative:.3f})"


def _next_distinct(ranked: list[Numbering]) -> Numbering:
    best = ranked[0]
    return next(c for c in ranked[1:] if abs(c.no_load_rms - best.no_load_rms) > 1e-9)


def _added(scenario, load_kg, h):
    return load_case_scenario(scenario, load_kg, "add", h)[0]


def hypotheses_table(result: dict):
    """The report table of :func:`evaluate_hypotheses`."""
    rows = [[h.key, h.statement, h.predicts, h.uses, h.tested_on,
             "" if h.residual_used is None else round(h.residual_used, 3), round(h.residual_unused, 3), h.verdict]
            for h in result["hypotheses"]]
    return Table("hypotheses", "What the paper's numbers tell us: hypotheses about its unstated assumptions",
                 ["", "hypothesis", "predicts", "paper data used", "tested on (not used)", "residual on data used",
                  "residual on data not used", "verdict"], rows,
                 note="Residual: relative RMS difference sqrt(mean(((ours - paper)/paper)^2)); H0, H1, H2 and H3 "
                      "compare each motion's six maxima sorted (no leg numbering needed), H4 leg by leg. H1-H3 are "
                      f"evaluated together (modal payload, one-way ramps, 10 t block added with its centre of mass "
                      f"{0.5 * sum(H2_HEIGHT_RANGE_M):g} m above C). Closed-form model, assumed geometry.",
                 digits=4)


def height_table(result: dict):
    """H2: the 10 t rows' residual against the added load's centre-of-mass height (an inference, not a fit)."""
    h2 = next(h for h in result["hypotheses"] if h.key == "H2")
    rows = [[float(h), v] for h, v in h2.detail["ten_t_sorted_rms_by_height_m"].items()]
    rows.append(["replaces the payload: block 0.5 m above C (H0)", h2.detail["ten_t_sorted_rms_replace"]])
    return Table("hypotheses_load_height", "H2: residual of the 10 t rows against the added load's height above C",
                 ["centre of mass above C (m)", "10 t rows, sorted relative RMS"], rows,
                 note="Inference from Table 2's 10 t rows (data the shipped study does not fit): the lower the "
                      "load's centre of mass, the closer our maxima come to the paper's. The shipped study does not "
                      f"take the best height; it uses H2's stated range {list(H2_HEIGHT_RANGE_M)} m.", digits=4)
