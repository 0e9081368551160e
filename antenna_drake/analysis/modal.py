"""Modal analysis of the mechanism at a static equilibrium (paper Sec. 2.4 and 4.1).

Two methods on the same Drake plant (legs as ``PrismaticSpring``s, loops
closed by stiff bushings at B_i):

``method="linearize"``
    :func:`pydrake.systems.primitives.Linearize` of the continuous plant at
    the static equilibrium (:mod:`antenna_drake.analysis.equilibrium`), with
    the actuator forces held constant. From ``A`` the stiffness and damping
    in velocity coordinates are ``K = -M A_vq N(q)`` and ``D = -M A_vv``
    (``N(q)`` the velocity-to-qdot map, which also reduces a quaternion
    model to minimal coordinates). ``eigh(K, M)`` gives 24 modes: the six
    mechanism modes (mobility 6 = 24 velocities - 18 closure constraints)
    and 18 closure (bushing) modes near sqrt(k_bushing / link mass).
    Damping ratios come from the eigenvalues of ``A`` (the plant's physical
    damping: leg and bushing dampers).

``method="rigid_loop"``
    The exact rigid-joint mechanism on the closure null space ``N`` (from
    the Jacobians of the bushing frames, :func:`equilibrium.closure_null_space`):
    ``M_r = N^T M N`` and ``K_r = k J^T J + K_g``, where ``K_g`` is the
    geometric stiffness of gravity and the leg preload, the derivative of
    ``-N^T (tau_g + B f)`` along the constraint manifold (forward differences
    of Drake's gravity forces and Jacobians, step 1e-6 m / 1e-6 rad) with the
    total leg forces f held. No closure modes; the fast path for sweeps.
    K_r is linear in the leg stiffness k (the total leg forces at
    equilibrium do not depend on k), so a K2/K1 frequency ratio is
    exactly sqrt(k2/k1) only where K_g vanishes (gravity off).

Mode shapes are platform motion at the platform centre C: ``[dx, dy, dz]``
(m) and a small rotation ``[droll, dpitch, dyaw]`` (rad) about the world x,
y, z axes (the twist coordinates of V). Each is normalised so that
``[dp, r dtheta]`` (r = mean platform joint radius) has unit 2-norm and its
largest component is positive; the label names the dominant component(s).

Gravity: the plant (build_plant) applies ``scenario.gravity_m_s2``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.analysis import equilibrium as eqm
from antenna_drake.config.scenario import BushingParams, ScenarioError
from antenna_drake.plant import build_plant

METHODS = ("linearize", "rigid_loop")
# Lowest closure mode / highest mechanism mode required by the linearization path.
MIN_SEPARATION_RATIO = 20.0


class BushingTooSoftError(ScenarioError):
    """The loop-closure bushings are too soft to separate closure modes from mechanism modes."""
MOTION_NAMES = ("x", "y", "z", "roll", "pitch", "yaw")
MOBILITY = 6


@dataclasses.dataclass
class ModalResult:
    """Modes of the mechanism at one pose.

    Attributes
    ----------
    method : "linearize" or "rigid_loop".
    pose : (6,) X (m, rad).
    leg_stiffness_n_per_m : axial stiffness of every leg used, N/m.
    frequencies_hz : (6,) undamped natural frequencies of the mechanism modes, ascending, Hz.
    damping_ratios : (6,) physical damping ratio of each mechanism mode (1).
    mode_shapes : (6, 6) column j = platform motion of mode j, [dx, dy, dz] m
        and [droll, dpitch, dyaw] rad about world axes, normalised (module doc).
    participation : (6, 6) column j = share of each motion component in mode j
        (squares of the scaled shape, summing to 1).
    labels : dominant motion of each mode, e.g. "y", "x+pitch".
    closure_frequencies_hz : (n_c,) closure (bushing) mode frequencies, Hz
        (empty for the rigid loop).
    lowest_closure_mode_hz : lowest closure frequency (nan for the rigid loop).
    separation_ratio : lowest closure / highest mechanism frequency (inf for the rigid loop).
    equilibrium_residual_n : max residual generalized force at the equilibrium (N, N m).
    equilibrium_residual_acceleration : max |M^-1 residual| (m/s^2, rad/s^2).
    actuator_forces_n : (6,) equilibrium actuator forces u (N).
    leg_forces_n : (6,) total axial leg forces at equilibrium (N).
    M, K, D : model matrices in the model's coordinates (24 x 24 velocity
        coordinates for "linearize", 6 x 6 twist coordinates for "rigid_loop").
    S : (6, n) maps model coordinates to platform twist displacement [dp_C, dtheta].
    omega_rad_s : (n,) all undamped natural frequencies (rad/s), ascending (0 for a negative-stiffness mode).
    unstable_modes : number of mechanism modes of negative stiffness (statically unstable; see
        :func:`require_statically_stable`).
    Phi : (n, n) mass-normalised undamped modes (columns), ``Phi^T M Phi = I``.
    A : (2n, 2n) first-order matrix [[0, I], [-M^-1 K, -M^-1 D]] for the physical-damping FRF.
    """

    method: str
    pose: np.ndarray
    leg_stiffness_n_per_m: float
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    mode_shapes: np.ndarray
    participation: np.ndarray
    labels: list
    closure_frequencies_hz: np.ndarray
    lowest_closure_mode_hz: float
    separation_ratio: float
    equilibrium_residual_n: float
    equilibrium_residual_acceleration: float
    actuator_forces_n: np.ndarray
    leg_forces_n: np.ndarray
    M: np.ndarray
    K: np.ndarray
    D: np.ndarray
    S: np.ndarray
    omega_rad_s: np.ndarray
    Phi: np.ndarray
    # Mechanism modes of negative stiffness (K has a negative eigenvalue: the mode diverges; its frequency reads 0).
    unstable_modes: int = 0

    @property
    def A(self) -> np.ndarray:
        return first_order_matrix(self.M, self.K, self.D)

    def summary(self) -> dict:
        """Plain-Python summary (JSON-ready; nan/inf replaced by None)."""
        def fin(x):
            return float(x) if np.isfinite(x) else None

        return {
            "method": self.method,
            "pose": self.pose.tolist(),
            "leg_stiffness_n_per_m": self.leg_stiffness_n_per_m,
            "frequencies_hz": self.frequencies_hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "mode_labels": list(self.labels),
            "mode_shapes": self.mode_shapes.T.tolist(),
            "lowest_closure_mode_hz": fin(self.lowest_closure_mode_hz),
            "separation_ratio": fin(self.separation_ratio),
            "equilibrium_residual_n": self.equilibrium_residual_n,
            "actuator_forces_n": self.actuator_forces_n.tolist(),
            "leg_forces_n": self.leg_forces_n.tolist(),
        }


def normalise_shapes(shapes: np.ndarray, length_m: float) -> tuple[np.ndarray, np.ndarray, list]:
    """Normalise platform mode shapes (6, n); return (shapes, participation, labels).

    Rotations are weighed by ``length_m`` (a rotation of 1/length rad counts
    like 1 m). Label: the dominant component, plus the second when the first
    holds less than 80 % of the scaled squared norm.
    """
    w = np.array([1, 1, 1, length_m, length_m, length_m], float)[:, None]
    scaled = shapes * w
    norm = np.linalg.norm(scaled, axis=0)
    norm[norm == 0] = 1.0
    scaled = scaled / norm
    k = np.argmax(np.abs(scaled), axis=0)
    sign = np.sign(scaled[k, np.arange(scaled.shape[1])])
    sign[sign == 0] = 1.0
    scaled = scaled * sign
    part = scaled**2
    labels = []
    for j in range(scaled.shape[1]):
        order = np.argsort(-part[:, j])
        lab = MOTION_NAMES[order[0]]
        if part[order[0], j] < 0.8:
            lab += "+" + MOTION_NAMES[order[1]]
        labels.append(lab)
    return scaled / w, part, labels


def _small_rotations(h: float) -> np.ndarray:
    """Rotations by +h about the world x, y, z axes, (3, 3, 3)."""
    out = np.empty((3, 3, 3))
    for k in range(3):
        S = np.zeros((3, 3))
        a, b = (k + 1) % 3, (k + 2) % 3
        S[b, a], S[a, b] = 1.0, -1.0  # skew of e_k
        out[k] = np.eye(3) + np.sin(h) * S + (1 - np.cos(h)) * S @ S
    return out


def perturbed_poses(X: np.ndarray, h: float, R_small: np.ndarray | None = None) -> np.ndarray:
    """Poses X displaced by h along each twist-displacement direction, (6, 6).

    Row j < 3 translates C by h along world axis j (m); row j >= 3 rotates the
    platform by h rad about world axis j - 3 (R = exp(h [e]) R_WP).
    """
    R_small = _small_rotations(h) if R_small is None else R_small
    out = np.tile(np.asarray(X, float), (6, 1))
    out[np.arange(3), np.arange(3)] += h
    R0 = kin.rpy_to_rotation(out[0, 3:])
    out[3:, 3:] = kin.rotation_to_rpy(R_small @ R0)
    return out


class ModalAnalyser:
    """Keeps one plant and context per leg stiffness for fast repeated modal analyses.

    Parameters
    ----------
    scenario : a validated Scenario.

    Examples
    --------
    >>> from antenna_drake.config.scenario import load_scenario
    >>> an = ModalAnalyser(load_scenario("paper_k1"))
    >>> r = an.analyse(an.home_pose, method="rigid_loop")
    >>> r.frequencies_hz.shape
    (6,)
    """

    def __init__(self, scenario):
        self.scenario = scenario
        self.geometry = scenario.geometry()
        self.home_pose = self.geometry.home_pose.copy()
        self._models = {}
        self._rotations = {}
        self._model(float(scenario.legs.stiffness_n_per_m))

    # -- plant cache -------------------------------------------------------
    def _model(self, k: float):
        m = self._models.get(k)
        if m is not None:
            return m

        sc = self.scenario
        if k != float(sc.legs.stiffness_n_per_m):
            sc = dataclasses.replace(sc, legs=dataclasses.replace(sc.legs, stiffness_n_per_m=k))
        ap = build_plant(sc)
        ctx = ap.plant.CreateDefaultContext()
        m = {"ap": ap, "ctx": ctx, "index": eqm.PlantIndex(ap)}
        self._models[k] = m
        return m

    @property
    def plant(self):
        """The AntennaPlant at the scenario's leg stiffness."""
        return self._model(float(self.scenario.legs.stiffness_n_per_m))["ap"]

    def _leg_stiffness(self, leg_stiffness):
        if leg_stiffness is None:
            return float(self.scenario.legs.stiffness_n_per_m)
        k = float(leg_stiffness)
        if not np.isfinite(k) or k <= 0:
            raise ValueError(f"leg_stiffness = {leg_stiffness} N/m must be > 0 (allowed range (0, inf) N/m)")
        return k

    # -- public ------------------------------------------------------------
    def analyse(self, X=None, *, leg_stiffness=None, method: str = "linearize",
                check_workspace: bool = True, min_separation_ratio: float = MIN_SEPARATION_RATIO) -> ModalResult:
        """Modal analysis at pose X (default: the initial position).

        Parameters
        ----------
        X : (6,) pose [x, y, z, roll, pitch, yaw] (m, rad) inside the workspace.
        leg_stiffness : axial leg stiffness (N/m); default the scenario's.
        method : "linearize" (Drake Linearize of the bushing plant) or
            "rigid_loop" (closure null-space model, no closure modes).
        check_workspace : raise WorkspaceError for a pose outside the
            workspace (costs about 0.25 ms; sweeps check all poses at once
            and pass False).
        min_separation_ratio : "linearize" raises :class:`BushingTooSoftError`
            when the lowest closure (bushing) mode is less than this many times
            the highest mechanism mode (the two families would mix and the
            mechanism modes would carry bushing compliance); 0 disables.
        """
        if method not in METHODS:
            raise ValueError(f"method = {method!r}: allowed values are {', '.join(METHODS)}")
        k = self._leg_stiffness(leg_stiffness)
        X = self.home_pose if X is None else X
        if method == "linearize":
            result = self._linearize(X, k, check_workspace)
            if result.separation_ratio < min_separation_ratio:
                kb = self.scenario.bushing.force_stiffness_n_per_m
                need = kb * (min_separation_ratio / result.separation_ratio) ** 2
                raise BushingTooSoftError(
                    f"bushing.force_stiffness_n_per_m = {kb:g} N/m is too soft: the lowest closure mode "
                    f"({result.lowest_closure_mode_hz:.4g} Hz) is only {result.separation_ratio:.3g} times the "
                    f"highest mechanism mode ({result.frequencies_hz[-1]:.4g} Hz); at least {min_separation_ratio:g} "
                    f"is required (allowed range: bushing stiffness >= about {need:.2g} N/m for this model)")
            return result
        return self._rigid_loop(X, k, check_workspace)

    # -- linearization -------------------------------------------------------
    def _linearize(self, X, k, check_workspace=True) -> ModalResult:
        import scipy.linalg
        from pydrake.systems.framework import InputPortSelection, OutputPortSelection
        from pydrake.systems.primitives import Linearize

        m = self._model(k)
        ap, ctx, idx = m["ap"], m["ctx"], m["index"]
        p = ap.plant
        eq = eqm.solve_equilibrium(ap, ctx, X, index=idx, check_workspace=check_workspace)
        # The leg loads go through the applied-generalized-force port: Drake
        # clamps the actuation port to the joints' effort limit, and with the
        # springs' rest at the home length u is far above it away from home.
        p.get_actuation_input_port().FixValue(ctx, np.zeros(p.num_actuators()))
        tau = np.zeros(p.num_velocities())
        tau[idx.leg_v] = eq.actuator_forces_n
        p.get_applied_generalized_force_input_port().FixValue(ctx, tau)
        lin = Linearize(p, ctx, InputPortSelection.kNoInput, OutputPortSelection.kNoOutput,
                        equilibrium_check_tolerance=max(1e-6, 10 * eq.residual_acceleration))
        A = lin.A()
        nq, nv = idx.nq, idx.nv
        Nq = p.MakeVelocityToQDotMap(ctx)
        Nq = Nq.toarray() if hasattr(Nq, "toarray") else np.asarray(Nq)
        M = p.CalcMassMatrix(ctx)
        K = -M @ A[nq:, :nq] @ Nq
        D = -M @ A[nq:, nq:]
        K = 0.5 * (K + K.T)
        D = 0.5 * (D + D.T)
        w2, Phi = scipy.linalg.eigh(K, M)
        omega = np.sqrt(np.maximum(w2, 0.0))
        S = np.zeros((6, nv))
        S[np.arange(6), idx.plat_v] = 1.0
        f_hz = omega / (2 * np.pi)
        mech = slice(0, MOBILITY)
        zeta = _damping_ratios(M, K, D, omega[mech])
        shapes, part, labels = normalise_shapes(S @ Phi[:, mech], self.geometry.characteristic_length_m)
        closure = f_hz[MOBILITY:]
        return ModalResult(
            method="linearize", pose=eq.pose, leg_stiffness_n_per_m=k,
            frequencies_hz=f_hz[mech], damping_ratios=zeta, mode_shapes=shapes,
            participation=part, labels=labels, closure_frequencies_hz=closure,
            lowest_closure_mode_hz=float(closure[0]) if closure.size else np.nan,
            separation_ratio=float(closure[0] / f_hz[MOBILITY - 1]) if closure.size and f_hz[MOBILITY - 1] > 0
            else np.inf,
            equilibrium_residual_n=eq.residual_force,
            equilibrium_residual_acceleration=eq.residual_acceleration,
            actuator_forces_n=eq.actuator_forces_n, leg_forces_n=eq.leg_forces_n,
            M=M, K=K, D=D, S=S, omega_rad_s=omega, Phi=Phi, unstable_modes=_negative_count(w2[mech]),
        )

    # -- rigid loop ----------------------------------------------------------
    def rigid_loop_matrices(self, X, leg_stiffness=None, step: float = 1e-6, check_workspace: bool = True):
        """(M_r, K_r, D_r, f_leg, J, residual) of the rigid-loop model at pose X, twist coordinates.

        M_r = N^T M N (kg, kg m, kg m^2), K_r = k J^T J + K_g (N/m, N, N m),
        D_r = c J^T J with the legs' viscous damping c, f_leg the total leg
        forces at equilibrium (N), J (6, 6) the leg Jacobian, residual the
        max |N^T (tau_g + B f)| (N, N m).
        """
        k = self._leg_stiffness(leg_stiffness)
        m = self._model(float(self.scenario.legs.stiffness_n_per_m))
        ap, ctx, idx = m["ap"], m["ctx"], m["index"]
        p = ap.plant
        X = eqm.validate_pose(ap, X) if check_workspace else np.asarray(X, float).reshape(6)
        R_small = self._rotations.get(step)
        if R_small is None:
            R_small = self._rotations[step] = _small_rotations(step)
        poses = np.vstack([X[None], perturbed_poses(X, step, R_small)])
        Q = eqm.assembled_positions_batch(ap, poses, idx)
        p.SetVelocities(ctx, np.zeros(idx.nv))
        p.SetPositions(ctx, Q[0])
        N = eqm.closure_null_space(ap, ctx, idx)
        tau_g = p.CalcGravityGeneralizedForces(ctx)
        J = N[idx.leg_v]
        f = -np.linalg.solve(J.T, N.T @ tau_g)
        F0 = N.T @ tau_g + J.T @ f
        residual = float(np.max(np.abs(F0)))
        M_r = N.T @ p.CalcMassMatrix(ctx) @ N
        F = np.empty((6, 6))
        for i in range(6):
            p.SetPositions(ctx, Q[i + 1])
            Ni = eqm.closure_null_space(ap, ctx, idx)
            F[i] = Ni.T @ p.CalcGravityGeneralizedForces(ctx) + Ni[idx.leg_v].T @ f
        p.SetPositions(ctx, Q[0])
        # Forward differences: K_g is 1e-4..1e-2 of k J^T J, so an O(step)
        # relative error of it is far below anything reported.
        K_g = -(F - F0[None]).T / step  # column j = -dF/dxi_j
        K_r = k * J.T @ J + K_g
        K_r = 0.5 * (K_r + K_r.T)
        c = float(self.scenario.legs.damping_n_s_per_m)
        return M_r, K_r, c * J.T @ J, f, J, residual

    def _rigid_loop(self, X, k, check_workspace=True) -> ModalResult:
        from antenna_drake.analysis.reduced import generalized_eigh

        M_r, K_r, D_r, f, J, residual = self.rigid_loop_matrices(X, k, check_workspace=check_workspace)
        w2, Phi = generalized_eigh(K_r, M_r)
        omega = np.sqrt(np.maximum(w2, 0.0))
        shapes, part, labels = normalise_shapes(Phi, self.geometry.characteristic_length_m)
        zeta = _damping_ratios(M_r, K_r, D_r, omega)
        Minv_res = residual / np.min(np.linalg.eigvalsh(M_r))
        ap = self._model(float(self.scenario.legs.stiffness_n_per_m))["ap"]
        x_leg = np.linalg.norm(self.geometry.p_PB @ kin.rpy_to_rotation(np.asarray(X[3:], float)).T
                               + np.asarray(X[:3], float) - self.geometry.p_WA, axis=1) - ap.home_lengths_m
        return ModalResult(
            method="rigid_loop", pose=np.asarray(X, float).copy(), leg_stiffness_n_per_m=k,
            frequencies_hz=omega / (2 * np.pi), damping_ratios=zeta, mode_shapes=shapes,
            participation=part, labels=labels, closure_frequencies_hz=np.zeros(0),
            lowest_closure_mode_hz=np.nan, separation_ratio=np.inf,
            equilibrium_residual_n=residual, equilibrium_residual_acceleration=float(Minv_res),
            actuator_forces_n=f + k * x_leg, leg_forces_n=f,
            M=M_r, K=K_r, D=D_r, S=np.eye(6), omega_rad_s=omega, Phi=Phi, unstable_modes=_negative_count(w2),
        )


