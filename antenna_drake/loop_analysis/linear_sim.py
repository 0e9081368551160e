"""The linear mode: the exact sampled closed loop linearized along the trajectory, stepped at the control rate.

Model
-----
The loop of :mod:`antenna_drake.loop_analysis.loop` (plant and drives discretized with a zero-order hold,
the sensors' delay line, the controller's own linearization) is frozen at rest at poses ``X_i`` along the
path (the nodes, :func:`path_nodes`: one every ``node_spacing_deg`` of attitude change). Between nodes its
matrices are interpolated linearly in the path parameter ``p`` (the maneuver's ``s(t)``, or the time of a
sampled path such as a satellite pass), and the operating point ``xi_0(p)`` (the whole loop state at rest
at ``X(p)``: plant positions, drive forces, sensor readings, controller state) by a cubic spline through
the nodes. With ``chi = xi - xi_0(p_k)`` the deviation from the moving operating point::

    chi[k+1] = A(p_k) chi[k] + B_r(p_k) (r[k] - r_0(p_k)) + B_w(p_k) w[k] + B_n n[k]
               + c(p_k) + xi_0(p_k) - xi_0(p_{k+1})

``r`` the reference the controller reads (desired pose, twist, acceleration; ``r_0 = [X(p), 0, 0]``), ``w``
the wind wrench of the run's wind model on the desired path (the same seeded gusts as the simulation),
``n`` the sensors' errors (noise and quantisation as white noise of the same standard deviation, seeded;
a different realisation from the simulation's). The reference does not enter through a linearization:
the controller's own update is evaluated at the operating point with the run's reference (its
feed-forward is far from linear: it compensates Coulomb friction with ``F_c sat(v / v_s)``). The actuators'
smoothed Coulomb friction ``-F_c sat(v / v_s)`` is split by the commanded nut speed ``v_ref``: a leg
faster than ``v_s`` slides (``-F_c sgn(v_ref)``, a known input), a slower one sits on the ramp (the damper
``-F_c / v_s`` on its nut speed, a state feedback applied in the recursion); both act at the nuts, as in
the simulation. The run starts from the simulation's initial state (at rest
at the path's first pose, the controller initialised with the reference at t = 0).

Left out (the nonlinear terms)
------------------------------
* velocity products: Coriolis and centrifugal forces, the rate of change of the leg directions
  (quadratic in the slew rate);
* the variation of the loop between nodes beyond the linear interpolation of its matrices;
* friction where the actual nut speed is on the other side of ``v_s`` than the commanded one (at the
  start from rest while the reference already moves), the LuGre model's bristle dynamics (the smoothed
  law is used for both models), force saturation, the speed limit, the health checks;
* the wind's dependence on the actual (rather than the desired) attitude; quantisation as a deterministic
  staircase.

Everything is vectorised except the state recursion, which is sequential by nature; it runs in chunks whose
inputs are built in one pass each.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config.maneuver import Maneuver
from antenna_drake.control.diagram import (
    SENSOR_PORTS,
    build_closed_loop,
    with_closed_loop_bushing,
    with_structural_damping,
)
from antenna_drake.control.trajectory import evaluate_maneuver, quintic_profile
from antenna_drake.control.wind import wind_wrench
from antenna_drake.loop_analysis.loop import DiscreteLoop, _plant_linearization, _zoh
from antenna_drake.loop_analysis.loop_response import noise_input_matrix, sensor_error_std
from antenna_drake.pointing import boresight_errors_rad
from antenna_drake.rotations import rpy_to_rotation

#: Default largest attitude change between two nodes, deg.
NODE_SPACING_DEG = 2.0
#: Fewest node intervals along a path that moves (a cubic spline of the operating point needs four nodes).
MIN_NODE_INTERVALS = 3
#: Largest change of the interpolation weight between two nodes over which one loop matrix is held.
LAMBDA_HOLD = 0.01
#: Steps per chunk of the recursion (inputs built per chunk).
CHUNK_STEPS = 20_000
#: What the linear mode leaves out (reported with its results).
LEFT_OUT = ("Coriolis and centrifugal terms (quadratic in the rates)", "loop variation between nodes beyond "
            "linear interpolation", "friction where the actual nut speed is on the other side of v_s than the "
            "commanded one",
            "force saturation and the speed limit", "health checks",
            "wind on the actual rather than the desired attitude", "quantisation other than as white noise")


@dataclasses.dataclass
class PathNodes:
    """Path parameters ``p`` (M,) of the nodes and their poses (M, 6)."""

    p: np.ndarray
    poses: np.ndarray


def _is_path(maneuver) -> bool:
    return hasattr(maneuver, "evaluate")


def path_parameter(maneuver, t_s: np.ndarray) -> np.ndarray:
    """The path parameter at times t: the time itself for a sampled path, the quintic's s(t) otherwise."""
    t = np.asarray(t_s, float)
    if _is_path(maneuver):
        return np.clip(t, 0.0, maneuver.move_duration_s)

    return quintic_profile(t, maneuver.move_duration_s)[0]


