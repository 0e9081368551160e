"""Limit cycles of a hold: a sustained periodic pointing oscillation (friction hunting), its amplitude and frequency.

:func:`detect_limit_cycle` looks at the roll and pitch errors (true pose) over
the settled part of a run: the second half of the time after the move ends
(at least :data:`MIN_WINDOW_S`). For the component with the larger spread,
mean removed:

* ``frequency_hz``: the peak of its spectrum (Hann window, parabolic
  interpolation between bins), above ``1 / window`` (a drift is no cycle);
* ``amplitude_deg``: ``sqrt(2)`` times its standard deviation (a sinusoid's
  amplitude);
* ``periodicity``: the smallest of its normalised autocorrelations at one,
  two and three periods (those within half the window): about 1 for a
  sustained cycle at every lag, about 0 for noise, and ``exp(-2 pi zeta k)``
  at k periods for a lightly damped mode of damping ratio zeta rung by noise,
  which is a resonance, not a cycle;
* ``sustained``: the standard deviation of the window's second half over its
  first half (about 1 for a cycle, well below 1 for a decaying transient).

A limit cycle is ``detected`` when the periodicity is at least
:data:`MIN_PERIODICITY`, the oscillation is sustained (ratio at least
:data:`MIN_SUSTAINED`) and the amplitude is above ``min_amplitude_deg``.
"""

from __future__ import annotations

import math

import numpy as np

#: Shortest settled window analysed, s.
MIN_WINDOW_S = 0.4
#: Autocorrelation at one period needed to call the oscillation periodic, 1.
MIN_PERIODICITY = 0.6
#: Standard deviation of the window's second half over its first half needed to call it sustained, 1.
MIN_SUSTAINED = 0.7
#: Smallest amplitude reported as a limit cycle, deg.
MIN_AMPLITUDE_DEG = 1.0e-7


def _peak_frequency(x: np.ndarray, dt: float, f_min: float) -> float:
    n = x.size
    X = np.abs(np.fft.rfft(x * np.hanning(n)))
    f = np.fft.rfftfreq(n, dt)
    X[f < f_min] = 0.0
    k = int(np.argmax(X))
    if 0 < k < X.size - 1 and X[k] > 0:  # parabola through the log magnitudes of the three bins
        a, b, c = np.log(X[k - 1] + 1e-300), np.log(X[k]), np.log(X[k + 1] + 1e-300)
        den = a - 2 * b + c
        k_f = k + (0.5 * (a - c) / den if den != 0 else 0.0)
        return float(k_f * (f[1] - f[0]))
    return float(f[k])


def _autocorrelation(x: np.ndarray, lag: int) -> float:
    if lag <= 0 or lag >= x.size:
        return 0.0
    den = float(np.dot(x, x))
    return float(np.dot(x[:-lag], x[lag:]) / den * x.size / (x.size - lag)) if den > 0 else 0.0


def detect_limit_cycle(time_s: np.ndarray, rpy_error_rad: np.ndarray, move_end_s: float,
                       min_amplitude_deg: float = MIN_AMPLITUDE_DEG) -> dict:
    """The limit-cycle figures of a run (module docstring); JSON-ready.

    Keys: ``analysed`` (False when the settled window is shorter than :data:`MIN_WINDOW_S`), ``detected``,
    ``amplitude_deg``, ``frequency_hz``, ``periodicity``, ``sustained``, ``axis`` ("roll" or "pitch"),
    ``window_s`` ([start, end]).
    """
    t = np.asarray(time_s, float)
    out: dict = {"analysed": False, "detected": False, "amplitude_deg": math.nan, "frequency_hz": math.nan,
                 "periodicity": math.nan, "sustained": math.nan, "axis": None, "window_s": None}
    if t.size < 8:
        return out
    start = max(float(move_end_s), t[0]) + 0.5 * max(t[-1] - max(float(move_end_s), t[0]), 0.0)
    sel = t >= start
    if t[-1] - start < MIN_WINDOW_S or int(sel.sum()) < 16:
        return out
    e = np.degrees(np.asarray(rpy_error_rad, float)[sel, :2])
    e = e - e.mean(axis=0)
    j = int(np.argmax(e.std(axis=0)))
    x = e[:, j]
    dt = float(np.median(np.diff(t[sel])))
    window = float(t[sel][-1] - t[sel][0])
    f = _peak_frequency(x, dt, 2.0 / window) if x.std() > 0 else math.nan
    half = x.size // 2
    s1, s2 = float(x[:half].std()), float(x[half:].std())
    sustained = s2 / s1 if s1 > 0 else 0.0
    periodicity = 0.0
    if math.isfinite(f) and f > 0:
        lag = 1.0 / (f * dt)
        lags = [int(round(k * lag)) for k in (1, 2, 3) if k * lag <= x.size / 2] or [int(round(lag))]
        periodicity = min(_autocorrelation(x, m) for m in lags)
    amp = math.sqrt(2.0) * float(x.std())
    detected = bool(periodicity >= MIN_PERIODICITY and sustained >= MIN_SUSTAINED and amp > min_amplitude_deg)
    out.update(analysed=True, detected=detected, amplitude_deg=amp, frequency_hz=f, periodicity=periodicity,
               sustained=sustained, axis=("roll", "pitch")[j], window_s=[float(t[sel][0]), float(t[sel][-1])])
    return out


__all__ = ["MIN_AMPLITUDE_DEG", "MIN_PERIODICITY", "MIN_SUSTAINED", "MIN_WINDOW_S", "detect_limit_cycle"]
