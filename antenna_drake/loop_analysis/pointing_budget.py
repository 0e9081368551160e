"""Pointing error budget of a closed-loop run: servo, structural deflection, model error, sensor noise, wind.

The run budgeted is ``simulate --maneuver paper --wind-speed-m-s 20 --model-scale 1.2`` with sensor noise
on (:class:`BudgetSetup` defaults): the cascade controller on the series-elastic plant.

How the contributions are separated
-----------------------------------
Five simulations from the same seeds switch the effects on one after the other (a chain; every
difference is a signal over the run, the pointing error of ``simulate``: desired minus true roll,
pitch and yaw, on the true pose)::

    servo        the maneuver alone: exact model, ideal sensors (no noise, no quantisation; sample rate
                 and latency kept, they belong to the servo), no wind
    servo_stiff  the same with leg and bushing stiffness times F (``stiffness_factor``), the
                 controller's gains held at those of the nominal plant
    model        servo + the controller's platform/payload model times ``model_scale``
    no_wind      model + the sensors' noise and quantisation
    total        no_wind + the wind: the run budgeted

* **model error** = model - servo; **sensor noise** = no_wind - model; **wind** = total - no_wind.
* **structural deflection** and **servo**: the servo run's error is taken as linear in the structure's
  compliance 1/k (assumed; checked by a third stiffness in the tests),
  ``e(1/k) = e_rigid + g / k``; the two stiffnesses give ``g`` and ``e_rigid``. *Structural deflection*
  is ``e(nominal) - e_rigid`` (what the legs' and bushings' compliance adds under the slew's inertial
  loads, beyond what the controller's deflection compensation removes); *servo* is ``e_rigid``, the
  same servo on a rigid structure. The wind's and the model error's own deflections stay in their lines.

Boresight: every line is also given at the beam (``boresight_max_deg``, ``boresight_rms_deg``): its
roll/pitch/yaw signal mapped to the small-angle boresight error vector along the commanded path
(:func:`antenna_drake.pointing.boresight_error_vectors`, linear, so the mapped lines still add up to the
mapped total); the measured total is the run's own ``max_boresight_error_deg``. The requirement judges
the boresight figures.

The chain telescopes: the five signals add up to the total exactly, so how they combine is a question
of their maxima and RMS values, which do not add (their peaks fall at different times and axes):
the table gives the sum of the maxima (a bound), their root sum of squares (independent
contributions) and the root sum of squares of the RMS values beside the measured total.

Linear predictions (:mod:`antenna_drake.loop_analysis.loop_response`, the exact sampled loop frozen along the
maneuver) are given where the linear model contains the effect: the **wind** (driven by the wind model's
wrench on the desired path; split into the mean wind and the gusts) and the **sensor noise** (its
stationary RMS from the loop's covariance, and the maximum of an independent realisation). The servo
and the model error enter through the feed-forward of the desired motion, which a regulator model about
an operating point does not contain: simulation only. Where the simulated and linear wind terms differ,
the difference (``wind_interaction``) is what the linear model leaves out: the actuators' Coulomb
friction, in its stiction band while the legs start from rest (measured, paper_calibrated, servo and
wind runs without friction: the simulated wind term then agrees with the five-node loop to 0.3 % of
its peak at every instant; with friction, in the budget's chain, they differ by up to 38 % of the
peak at t = 0.07 s, 13 % after 0.1 s, while their maxima agree to 0.1 %; paper_10t: 14 % at 0.14 s).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field
from typing import Any

import numpy as np

from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.controllers import CascadeControllerConfig
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.config.wind import WindConfig
from antenna_drake.control.controllers import build_controller, make_context
from antenna_drake.control.controllers.cascade import IFF_MAX_MODE_FRACTION
from antenna_drake.control.diagram import closed_loop_bushing_stiffness
from antenna_drake.control.simulate import scaled_model_scenario
from antenna_drake.control.wind import wind_wrench
from antenna_drake.loop_analysis.loop_response import DEFAULT_NODES, build_path_loop, sensor_error_std, stationary_std
from antenna_drake.loop_analysis.runs import RunSignals, RunSpec, run_all, signal_stats, vector_stats

#: The chain of budget runs, in order.
BUDGET_RUNS = ("servo", "servo_stiff", "model", "no_wind", "total")


@dataclasses.dataclass
class BudgetSetup:
    """The run budgeted (defaults: the requirement run)."""

    # Shipped maneuver name or a Maneuver.
    maneuver: Any = "paper"
    # The wind of the total run.
    wind: WindConfig = field(default_factory=lambda: WindConfig(mean_speed_m_s=20.0))
    # The controller's platform and payload mass and inertia factor (model error), 1.
    model_scale: float = 1.2
    # The sensors of the noisy runs (the ideal runs: the same without noise and quantisation).
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    # Controller: a CascadeControllerConfig (None: the default cascade).
    controller: Any = None
    # Leg and bushing stiffness factor F of the stiff servo run, 1 (> 1).
    stiffness_factor: float = 2.0
    # Simulated time, s (None: the maneuver's).
    duration_s: float | None = None
    # Maneuver fractions of the linear model's frozen poses.
    nodes: tuple = DEFAULT_NODES


def ideal_sensors(sensors: SensorsConfig) -> SensorsConfig:
    """``sensors`` without noise and quantisation, every sensor of the table (sample periods and latency kept)."""
    return dataclasses.replace(sensors, noise=False, quantise=False)


def derived_gains(scenario, controller, sensors: SensorsConfig | None = None) -> dict:
    """The gains the controller derives for ``scenario`` (its ``gains()``; no diagram is built)."""

    ctx = make_context(scenario, ClosedFormModel(scenario), float(controller.control_period_s),
                       scenario.leg_model == "series_elastic", scenario.home_pose, sensors)
    return dict(build_controller(controller, ctx).gains())


def _cascade(controller):
    c = CascadeControllerConfig() if controller is None else controller
    if not isinstance(c, CascadeControllerConfig):
        raise ValueError(f"pointing budget: the controller must be cascade (got {type(c).__name__}); the "
                         "structural term holds the cascade's gains while the legs are stiffened")
    return c


def stiff_variant(scenario, controller, factor: float, sensors: SensorsConfig | None = None):
    """(scenario with legs stiffer by ``factor``, the controller with the nominal gains held, bushing N/m).

    The bushings are stiffened by the same factor (from the nominal closed-loop bushing). The cascade's
    servo, integral and integral-force-feedback gains are fixed at the values it derives for the nominal
    scenario (its IFF gain and leak are given as the multiples of the stiff plant's first mode that
    reproduce them). Raises ValueError where the stiff plant's first mode would switch IFF off.
    """

    if not factor > 1.0:
        raise ValueError(f"stiffness_factor = {factor!r} must be > 1")
    c = _cascade(controller)
    r = dataclasses.replace
    stiff = r(scenario, legs=r(scenario.legs, stiffness_n_per_m=factor * scenario.legs.stiffness_n_per_m))
    g = derived_gains(scenario, c, sensors)
    f1, f1s = g["first_mode_hz"], derived_gains(stiff, c, sensors)["first_mode_hz"]
    iff_on = g["iff_gain_m_per_n_s"] > 0
    if iff_on and f1s > IFF_MAX_MODE_FRACTION / c.control_period_s:
        raise ValueError(f"stiffness_factor {factor:g}: the stiff plant's first mode {f1s:.3g} Hz would switch "
                         f"integral force feedback off (limit {IFF_MAX_MODE_FRACTION / c.control_period_s:.3g} Hz); "
                         f"choose a smaller factor")
    held = r(c, servo_kp_n_per_m=g["servo_kp_n_per_m"], servo_kv_n_s_per_m=g["servo_kv_n_s_per_m"],
             integral_gain_1_per_s=g["integral_gain_1_per_s"] if c.integral_action else 0.0,
             iff_tuning=c.iff_tuning * (f1 / f1s) * factor, iff_leak_fraction=c.iff_leak_fraction * f1 / f1s,
             iff_highpass_fraction=c.iff_highpass_fraction * f1 / f1s)
    return stiff, held, factor * closed_loop_bushing_stiffness(scenario)


def budget_runs(scenario, setup: BudgetSetup | None = None) -> list[RunSpec]:
    """The five runs of the budget chain (module docstring), named as in :data:`BUDGET_RUNS`."""

    st = BudgetSetup() if setup is None else setup
    c = _cascade(st.controller)
    ideal = ideal_sensors(st.sensors)
    model = scaled_model_scenario(scenario, st.model_scale) if st.model_scale != 1.0 else None
    stiff, held, k_b = stiff_variant(scenario, c, st.stiffness_factor, ideal)

    def cfg(**kw):
        return SimulationConfig(duration_s=st.duration_s, controller=c, **kw)

    F = st.stiffness_factor
    return [
        RunSpec("servo", scenario, cfg(sensors=ideal), None, st.maneuver,
                "the maneuver alone: exact model, ideal sensors, no wind"),
        RunSpec("servo_stiff", stiff, dataclasses.replace(cfg(sensors=ideal), controller=held,
                                                          bushing_stiffness_n_per_m=k_b), None, st.maneuver,
                f"servo with leg and bushing stiffness x{F:g}, gains held"),
        RunSpec("model", scenario, cfg(sensors=ideal), model, st.maneuver,
                f"servo + the controller's model x{st.model_scale:g}"),
        RunSpec("no_wind", scenario, cfg(sensors=st.sensors), model, st.maneuver,
                "model error + sensor noise and quantisation"),
        RunSpec("total", scenario, cfg(sensors=st.sensors, wind=st.wind), model, st.maneuver,
                f"everything: + wind {st.wind.mean_speed_m_s:g} m/s"),
    ]


@dataclasses.dataclass
class Contribution:
    """One line of the budget: a pointing-error signal and its maximum and RMS (deg), and the linear prediction."""

    name: str
    label: str
    source: str
    max_deg: float
    rms_deg: float
    signal_deg: np.ndarray | None = None
    linear_max_deg: float = math.nan
    linear_rms_deg: float = math.nan
    linear_source: str = ""
    # The same line at the beam (boresight error vector along the commanded path), deg.
    boresight_max_deg: float = math.nan
    boresight_rms_deg: float = math.nan
    linear_boresight_max_deg: float = math.nan


@dataclasses.dataclass
class PointingBudget:
    """The budget of one scenario (see the module docstring); every value in deg."""

    scenario_name: str
    setup: BudgetSetup
    time_s: np.ndarray
    contributions: list[Contribution]
    measured_max_deg: float
    measured_rms_deg: float
    # The envelope's prediction of the total: the simulated no-wind run plus the linear wind response.
    predicted_max_deg: float
    # max |simulated wind term - linear wind term| and when it occurs, s.
    wind_interaction_max_deg: float
    wind_interaction_time_s: float
    runs: dict
    path_loop: Any = None
    # At the beam: the total run's max and RMS boresight error, and the superposition's prediction, deg.
    measured_boresight_max_deg: float = math.nan
    measured_boresight_rms_deg: float = math.nan
    predicted_boresight_max_deg: float = math.nan

    def contribution(self, name: str) -> Contribution:
        return next(c for c in self.contributions if c.name == name)

    @property
    def chain(self) -> list[Contribution]:
        """The five contributions that add up to the total (wind sub-lines excluded)."""
        return [c for c in self.contributions if c.name in ("servo", "structural", "model", "noise", "wind")]

    @property
    def sum_of_max_deg(self) -> float:
        return float(sum(c.max_deg for c in self.chain))

    @property
    def rss_of_max_deg(self) -> float:
        return float(math.sqrt(sum(c.max_deg**2 for c in self.chain)))

    @property
    def rss_of_rms_deg(self) -> float:
        return float(math.sqrt(sum(c.rms_deg**2 for c in self.chain)))

    @property
    def sum_of_boresight_max_deg(self) -> float:
        return float(sum(c.boresight_max_deg for c in self.chain))

    @property
    def rss_of_boresight_max_deg(self) -> float:
        return float(math.sqrt(sum(c.boresight_max_deg**2 for c in self.chain)))

    def summary(self) -> dict:
        """JSON-ready numbers."""
        return {"contributions": {c.name: {"max_deg": c.max_deg, "rms_deg": c.rms_deg, "source": c.source,
                                           "linear_max_deg": c.linear_max_deg, "linear_rms_deg": c.linear_rms_deg,
                                           "boresight_max_deg": c.boresight_max_deg,
                                           "boresight_rms_deg": c.boresight_rms_deg,
                                           "linear_boresight_max_deg": c.linear_boresight_max_deg}
                                  for c in self.contributions},
                "measured_boresight_max_deg": self.measured_boresight_max_deg,
                "measured_boresight_rms_deg": self.measured_boresight_rms_deg,
                "predicted_boresight_max_deg": self.predicted_boresight_max_deg,
                "sum_of_boresight_max_deg": self.sum_of_boresight_max_deg,
                "rss_of_boresight_max_deg": self.rss_of_boresight_max_deg,
                "measured_max_deg": self.measured_max_deg, "measured_rms_deg": self.measured_rms_deg,
                "sum_of_max_deg": self.sum_of_max_deg, "rss_of_max_deg": self.rss_of_max_deg,
                "rss_of_rms_deg": self.rss_of_rms_deg, "predicted_max_deg": self.predicted_max_deg,
                "wind_interaction_max_deg": self.wind_interaction_max_deg,
                "wind_interaction_time_s": self.wind_interaction_time_s,
                "wind_speed_m_s": self.setup.wind.mean_speed_m_s, "model_scale": self.setup.model_scale,
                "stiffness_factor": self.setup.stiffness_factor}


def linear_wind_response(path_loop, t_s, wind: WindConfig) -> np.ndarray:
    """Pointing error (N, 3) rad of the path loop driven by the wind model's wrench on the desired path."""
    t = np.asarray(t_s, float)
    return path_loop.response(t, wind_wrench(wind, path_loop.desired_poses(t), t))


