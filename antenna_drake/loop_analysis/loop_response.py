"""Time-domain responses of the sampled closed loop along a maneuver: wind and sensor-noise inputs.

The exact sampled-loop model of :mod:`antenna_drake.loop_analysis.loop` holds at one
pose. Along a slew the loop changes with the pose (leg directions, the
Jacobian that maps the pointing integral to the legs): the response to a wind
wrench at the end of the ``paper`` maneuver is several times the response at
the initial position, mostly in roll. :class:`PathLoop` is the loop frozen at
a few poses ``X_i = X_0 + s_i delta`` along the maneuver (``s_i`` fractions of
the move, the nodes) and interpolated linearly in the maneuver's time law
``s(t)`` between them, a linear time-varying model (LTV)::

    x[k+1] = A(s_k) x[k] + B_w(s_k) w[k] + B_n n[k],    e[k] = -C_rpy x[k]

``w`` the wind wrench ``[F (N), n about C (N m)]`` (world, held over each
period like the simulated load), ``n`` the sensor errors added to the 12
readings (6 encoders in m, 6 load cells in N) when they are sampled, ``e``
the pointing error (desired minus true roll, pitch and yaw, rad: the
simulation's sign). The plant state is the deviation from the motion without
these inputs; velocity-dependent terms of the moving operating point are left
out (the slew is slow: 0.16 rad/s at most).

Accuracy (measured, ``paper_calibrated``, cascade, ``paper`` maneuver, steady
20 m/s wind, simulation without Coulomb friction): the pitch response agrees
with the simulated one to 0.04 % at every node count; the roll response that
appears during the slew is missed by one node (the loop at the initial
position), within 2 % of its peak with 2 nodes, 1.2 % with 3 and 0.3 % with 5
(:data:`DEFAULT_NODES`). Switching between the frozen models instead of
interpolating them is much worse (jumps excite the loop).

The recursion over time samples is sequential by nature (as in
``scipy.signal.dlsim``); it is vectorised over any number of input cases
(wind speeds, seeds) and costs a few tens of milliseconds for a 2 s run.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.control.trajectory import evaluate_maneuver, get_maneuver, quintic_profile
from antenna_drake.loop_analysis.loop import build_loop_model, discrete_loop

#: Maneuver fractions at which the loop is linearised by default.
DEFAULT_NODES = (0.0, 0.25, 0.5, 0.75, 1.0)


@dataclasses.dataclass
class PathLoop:
    """The sampled loop frozen at poses along a maneuver (see the module docstring).

    Attributes
    ----------
    nodes : (M,) maneuver fractions s_i of the frozen models, increasing, in [0, 1].
    A, B_w : (M, n, n), (M, n, 6) loop matrices at the nodes.
    B_n : (n, 12) sensor-error input (encoders m, load cells N), the same at every node.
    C_rpy : (3, n) true roll, pitch, yaw deviation (rad).
    T : control period, s.
    loops : the :class:`~antenna_drake.loop_analysis.loop.DiscreteLoop` of each node.
    maneuver : the maneuver; home_pose : its start pose.
    gains : the controller's gains at the first node (derived or given).
    """

    nodes: np.ndarray
    A: np.ndarray
    B_w: np.ndarray
    B_n: np.ndarray
    C_rpy: np.ndarray
    T: float
    loops: list
    maneuver: Any
    home_pose: np.ndarray
    gains: dict

    @property
    def spectral_radius(self) -> np.ndarray:
        """max |eig A| at each node (< 1: that frozen loop is stable)."""
        return np.array([np.max(np.abs(np.linalg.eigvals(a))) for a in self.A])

    def stability(self, tol: float = 1e-9) -> tuple[float, int]:
        """(max |eig A| over the nodes without the eigenvalues at exactly 1, how many are at 1 per node).

        Eigenvalues exactly at 1 belong to integrator states that nothing drives (the pointing
        integral of a cascade without integral action keeps its state): they do not grow.
        """
        z = np.concatenate([np.linalg.eigvals(a) for a in self.A])
        at_one = np.abs(z - 1.0) < tol
        rest = np.abs(z[~at_one])
        return float(rest.max()) if rest.size else 0.0, int(at_one.sum()) // len(self.nodes)

    def maneuver_fraction(self, t_s: np.ndarray) -> np.ndarray:
        """s(t) of the maneuver's time law at times t (s): 0 at the start, 1 after the move."""
        return quintic_profile(np.asarray(t_s, float), self.maneuver.move_duration_s)[0]

    def desired_poses(self, t_s: np.ndarray) -> np.ndarray:
        """X_d(t) (N, 6), m and rad."""
        return evaluate_maneuver(self.maneuver, self.home_pose, np.asarray(t_s, float))[0]

    def response(self, t_s, wrench_W=None, sensor_errors=None) -> np.ndarray:
        """Pointing error e[k] (N, 3[, K]) rad, desired minus true roll/pitch/yaw, from rest at t_0.

        Parameters
        ----------
        t_s : (N,) sample times, s, spaced by the control period.
        wrench_W : (N, 6[, K]) wind wrench held over each period, N and N m (world, about C); None: none.
        sensor_errors : (N, 12[, K]) errors added to the readings sampled at t_k (m, N); None: none.
        """
        t = np.asarray(t_s, float)
        N = t.size
        given = [a for a in (wrench_W, sensor_errors) if a is not None]
        if not given:
            raise ValueError("give wrench_W or sensor_errors")
        batch = np.ndim(given[0]) == 3
        K = np.shape(given[0])[2] if batch else 1
        w = None if wrench_W is None else np.asarray(wrench_W, float).reshape(N, 6, K)
        v = None if sensor_errors is None else np.asarray(sensor_errors, float).reshape(N, self.B_n.shape[1], K)
        i, lam = self._segments(self.maneuver_fraction(t))
        last = len(self.nodes) - 1
        dA = self.A[np.minimum(np.arange(last + 1) + 1, last)] - self.A  # per node: A_{i+1} - A_i
        dB = self.B_w[np.minimum(np.arange(last + 1) + 1, last)] - self.B_w
        x = np.zeros((self.A.shape[1], K))
        out = np.empty((N, 3, K))
        for k in range(N):  # the state recursion (sequential); vectorised over the K cases
            out[k] = self.C_rpy @ x
            j, a = i[k], lam[k]
            nxt = self.A[j] @ x + a * (dA[j] @ x)
            if w is not None:
                nxt += self.B_w[j] @ w[k] + a * (dB[j] @ w[k])
            if v is not None:
                nxt += self.B_n @ v[k]
            x = nxt
        out = -out
        return out if batch else out[:, :, 0]

    def _segments(self, s: np.ndarray):
        """Node index i (N,) and interpolation weight lam (N,) in [0, 1] for maneuver fractions s."""
        nodes = self.nodes
        if nodes.size == 1:
            return np.zeros(s.size, int), np.zeros(s.size)
        i = np.clip(np.searchsorted(nodes, s, side="right") - 1, 0, nodes.size - 2)
        lam = np.clip((s - nodes[i]) / (nodes[i + 1] - nodes[i]), 0.0, 1.0)
        return i, lam


