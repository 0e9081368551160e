"""Closed-loop linear analysis: the sampled controller around the series-elastic plant.

Model (exact for the linear, sampled loop; Coulomb friction, quantisation and
noise left out)::

    plant + drives (continuous)  --Drake Linearize-->  dx/dt = A x + B_u u + B_w w,  y = C x
    zero-order hold at T         --matrix exponential-->  x[k+1] = Phi x[k] + G_u u[k] + G_w w[k]
    sensors                       y_meas[k] = y[k - L]                      (L = latency samples)
    controller                    xc[k+1] = Ac xc[k] + Bc y_meas[k],  u[k] = first 6 of xc[k+1]

``y = [encoder leg lengths (6, m), load-cell forces (6, N)]``; ``w`` the
wind wrench ``[F (N), n about C (N m)]`` (world), held over each period
like the simulated wind load. The controller's matrices come from
:meth:`antenna_drake.control.controllers.base.SampledController.linearize`
(central differences of its pure update function, about the operating point
the simulation starts from). A Python controller cannot be converted to
AutoDiff, so it is never linearized by Drake (DRAKE_NOTES).

Margins are those of each leg's loop broken at the actuator input (the drive
command) with the other five closed; the worst leg is reported. The
disturbance response is the pointing error (true platform attitude, deg) per
newton of horizontal wind force applied at the centre of pressure.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg
from scipy.optimize import minimize_scalar

from antenna_drake import kinematics as kin
from antenna_drake.config.maneuver import Maneuver
from antenna_drake.control.diagram import build_closed_loop, with_closed_loop_bushing, with_structural_damping
from antenna_drake.control.simulate import scaled_model_scenario
from antenna_drake.loop_analysis.linearization import plant_linearization


@dataclasses.dataclass
class DiscreteLoop:
    """The discrete closed loop and its parts.

    State ``[x_p (plant and drives), z (sensor delay line: L blocks of y, oldest first), x_c (controller)]``.

    Attributes
    ----------
    T : control period, s.
    Phi, Gu, Gw : the plant discretized with a zero-order hold (command and wind-wrench inputs).
    Cy : (12, n_p) encoders (m) and load cells (N); Cp : (6, n_p) true pose deviation (m, rad).
    Ac, By : the controller's linearization (By from the 12 sensor readings).
    latency : L, sensor latency in periods.
    X0 : the operating pose.
    A_cont, Bu_cont : the continuous plant and drives before the hold.
    """

    T: float
    Phi: np.ndarray
    Gu: np.ndarray
    Gw: np.ndarray
    Cy: np.ndarray
    Cp: np.ndarray
    Ac: np.ndarray
    By: np.ndarray
    latency: int
    X0: np.ndarray
    #: The continuous plant and drives (dx/dt = A x + B_u u) the hold discretized (for delays off the grid).
    A_cont: np.ndarray | None = None
    Bu_cont: np.ndarray | None = None

    @property
    def sizes(self) -> tuple[int, int, int]:
        return self.Phi.shape[0], 12 * self.latency, self.Ac.shape[0]

    def matrices(self, open_leg: int | None = None, open_legs=None):
        """(A, B_w, B_v, C_pose, C_u) of the loop; with ``open_leg`` that leg's command is cut.

        ``B_v`` injects a command into the drives (all six; with ``open_leg``
        the cut leg's drive gets only this); ``C_u`` is the controller's
        command ``u[k] = C_u x[k]`` computed at step k. ``open_legs`` (a
        sequence of legs) cuts several commands at once (all six: the open loop).
        """
        n_p, n_z, n_c = self.sizes
        n = n_p + n_z + n_c
        ip, iz, ic = slice(0, n_p), slice(n_p, n_p + n_z), slice(n_p + n_z, n)
        n_y = 12
        Z0 = np.zeros((n_y, n_z))
        Z0[:, :n_y] = np.eye(n_y)
        S_u = np.zeros((6, n_c))
        S_u[:, :6] = np.eye(6)
        C_u = np.zeros((6, n))
        C_u[:, ic] = S_u @ self.Ac
        C_u[:, iz] = S_u @ self.By @ Z0
        Gu_fb = self.Gu.copy()
        if open_leg is not None:
            Gu_fb[:, open_leg] = 0.0
        if open_legs is not None:
            Gu_fb[:, list(open_legs)] = 0.0
        A = np.zeros((n, n))
        A[ic, ic] = self.Ac
        A[ic, iz] = self.By @ Z0
        A[ip, ip] = self.Phi
        A[ip] += Gu_fb @ C_u
        for j in range(self.latency - 1):
            A[n_p + j * n_y: n_p + (j + 1) * n_y, n_p + (j + 1) * n_y: n_p + (j + 2) * n_y] = np.eye(n_y)
        A[n_p + (self.latency - 1) * n_y: n_p + self.latency * n_y, ip] = self.Cy
        B_w = np.zeros((n, 6))
        B_w[ip] = self.Gw
        B_v = np.zeros((n, 6))
        B_v[ip] = self.Gu
        C_pose = np.zeros((6, n))
        C_pose[:, ip] = self.Cp
        return A, B_w, B_v, C_pose, C_u


def _plant_linearization(closed_loop, root_context):
    """Continuous (A, B_u, B_w, C_y, C_pose) of plant + drives at the state in ``root_context``."""
    ap = closed_loop.plant
    pctx = ap.plant.GetMyContextFromRoot(root_context)
    lag = closed_loop.drive.systems["force_loop"]
    u_drive = 1e3 * lag.GetMyContextFromRoot(root_context).get_continuous_state_vector().CopyToVector()
    A, B, C, _, _ = plant_linearization(ap, ap.plant.GetPositions(pctx), ap.plant.GetVelocities(pctx), u_drive)
    return A, B[:, :6], B[:, 6:], C[:12], C[12:18]


def _zoh(A, B, T):
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * T)
    return E[:n, :n], E[:n, n:]


def discrete_loop(closed_loop, root_context) -> DiscreteLoop:
    """The exact linear sampled loop at the operating point held in ``root_context`` (after ``initialize``)."""
    cl = closed_loop
    if not cl.plant.series_elastic:
        raise ValueError("loop analysis needs series-elastic legs (leg_model: series_elastic)")
    ctrl = cl.controller
    if not hasattr(ctrl, "linearize"):
        raise ValueError(f"controller {type(ctrl).__name__} provides no linearization (derive it from "
                         f"SampledController to get one)")
    T = float(ctrl.period_s)
    cfg = cl.sensors.config
    L = int(cfg.encoders.latency_samples)
    if (cfg.load_cells.latency_samples != L or abs(cfg.encoders.sample_period_s - T) > 1e-12
            or abs(cfg.load_cells.sample_period_s - T) > 1e-12):
        raise ValueError("loop analysis assumes encoders and load cells sampled at the control period with "
                         "the same latency")
    A, Bu, Bw, Cy, Cp = _plant_linearization(cl, root_context)
    Phi, G = _zoh(A, np.hstack([Bu, Bw]), T)
    u_in = {n: cl.trajectory.value(n, root_context) for n in ("desired_pose", "desired_twist", "desired_acceleration")}
    sctx = cl.sensors.GetMyContextFromRoot(root_context)
    for n in ("encoder_leg_lengths", "load_cell_forces"):
        u_in[n] = np.asarray(cl.sensors.GetOutputPort(n).Eval(sctx), float)
    xc0 = np.asarray(ctrl.GetMyContextFromRoot(root_context).get_discrete_state(0).get_value(), float)
    Ac, Bc, _ = ctrl.linearize(xc0, u_in)
    zeros = np.zeros((xc0.size, 6))
    By = np.hstack([Bc.get("encoder_leg_lengths", zeros), Bc.get("load_cell_forces", zeros)])
    X0 = cl.plant.platform_pose(cl.plant.plant.GetMyContextFromRoot(root_context))
    return DiscreteLoop(T, Phi, G[:, :6], G[:, 6:], Cy, Cp, Ac, By, L, X0, A, Bu)


class ModalResponse:
    """H(z) = C (zI - A)^-1 B + D evaluated fast at many z from one complex Schur form of A.

    ``A = U T U^H`` with T upper triangular; ``(zI - T) y = U^H B`` is solved by
    back substitution vectorised over the frequencies (exact; works for
    defective A, e.g. the delay lines of a sampled loop).
    """

    def __init__(self, A, B, C, D):
        # Balance first: the sampled loop mixes states of N, m and rad (entries from 1e-6 to 1e9);
        # without it the Schur form loses up to 30 % of the response (measured against direct solves).
        Ab, Tb = scipy.linalg.matrix_balance(np.asarray(A, float), permute=False)
        B = np.linalg.solve(Tb, np.asarray(B, float))
        C = np.asarray(C, float) @ Tb
        T, U = scipy.linalg.schur(Ab, output="complex")
        self.T = T
        self.diag = np.diag(T).copy()
        self.right = U.conj().T @ np.asarray(B, complex)  # (n, m)
        self.left = np.asarray(C, complex) @ U  # (p, n)
        self.D = np.asarray(D, complex)
        self.lam = self.diag

    def __call__(self, z) -> np.ndarray:
        z = np.atleast_1d(np.asarray(z, complex))
        if z.size <= 4:  # a few points (refinements): LAPACK triangular solves on the same Schur form
            eye = np.eye(self.T.shape[0])
            return np.stack([self.left @ scipy.linalg.solve_triangular(zi * eye - self.T, self.right)
                             for zi in z]) + self.D
        n, m = self.right.shape
        K = z.size
        out = np.empty((K, self.left.shape[0], m), complex)
        for col in range(m):
            y = np.zeros((K, n), complex)
            r = self.right[:, col]
            for i in range(n - 1, -1, -1):
                acc = r[i] + y[:, i + 1:] @ self.T[i, i + 1:]
                y[:, i] = acc / (z - self.diag[i])
            out[:, :, col] = y @ self.left.T
        return out + self.D


def frequency_response(A, B, C, D, T, f_hz) -> np.ndarray:
    """H(e^{j w T}) (len(f), p, m) of a discrete system (modal evaluation; checked against direct solves)."""
    return ModalResponse(A, B, C, D)(np.exp(1j * 2 * np.pi * np.atleast_1d(np.asarray(f_hz, float)) * T))


def leg_loop(loop: DiscreteLoop, leg: int):
    """(A, b, c, d) of L_i: leg ``leg`` broken at its drive command, the other five closed.

    ``v`` drives the cut leg's drive; ``u_i`` is what its controller commands
    in response; ``L = -u_i / v`` (negative-feedback convention: a stable loop
    has positive margins).
    """
    A, _, B_v, _, C_u = loop.matrices(open_leg=leg)
    return A, B_v[:, leg:leg + 1], -C_u[leg:leg + 1], np.zeros((1, 1))


def _refine(fun, a: float, b: float) -> float:
    from scipy.optimize import brentq

    return float(brentq(fun, a, b, xtol=1e-12, rtol=1e-12))


def refine_peak(fun, f: np.ndarray, values: np.ndarray, k: int | None = None) -> tuple[float, float]:
    """(max, frequency) of ``fun(f)`` refined by a bounded scalar search around grid point k (default argmax).

    The search runs on log f between the grid neighbours of k; the grid value is kept if it is higher.
    """
    k = int(np.argmax(values)) if k is None else int(k)
    lo, hi = float(f[max(k - 1, 0)]), float(f[min(k + 1, f.size - 1)])
    best = (float(values[k]), float(f[k]))
    if hi > lo:
        r = minimize_scalar(lambda lf: -fun(math.exp(lf)), bounds=(math.log(lo), math.log(hi)), method="bounded",
                            options={"xatol": 1e-9})
        if -float(r.fun) > best[0]:
            best = (-float(r.fun), math.exp(float(r.x)))
    return best


def local_peaks(values: np.ndarray, rel: float = 0.0) -> list[int]:
    """Grid indices of the interior local maxima of ``values`` at least ``rel`` times the largest (and the argmax)."""
    v = np.asarray(values, float)
    k = np.flatnonzero((v[1:-1] >= v[:-2]) & (v[1:-1] > v[2:])) + 1
    keep = sorted(set(int(i) for i in k if v[i] >= rel * v.max()) | {int(np.argmax(v))})
    return keep


def margins(loop: DiscreteLoop, leg: int, f_min_hz: float = 0.01, num: int = 4000) -> dict:
    """Stability margins of one leg's broken loop (see :func:`leg_loop`).

    ``gain_margin_db``: at each phase crossover (L real and negative) the
    factor by which the loop gain can change before instability, 20 log10
    (1/|L|); the crossover closest to instability in either direction is
    reported with its sign (negative: a reduction of gain destabilises, a
    conditionally stable loop). ``phase_margin_deg``: the smallest
    ``180 + angle L`` at the gain crossovers (|L| = 1).
    """
    A, b, c, d = leg_loop(loop, leg)
    resp = ModalResponse(A, b, c, d)
    f_nyq = 0.5 / loop.T
    f = np.geomspace(f_min_hz, f_nyq * (1 - 1e-9), num)

    def L(fr):
        return complex(resp(np.exp(1j * 2 * np.pi * fr * loop.T))[0, 0, 0])

    H = resp(np.exp(1j * 2 * np.pi * f * loop.T))[:, 0, 0]
    gms, pms = [], []
    im = H.imag
    for k in np.flatnonzero((np.sign(im[:-1]) != np.sign(im[1:])) & (H.real[:-1] < 0)):
        fc = _refine(lambda x: L(x).imag, f[k], f[k + 1])
        Lc = L(fc)
        if Lc.real < 0:
            gms.append((-20 * math.log10(abs(Lc)), fc))
    lm = np.log(np.abs(H))
    for k in np.flatnonzero(np.sign(lm[:-1]) != np.sign(lm[1:])):
        fc = _refine(lambda x: math.log(abs(L(x))), f[k], f[k + 1])
        ph = math.degrees(np.angle(L(fc)))
        pms.append((((ph + 180.0) % 360.0), fc))
    gm = min(gms, key=lambda g: abs(g[0])) if gms else (math.inf, math.nan)
    pm = min(pms) if pms else (math.inf, math.nan)
    S = 1.0 / np.abs(1.0 + H)
    s_peak, s_hz = refine_peak(lambda x: 1.0 / abs(1.0 + L(x)), f, S)
    return {"gain_margin_db": gm[0], "gain_margin_hz": gm[1], "phase_margin_deg": pm[0],
            "phase_margin_hz": pm[1], "sensitivity_peak_db": float(20 * np.log10(s_peak)),
            "sensitivity_peak_hz": s_hz,
            "phase_crossovers": [{"frequency_hz": fc, "gain_margin_db": g} for g, fc in sorted(gms, key=lambda x: x[1])],
            "gain_crossovers": [{"frequency_hz": fc, "phase_margin_deg": p} for p, fc in sorted(pms, key=lambda x: x[1])]}


def poles(loop: DiscreteLoop) -> list[dict]:
    """Closed-loop poles as s = log(z) / T: frequency (Hz) and damping ratio, slowest first."""
    z = np.linalg.eigvals(loop.matrices()[0])
    z = z[np.abs(z) > 1e-12]
    s = np.log(z.astype(complex)) / loop.T
    keep = s.imag >= -1e-9
    s = s[keep]
    wn = np.abs(s)
    out = [{"frequency_hz": float(w / (2 * np.pi)), "damping_ratio": float(-si.real / w) if w > 0 else 1.0,
            "magnitude_z": float(abs(np.exp(si * loop.T)))} for si, w in zip(s, wn)]
    return sorted(out, key=lambda p: p["frequency_hz"])


def dc_gain(A: np.ndarray, b: np.ndarray, C: np.ndarray) -> np.ndarray:
    """y = C x of the discrete steady state x = A x + b (z = 1), exact.

    States that nothing drives (a row of A equal to that of the identity, b = 0: an integrator switched
    off) stay at rest, as the frequency response has them for z -> 1. The rest is balanced (states of
    N, m and rad) and solved directly.
    """
    n = A.shape[0]
    eye = np.eye(n)
    held = np.all(A == eye, axis=1) & (b == 0)
    keep = ~held
    Ak = A[np.ix_(keep, keep)]
    Ab, Tb = scipy.linalg.matrix_balance(Ak, permute=False)
    x = np.zeros(n)
    x[keep] = Tb @ np.linalg.solve(np.eye(int(keep.sum())) - Ab, np.linalg.solve(Tb, b[keep]))
    return C @ x


def disturbance_response(loop: DiscreteLoop, direction_deg: float, p_CCp_P, f_hz) -> dict:
    """Pointing error per newton of horizontal force at the centre of pressure, over frequency, at DC and at peaks.

    Returns rotation error amplitudes (deg/N) per axis [roll, pitch, yaw] and
    their maximum, and the position error (m/N), at the frequencies ``f_hz``;
    the same at DC (``dc_*``: the model solved at z = 1, exact); and the
    resonance peaks of the largest rotation error (``peaks``: each local
    maximum of the grid refined in frequency; ``peak_*``: the highest).
    """
    psi = math.radians(direction_deg)
    d = np.array([math.cos(psi), math.sin(psi), 0.0])
    R = kin.rpy_to_rotation(loop.X0[3:])
    r = R @ np.asarray(p_CCp_P, float)
    wrench = np.r_[d, np.cross(r, d)]
    A, B_w, _, C_pose, _ = loop.matrices()
    b = B_w @ wrench[:, None]
    f = np.asarray(f_hz, float)
    resp = ModalResponse(A, b, C_pose, np.zeros((6, 1)))
    H = resp(np.exp(1j * 2 * np.pi * np.atleast_1d(f) * loop.T))[:, :, 0]
    # To first order the rpy-coordinate deviations are the reported roll/pitch/yaw errors.
    rot = np.abs(H[:, 3:]) * 180 / np.pi
    rot_max = rot.max(axis=1)
    h_dc = dc_gain(A, b[:, 0], C_pose)
    dc_rot = np.abs(h_dc[3:]) * 180 / np.pi

    def max_rot(fr: float) -> float:
        return float(np.abs(resp(np.exp(2j * np.pi * fr * loop.T))[0, 3:, 0]).max() * 180 / np.pi)

    peaks = []
    if f.size >= 3:
        for k in local_peaks(rot_max, 0.01):
            v, fk = refine_peak(max_rot, f, rot_max, k)
            peaks.append({"frequency_hz": fk, "max_rotation_error_deg_per_n": v})
    top = max(peaks, key=lambda p: p["max_rotation_error_deg_per_n"]) if peaks else \
        {"frequency_hz": float(f[int(np.argmax(rot_max))]), "max_rotation_error_deg_per_n": float(rot_max.max())}
    return {"frequencies_hz": f.tolist(),
            "rotation_error_deg_per_n": rot.tolist(),
            "max_rotation_error_deg_per_n": rot_max.tolist(),
            "position_error_m_per_n": np.linalg.norm(np.abs(H[:, :3]), axis=1).tolist(),
            "dc_rotation_error_deg_per_n": dc_rot.tolist(), "dc_max_rotation_error_deg_per_n": float(dc_rot.max()),
            "dc_position_error_m_per_n": float(np.linalg.norm(h_dc[:3])),
            "peak_max_rotation_error_deg_per_n": top["max_rotation_error_deg_per_n"],
            "peak_frequency_hz": top["frequency_hz"], "peaks": peaks}


def analyse(closed_loop, root_context, *, direction_deg: float = 0.0, center_of_pressure_m=(0.0, 0.0, 0.25),
            f_hz=None, drives: bool = True) -> dict:
    """Stability, worst-leg margins, sensitivity peak, poles and wind-disturbance response (JSON-ready).

    ``drives``: also the margins of all six drives broken at once
    (:func:`antenna_drake.loop_analysis.margins.drive_margins`).
    """
    loop = discrete_loop(closed_loop, root_context)
    p = poles(loop)
    stable = bool(max(q["magnitude_z"] for q in p) < 1.0)
    per_leg = [margins(loop, i) for i in range(kin.NUM_LEGS)]
    worst = min(range(kin.NUM_LEGS), key=lambda i: (abs(per_leg[i]["gain_margin_db"]), per_leg[i]["phase_margin_deg"]))
    gm = min((m["gain_margin_db"] for m in per_leg), key=abs)
    pm = min(m["phase_margin_deg"] for m in per_leg)
    f_hz = np.geomspace(0.01, 0.5 / loop.T * 0.98, 200) if f_hz is None else np.asarray(f_hz, float)
    dist = disturbance_response(loop, direction_deg, center_of_pressure_m, f_hz)
    lightest = min((q for q in p if q["frequency_hz"] > 1e-6), key=lambda q: q["damping_ratio"])
    s_leg = max(per_leg, key=lambda m: m["sensitivity_peak_db"])
    out = {"stable": stable, "gain_margin_db": gm, "phase_margin_deg": pm,
           "gain_margin_hz": per_leg[worst]["gain_margin_hz"], "phase_margin_hz": per_leg[worst]["phase_margin_hz"],
           "sensitivity_peak_db": s_leg["sensitivity_peak_db"], "sensitivity_peak_hz": s_leg["sensitivity_peak_hz"],
           "worst_leg": worst + 1, "per_leg": per_leg, "closed_loop_poles": p,
           "lightest_pole": lightest, "disturbance_response": dist, "control_period_s": loop.T,
           "num_states": int(sum(loop.sizes))}
    if drives:
        from antenna_drake.loop_analysis.margins import drive_margins

        out.update(drive_margins(loop))
    return out


def build_loop_model(scenario, controller=None, *, sensors=None, structural_damping_ratio: float = 0.02,
                     bushing_stiffness_n_per_m: float | None = None, model_scale: float = 1.0, pose=None):
    """(closed loop, root context, setup) at rest at ``pose`` (default home), built as ``simulate`` builds it.

    A pose other than home is held after a 1 ms move to it (the context's time is set after the move).
    ``setup["static_drive_forces_n"]``: the drive forces that hold the pose (N).
    """

    plant_scenario, k_b = with_closed_loop_bushing(scenario, bushing_stiffness_n_per_m)
    plant_scenario, c = with_structural_damping(plant_scenario, structural_damping_ratio)
    ctrl_scenario = scaled_model_scenario(scenario, model_scale) if model_scale != 1.0 else None
    X = scenario.home_pose if pose is None else np.asarray(pose, float)
    kin.require_in_workspace(scenario.geometry(), X)
    d = X - scenario.home_pose
    man = Maneuver("operating_point", "hold at the analysed pose", 1e-3, tuple(d[:3]), tuple(np.degrees(d[3:])))
    cl = build_closed_loop(plant_scenario, man, controller=controller, sensors=sensors,
                           leg_model="series_elastic", controller_scenario=ctrl_scenario)
    ctx = cl.diagram.CreateDefaultContext()
    if pose is not None:
        ctx.SetTime(1.0)
    init = cl.initialize(ctx, X)
    return cl, ctx, {"bushing_stiffness_n_per_m": k_b, "leg_damping_n_s_per_m": c, "pose": X,
                     "static_drive_forces_n": np.asarray(init["actuator_forces_n"], float)}


def bode_table(loop: DiscreteLoop, leg: int, f_hz) -> dict:
    """Frequency (Hz), magnitude (dB) and phase (deg) of leg ``leg``'s broken loop L."""
    A, b, c, d = leg_loop(loop, leg)
    H = frequency_response(A, b, c, d, loop.T, f_hz)[:, 0, 0]
    return {"frequency_hz": np.asarray(f_hz, float), "magnitude_db": 20 * np.log10(np.abs(H)),
            "phase_deg": np.degrees(np.unwrap(np.angle(H)))}
