"""Operating envelope: the maximum pointing error of a maneuver against the mean wind speed.

For one controller and payload the envelope is the maximum over the run of the pointing error of
the maneuver flown in a mean wind ``V`` (with the run's model error and sensor noise), for a dense
set of speeds. It is predicted by superposition::

    e(t; V) = e_no_wind(t) + e_wind(t; V)

``e_no_wind`` is one simulated run without wind (maneuver, model error, noise: nonlinear effects such
as Coulomb friction included); ``e_wind`` is the wind model's wrench on the desired path at speed V
(mean wind plus the same seeded gusts the simulation would draw) through the sampled loop frozen
along the maneuver (:class:`~antenna_drake.loop_analysis.loop_response.PathLoop`). The mean wind's wrench
scales with V^2 (dynamic pressure); the gusts' spectrum also changes shape with V (Kaimal: L/V).
Time simulations at a few speeds check the superposition (:func:`validate`).

The requirement is judged at the beam: ``max_boresight_error_deg`` is the maximum over the run of the
boresight error (the roll/pitch/yaw superposition mapped to the small-angle boresight error vector along
the commanded path, :func:`antenna_drake.pointing.boresight_error_vectors`), and ``exceeds_at_m_s`` and
``bound_speed_lower_estimate_m_s`` use it; ``max_error_deg`` stays the largest roll/pitch/yaw component.

Also per speed:

* ``steady_error_deg``: the error left by the mean wind when the loop holds the maneuver's final
  pose (the linear response after a long hold): zero with integral action, proportional to V^2
  without;
* ``gust_rms_deg``: the stationary RMS of the gusts' pointing error at the initial pose, from the
  loop's frequency response and the gust spectrum (longitudinal gusts, quasi-steady: the wrench
  derivative ``2 W_mean / V``), beside the one realisation a run sees.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from antenna_drake.control.wind import kaimal_spectrum, wind_wrench
from antenna_drake.loop_analysis.loop import frequency_response
from antenna_drake.loop_analysis.runs import RunSignals, signal_stats, vector_stats

#: Default speeds of the dense curve, m/s.
DEFAULT_SPEEDS_M_S = tuple(float(v) for v in np.arange(0.0, 25.5, 1.0))
#: Hold after the maneuver for the steady error, s.
STEADY_HOLD_S = 4.0


@dataclasses.dataclass
class Envelope:
    """The envelope of one controller on one payload; errors in deg, speeds in m/s."""

    scenario_name: str
    controller: str
    speeds_m_s: np.ndarray
    max_error_deg: np.ndarray
    wind_max_deg: np.ndarray
    steady_error_deg: np.ndarray
    gust_rms_deg: np.ndarray
    no_wind_max_deg: float
    bound_deg: float
    validation: list = dataclasses.field(default_factory=list)
    # At the beam (module docstring), deg: per speed, the maximum boresight error and the wind term's; no wind.
    max_boresight_error_deg: np.ndarray | None = None
    wind_boresight_max_deg: np.ndarray | None = None
    no_wind_boresight_max_deg: float = math.nan

    @property
    def _judged(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(max error, wind max, no-wind max) the bound judges: the boresight figures where known."""
        if self.max_boresight_error_deg is None or self.wind_boresight_max_deg is None:
            return self.max_error_deg, self.wind_max_deg, self.no_wind_max_deg
        return self.max_boresight_error_deg, self.wind_boresight_max_deg, self.no_wind_boresight_max_deg

    @property
    def exceeds_at_m_s(self) -> float | None:
        """Lowest speed of the dense curve where the maximum boresight error reaches the bound (interpolated),
        else None."""
        v, e = self.speeds_m_s, self._judged[0]
        over = np.flatnonzero(e >= self.bound_deg)
        if over.size == 0:
            return None
        k = int(over[0])
        if k == 0:
            return float(v[0])
        return float(v[k - 1] + (self.bound_deg - e[k - 1]) * (v[k] - v[k - 1]) / (e[k] - e[k - 1]))

    @property
    def bound_speed_lower_estimate_m_s(self) -> float:
        """Speed at which ``no_wind_max + wind_max(V_top) (V / V_top)^2`` reaches the bound, m/s.

        A lower estimate of where the bound is reached beyond the curve (the maximum of a sum is at most
        the sum of the maxima), if the wind term keeps scaling with V^2; inf where nothing is left.
        """
        _, wind, no_wind = self._judged
        v, w = float(self.speeds_m_s[-1]), float(wind[-1])
        room = self.bound_deg - no_wind
        if room <= 0:
            return 0.0
        return math.inf if w <= 0 else v * math.sqrt(room / w)

    def at(self, speed_m_s: float) -> float:
        """The predicted maximum error (largest roll/pitch/yaw component) at one speed (interpolated), deg."""
        return float(np.interp(speed_m_s, self.speeds_m_s, self.max_error_deg))

    def boresight_at(self, speed_m_s: float) -> float:
        """The predicted maximum boresight error at one speed (interpolated on the dense curve), deg."""
        return float(np.interp(speed_m_s, self.speeds_m_s, self._judged[0]))

    def summary(self) -> dict:
        b = self.max_boresight_error_deg
        return {"controller": self.controller, "speeds_m_s": self.speeds_m_s.tolist(),
                "max_boresight_error_deg": None if b is None else b.tolist(),
                "no_wind_boresight_max_deg": self.no_wind_boresight_max_deg,
                "max_error_deg": self.max_error_deg.tolist(), "steady_error_deg": self.steady_error_deg.tolist(),
                "gust_rms_deg": self.gust_rms_deg.tolist(), "no_wind_max_deg": self.no_wind_max_deg,
                "exceeds_bound_at_m_s": self.exceeds_at_m_s,
                "bound_speed_lower_estimate_m_s": self.bound_speed_lower_estimate_m_s,
                "validation": self.validation}