def noise_input_matrix(loop) -> np.ndarray:
    """B_n (n, 12) of a :class:`~antenna_drake.loop_analysis.loop.DiscreteLoop`: errors on the sampled readings.

    The readings enter the newest block of the sensor delay line (state
    layout of :meth:`DiscreteLoop.matrices`).
    """
    n_p, n_z, n_c = loop.sizes
    n_y = 2 * kin.NUM_LEGS  # encoders, then load cells
    B = np.zeros((n_p + n_z + n_c, n_y))
    r0 = n_p + (loop.latency - 1) * n_y
    B[r0:r0 + n_y] = np.eye(n_y)
    return B


def build_path_loop(scenario, maneuver, controller=None, *, sensors=None, model_scale: float = 1.0,
                    nodes=DEFAULT_NODES, structural_damping_ratio: float = 0.02,
                    bushing_stiffness_n_per_m: float | None = None) -> PathLoop:
    """The loop of ``simulate`` (same plant, bushings, damping, controller and model) frozen along ``maneuver``.

    Parameters
    ----------
    scenario : the simulated mechanism.
    maneuver : a :class:`~antenna_drake.config.maneuver.Maneuver` or a shipped maneuver name.
    controller : a controller config (None: the scenario's, else cascade).
    sensors : the sensors (their rates and latency enter the loop; noise does not).
    model_scale : the controller's platform/payload mass and inertia factor (its gains follow its model).
    nodes : maneuver fractions of the frozen models (one node: an LTI model at that pose).
    """

    man = get_maneuver(maneuver) if isinstance(maneuver, str) else maneuver
    nodes_a = np.asarray(sorted(float(v) for v in nodes))
    if nodes_a.size == 0 or nodes_a[0] < 0 or nodes_a[-1] > 1:
        raise ValueError(f"nodes {list(nodes)} must be maneuver fractions in [0, 1]")
    loops, mats = [], []
    gains: dict = {}
    for f in nodes_a:
        X = scenario.home_pose + f * man.delta
        cl, ctx, _ = build_loop_model(scenario, controller, sensors=sensors, model_scale=model_scale,
                                      structural_damping_ratio=structural_damping_ratio,
                                      bushing_stiffness_n_per_m=bushing_stiffness_n_per_m,
                                      pose=None if f == 0.0 else X)
        lp = discrete_loop(cl, ctx)
        if not gains and hasattr(cl.controller, "gains"):
            gains = dict(cl.controller.gains())
        loops.append(lp)
        mats.append(lp.matrices())
    A = np.stack([m[0] for m in mats])
    B_w = np.stack([m[1] for m in mats])
    C_rpy = mats[0][3][3:]
    return PathLoop(nodes_a, A, B_w, noise_input_matrix(loops[0]), C_rpy, loops[0].T, loops, man,
                    np.asarray(scenario.home_pose, float), gains)


