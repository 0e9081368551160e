"""Headless closed-loop runs: build, simulate, derive the logged signals (no file writing here).

Tracking error definition
-------------------------
Always on the TRUE platform pose from the plant state, never on the sensors.
Position: ``p_d - p`` of the platform centre C (m, world); the reported
``max_position_error_m`` is the largest Euclidean norm over the run.
Rotation: the proper rotation error ``e_R = log(R_d R^T)`` (axis-angle, world)
expressed as roll, pitch and yaw increments at the desired attitude,
``E(rpy_d)^-1 e_R`` (equal to ``rpy_d - rpy`` to first order).
``max_tracking_error_deg`` is the largest roll/pitch/yaw component (absolute
value over the run and the three rotations); ``final_tracking_error_deg`` the
same at the last sample.

Pointing (what the beam sees, :mod:`antenna_drake.pointing`): the dish axis is
the scenario's ``antenna.boresight_axis`` in the platform frame.
``max_boresight_error_deg`` / ``rms_boresight_error_deg`` are the largest and
RMS angle between the commanded and the actual axis, ``max_polarization_error_deg``
the largest rotation about the axis, ``final_boresight_error_deg`` /
``final_boresight_error_rms_deg`` the mean / RMS over the last
``antenna.final_window_s`` (with the ``hold`` maneuver: the regulation error
against steady wind). The requirement (``pointing_requirement_deg``, from the
antenna's beamwidth or the paper's bound, :func:`antenna_drake.config.antenna.pointing_requirement`)
judges ``max_boresight_error_deg`` (``meets_requirement``).

Integrator and bushings
-----------------------
Drake's :class:`~pydrake.systems.analysis.SimulatorConfig` is applied with
``ApplySimulatorConfig``: the run's ``simulator_config`` if given, else the
step rule of :mod:`antenna_drake.control.stepping` (semi-explicit Euler at a
step from the plant's fastest mode; the choice is in ``setup["integrator"]``).
The closure bushings of the simulated plant are chosen from the model
(:func:`antenna_drake.control.diagram.closed_loop_bushing_stiffness`) unless
``SimulationConfig.bushing_stiffness_n_per_m`` is given.

Health checks and incomplete runs
---------------------------------
``SimulationConfig.health`` (:class:`antenna_drake.config.health.HealthLimits`)
is checked by the diagram's health monitor at a fixed rate. The first violated
condition stops the run; :func:`simulate_closed_loop` then raises
:class:`~antenna_drake.control.health.SimulationHealthError` (or
:class:`~antenna_drake.control.health.SimulationInterrupted` for SIGINT/SIGTERM
when a ``stop`` request is passed) whose ``result`` holds the logs up to the
failure time, with ``summary["complete"] = False`` and ``summary["failure"]``.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from antenna_drake.config.antenna import AntennaConfig, pointing_requirement
from antenna_drake.config.controllers import controller_name_of
from antenna_drake.config.run import SimulationConfig  # noqa: F401  (the Python API's config)
from antenna_drake.control.diagram import (
    build_closed_loop,
    bushing_deflections_from_state,
    with_closed_loop_bushing,
    with_structural_damping,
)
from antenna_drake.control.health import (
    HealthFailure,
    SimulationHealthError,
    SimulationInterrupted,
    StopRequest,
)
from antenna_drake.control.limit_cycle import detect_limit_cycle
from antenna_drake.control.model_error import controller_scenario as model_scenario
from antenna_drake.control.model_error import sensor_errors
from antenna_drake.control.resolved import ResolvedRun, resolve_run, resolved_with
from antenna_drake.control.sensor_table import sensors
from antenna_drake.control.trajectory import Maneuver, check_maneuver_in_workspace, get_maneuver
from antenna_drake.deprecation import moved, same_names
from antenna_drake.parameters import scale_body_masses
from antenna_drake.pointing import pointing_stats, pose_pointing_errors_rad
from antenna_drake.rotations import pose_error, rpy_equivalent_error


@dataclasses.dataclass
class ClosedLoopResult:
    """Logs (arrays with time along axis 0) and summary of one run."""

    scenario_name: str
    maneuver: Maneuver
    config: SimulationConfig
    logs: dict  # name -> array (T, ...)
    summary: dict
    integrator_statistics: dict
    # Why the run stopped early (None: it reached the requested duration).
    failure: HealthFailure | None = None
    # Health limits as applied (defaults resolved), for the metadata.
    health_limits: dict = dataclasses.field(default_factory=dict)
    # What the run was: leg model, controller name and settings, derived gains, bushing stiffness.
    setup: dict = dataclasses.field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return self.failure is None


def scaled_model_scenario(scenario, scale: float):
    """``scenario`` with platform and payload mass and inertia multiplied by ``scale`` (registry ``mass_scale``)."""
    return scale_body_masses(scenario, scale)


def derive_signals(ap, t: np.ndarray, state: np.ndarray, desired_pose: np.ndarray) -> dict:
    """Platform pose/twist, tracking error, leg lengths, bushing and spring deflections from logged plant states.

    Vectorised over the T samples; ``state`` (T, nq + nv), ``desired_pose`` (T, 6).
    """
    nq = ap.plant.num_positions()
    q, v = state[:, :nq], state[:, nq:]
    X = q[:, ap.platform_q_index]
    e = pose_error(desired_pose, X)
    out = {
        "time_s": t,
        "desired_pose": desired_pose,
        "platform_pose": X,
        "platform_twist": v[:, ap.platform_v_index],
        "position_error_m": e[:, :3],
        "rotation_error_vector_rad": e[:, 3:],
        "rpy_error_rad": rpy_equivalent_error(desired_pose, e),
        "leg_lengths_m": ap.leg_lengths_from_q(q),
        "bushing_deflection_m": bushing_deflections_from_state(ap, q),
    }
    if ap.series_elastic:
        out["motor_lengths_m"] = ap.motor_lengths_from_q(q)
        out["spring_deflection_m"] = ap.spring_deflections_from_state(state)[0]  # nut to B_i
        out["actuator_speed_m_s"] = v[:, ap.actuator_v_index]
    return out


def simulate_closed_loop(scenario, maneuver: Maneuver | str = "paper", config: SimulationConfig | None = None,
                         *, controller_model=None, controller_scenario=None, meshcat=None,
                         stop: StopRequest | None = None, progress=None, disturbance=None) -> ClosedLoopResult:
    """Run a closed loop headless and return its logs and summary.

    Parameters
    ----------
    scenario : the simulated mechanism (a Scenario).
    maneuver : a :class:`Maneuver` or a shipped maneuver name.
    config : SimulationConfig (defaults when None): leg model, controller, sensors, wind, integrator, health,
        and ``model_error`` (applied over ``controller_scenario`` unless ``controller_model`` is given; its sensor
        terms always apply to the readings).
    controller_model : the controller's model (``ClosedFormModel``); default that of ``controller_scenario``.
    controller_scenario : the mechanism the controller is designed for (default ``scenario``;
        ``scaled_model_scenario(scenario, 1.2)`` for a 20 % heavy model).
    meshcat : optional Meshcat instance (records an animation; see ``results.write_animation_html``).
    stop : optional :class:`StopRequest` polled by the monitor (SIGINT/SIGTERM end the run as ``interrupted``).
    progress : optional callable ``progress(t_s, duration_s)`` called about every 0.1 s of simulated time.
    disturbance : optional Drake system with output ``wind_wrench`` replacing the wind (see ``build_closed_loop``).

    Raises
    ------
    SimulationHealthError, SimulationInterrupted : with ``.result`` the partial result.
    """
    config = SimulationConfig() if config is None else config
    config.validate()
    maneuver = get_maneuver(maneuver) if isinstance(maneuver, str) else maneuver
    check_maneuver_in_workspace(scenario.geometry(), maneuver)
    if controller_model is None:  # the model error applies to the controller's scenario (the plant stays the truth)
        base = scenario if controller_scenario is None else controller_scenario
        erroneous = model_scenario(base, config.model_error)
        controller_scenario = controller_scenario if erroneous is None else erroneous
    return _simulate(scenario, maneuver, config, controller_model, controller_scenario, meshcat, stop, progress,
                     disturbance)


def _simulate(scenario, maneuver: Maneuver, config: SimulationConfig, controller_model, controller_scenario,
              meshcat=None, stop: StopRequest | None = None, progress=None, disturbance=None) -> ClosedLoopResult:
    """:func:`simulate_closed_loop` on inputs already validated (and the controller's scenario final)."""
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

    duration = maneuver.move_duration_s if config.duration_s is None else float(config.duration_s)

    se = (config.leg_model or scenario.leg_model) == "series_elastic"
    plant_scenario, k_bushing = with_closed_loop_bushing(scenario, config.bushing_stiffness_n_per_m, se,
                                                         mode=config.mode)
    plant_scenario, c_leg = with_structural_damping(plant_scenario, config.structural_damping_ratio if se else 0.0)

    health_limits = config.health
    if config.mode == "fast" and config.resolved_simulator_config() is None:
        from antenna_drake.control.stepping import fast_health_limits

        health_limits = fast_health_limits(config.health)
    cl = build_closed_loop(plant_scenario, maneuver, controller_model, controller=config.controller,
                           leg_model=config.leg_model or None, sensors=config.sensors,
                           exact_state=config.exact_state_feedback, wind=config.wind,
                           leg_springs=config.leg_springs, coulomb=config.coulomb_friction,
                           log_period_s=config.log_period_s, meshcat=meshcat,
                           controller_scenario=controller_scenario, disturbance=disturbance,
                           health=health_limits, sensor_errors=sensor_errors(scenario, config.model_error))
    sim = Simulator(cl.diagram)
    ctx = sim.get_mutable_context()
    cl.initialize(ctx, getattr(maneuver, "start_pose", scenario.home_pose))  # a sampled path starts at its own pose
    sim_config = config.resolved_simulator_config()
    if sim_config is None:
        from antenna_drake.control.stepping import reference_simulator_config

        sim_config, integrator = reference_simulator_config(cl, ctx, plant_scenario, config.mode)
    else:
        integrator = {"rule": "the run's simulator_config"}
    integrator["simulator_config"] = {k: getattr(sim_config, k) for k in (
        "integration_scheme", "max_step_size", "accuracy", "use_error_control")}
    ApplySimulatorConfig(sim_config, sim)
    monitor = cl.health
    monitor.stop, monitor.progress, monitor.duration_s = stop, progress, duration
    if cl.meshcat_visualizer is not None:
        cl.meshcat_visualizer.StartRecording()
    wall0 = time.perf_counter()
    if stop is not None:
        stop.armed = True
    try:
        sim.Initialize()
        if monitor.failure is None:
            sim.AdvanceTo(duration)
    except RuntimeError as e:
        monitor.failure = _simulator_failure(cl, ctx, e)
    finally:
        if stop is not None:
            stop.armed = False
    wall = time.perf_counter() - wall0
    if cl.meshcat_visualizer is not None:
        cl.meshcat_visualizer.StopRecording()
        cl.meshcat_visualizer.PublishRecording()

    logs = _collect_logs(cl, ctx)
    if monitor.failure is None:  # the checks between the periodic ones: every logged sample, then the end state
        monitor.check_logs(logs)
        monitor.check_final(ctx)
    integ = sim.get_integrator()
    stats = {"num_steps_taken": int(integ.get_num_steps_taken()),
             "num_derivative_evaluations": int(integ.get_num_derivative_evaluations()),
             "integration_scheme": sim_config.integration_scheme}
    failure = monitor.failure
    t_end = duration if failure is None else float(ctx.get_time())
    summary = summarize(logs, t_end, wall, plant_scenario.legs.force_limit_n, antenna=scenario.antenna)
    setup = {**_setup(cl, config, k_bushing), "leg_damping_n_s_per_m": c_leg, "integrator": integrator,
             "force_limit_n": float(plant_scenario.legs.force_limit_n), "payload_kg": float(scenario.payload.mass_kg)}
    summary.update({"complete": failure is None, "failure": None if failure is None else failure.as_dict(),
                    "requested_duration_s": float(duration), "leg_model": setup["leg_model"],
                    "controller": setup["controller"], "bushing_stiffness_n_per_m": k_bushing})
    summary["mode"] = config.mode if config.resolved_simulator_config() is None else "custom"
    summary["model_error"] = config.model_error.as_dict()

    summary["limit_cycle"] = detect_limit_cycle(logs["time_s"], logs["rpy_error_rad"], maneuver.move_duration_s)
    result = ClosedLoopResult(scenario.name, maneuver, config, logs, summary, stats, failure,
                              monitor.resolved_limits(), setup)
    if failure is not None:
        if failure.condition == "interrupted":
            raise SimulationInterrupted(failure, result, None if stop is None else stop.signum)
        raise SimulationHealthError(failure, result)
    return result


def simulate_run(run, scenario=None, maneuver: Maneuver | None = None, **kwargs) -> ClosedLoopResult:
    """Run one closed-loop run: a :class:`~antenna_drake.control.resolved.ResolvedRun` (trusted as it is), or a
    :class:`~antenna_drake.config.run.RunConfig` (``load_run_config(NAME_OR_PATH)``, resolved here first).

    The same run as ``antenna-drake simulate --config RUN`` without writing files: its scenario with
    ``scenario_overrides``, its maneuver, and the controller designed for its model (``model_scale``,
    ``model_error``). ``scenario`` / ``maneuver`` (with a RunConfig): already loaded by the caller, used instead
    of loading them again. ``kwargs`` go to :func:`simulate_closed_loop` (``stop``, ``progress``, ``meshcat``,
    ``disturbance``).
    """
    if not isinstance(run, ResolvedRun):
        if scenario is None:
            run = resolve_run(run=run)
        else:
            run.validate()
            run = resolved_with(run, scenario, maneuver)
    return _simulate(run.scenario, run.maneuver, run.run, None, run.model_scenario, **kwargs)


def _setup(cl, config: SimulationConfig, k_bushing: float) -> dict:
    ctrl = cl.controller
    cfg = getattr(ctrl, "config", None)
    name = "inverse_dynamics (exact state, idealised)" if cl.exact_state else (
        controller_name_of(cfg) if cfg is not None else type(ctrl).__name__)
    gains = ctrl.gains() if hasattr(ctrl, "gains") else {}
    return {"leg_model": "series_elastic" if cl.plant.series_elastic else "ideal_force", "controller": name,
            "controller_config": None if cfg is None else dataclasses.asdict(cfg), "derived_gains": gains,
            "bushing_stiffness_n_per_m": k_bushing, "exact_state_feedback": bool(cl.exact_state)}


def _collect_logs(cl, ctx) -> dict[str, Any]:
    raw = {k: lg.FindLog(ctx) for k, lg in cl.loggers.items()}
    t = raw["plant_state"].sample_times()
    logs = derive_signals(cl.plant, t, raw["plant_state"].data().T, raw["desired_pose"].data().T)
    logs["actuator_forces_n"] = raw["applied_actuator_force"].data().T
    logs["commanded_forces_n"] = raw["actuator_force_command"].data().T

    logs["boresight_error_rad"], logs["polarization_error_rad"] = pose_pointing_errors_rad(
        logs["desired_pose"], logs["platform_pose"], cl.plant.scenario.antenna.axis_P)
    sc = cl.plant.scenario
    if cl.plant.series_elastic and sc.actuator.drive_envelope == "torque_speed":
        from antenna_drake.drive_envelope import drive_envelope

        lo, hi = drive_envelope(sc.actuator, sc.legs.force_limit_n, logs["actuator_speed_m_s"])
        cmd = logs["commanded_forces_n"]
        logs["saturated"] = np.any((cmd > hi) | (cmd < lo), axis=1).astype(float)
    else:
        limit = sc.legs.force_limit_n
        logs["saturated"] = np.any(np.abs(logs["commanded_forces_n"]) > limit, axis=1).astype(float)
    for key, name in (*((s.port, s.log) for s in sensors()),  # every sensor of the table
                      ("estimated_pose", "estimated_pose"), ("wind_wrench", "wind_wrench")):
        if key in raw:
            logs[name] = raw[key].data().T
    if "estimated_pose" in logs:
        e = pose_error(logs["platform_pose"], logs["estimated_pose"])
        logs["estimation_error_rpy_rad"] = rpy_equivalent_error(logs["platform_pose"], e)
    return logs


def _simulator_failure(cl, root_context, error: RuntimeError) -> HealthFailure:
    """Classify an exception of the simulator as ``non_finite_state`` or ``simulator_error``."""
    t = float(root_context.get_time())
    ap = cl.plant
    x = ap.plant.GetPositionsAndVelocities(ap.plant.GetMyContextFromRoot(root_context))
    text = " ".join(str(error).split())
    if "nan" in text.lower() or not np.all(np.isfinite(x)):
        return HealthFailure("non_finite_state", t, None, None,
                             f"non_finite_state: the simulation produced a value that is not finite at "
                             f"t = {t:.6g} s (limit: every state, actuation and applied force finite); "
                             f"simulator: {text}")
    return HealthFailure("simulator_error", t, None, None,
                         f"simulator_error: the simulator failed at t = {t:.6g} s: {text}")


def _max(a) -> float:
    return float(np.max(a)) if np.size(a) else float("nan")


def pointing_summary(logs: dict, antenna=None) -> dict:
    """Boresight figures of a run's logs and the antenna's requirement (module docstring; deg, JSON-ready).

    ``antenna``: an :class:`~antenna_drake.config.antenna.AntennaConfig` (default: the default section, the
    platform z axis and the paper's bound).
    """

    a = AntennaConfig() if antenna is None else antenna
    if "boresight_error_rad" in logs and "polarization_error_rad" in logs:  # as logged (about the same axis)
        b, p = logs["boresight_error_rad"], logs["polarization_error_rad"]
    else:
        b, p = pose_pointing_errors_rad(logs["desired_pose"], logs["platform_pose"], a.axis_P)
    out = pointing_stats(logs["time_s"], b, p, a.final_window_s)
    req = pointing_requirement(a)
    out.update({k: req[k] for k in ("beamwidth_deg", "pointing_requirement_deg", "requirement_source",
                                    "frequency_ghz", "dish_diameter_m", "beamwidth_fraction", "boresight_axis")})
    m = out["max_boresight_error_deg"]
    out["meets_requirement"] = bool(np.isfinite(m) and m <= req["pointing_requirement_deg"])
    return out


def summarize(logs: dict, duration_s: float, wall_time_s: float, force_limit_n: float | None = None,
              antenna=None) -> dict:
    """The run's headline numbers (JSON-ready; NaN where a log is empty); ``antenna`` as :func:`pointing_summary`."""
    n = logs["time_s"].size
    rpy_deg = np.degrees(np.abs(logs["rpy_error_rad"])) if n else np.full((1, 3), np.nan)
    out = {
        "max_tracking_error_deg": _max(rpy_deg),
        "max_tracking_error_rpy_deg": rpy_deg.max(axis=0).tolist(),
        "final_tracking_error_deg": float(rpy_deg[-1].max()),
        "final_tracking_error_rpy_deg": rpy_deg[-1].tolist(),
        "max_rotation_angle_deg": _max(np.degrees(np.linalg.norm(logs["rotation_error_vector_rad"], axis=1))),
        "max_position_error_m": _max(np.linalg.norm(logs["position_error_m"], axis=1)),
        "final_position_error_m": float(np.linalg.norm(logs["position_error_m"][-1])) if n else float("nan"),
        "max_actuator_force_n": _max(np.abs(logs["actuator_forces_n"])),
        "max_commanded_force_n": _max(np.abs(logs["commanded_forces_n"])),
        "max_bushing_deflection_m": _max(np.linalg.norm(logs["bushing_deflection_m"], axis=-1)),
        "saturated": bool(np.any(logs["saturated"] > 0)),
        "saturated_fraction": float(np.mean(logs["saturated"] > 0)) if n else float("nan"),
        "simulated_time_s": float(duration_s),
        "wall_time_s": float(wall_time_s),
        "real_time_factor": float(duration_s / wall_time_s) if wall_time_s > 0 else float("inf"),
    }
    out.update(pointing_summary(logs, antenna))
    if "actuator_speed_m_s" in logs:
        out["max_actuator_speed_m_s"] = _max(np.abs(logs["actuator_speed_m_s"]))
        out["max_spring_deflection_m"] = _max(np.abs(logs["spring_deflection_m"]))
    if "estimation_error_rpy_rad" in logs:
        out["max_estimation_error_deg"] = _max(np.degrees(np.abs(logs["estimation_error_rpy_rad"])))
    return out


# Writing a run's files is not the simulation's business: the old names here lead to the results writer.
__getattr__ = moved(__name__, same_names("antenna_drake.control.results", ["write_results", "write_animation_html"]))