def _negative_count(w2) -> int:
    """Eigenvalues of K (M-normalised) below zero beyond round-off: modes of negative stiffness."""
    w2 = np.asarray(w2, float)
    return int(np.sum(w2 < -1e-9 * max(1.0, float(np.max(np.abs(w2))))))


class UnstableMechanismError(ScenarioError):
    """The mechanism has negative stiffness at a pose: its compressive leg loads soften it more than the legs
    stiffen it, so it buckles sideways (a mode whose frequency would read 0 Hz)."""


def require_statically_stable(result: ModalResult, where: str = "at the pose analysed") -> ModalResult:
    """``result`` itself, or :class:`UnstableMechanismError` naming the leg stiffness when a mode diverges."""
    if result.unstable_modes:
        raise UnstableMechanismError(
            f"legs.stiffness_n_per_m = {result.leg_stiffness_n_per_m:g} N/m: the mechanism is statically unstable "
            f"{where} ({result.unstable_modes} of its 6 modes have negative stiffness: the legs' compressive loads "
            f"soften it more than their axial stiffness stiffens it, so it buckles); give stiffer legs or less load")
    return result


def first_order_matrix(M, K, D) -> np.ndarray:
    """A = [[0, I], [-M^-1 K, -M^-1 D]] of ``M x'' + D x' + K x = f`` in the state [x, x'] (1/s units per row)."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])


def _damping_ratios(M, K, D, omega) -> np.ndarray:
    """Damping ratio of each undamped mode ``omega`` (rad/s) from the damped eigenvalues.

    The eigenvalue of [[0, I], [-M^-1 K, -M^-1 D]] with Im >= 0 whose modulus
    is closest to each omega is taken (light damping); zero when D is zero.
    """
    omega = np.asarray(omega, float)
    if not np.any(D):
        return np.zeros(omega.size)
    lam = np.linalg.eigvals(first_order_matrix(M, K, D))
    lam = lam[lam.imag >= 0]
    j = np.argmin(np.abs(np.abs(lam)[None, :] - omega[:, None]), axis=1)
    return -lam[j].real / np.abs(lam[j])


_ANALYSERS: dict = {}


def modal_analysis(scenario_or_analyser, X=None, leg_stiffness=None, method: str = "linearize") -> ModalResult:
    """Modal analysis of a scenario (or a prebuilt :class:`ModalAnalyser`) at pose X.

    Parameters
    ----------
    scenario_or_analyser : Scenario, scenario name, or ModalAnalyser.
    X : (6,) pose (m, rad); default the initial position.
    leg_stiffness : N/m, default the scenario's.
    method : "linearize" or "rigid_loop".

    Returns
    -------
    ModalResult
    """
    an = scenario_or_analyser
    if not isinstance(an, ModalAnalyser):
        if isinstance(an, str):
            from antenna_drake.config.scenario import load_scenario

            an = load_scenario(an)
        an = ModalAnalyser(an)
    return an.analyse(X, leg_stiffness=leg_stiffness, method=method)


_HOME_FREQUENCIES: dict[str, np.ndarray] = {}


def home_frequencies_hz(scenario) -> np.ndarray:
    """The six rigid-loop (locked-actuator) natural frequencies at the initial position, Hz (memoised).

    What the closed loop derives its gains and structural damping from. The
    rigid loop does not depend on the bushings, the leg dampers, the name or
    the controller section, so those are left out of the memo's key (the
    scenario's dataclass ``repr``: every field, floats to the last bit, about
    50 times cheaper than its YAML); at most 64 mechanisms are kept.
    """
    import dataclasses

    key = repr(dataclasses.replace(
        scenario, name="", description="", controller=None, bushing=BushingParams(),
        legs=dataclasses.replace(scenario.legs, damping_n_s_per_m=0.0)))
    f = _HOME_FREQUENCIES.get(key)
    if f is None:
        r = modal_analysis(scenario, scenario.home_pose, method="rigid_loop")
        f = np.array(require_statically_stable(r, "at the initial position").frequencies_hz, float)
        if len(_HOME_FREQUENCIES) >= 64:
            _HOME_FREQUENCIES.pop(next(iter(_HOME_FREQUENCIES)))
        _HOME_FREQUENCIES[key] = f
    return f.copy()


def pose_from_angles(analyser_or_geometry, roll_deg: float = 0.0, pitch_deg: float = 0.0) -> np.ndarray:
    """The initial position rotated by roll and pitch (deg): X (6,) in m and rad."""
    g = analyser_or_geometry.geometry if hasattr(analyser_or_geometry, "geometry") else analyser_or_geometry
    X = np.array(g.home_pose, float)
    X[3] += np.radians(roll_deg)
    X[4] += np.radians(pitch_deg)
    return X


def frequency_map(analyser: ModalAnalyser, roll_deg, pitch_deg, *, leg_stiffness=None,
                  method: str = "rigid_loop", num_modes: int = 1) -> np.ndarray:
    """Lowest ``num_modes`` natural frequencies (Hz) over a roll x pitch grid.

    Parameters
    ----------
    roll_deg, pitch_deg : 1-D arrays (deg) from the initial position.
    Returns
    -------
    (len(roll_deg), len(pitch_deg), num_modes) Hz; NaN where the pose is outside the workspace.
    """
    roll = np.asarray(roll_deg, float).ravel()
    pitch = np.asarray(pitch_deg, float).ravel()
    if not 1 <= int(num_modes) <= MOBILITY:
        raise ValueError(f"num_modes = {num_modes} is outside the allowed range [1, {MOBILITY}]")
    R, P = np.meshgrid(roll, pitch, indexing="ij")
    X = np.tile(analyser.home_pose, (R.size, 1))
    X[:, 3] += np.radians(R.ravel())
    X[:, 4] += np.radians(P.ravel())
    ok = kin.check_workspace(analyser.geometry, X).feasible  # one batched check
    out = np.full((R.size, int(num_modes)), np.nan)
    for i in np.flatnonzero(ok):
        r = analyser.analyse(X[i], leg_stiffness=leg_stiffness, method=method, check_workspace=False)
        out[i] = r.frequencies_hz[: int(num_modes)]
    return out.reshape(R.shape + (int(num_modes),))