def pointing_budget(scenario, setup: BudgetSetup | None = None, *, runs: dict | None = None, path_loop=None,
                    workers: int = 1) -> PointingBudget:
    """The budget of ``scenario`` (module docstring).

    Parameters
    ----------
    scenario : the simulated mechanism.
    setup : the run budgeted (default :class:`BudgetSetup`).
    runs : the five runs already simulated (``{name: RunSignals}``; default: simulated here).
    path_loop : the linear model of the total run's loop (default: built here, at ``setup.model_scale``).
    workers : local processes for the simulations.
    """
    st = BudgetSetup() if setup is None else setup
    c = _cascade(st.controller)
    if runs is None:
        runs = run_all(budget_runs(scenario, st), workers)
    missing = [n for n in BUDGET_RUNS if n not in runs]
    if missing:
        raise ValueError(f"pointing budget: runs {missing} missing")
    if path_loop is None:
        path_loop = build_path_loop(scenario, st.maneuver, c, sensors=st.sensors, model_scale=st.model_scale,
                                    nodes=st.nodes)
    r: dict[str, RunSignals] = runs
    t = r["total"].time_s
    for n in BUDGET_RUNS:
        if r[n].time_s.shape != t.shape or not r[n].summary.get("complete", True):
            raise ValueError(f"pointing budget: run {n} is incomplete or sampled differently")
    if not np.allclose(np.diff(t), path_loop.T, rtol=1e-9, atol=1e-12):
        raise ValueError("pointing budget: the runs must be logged at the control period")
    e = {n: r[n].rpy_error_deg for n in BUDGET_RUNS}
    F = st.stiffness_factor
    g = (e["servo"] - e["servo_stiff"]) * F / (F - 1.0)  # compliance slope times the nominal compliance
    signals = {"servo": e["servo"] - g, "structural": g, "model": e["model"] - e["servo"],
               "noise": e["no_wind"] - e["model"], "wind": e["total"] - e["no_wind"]}

    lin_wind = np.degrees(linear_wind_response(path_loop, t, st.wind))
    lin_mean = np.degrees(linear_wind_response(path_loop, t, dataclasses.replace(st.wind, turbulence_intensity=0.0)))
    std = sensor_error_std(st.sensors)
    noise_rms = float(np.degrees(stationary_std(path_loop.A[0], path_loop.B_n, path_loop.C_rpy, std)).max())
    rng = np.random.default_rng(st.sensors.seed)
    lin_noise = np.degrees(path_loop.response(t, sensor_errors=rng.standard_normal((t.size, std.size)) * std))

    total = r["total"]
    has_poses = total.desired_pose is not None

    def beam(sig):
        """(max, RMS) deg of a roll/pitch/yaw signal at the beam, NaN without commanded poses."""
        return vector_stats(total.boresight_vectors_deg(sig)) if sig is not None and has_poses else (math.nan,
                                                                                                    math.nan)

    def con(name, label, source, sig, lin=None, lin_source="", lin_rms=None):
        mx, rms = signal_stats(sig) if sig is not None else (math.nan, math.nan)
        lmx, lrms = signal_stats(lin) if lin is not None else (math.nan, math.nan)
        bmx, brms = beam(sig)
        return Contribution(name, label, source, mx, rms, sig, lmx, lrms if lin_rms is None else lin_rms, lin_source,
                            bmx, brms, beam(lin)[0])

    sim = "simulation"
    F_txt = f"x{F:g}"
    w = st.wind
    contributions = [
        con("servo", "servo (maneuver tracking, rigid structure)", f"simulation, extrapolated to rigid legs "
            f"(nominal and {F_txt} stiffness)", signals["servo"]),
        con("structural", "structural deflection (leg and bushing compliance)",
            f"simulation: nominal minus rigid-extrapolated servo run ({F_txt} stiffness, gains held)",
            signals["structural"]),
        con("model", f"model error (controller's platform/payload x{st.model_scale:g})", sim, signals["model"]),
        con("noise", "sensor noise and quantisation (encoders, load cells)", sim, signals["noise"], lin_noise,
            "RMS stationary at the initial pose, max of an independent realisation", noise_rms),
        con("wind", f"wind ({w.mean_speed_m_s:g} m/s mean, turbulence {w.turbulence_intensity:g}, seed {w.seed})",
            sim, signals["wind"], lin_wind, "the loop frozen along the maneuver"),
        con("wind_mean", "  of which the mean wind (steady, applied at t = 0)", "linear only", None, lin_mean,
            "the loop frozen along the maneuver"),
        con("wind_gusts", "  of which the gusts", "linear only", None, lin_wind - lin_mean,
            "the loop frozen along the maneuver"),
    ]
    m_max, m_rms = signal_stats(e["total"])
    pred_max = signal_stats(e["no_wind"] + lin_wind)[0]
    gap = np.abs(signals["wind"] - lin_wind).max(axis=1)
    k = int(np.argmax(gap))
    b_max = float(total.summary.get("max_boresight_error_deg", beam(e["total"])[0]))
    b_rms = float(total.summary.get("rms_boresight_error_deg", beam(e["total"])[1]))
    return PointingBudget(scenario.name, st, t, contributions, m_max, m_rms, pred_max, float(gap[k]), float(t[k]), r,
                          path_loop, b_max, b_rms, beam(e["no_wind"] + lin_wind)[0])
