"""Passes of a satellite over a site: acquisition (AOS), closest approach (TCA, highest elevation), loss (LOS).

The elevation is sampled on a coarse grid (:data:`SEARCH_STEP_S`, fine enough for every orbit above about
200 km: a pass lasts minutes), the horizon crossings are refined by Brent's method and the culmination by a
bounded scalar maximisation of the elevation, each on SGP4 directly (to :data:`TIME_TOLERANCE_S`).
A pass cut by the start or the end of the window starts or ends there (``aos_clipped`` / ``los_clipped``).
"""

from __future__ import annotations

import dataclasses
import datetime as dt

import numpy as np

from antenna_drake.orbits.topocentric import Site, look_angles

#: Grid of the pass search, s.
SEARCH_STEP_S = 20.0
#: Tolerance of the refined AOS, TCA and LOS, s.
TIME_TOLERANCE_S = 1e-3
#: How far ``next pass`` mode looks ahead, s.
NEXT_PASS_SEARCH_S = 2 * 86400.0


@dataclasses.dataclass(frozen=True)
class Pass:
    """One pass, times in s after the window's start ``t0_utc``."""

    t0_utc: dt.datetime
    aos_s: float
    tca_s: float
    los_s: float
    max_elevation_deg: float
    aos_clipped: bool = False
    los_clipped: bool = False

    @property
    def duration_s(self) -> float:
        return self.los_s - self.aos_s


def _elevation(tle, site: Site, t0_utc, t):
    return look_angles(tle, site, t0_utc, np.atleast_1d(t)).elevation_deg


def find_passes(tle, site: Site, t0_utc: dt.datetime, duration_s: float, min_elevation_deg: float = 0.0,
                step_s: float = SEARCH_STEP_S) -> list[Pass]:
    """Every pass above ``min_elevation_deg`` in ``[t0_utc, t0_utc + duration_s]``, in time order."""
    from scipy.optimize import brentq, minimize_scalar

    n = max(int(np.ceil(duration_s / step_s)), 1)
    t = np.linspace(0.0, duration_s, n + 1)
    el = _elevation(tle, site, t0_utc, t) - min_elevation_deg
    up = el > 0.0

    def f(x):
        return float(_elevation(tle, site, t0_utc, x)[0] - min_elevation_deg)

    def cross(a, b):
        return float(brentq(f, a, b, xtol=TIME_TOLERANCE_S))

    edges = np.flatnonzero(np.diff(up.astype(int)))
    starts: list[int] = [0] if up[0] else []
    ends: list[int] = []
    for k in edges:
        (starts if not up[k] else ends).append(k)
    if up[-1]:
        ends.append(len(t) - 1)
    out = []
    for i0, i1 in zip(starts, ends):
        aos = 0.0 if (i0 == 0 and up[0]) else cross(t[i0], t[i0 + 1])
        los = duration_s if (i1 == len(t) - 1 and up[-1]) else cross(t[i1], t[i1 + 1])
        seg = slice(i0, i1 + 2)
        k = i0 + int(np.argmax(el[seg]))
        lo, hi = max(t[max(k - 1, 0)], aos), min(t[min(k + 1, len(t) - 1)], los)
        r = minimize_scalar(lambda x: -f(x), bounds=(lo, hi), method="bounded",
                            options={"xatol": TIME_TOLERANCE_S})
        tca = float(r.x)
        emax = -float(r.fun) + min_elevation_deg
        for cand in (aos, los):  # a clipped pass may culminate at its edge
            e = f(cand) + min_elevation_deg
            if e > emax:
                tca, emax = cand, e
        out.append(Pass(t0_utc, aos, tca, los, emax, aos_clipped=aos == 0.0 and up[0],
                        los_clipped=los == duration_s and up[-1]))
    return out


def next_pass(tle, site: Site, t0_utc: dt.datetime, min_elevation_deg: float = 0.0,
              search_s: float = NEXT_PASS_SEARCH_S) -> Pass | None:
    """The first pass that ends after ``t0_utc`` (a pass in progress counts, from ``t0_utc``).

    None when none begins within ``search_s``; a satellite that stays above the horizon over the whole
    search (a geostationary one) gives a pass clipped at both ends.
    """
    passes = find_passes(tle, site, t0_utc, search_s, min_elevation_deg)
    return passes[0] if passes else None