def _wrenches(wind, speeds, X, t) -> np.ndarray:
    return np.stack([wind_wrench(dataclasses.replace(wind, mean_speed_m_s=float(v)), X, t) for v in speeds], axis=2)


def gust_rms(loop, wind, speeds, X0, f_num: int = 400, axis: int | None = None) -> np.ndarray:
    """Stationary RMS (len(speeds),) deg of the gusts' pointing error at pose X0: worst rotation, or ``axis``.

    ``sigma^2 = int |H(f) dW|^2 S_u(f) df`` over the wind's gust band, H the loop's response to the
    wrench (``loop``: a DiscreteLoop), ``dW = 2 W_mean / V`` the quasi-steady wrench per m/s of
    longitudinal gust, ``S_u`` the wind model's longitudinal spectrum (one-sided).
    """

    A, B_w, _, C_pose, _ = loop.matrices()
    f = np.geomspace(wind.gust_min_frequency_hz, min(wind.gust_max_frequency_hz, 0.49 / loop.T), f_num)
    X0 = np.asarray(X0, float)[None]
    mean = dataclasses.replace(wind, turbulence_intensity=0.0, mean_speed_m_s=1.0)
    W1 = wind_wrench(mean, X0, np.zeros(1))[0]  # the mean wrench at 1 m/s; at V it is V^2 W1
    H = frequency_response(A, B_w @ W1[:, None], C_pose[3:], np.zeros((3, 1)), loop.T, f)[:, :, 0]  # (F, 3)
    out = []
    for v in speeds:
        cfg = dataclasses.replace(wind, mean_speed_m_s=float(v))
        if v <= 0:
            out.append(0.0)
            continue
        g = np.abs(2.0 * v * H) ** 2  # |H dW|^2 with dW = 2 W_mean / V = 2 V W1
        var = np.trapezoid(g * kaimal_spectrum(f, cfg)[:, None], f, axis=0)
        out.append(float(np.degrees(np.sqrt(var.max() if axis is None else var[axis]))))
    return np.array(out)