def path_nodes(maneuver, home_pose: np.ndarray, node_spacing_deg: float = NODE_SPACING_DEG) -> PathNodes:
    """Nodes along the path, at most ``node_spacing_deg`` of attitude apart (ends included)."""
    if _is_path(maneuver):
        t = maneuver.times_s
        X = maneuver.poses
        R = kin.rpy_to_rotation(X[:, 3:])
        step = np.degrees(np.linalg.norm(kin.rotation_vector(np.swapaxes(R[:-1], 1, 2) @ R[1:]), axis=1))
        along = np.r_[0.0, np.cumsum(step)]
        n = max(int(math.ceil(along[-1] / node_spacing_deg)), MIN_NODE_INTERVALS)
        p = np.interp(np.linspace(0.0, along[-1], n + 1), along, t) if along[-1] > 0 else np.array([0.0, t[-1]])
        return PathNodes(p, maneuver.evaluate(p)[0])
    d = maneuver.delta
    angle = np.degrees(np.linalg.norm(d[3:]))
    n = max(int(math.ceil(angle / node_spacing_deg)), MIN_NODE_INTERVALS if angle > 0 else 1)
    p = np.linspace(0.0, 1.0, n + 1)
    return PathNodes(p, np.asarray(home_pose, float)[None] + p[:, None] * d[None])


@dataclasses.dataclass
class LinearResult:
    """Logs (time along axis 0, as the simulation's) and summary of a linear-mode run."""

    logs: dict
    summary: dict
    nodes: PathNodes
    setup: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class _Node:
    A: np.ndarray  # (n, n)
    B_w: np.ndarray  # (n, 6)
    xi0: np.ndarray  # (n,) the loop state at rest at the node
    xc_start: np.ndarray | None = None  # the controller's initial state for the run's reference at t = 0


