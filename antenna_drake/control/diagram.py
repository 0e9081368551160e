"""The closed-loop Diagram: plant + drives + sensors + trajectory + controller + wind + loggers.

:func:`build_closed_loop` wires (series-elastic legs, the default)::

    trajectory --desired_*--> controller --actuator_force_command--> drives --> plant (continuous)
    plant state --> sensors --encoder_leg_lengths, load_cell_forces, imu_*--> controller
    wind --wind_wrench--> plant applied generalized force (and disturbance_wrench)
    loggers (desired pose, plant state, commands, applied forces, sensors, estimate, wind)

The controller reads only sensors and references (the port contract of
:mod:`antenna_drake.control.controllers.base`); the pointing error is computed
from the true plant state, never from the sensors. Controllers, sensors and
wind are discrete (zero-order hold), so no Python runs inside the plant's
derivative evaluations.

``leg_model="ideal_force"`` is the idealised plant (an ideal force source
on a rigid leg); with ``exact_state=True`` the idealised controller reads
the exact plant pose and twist there (kept for comparison only).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, MatrixGain

from antenna_drake import kinematics as kin
from antenna_drake.analysis import equilibrium as eqm
from antenna_drake.analysis.modal import MIN_SEPARATION_RATIO, home_frequencies_hz
from antenna_drake.analysis.reduced import leg_lumped_masses, reduced_model
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.controllers import WorkspaceControllerConfig, choose_controller
from antenna_drake.config.health import HealthLimits
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.control.actuators import add_actuator_drive, selection_matrix
from antenna_drake.control.controllers import build_controller, make_context
from antenna_drake.control.controllers.base import COMMAND_PORT
from antenna_drake.control.sensor_table import sensor_ports
from antenna_drake.control.sensors import SENSOR_PORTS, SensorSuite  # noqa: F401 (SENSOR_PORTS: its import path)
from antenna_drake.control.trajectory import TRAJECTORY_PORTS, Maneuver, add_trajectory_source
from antenna_drake.control.wind import WindConfig, WindLoad
from antenna_drake.plant import AntennaPlant, build_plant
from antenna_drake.rotations import pose_error, rpy_equivalent_error

#: Smallest bushing stiffness of a closed-loop plant, as a multiple of the leg stiffness (a joint not softer
#: than the leg it closes; the plausibility checks refuse a scenario bushing softer than the legs).
MIN_BUSHING_TO_LEG_STIFFNESS = 1.0
#: Largest relative lowering of a locked-actuator mode by the bushings' compliance that the closed-loop
#: bushing is sized for (1): half the 0.1 % the leg model is held to against the rigid loop.
CLOSURE_MODE_TOLERANCE = 8.0e-4
#: The same for the fast mode (``--fast``), which trades accuracy for speed: 1 %.
FAST_CLOSURE_MODE_TOLERANCE = 1.0e-2


def closure_frequency_error(scenario, bushing_stiffness_n_per_m: float) -> np.ndarray:
    """Estimated relative lowering (1) of each of the six rigid-loop modes by bushings of stiffness k_b (N/m).

    In the series-elastic plant the bushing at B_i carries only the leg's own inertia (the leg spring
    joins the nut to B_i directly), so by Rayleigh's quotient each mode (frequency w, platform shape
    xi, mass matrix M) is lowered by about ``1/2 w^2 sum_i |M_Bi x_Bi|^2 / (k_b xi^T M xi)``, with
    ``M_Bi`` the leg's kinetic lumping at B_i and ``x_Bi`` the motion of B_i
    (:func:`antenna_drake.analysis.reduced.reduced_model`, initial position). Inversely proportional to k_b.
    """
    red = reduced_model(scenario, scenario.home_pose)
    w2, Phi = red.frequencies_hz, red.mode_shapes
    w2 = (2 * np.pi * w2) ** 2
    M_B, T = leg_lumped_masses(scenario, scenario.home_pose)  # (6, 3, 3), (6, 3, 6)
    f_B = np.einsum("kij,kjl,lm->mki", M_B, T, Phi)  # (mode, leg, 3): M_Bi x_Bi per unit modal amplitude
    num = np.einsum("mki,mki->m", f_B, f_B)
    den = np.einsum("im,ij,jm->m", Phi, red.M, Phi)
    return 0.5 * np.maximum(w2, 0.0) * num / (float(bushing_stiffness_n_per_m) * den)


def closed_loop_bushing_stiffness(scenario, series_elastic: bool = True,
                                  tolerance: float = CLOSURE_MODE_TOLERANCE) -> float:
    """Bushing stiffness (N/m) of the closed-loop plant, chosen from the model.

    Series-elastic legs: the softest bushing (fewest explicit steps) that lowers no locked-actuator
    mode by more than ``tolerance`` (:func:`closure_frequency_error`; default ``CLOSURE_MODE_TOLERANCE``), and at least
    ``MIN_BUSHING_TO_LEG_STIFFNESS`` times the leg stiffness. The leg spring is not in series with
    the bushing (:mod:`antenna_drake.plant`), so the bushing changes no static deflection; light
    platforms (where the legs' inertia is a larger share) get stiffer bushings.

    Locked-actuator legs (the spring on the leg joint, in series with the bushing's closure of the
    piston): the separation rule, the lowest closure mode ``sqrt(k_b / m_u)`` at least
    ``MIN_SEPARATION_RATIO`` (20) times the highest locked-actuator mode.
    """
    k = float(scenario.legs.stiffness_n_per_m)
    if series_elastic:
        k0 = MIN_BUSHING_TO_LEG_STIFFNESS * k
        e0 = float(np.max(closure_frequency_error(scenario, k0)))
        return float(np.clip(max(k0, k0 * e0 / float(tolerance)), 1e6, 1e13))

    f_max = float(home_frequencies_hz(scenario)[-1])
    S = float(scenario.upper_link.mass_kg) * (2 * np.pi * MIN_SEPARATION_RATIO * f_max) ** 2
    return float(np.clip(max(S, 2.0 * k), 1e6, 1e13))


def with_structural_damping(scenario, damping_ratio: float):
    """(scenario with leg dampers giving every locked-actuator mode at most ``damping_ratio``, damping N s/m).

    ``c = 2 zeta k / w_max`` (stiffness-proportional damping matched at the
    highest mechanism mode w_max). A scenario whose legs already have damping
    keeps it.
    """
    c0 = float(scenario.legs.damping_n_s_per_m)
    if c0 > 0 or damping_ratio <= 0:
        return scenario, c0
    f_max = float(home_frequencies_hz(scenario)[-1])
    c = 2 * damping_ratio * scenario.legs.stiffness_n_per_m / (2 * np.pi * f_max)
    return dataclasses.replace(scenario, legs=dataclasses.replace(scenario.legs, damping_n_s_per_m=float(c))), c


def with_closed_loop_bushing(scenario, stiffness_n_per_m: float | None = None, series_elastic: bool = True,
                             mode: str = "reference"):
    """(scenario with the closed-loop bushing, its stiffness): damping scaled to keep the closure damping ratio.

    ``mode`` "fast" sizes the bushing for ``FAST_CLOSURE_MODE_TOLERANCE`` instead of ``CLOSURE_MODE_TOLERANCE``.
    """
    tol = FAST_CLOSURE_MODE_TOLERANCE if mode == "fast" else CLOSURE_MODE_TOLERANCE
    k_b = (closed_loop_bushing_stiffness(scenario, series_elastic, tol) if stiffness_n_per_m is None
           else float(stiffness_n_per_m))
    b = scenario.bushing
    if k_b == b.force_stiffness_n_per_m:
        return scenario, k_b
    c_b = b.force_damping_n_s_per_m * np.sqrt(k_b / b.force_stiffness_n_per_m)
    return dataclasses.replace(scenario, bushing=dataclasses.replace(
        b, force_stiffness_n_per_m=k_b, force_damping_n_s_per_m=float(c_b))), k_b


def bushing_deflections_from_state(ap: AntennaPlant, q: np.ndarray, R_WF: np.ndarray | None = None) -> np.ndarray:
    """Bushing deflections (..., 6, 3) m, world: upper-link joint point minus B_i.

    Vectorised over samples of plant positions ``q`` (..., nq): the upper link's
    joint point is ``A_i + l_i s_i(q0, q1)`` with ``l_i`` the leg length and
    ``s_i`` the universal joint's leg axis. ``R_WF``: the universal-joint
    frames (:func:`kinematics.universal_joint_frames`), if precomputed.
    """
    q = np.asarray(q, float)
    g = ap.geometry
    qu = q[..., ap.universal_q_index]  # (..., 6, 2)
    q0, q1 = qu[..., 0], qu[..., 1]
    s_F = np.stack([np.sin(q1), -np.sin(q0) * np.cos(q1), np.cos(q0) * np.cos(q1)], -1)
    R_WF = kin.universal_joint_frames(g) if R_WF is None else R_WF
    s_W = np.einsum("kij,...kj->...ki", R_WF, s_F)
    p_upper = g.p_WA + ap.leg_lengths_from_q(q)[..., None] * s_W
    X = q[..., ap.platform_q_index]
    R = kin.rpy_to_rotation(X[..., 3:])
    p_WB = X[..., None, :3] + np.einsum("...ij,kj->...ki", R, g.p_PB)
    return p_upper - p_WB


class MechanismMonitor(LeafSystem):
    """Signals for inspection, computed from the plant state and the desired pose.

    Input ports: ``plant_state`` (nq + nv), ``desired_pose`` (6, m, rad).
    Output ports: ``tracking_error`` (6: p_d - p in m, then roll/pitch/yaw error
    ``E(rpy_d)^-1 log(R_d R^T)`` in rad), ``leg_lengths`` (6, m),
    ``bushing_deflection`` (18, m, world).
    """

    def __init__(self, ap: AntennaPlant):
        super().__init__()
        self.set_name("monitor")
        self._ap = ap
        nq, nv = ap.plant.num_positions(), ap.plant.num_velocities()
        self._nq = nq
        self._R_WF = kin.universal_joint_frames(ap.geometry)
        self._state = self.DeclareVectorInputPort("plant_state", nq + nv)
        self._desired = self.DeclareVectorInputPort("desired_pose", 6)
        self.DeclareVectorOutputPort("tracking_error", 6, self._calc_error)
        self.DeclareVectorOutputPort("leg_lengths", 6, self._calc_lengths)
        self.DeclareVectorOutputPort("bushing_deflection", 18, self._calc_bushing)

    def _calc_error(self, context, out):
        X = np.asarray(self._state.Eval(context))[self._ap.platform_q_index]
        X_d = np.asarray(self._desired.Eval(context))
        e = pose_error(X_d, X)
        out.SetFromVector(np.r_[e[:3], rpy_equivalent_error(X_d, e)])

    def _calc_lengths(self, context, out):
        out.SetFromVector(self._ap.leg_lengths_from_q(np.asarray(self._state.Eval(context))[: self._nq]))

    def _calc_bushing(self, context, out):
        q = np.asarray(self._state.Eval(context))[: self._nq]
        out.SetFromVector(bushing_deflections_from_state(self._ap, q, self._R_WF).ravel())


class _LogData:
    """One signal's part of the combined log (the interface of Drake's ``VectorLog``)."""

    def __init__(self, log, rows: slice):
        self._log, self._rows = log, rows

    def sample_times(self) -> np.ndarray:
        return self._log.sample_times()

    def data(self) -> np.ndarray:
        return self._log.data()[self._rows]


class SignalLogView:
    """One logged signal of :func:`add_signal_log`; ``FindLog(root_context)`` like a ``VectorLogSink``."""

    def __init__(self, sink, rows: slice):
        self.sink, self.rows = sink, rows

    def FindLog(self, root_context) -> _LogData:  # noqa: N802 - the Drake method name
        return _LogData(self.sink.FindLog(root_context), self.rows)


def add_signal_log(builder, ports: dict, period_s: float) -> dict[str, SignalLogView]:
    """Log every port of ``ports`` (name -> output port) through one Multiplexer and one VectorLogSink.

    One logger instead of one per signal: a single periodic event, which the
    simulator otherwise schedules once per signal at every integrator step.
    Returns name -> :class:`SignalLogView`.
    """
    from pydrake.systems.primitives import Multiplexer

    sizes = [p.size() for p in ports.values()]
    mux = builder.AddSystem(Multiplexer(sizes))
    mux.set_name("logged_signals")
    for i, p in enumerate(ports.values()):
        builder.Connect(p, mux.get_input_port(i))
    sink = LogVectorOutput(mux.get_output_port(), builder, period_s)
    sink.set_name("log")
    bounds = np.r_[0, np.cumsum(sizes)]
    return {name: SignalLogView(sink, slice(int(a), int(b))) for name, a, b in zip(ports, bounds[:-1], bounds[1:])}


@dataclasses.dataclass
class ClosedLoop:
    """The built diagram and handles to its parts."""

    diagram: Any
    plant: AntennaPlant
    trajectory: Any
    controller: Any
    wind: Any
    loggers: dict  # signal name -> VectorLogSink
    monitor: Any
    meshcat_visualizer: Any = None
    sensors: Any = None
    drive: Any = None
    controller_context: Any = None
    exact_state: bool = False
    command_port: Any = None  # the controller's actuator_force_command output port
    health: Any = None  # the HealthMonitor system, when the diagram has one
    control_period_s: float = 1.0e-3  # the controller's sample period, s

    def initialize(self, root_context, X0: np.ndarray | None = None) -> dict:
        """Put the plant at rest at X0 in static equilibrium and every discrete state where it belongs.

        Returns the equilibrium's actuator forces and what the sensors read.
        """
        ap = self.plant
        X0 = ap.geometry.home_pose if X0 is None else np.asarray(X0, float)
        pctx = ap.plant.GetMyMutableContextFromRoot(root_context)
        if ap.series_elastic:
            eq = eqm.solve_equilibrium(ap, pctx, X0)
            u0 = eq.actuator_forces_n
            self.drive.systems["force_loop"].set_initial_output_value(
                self.drive.systems["force_loop"].GetMyMutableContextFromRoot(root_context), 1e-3 * u0)
        else:
            ap.set_pose(pctx, X0)
            u0 = np.zeros(kin.NUM_LEGS)
        x = ap.plant.GetPositionsAndVelocities(pctx)
        readings = {}
        if self.sensors is not None:
            sctx = self.sensors.GetMyMutableContextFromRoot(root_context)
            self.sensors.initialize(sctx, x, u0)
            readings = self.sensors.true_values(x, u0)
        if not self.exact_state and hasattr(self.controller, "initial_state"):
            u_in = {n: self.trajectory.value(n, root_context) for n in TRAJECTORY_PORTS}
            sctx = self.sensors.GetMyContextFromRoot(root_context)
            for n in sensor_ports():
                u_in[n] = np.asarray(self.sensors.GetOutputPort(n).Eval(sctx), float)
            cctx = self.controller.GetMyMutableContextFromRoot(root_context)
            self.controller.set_state(cctx, self.controller.initial_state(u_in))
        return {"actuator_forces_n": u0, "sensors": readings}


def _resolve_controller(scenario, controller):
    return choose_controller(None, controller, scenario.controller)


def build_closed_loop(
    scenario,
    maneuver: Maneuver,
    controller_model=None,
    *,
    controller=None,
    leg_model: str | None = None,
    sensors: SensorsConfig | None = None,
    exact_state: bool = False,
    wind: WindConfig | None = None,
    leg_springs: bool = False,
    coulomb: bool = True,
    log_period_s: float = 1e-3,
    meshcat=None,
    controller_scenario=None,
    disturbance=None,
    health: HealthLimits | None = None,
    sensor_errors=None,
) -> ClosedLoop:
    """Build the closed-loop diagram for ``scenario`` (the simulated plant) and ``maneuver``.

    Parameters
    ----------
    scenario : the simulated mechanism.
    maneuver : the desired motion, starting at ``scenario.home_pose``.
    controller_model : the controller's model (``ClosedFormModel``); default that of
        ``controller_scenario`` (default ``scenario``). Pass a perturbed one for model-error studies.
    controller : a registered controller config (default: the scenario's, else cascade).
    leg_model : "series_elastic" or "ideal_force" (default the scenario's ``leg_model``).
    sensors : sensor suite (default :class:`SensorsConfig`).
    exact_state : ideal_force legs only: the Fig. 11 controller on the exact state (idealised).
    wind : wind load (None for none).
    leg_springs : ideal_force legs only: add the leg springs in parallel with the force sources.
    coulomb : include the actuators' Coulomb friction.
    log_period_s : period of every logger, s.
    meshcat : a ``Meshcat`` instance to visualise and record (None: headless).
    controller_scenario : the mechanism the controller is designed for (default ``scenario``).
    disturbance : a Drake system with output port ``wind_wrench`` (6: [F (N), n about C (N m)],
        world) and optionally an input port ``platform_pose``, used instead of ``wind`` (e.g. a
        sinusoidal test force).
    health : limits of a :class:`~antenna_drake.control.health.HealthMonitor` added to the diagram
        (None: none; ``simulate_closed_loop`` always adds one).
    sensor_errors : what the sensors read wrong (:class:`antenna_drake.control.model_error.SensorErrors`;
        None: exact scale and no thermal growth).
    """
    leg_model = leg_model or scenario.leg_model
    se = leg_model == "series_elastic"
    if exact_state and se:
        from antenna_drake.config.validation import ConfigError

        raise ConfigError("exact_state_feedback applies to leg_model ideal_force only (the idealised plant)")
    ctrl_scenario = scenario if controller_scenario is None else controller_scenario
    model = ClosedFormModel(ctrl_scenario) if controller_model is None else controller_model
    ctrl_cfg = _resolve_controller(scenario, controller)
    sensors = SensorsConfig() if sensors is None else sensors

    builder = DiagramBuilder()
    ap = build_plant(scenario, builder, leg_springs=leg_springs and not se, series_elastic=se)
    plant = ap.plant
    nq, nv = plant.num_positions(), plant.num_velocities()
    state_port = plant.get_state_output_port()
    period = float(ctrl_cfg.control_period_s)
    traj = add_trajectory_source(builder, maneuver, scenario.home_pose, period)

    drive = add_actuator_drive(builder, ap, coulomb=coulomb) if se else None
    applied_port = drive.applied_force_output if drive is not None else None
    sensor_sys = builder.AddSystem(SensorSuite(ap, sensors, sensor_errors))
    builder.Connect(state_port, sensor_sys.GetInputPort("plant_state"))

    cctx = None
    if exact_state:
        from antenna_drake.control.controller import WorkspaceController

        cfg = ctrl_cfg if isinstance(ctrl_cfg, WorkspaceControllerConfig) else WorkspaceControllerConfig()
        ctrl = builder.AddSystem(WorkspaceController(model, cfg, scenario.legs.force_limit_n))
        pose = builder.AddSystem(MatrixGain(selection_matrix(ap.platform_q_index, nq + nv)))
        pose.set_name("platform_pose")
        twist = builder.AddSystem(MatrixGain(selection_matrix(nq + ap.platform_v_index, nq + nv)))
        twist.set_name("platform_twist")
        builder.Connect(state_port, pose.get_input_port())
        builder.Connect(state_port, twist.get_input_port())
        builder.Connect(pose.get_output_port(), ctrl.GetInputPort("platform_pose"))
        builder.Connect(twist.get_output_port(), ctrl.GetInputPort("platform_twist"))
        command = ctrl.GetOutputPort("actuator_forces")
    else:
        cctx = make_context(ctrl_scenario, model, period, se, scenario.home_pose, sensors, maneuver)
        ctrl = builder.AddSystem(build_controller(ctrl_cfg, cctx))
        command = ctrl.GetOutputPort(COMMAND_PORT)
        for name in sensor_ports():
            if ctrl.HasInputPort(name):
                builder.Connect(sensor_sys.GetOutputPort(name), ctrl.GetInputPort(name))
    for name in ("desired_pose", "desired_twist", "desired_acceleration"):
        if ctrl.HasInputPort(name):
            builder.Connect(traj.GetOutputPort(name), ctrl.GetInputPort(name))
    if drive is not None:
        builder.Connect(command, drive.command_input)
    else:
        builder.Connect(command, plant.get_actuation_input_port())
        applied_port = command
    builder.Connect(applied_port, sensor_sys.GetInputPort("actuator_force"))

    health_sys = None
    if health is not None:
        from antenna_drake.control.health import HealthMonitor

        health_sys = builder.AddSystem(HealthMonitor(ap, health))
        builder.Connect(state_port, health_sys.GetInputPort("plant_state"))
        builder.Connect(command, health_sys.GetInputPort("actuator_force_command"))

    monitor = builder.AddSystem(MechanismMonitor(ap))
    builder.Connect(state_port, monitor.GetInputPort("plant_state"))
    builder.Connect(traj.GetOutputPort("desired_pose"), monitor.GetInputPort("desired_pose"))

    logged = {"desired_pose": traj.GetOutputPort("desired_pose"), "plant_state": state_port,
              "actuator_force_command": command, "applied_actuator_force": applied_port}
    logged.update({n: sensor_sys.GetOutputPort(n) for n in sensor_ports()})
    if ctrl.HasOutputPort("estimated_pose"):
        logged["estimated_pose"] = ctrl.GetOutputPort("estimated_pose")
    if ctrl.HasOutputPort("saturated"):
        logged["saturated"] = ctrl.GetOutputPort("saturated")
    exported = {**logged, "desired_twist": traj.GetOutputPort("desired_twist"),
                "desired_acceleration": traj.GetOutputPort("desired_acceleration"),
                "tracking_error": monitor.GetOutputPort("tracking_error"),
                "leg_lengths": monitor.GetOutputPort("leg_lengths"),
                "bushing_deflection": monitor.GetOutputPort("bushing_deflection")}
    wind_sys = None
    if wind is not None or disturbance is not None:
        if disturbance is None:
            assert wind is not None
            disturbance = WindLoad(wind, period)
        wind_sys = builder.AddSystem(disturbance)
        if wind_sys.HasInputPort("platform_pose"):
            pose_sel = builder.AddSystem(MatrixGain(selection_matrix(ap.platform_q_index, nq + nv)))
            pose_sel.set_name("wind_platform_pose")
            builder.Connect(state_port, pose_sel.get_input_port())
            builder.Connect(pose_sel.get_output_port(), wind_sys.GetInputPort("platform_pose"))
        # The platform joint's generalized forces are [torque about C, force] in world,
        # power-conjugate to its velocities [w_WP_W, v_WC_W]: a constant map from the wrench.
        to_generalized = builder.AddSystem(MatrixGain(selection_matrix(ap.platform_v_index, nv).T))
        to_generalized.set_name("wind_to_generalized_force")
        builder.Connect(wind_sys.GetOutputPort("wind_wrench"), to_generalized.get_input_port())
        builder.Connect(to_generalized.get_output_port(), plant.get_applied_generalized_force_input_port())
        if ctrl.HasInputPort("disturbance_wrench"):
            builder.Connect(wind_sys.GetOutputPort("wind_wrench"), ctrl.GetInputPort("disturbance_wrench"))
        logged["wind_wrench"] = exported["wind_wrench"] = wind_sys.GetOutputPort("wind_wrench")
    for name, port in exported.items():
        builder.ExportOutput(port, name)
    loggers = add_signal_log(builder, logged, log_period_s)

    vis = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        vis = MeshcatVisualizer.AddToBuilder(builder, ap.scene_graph, meshcat,
                                             MeshcatVisualizerParams(publish_period=1.0 / 32.0))  # exact in binary: no lost frame
    diagram = builder.Build()
    diagram.set_name(f"closed_loop_{scenario.name}_{maneuver.name}")
    return ClosedLoop(diagram, ap, traj, ctrl, wind_sys, loggers, monitor, vis, sensor_sys, drive, cctx,
                      exact_state, command, health_sys, period)