def steady_error(path_loop, wind, speeds, hold_s: float = STEADY_HOLD_S) -> np.ndarray:
    """The mean wind's pointing error (deg, worst rotation) left while holding the maneuver's final pose.

    The linear response to the mean wind (no gusts) ``hold_s`` after the move ends. The mean wrench
    scales with V^2 (dynamic pressure) and so does its linear response: it is computed at the highest
    speed and scaled.
    """
    speeds = np.asarray(speeds, float)
    T, v_ref = path_loop.T, float(speeds.max()) if speeds.max() > 0 else 1.0
    t = np.arange(int(round((path_loop.maneuver.move_duration_s + hold_s) / T)) + 1) * T
    mean = dataclasses.replace(wind, turbulence_intensity=0.0)
    e = np.degrees(path_loop.response(t, _wrenches(mean, [v_ref], path_loop.desired_poses(t), t)))
    return float(np.abs(e[-1]).max()) * (speeds / v_ref) ** 2


def wind_envelope(path_loop, no_wind: RunSignals, wind, *, speeds=DEFAULT_SPEEDS_M_S, bound_deg: float = 0.05,
                  controller: str = "", scenario_name: str = "") -> Envelope:
    """The envelope (module docstring) from the no-wind run and the loop along the maneuver.

    Parameters
    ----------
    path_loop : :class:`~antenna_drake.loop_analysis.loop_response.PathLoop` of the run's controller and model.
    no_wind : the simulated run without wind (same maneuver, model error, sensors).
    wind : WindConfig template (direction, turbulence, seed, aerodynamics); its speed is replaced.
    speeds : mean wind speeds, m/s.
    bound_deg : the pointing requirement, deg.
    """
    speeds = np.asarray(speeds, float)
    t = no_wind.time_s
    X = path_loop.desired_poses(t)
    e_w = np.degrees(path_loop.response(t, _wrenches(wind, speeds, X, t)))  # (N, 3, V)
    total = no_wind.rpy_error_deg[:, :, None] + e_w
    max_err = np.abs(total).max(axis=(0, 1))
    wind_max = np.abs(e_w).max(axis=(0, 1))
    steady = steady_error(path_loop, wind, speeds)
    rms = gust_rms(path_loop.loops[0], wind, speeds, path_loop.home_pose)
    env = Envelope(scenario_name, controller, speeds, max_err, wind_max, steady, rms,
                   signal_stats(no_wind.rpy_error_deg)[0], float(bound_deg))
    if no_wind.desired_pose is not None:
        beam = no_wind.boresight_vectors_deg  # linear in the roll/pitch/yaw errors along the commanded path
        env.max_boresight_error_deg = np.linalg.norm(beam(np.moveaxis(total, 2, 0)), axis=-1).max(axis=1)
        env.wind_boresight_max_deg = np.linalg.norm(beam(np.moveaxis(e_w, 2, 0)), axis=-1).max(axis=1)
        env.no_wind_boresight_max_deg = vector_stats(beam())[0]
    return env


def validate(envelope: Envelope, path_loop, no_wind: RunSignals, runs: dict[float, RunSignals], wind) -> list[dict]:
    """Compare simulated runs in wind (speed -> RunSignals) with the superposition; stores and returns the rows."""
    rows = []
    for v, r in sorted(runs.items()):
        e_w = np.degrees(path_loop.response(r.time_s, _wrenches(wind, [v], path_loop.desired_poses(r.time_s),
                                                                r.time_s)))[:, :, 0]
        pred = signal_stats(no_wind.rpy_error_deg + e_w)[0]
        sim = float(r.summary["max_tracking_error_deg"])
        row = {"speed_m_s": float(v), "simulated_max_deg": sim, "predicted_max_deg": pred,
               "difference_percent": 100.0 * (pred - sim) / sim,
               "simulated_wind_max_deg": signal_stats(r.rpy_error_deg - no_wind.rpy_error_deg)[0],
               "linear_wind_max_deg": signal_stats(e_w)[0]}
        if no_wind.desired_pose is not None and "max_boresight_error_deg" in r.summary:
            b_sim = float(r.summary["max_boresight_error_deg"])
            b_pred = vector_stats(no_wind.boresight_vectors_deg(no_wind.rpy_error_deg + e_w))[0]
            row.update({"simulated_boresight_max_deg": b_sim, "predicted_boresight_max_deg": b_pred,
                        "boresight_difference_percent": 100.0 * (b_pred - b_sim) / b_sim})
        rows.append(row)
    envelope.validation = rows
    return rows