class LinearPathModel:
    """The loop frozen at the nodes of a path (module docstring), with the index maps of its outputs."""

    def __init__(self, scenario, maneuver, config, *, node_spacing_deg: float = NODE_SPACING_DEG,
                 controller_scenario=None):

        self.maneuver = maneuver
        self.home_pose = np.asarray(scenario.home_pose, float)
        self.nodes = path_nodes(maneuver, self.home_pose, node_spacing_deg)
        plant_scenario, k_b = with_closed_loop_bushing(scenario, config.bushing_stiffness_n_per_m)
        plant_scenario, c_leg = with_structural_damping(plant_scenario, config.structural_damping_ratio)

        # the loop's systems at rest (a 1 ms hold: the controller tabulates no long reference)
        rest = Maneuver("operating_point", "the loop at rest, linearized at each node", 1e-3)
        cl = build_closed_loop(plant_scenario, rest, controller=config.controller, sensors=config.sensors,
                               leg_model="series_elastic", controller_scenario=controller_scenario)
        if getattr(cl.controller, "_table", None) is not None:
            # The reference computed directly at every node: a tabulated row answers for its pose whatever the
            # twist and acceleration, so the derivatives with respect to them would vanish there.
            cl.controller._table = None
        self.closed_loop = cl
        ctx = cl.diagram.CreateDefaultContext()
        self._loops, self._nut_inputs = [], []
        nodes = []
        for i, X in enumerate(self.nodes.poses):
            nodes.append(self._node(cl, ctx, X, start=(i == 0)))
        loop0 = self._loops[0]
        self.T = loop0.T
        self.n_p, self.n_z, self.n_c = loop0.sizes
        self.A = np.stack([nd.A for nd in nodes])
        self.B_w = np.stack([nd.B_w for nd in nodes])
        self.Gu = np.stack([lp.Gu for lp in self._loops])
        self.G_nut = np.stack(self._nut_inputs)  # (M, n_p, 6): a force at the nuts, held over a period
        self.xi0 = np.stack([nd.xi0 for nd in nodes])
        self.chi_start = np.zeros(self.A.shape[1])
        ic = slice(self.n_p + self.n_z, None)
        self.chi_start[ic] = nodes[0].xc_start - nodes[0].xi0[ic]
        self.B_n = noise_input_matrix(loop0)
        ap = cl.plant
        nq = ap.plant.num_positions()
        self.i_pose = np.asarray(ap.platform_q_index)
        self.i_speed = nq + np.asarray(ap.actuator_v_index)
        self.i_drive = np.arange(self.n_p - kin.NUM_LEGS, self.n_p)
        self.i_command = self.n_p + self.n_z + np.arange(kin.NUM_LEGS)
        self.setup = {"bushing_stiffness_n_per_m": k_b, "leg_damping_n_s_per_m": c_leg,
                      "nodes": int(self.nodes.p.size), "states": int(self.A.shape[1])}

    _loops: list
    _nut_inputs: list

    def _node(self, cl, ctx, X, start: bool) -> _Node:

        cl.initialize(ctx, X)
        ctrl = cl.controller
        sctx = cl.sensors.GetMyContextFromRoot(ctx)
        readings = {n: np.asarray(cl.sensors.GetOutputPort(n).Eval(sctx), float) for n in SENSOR_PORTS}
        z6 = np.zeros(6)
        u_rest = {"desired_pose": np.asarray(X, float), "desired_twist": z6, "desired_acceleration": z6, **readings}
        xc0 = np.asarray(ctrl.initial_state(u_rest), float)
        A_c, Bc, _ = ctrl.linearize(xc0, u_rest)
        Ap, Bu, Bw, Cy, Cp = _plant_linearization(cl, ctx)
        T = float(ctrl.period_s)
        # a force applied directly at the nuts (the drives' output, as friction is): where the drive state enters
        n_d = kin.NUM_LEGS
        B_nut = np.zeros((Ap.shape[0], n_d))
        B_nut[:-n_d] = 1e-3 * Ap[:-n_d, -n_d:]
        Phi, G = _zoh(Ap, np.hstack([Bu, Bw, B_nut]), T)
        self._nut_inputs.append(G[:, 12:])
        G = G[:, :12]
        L = int(cl.sensors.config.encoders.latency_samples)
        zeros = np.zeros((xc0.size, 6))
        By = np.hstack([Bc.get("encoder_leg_lengths", zeros), Bc.get("load_cell_forces", zeros)])
        loop = DiscreteLoop(T, Phi, G[:, :6], G[:, 6:], Cy, Cp, A_c, By, L, np.asarray(X, float))
        self._loops.append(loop)
        A, B_w, _, _, _ = loop.matrices()
        n_p, n_z, n_c = loop.sizes
        ap = cl.plant
        pctx = ap.plant.GetMyContextFromRoot(ctx)
        lag = cl.drive.systems["force_loop"]
        drive_kn = lag.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
        x_p0 = np.r_[ap.plant.GetPositions(pctx), ap.plant.GetVelocities(pctx), drive_kn]
        y0 = np.r_[readings["encoder_leg_lengths"], readings["load_cell_forces"]]
        xi0 = np.r_[x_p0, np.tile(y0, L), xc0]
        node = _Node(A, B_w, xi0)
        if start:
            from antenna_drake.control.trajectory import evaluate_maneuver

            Xd, Vd, Ad = evaluate_maneuver(self.maneuver, self.home_pose, 0.0)
            node.xc_start = np.asarray(ctrl.initial_state({**u_rest, "desired_pose": Xd, "desired_twist": Vd,
                                                           "desired_acceleration": Ad}), float)
        return node