def stationary_std(A: np.ndarray, B: np.ndarray, C: np.ndarray, input_std, tol: float = 1e-12) -> np.ndarray:
    """Standard deviation (p,) of y = C x of a stable x[k+1] = A x[k] + B n[k] driven by white n of std ``input_std``.

    The state covariance P = sum_k A^k B S B^T A^kT by the squared Smith
    iteration (P <- P + A^m P A^mT, A^m <- A^2m): robust where a Lyapunov
    solver loses digits on the loop's mixed units (m, N, rad).
    """
    S = np.diag(np.broadcast_to(np.asarray(input_std, float), (B.shape[1],)) ** 2)
    P = B @ S @ B.T
    Am = np.asarray(A, float)
    for _ in range(40):
        if np.max(np.abs(Am)) < tol:
            break
        P = P + Am @ P @ Am.T
        Am = Am @ Am
    else:
        raise ValueError("stationary_std: the loop is not stable (A^(2^40) has not vanished)")
    return np.sqrt(np.maximum(np.diag(C @ P @ C.T), 0.0))


def sensor_error_std(sensors) -> np.ndarray:
    """Standard deviation (12,) of the reading errors: white noise and quantisation, encoders (m) then load cells (N).

    Quantisation is taken as white and uniform over one step (variance
    step^2 / 12: assumed; it holds while the reading moves over many steps,
    as during a slew), independent of the noise.
    """
    e, lc = sensors.encoders, sensors.load_cells
    on = 1.0 if sensors.noise else 0.0
    enc = np.sqrt(on * e.noise_std_m**2 + e.resolution_m**2 / 12.0)
    cell = np.sqrt(on * lc.noise_std_n**2 + lc.resolution_n**2 / 12.0)
    return np.r_[np.full(kin.NUM_LEGS, enc), np.full(kin.NUM_LEGS, cell)]