def _segments(nodes_p: np.ndarray, p: np.ndarray):
    if nodes_p.size == 1:
        return np.zeros(p.size, int), np.zeros(p.size)
    i = np.clip(np.searchsorted(nodes_p, p, side="right") - 1, 0, nodes_p.size - 2)
    lam = np.clip((p - nodes_p[i]) / (nodes_p[i + 1] - nodes_p[i]), 0.0, 1.0)
    return i, lam


def _interp_apply(M: np.ndarray, dM: np.ndarray, seg: np.ndarray, lam: np.ndarray, u: np.ndarray) -> np.ndarray:
    """rows k: (M[seg_k] + lam_k dM[seg_k]) @ u_k. M (S, n, m), u (K, m) -> (K, n); ``seg`` non-decreasing."""
    out = np.empty((u.shape[0], M.shape[1]))
    cuts = np.flatnonzero(np.diff(seg)) + 1
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, seg.size]):
        j = seg[a]
        out[a:b] = u[a:b] @ M[j].T
        out[a:b] += lam[a:b, None] * (u[a:b] @ dM[j].T)
    return out


#: The reference response (one Python controller update) is evaluated every period for a rest-to-rest
#: maneuver of up to REFERENCE_EVERY_STEP_MAX periods (its friction feed-forward switches within
#: milliseconds at the start), every REFERENCE_STRIDE_PATH periods along a sampled path (a pass: smooth
#: over 10 ms), and every REFERENCE_STRIDE periods beyond REFERENCE_EVERY_STEP_MAX (long runs), its
#: difference from the operating point's controller state interpolated linearly in between.
REFERENCE_EVERY_STEP_MAX = 20_000
REFERENCE_STRIDE_PATH = 10
REFERENCE_STRIDE = 100


def _reference_response(m, maneuver, t: np.ndarray, xi0_spline):
    """(times, G - xc0): the controller's next state at the operating point with the run's reference, less
    the operating point's controller state (smooth along the path, so it interpolates well)."""
    if t.size > REFERENCE_EVERY_STEP_MAX:
        stride = REFERENCE_STRIDE
    else:
        stride = REFERENCE_STRIDE_PATH if _is_path(maneuver) else 1
    ts = t[::stride]
    if ts[-1] != t[-1]:
        ts = np.r_[ts, t[-1]]
    p = path_parameter(maneuver, ts)
    xi0 = xi0_spline(p) if xi0_spline is not None else np.tile(m.xi0[0], (ts.size, 1))
    Xd, Vd, Ad = evaluate_maneuver(maneuver, m.home_pose, ts)
    ic0, iz0 = m.n_p + m.n_z, m.n_p
    ctrl = m.closed_loop.controller
    out = np.empty((ts.size, m.n_c))
    for k in range(ts.size):  # the controller's own (Python) update, once per reference sample
        u = {"desired_pose": Xd[k], "desired_twist": Vd[k], "desired_acceleration": Ad[k],
             "encoder_leg_lengths": xi0[k, iz0:iz0 + 6], "load_cell_forces": xi0[k, iz0 + 6:iz0 + 12]}
        out[k] = ctrl.update(xi0[k, ic0:].copy(), u, 0.0) - xi0[k, ic0:]
    return ts, out


def _interp_rows(ts: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of the rows ``values`` (K, m) given at ``ts`` onto ``t``."""
    if ts.size == 1:
        return np.tile(values[0], (t.size, 1))
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, ts.size - 2)
    w = np.clip((t - ts[i]) / (ts[i + 1] - ts[i]), 0.0, 1.0)[:, None]
    return values[i] + w * (values[i + 1] - values[i])


def simulate_linear(scenario, maneuver, config, *, controller_scenario=None, model: LinearPathModel | None = None,
                    node_spacing_deg: float = NODE_SPACING_DEG, progress=None) -> LinearResult:
    """Run the linear mode of ``maneuver`` (a :class:`~antenna_drake.config.maneuver.Maneuver` or a sampled path).

    ``config``: the run's SimulationConfig (duration, controller, sensors, wind, damping, bushing). Returns
    logs named as the simulation's (``time_s``, ``desired_pose``, ``platform_pose``, ``actuator_forces_n``,
    ``commanded_forces_n``, ``actuator_speed_m_s``) at the control period, and a summary with
    ``wall_time_s``, ``real_time_factor`` and ``left_out`` (the nonlinear terms not modelled).
    """
    from scipy.interpolate import CubicSpline


    wall0 = time.perf_counter()
    if (config.leg_model or scenario.leg_model) != "series_elastic":
        raise ValueError("the linear mode needs series-elastic legs (leg_model: series_elastic)")
    m = model or LinearPathModel(scenario, maneuver, config, node_spacing_deg=node_spacing_deg,
                                 controller_scenario=controller_scenario)
    build_s = time.perf_counter() - wall0
    duration = maneuver.move_duration_s if config.duration_s is None else float(config.duration_s)
    T = m.T
    N = int(math.floor(duration / T + 1e-9)) + 1  # samples at k T <= duration, as the simulation logs them
    t = np.arange(N) * T
    nodes_p = m.nodes.p
    last = nodes_p.size - 1
    nxt = np.minimum(np.arange(last + 1) + 1, last)
    dA = m.A[nxt] - m.A
    xi0_spline = CubicSpline(nodes_p, m.xi0, axis=0) if nodes_p.size > 1 else None
    n = m.A.shape[1]
    noise_std = sensor_error_std(config.sensors)
    rng = np.random.default_rng(config.sensors.seed)
    logs = {k: np.empty((N, 6)) for k in ("desired_pose", "platform_pose", "actuator_forces_n",
                                           "commanded_forces_n", "actuator_speed_m_s")}
    ic = slice(m.n_p + m.n_z, n)
    # (M, n, 18): the inputs' matrices side by side (drive commands and nut forces act on the plant rows)
    B_in = np.zeros((m.A.shape[0], n, 18))
    B_in[:, :m.n_p, :6] = m.Gu
    B_in[:, :, 6:12] = m.B_w
    B_in[:, :m.n_p, 12:] = m.G_nut
    dB_in = B_in[nxt] - B_in
    i_speed, n_p = m.i_speed, m.n_p
    geometry = scenario.geometry()
    fc = float(scenario.actuator.coulomb_friction_n) if config.coulomb_friction else 0.0
    vs = float(scenario.actuator.coulomb_smoothing_speed_m_s)
    w_ref = time.perf_counter()
    t_ref, G_ref = _reference_response(m, maneuver, t, xi0_spline)
    reference_s = time.perf_counter() - w_ref
    x = m.chi_start.copy()
    for a in range(0, N, CHUNK_STEPS):
        b = min(a + CHUNK_STEPS, N)
        tk = t[a:b]
        p_ext = path_parameter(maneuver, np.r_[tk, tk[-1] + T])  # the chunk's steps and the one after
        p = p_ext[:-1]
        Xd, Vd, Ad = evaluate_maneuver(maneuver, m.home_pose, tk)
        if xi0_spline is not None:
            xi_ext = xi0_spline(p_ext)
            xi0, xi1 = xi_ext[:-1], xi_ext[1:]
        else:
            xi0 = xi1 = np.tile(m.xi0[0], (b - a, 1))
        seg, lam = _segments(nodes_p, p)
        f = xi0 - xi1
        # the controller's exact answer to the reference at the operating point (its nonlinear feed-forward)
        G = _interp_rows(t_ref, G_ref, tk) + xi0[:, ic]
        f[:, ic] = G - xi1[:, ic]
        # the inputs, in one product: drive commands' deviation, wind wrench, friction sliding at the nuts
        u_in = np.zeros((b - a, 18))
        u_in[:, :6] = G[:, :kin.NUM_LEGS] - 1e3 * xi0[:, m.i_drive]
        if config.wind is not None:
            u_in[:, 6:12] = wind_wrench(config.wind, Xd, tk)
        band = np.zeros((b - a, kin.NUM_LEGS))
        sliding = np.zeros((b - a, kin.NUM_LEGS))
        if fc > 0:  # Coulomb friction: sliding at the commanded nut speed, a damper F_c / v_s inside +-v_s
            v_ref = kin.leg_rates(geometry, Xd, Vd).length_rates
            slow = np.abs(v_ref) < vs
            sliding = np.where(slow, 0.0, -fc * np.sign(v_ref))
            u_in[:, 12:] = sliding
            band = np.where(slow, -fc / vs, 0.0)
        f += _interp_apply(B_in, dB_in, seg, lam, u_in)
        if np.any(noise_std > 0):
            f += (rng.standard_normal((b - a, noise_std.size)) * noise_std) @ m.B_n.T
        chi = np.empty((b - a, n))
        # Blocks of steps with one loop matrix: a new one where the segment or the friction pattern changes or
        # the interpolation weight has moved by LAMBDA_HOLD (the matrix then differs from the exactly
        # interpolated one by at most LAMBDA_HOLD of the difference between two neighbouring nodes).
        key = np.c_[seg, np.floor(lam / LAMBDA_HOLD), band]
        starts = np.r_[0, np.flatnonzero(np.any(key[1:] != key[:-1], axis=1)) + 1]
        for k0, k1 in zip(starts, np.r_[starts[1:], b - a]):
            j = seg[k0]
            A_k = m.A[j] + lam[k0] * dA[j]
            if band[k0].any():  # the friction damper of the legs slower than v_s, on their nut speed
                A_k[:n_p, i_speed] += m.G_nut[j] * band[k0][None, :]
            for k in range(k0, k1):  # the state recursion (sequential)
                chi[k] = x
                x = A_k @ x
                x += f[k]
        absolute = xi0 + chi
        logs["desired_pose"][a:b] = Xd
        logs["platform_pose"][a:b] = absolute[:, m.i_pose]
        # the force at the nuts, friction included (as the simulation logs it)
        logs["actuator_forces_n"][a:b] = 1e3 * absolute[:, m.i_drive] + sliding + band * absolute[:, m.i_speed]
        logs["commanded_forces_n"][a:b] = absolute[:, m.i_command]
        logs["actuator_speed_m_s"][a:b] = absolute[:, m.i_speed]
        if progress is not None:
            progress(float(t[b - 1]), duration)
    logs["time_s"] = t
    wall = time.perf_counter() - wall0
    forces = logs["actuator_forces_n"]
    summary = {"simulated_time_s": float(duration), "wall_time_s": wall, "model_build_s": build_s,
               "reference_s": reference_s, "stepping_s": wall - build_s - reference_s,
               "real_time_factor": float(duration / wall) if wall > 0 else math.inf,
               "max_actuator_force_n": float(np.max(np.abs(forces))),
               "max_actuator_speed_m_s": float(np.max(np.abs(logs["actuator_speed_m_s"]))),
               "saturated": bool(np.any(np.abs(logs["commanded_forces_n"]) > scenario.legs.force_limit_n)),
               "complete": True, "model": "linear", "left_out": list(LEFT_OUT), **m.setup}
    return LinearResult(logs, summary, m.nodes, m.setup)


def compare_with_full(full_logs: dict, linear_logs: dict, axis_P=(0.0, 0.0, 1.0)) -> dict:
    """Boresight errors of the two runs on their common samples: maxima, the largest difference and when.

    ``departure_fraction`` = max |e_linear - e_full| / max e_full (the validation's figure).
    """

    def err(lg):
        return np.degrees(boresight_errors_rad(rpy_to_rotation(lg["desired_pose"][:, 3:]),
                                               rpy_to_rotation(lg["platform_pose"][:, 3:]), axis_P)[0])

    tf, tl = np.asarray(full_logs["time_s"]), np.asarray(linear_logs["time_s"])
    ef = err(full_logs)
    el = np.interp(tf, tl, err(linear_logs))
    d = np.abs(el - ef)
    k = int(np.argmax(d))
    ff = np.max(np.abs(full_logs["actuator_forces_n"]))
    fl = np.max(np.abs(linear_logs["actuator_forces_n"]))
    return {"max_boresight_full_deg": float(ef.max()), "max_boresight_linear_deg": float(el.max()),
            "max_difference_deg": float(d[k]), "max_difference_time_s": float(tf[k]),
            "departure_fraction": float(d[k] / ef.max()) if ef.max() > 0 else math.inf,
            "max_relative_difference": float(abs(el.max() - ef.max()) / ef.max()) if ef.max() > 0 else math.inf,
            "max_force_full_n": float(ff), "max_force_linear_n": float(fl)}


__all__: list[Any] = ["LinearPathModel", "LinearResult", "simulate_linear", "compare_with_full", "path_nodes",
                      "LEFT_OUT", "NODE_SPACING_DEG"]
