"""Static equilibrium of the plant at a platform pose (gravity, payload, leg springs).

At a workspace pose X the platform is held where it is and the actuator forces
u (N, leg order 1..6) and the leg joint positions (universal angles and leg
extensions) are solved so that the continuous plant is at rest:

    tau_forces(q) + B u = 0,   v = 0,

where ``tau_forces`` holds gravity, the leg ``PrismaticSpring``s and the
bushings. The bushings must deflect slightly (by force / stiffness, about
1e-7 m for a 10 t load on 1e10 N/m bushings) to carry the joint reactions,
so the leg joints differ from their rigid inverse-kinematics values by that
much.

Two levels are provided:

* :func:`rigid_loop_leg_forces` gives the total axial leg forces of the
  rigid-joint mechanism (no bushing compliance), ``f = -J^-T N^T tau_g``,
  from Drake's gravity forces and the closure null space ``N``
  (:func:`closure_null_space`).
* :func:`solve_equilibrium` starts from there and runs a Newton iteration
  on (leg joint positions, u) for the bushing plant; the Jacobian is the
  bushing stiffness ``k_b G^T G`` plus the leg springs (the geometric
  stiffness, 1e-5 of it, is left out, which costs one extra iteration).

Every function takes the plant context and leaves the equilibrium state in it.
The actuator input port is not touched; callers fix it to ``u``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.tree import MultibodyForces

from antenna_drake import kinematics as kin


class EquilibriumError(RuntimeError):
    """The equilibrium iteration did not reach its tolerance."""


@dataclasses.dataclass
class Equilibrium:
    """The static equilibrium at one platform pose.

    Attributes
    ----------
    pose : (6,) X = [x, y, z, roll, pitch, yaw] (m, rad), held fixed.
    positions : (nq,) plant positions q at equilibrium.
    actuator_forces_n : (6,) u, N, positive extends the leg: the force added
        on each prismatic joint to its ``PrismaticSpring`` (rest at the home
        length). Away from home it is large (k times the extension) and far
        above the SDF effort limit, which Drake's actuation port clamps to:
        apply it through the applied-generalized-force port.
    leg_forces_n : (6,) total axial force of each leg (u + spring), N: what a
        servo actuator whose commanded length is ``spring_rest_extensions_m``
        carries.
    spring_rest_extensions_m : (6,) rest extension of each leg spring (from
        the home length) that would give the same equilibrium with u = 0, m.
    residual_force : max |tau_forces + B u| over all generalized forces (N, N m).
    residual_acceleration : max |M^-1 (tau_forces + B u)| (m/s^2, rad/s^2), the
        quantity ``Linearize`` checks against its tolerance.
    bushing_deflections_m : (6, 3) position of each upper link joint from B_i, world, m.
    iterations : Newton iterations used.
    """

    pose: np.ndarray
    positions: np.ndarray
    actuator_forces_n: np.ndarray
    leg_forces_n: np.ndarray
    spring_rest_extensions_m: np.ndarray
    residual_force: float
    residual_acceleration: float
    bushing_deflections_m: np.ndarray
    iterations: int


class PlantIndex:
    """Index bookkeeping of an AntennaPlant needed by the analyses (cached once).

    Attributes
    ----------
    plat_v : (6,) v indices of the twist V = [v_WC_W, w_WP_W].
    plat_q : (6,) q indices of X.
    other_v, other_q : v and q indices of the leg joints (universal, actuator and
        spring prismatic joints), in matching order (q_dot = v for these joints).
    leg_v : (6,) v indices of the prismatic leg (spring) joints.
    leg_in_other : (6,) position of ``leg_v`` inside ``other_v``.
    act_v, act_in_other : (6,) v indices where the actuator forces act (the
        actuator joints of series-elastic legs, else ``leg_v``) and their position
        inside ``other_v``.
    """

    def __init__(self, ap):
        p = ap.plant
        self.nq, self.nv = p.num_positions(), p.num_velocities()
        self.plat_q = ap.platform_q_index
        self.plat_v = ap.platform_v_index
        other_q, other_v = [], []
        for j in list(ap.universal_joints) + list(ap.actuator_joints) + list(ap.leg_joints):
            if j.num_positions() != j.num_velocities():
                raise ValueError(f"joint {j.name()}: expected q_dot = v (got {j.num_positions()} q, {j.num_velocities()} v)")
            other_q += list(range(j.position_start(), j.position_start() + j.num_positions()))
            other_v += list(range(j.velocity_start(), j.velocity_start() + j.num_velocities()))
        self.other_q = np.array(other_q)
        self.other_v = np.array(other_v)
        self.leg_v = ap.leg_v_index
        self.leg_q = ap.leg_q_index
        pos = {int(v): k for k, v in enumerate(self.other_v)}
        self.leg_in_other = np.array([pos[int(v)] for v in self.leg_v])
        self.act_v = np.asarray(ap.actuated_v_index)
        self.act_in_other = np.array([pos[int(v)] for v in self.act_v])
        self.series_elastic = bool(ap.series_elastic)
        self.univ_q = ap.universal_q_index
        # Per leg, the v indices of its three joints (universal q0, q1, prismatic), the closure
        # null space taken with the springs of series-elastic legs held (rigid loop).
        self.leg_cols = np.column_stack([ap.universal_v_index, self.act_v])  # (6, 3)
        # Row/column indices into G (18, nv): the 3x3 leg block and the 3x6 platform block of each bushing.
        rows = np.arange(18).reshape(6, 3)
        self.G_leg_index = (rows[:, :, None], self.leg_cols[:, None, :])
        self.G_plat_index = (rows[:, :, None], np.asarray(self.plat_v)[None, None, :])
        # Universal-joint base frames (cached: they depend on the home pose only).
        self.R_WF = kin.universal_joint_frames(ap.geometry)


def assembled_positions_batch(ap, X: np.ndarray, index: PlantIndex | None = None) -> np.ndarray:
    """Plant positions (n, nq) for poses X (n, 6), every loop closed (bushings undeflected).

    Same as ``AntennaPlant.assembled_positions`` for a batch of poses.
    """
    index = PlantIndex(ap) if index is None else index
    X = np.atleast_2d(np.asarray(X, float))
    ik = kin.inverse_kinematics(ap.geometry, X)
    q = np.zeros((X.shape[0], index.nq))
    q[:, index.plat_q] = X
    q[:, ap.actuator_q_index if index.series_elastic else index.leg_q] = ik.lengths - ap.home_lengths_m
    d = np.einsum("kji,nkj->nki", index.R_WF, ik.unit)  # leg direction in each F frame
    q[:, index.univ_q[:, 0]] = np.arctan2(-d[..., 1], d[..., 2])
    q[:, index.univ_q[:, 1]] = np.arcsin(np.clip(d[..., 0], -1.0, 1.0))
    return q


def closure_jacobian(ap, context) -> np.ndarray:
    """G (18, nv): velocity of each bushing frame C relative to its frame A, world coordinates.

    Rows 3i..3i+2 belong to bushing i (leg i+1). ``G v = 0`` is the closure
    constraint of the rigid loop (the spherical joints at B_i).
    """
    return ap.closure_jacobian(context)


def closure_null_space(ap, context, index: PlantIndex | None = None, G: np.ndarray | None = None) -> np.ndarray:
    """N (nv, 6) with ``G N = 0``, parameterised by the platform twist: v = N V.

    Built from the bushing-frame Jacobians G (:func:`closure_jacobian`): the
    platform rows of N are the identity (in the order of V), the leg rows
    solve ``G_leg N_leg = -G_platform``. Its prismatic rows equal the leg
    Jacobian J (ldot = J V).
    """
    index = PlantIndex(ap) if index is None else index
    G = closure_jacobian(ap, context) if G is None else G
    N = np.zeros((index.nv, 6))
    N[index.plat_v] = np.eye(6)
    # G restricted to the leg joints is block diagonal (bushing i sees leg i only).
    G_leg = G[index.G_leg_index]  # (6, 3, 3)
    G_plat = G[index.G_plat_index]  # (6, 3, 6)
    N[index.leg_cols.ravel()] = -np.linalg.solve(G_leg, G_plat).reshape(18, 6)
    return N


def spring_length_jacobian(ap, context) -> np.ndarray:
    """H (6, nv): rate of each series-elastic leg spring's length (nut to B_i) per generalized velocity, m/(unit).

    Row i is ``u_i^T (J_B - J_N)`` with ``u_i`` the unit vector from the nut of leg i+1 to B_i and
    ``J_B``, ``J_N`` the translational velocity Jacobians (world) of B_i on the platform and of the nut.
    """
    from pydrake.multibody.tree import JacobianWrtVariable

    p = ap.plant
    W = p.world_frame()
    rows = []
    for sp in ap.leg_springs:
        fa, fb = sp.bodyA().body_frame(), sp.bodyB().body_frame()
        p_P = fa.CalcPoseInWorld(context).multiply(sp.p_AP())
        p_Q = fb.CalcPoseInWorld(context).multiply(sp.p_BQ())
        d = p_Q - p_P
        u = d / np.linalg.norm(d)
        J_Q = p.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, fb, sp.p_BQ(), W, W)
        J_P = p.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, fa, sp.p_AP(), W, W)
        rows.append(u @ (J_Q - J_P))
    return np.array(rows)


def _generalized_forces(ap, context, forces: MultibodyForces) -> np.ndarray:
    ap.plant.CalcForceElementsContribution(context, forces)
    return ap.plant.CalcGeneralizedForces(context, forces)


def rigid_loop_leg_forces(ap, context, index: PlantIndex | None = None, N: np.ndarray | None = None) -> np.ndarray:
    """Total axial leg forces (N) holding the rigid-loop mechanism at its current pose.

    ``f = -(N^T B)^-1 N^T tau_g``: gravity on every body (platform, payload,
    links) balanced by the six leg forces. The context must hold an
    assembled configuration (loops closed) with v = 0.
    """
    index = PlantIndex(ap) if index is None else index
    N = closure_null_space(ap, context, index) if N is None else N
    tau_g = ap.plant.CalcGravityGeneralizedForces(context)
    J = N[index.act_v]  # (6, 6) = leg Jacobian
    return -np.linalg.solve(J.T, N.T @ tau_g)


def validate_pose(ap, X) -> np.ndarray:
    """X as a (6,) float array inside the workspace (raises WorkspaceError naming the limit)."""
    X = np.asarray(X, dtype=float)
    if X.shape != (6,) or not np.all(np.isfinite(X)):
        raise ValueError(f"pose X must be 6 finite numbers [x, y, z, roll, pitch, yaw] (m, rad); got {X!r}")
    kin.require_in_workspace(ap.geometry, X)
    return X


def solve_equilibrium(
    ap,
    context,
    X: np.ndarray,
    *,
    index: PlantIndex | None = None,
    tolerance_force_n: float | None = None,
    max_iterations: int = 8,
    check_workspace: bool = True,
) -> Equilibrium:
    """Static equilibrium of the bushing plant with the platform held at pose X.

    Parameters
    ----------
    ap : AntennaPlant (continuous, with leg springs and bushings).
    context : the plant's context; on return it holds the equilibrium state
        (v = 0). Its actuation input port is not fixed here.
    X : (6,) pose [x, y, z, roll, pitch, yaw], m and rad.
    tolerance_force_n : accept when max |tau + B u| (N, N m) is below this.
        Default: 1000 x the round-off floor of the bushing forces,
        ``1e3 * eps * k_bushing * L`` with L the largest joint distance from
        the world origin (3e-3 N for 1e10 N/m); the iteration stops at the
        floor (about 1e-6 N there) once below the tolerance.
    max_iterations : Newton iterations before :class:`EquilibriumError`.

    Returns
    -------
    Equilibrium
    """
    if tolerance_force_n is not None and not (np.isfinite(tolerance_force_n) and tolerance_force_n > 0):
        raise ValueError(f"tolerance_force_n = {tolerance_force_n} N must be > 0 (allowed range (0, inf) N)")
    if int(max_iterations) < 1:
        raise ValueError(f"max_iterations = {max_iterations} must be >= 1")
    X = validate_pose(ap, X) if check_workspace else np.asarray(X, float).reshape(6)
    p = ap.plant
    index = PlantIndex(ap) if index is None else index
    q = assembled_positions_batch(ap, X, index)[0]
    p.SetPositions(context, q)
    p.SetVelocities(context, np.zeros(index.nv))
    G = closure_jacobian(ap, context)
    N = closure_null_space(ap, context, index, G)
    f_leg = rigid_loop_leg_forces(ap, context, index, N)
    k_leg = np.array([s.stiffness() for s in ap.leg_springs]) if ap.leg_springs else np.zeros(6)
    # Series-elastic legs: the spring's rest is its free length (deflection 0); locked: the joint's rest.
    x0 = (np.zeros(6) if index.series_elastic or not ap.leg_springs
          else np.array([s.nominal_position() for s in ap.leg_springs]))
    if index.series_elastic:
        # The spring carries the leg force: it is compressed by f / k; the actuator pushes with f.
        q[index.leg_q] = x0 - f_leg / k_leg
        q[ap.actuator_q_index] -= q[index.leg_q]
        p.SetPositions(context, q)
        u = f_leg.copy()
    else:
        u = f_leg + k_leg * (q[index.leg_q] - x0)
    k_b = np.array([b.force_stiffness_constants() for b in ap.bushings])  # (6, 3)
    if np.any(np.abs(k_b - k_b[:, :1]) > 1e-9 * np.abs(k_b[:, :1])):
        raise ValueError("solve_equilibrium assumes isotropic bushing force stiffness")
    kb = np.repeat(k_b[:, 0], 3)
    if tolerance_force_n is None:
        L = float(np.max(np.linalg.norm(ap.geometry.p_WA, axis=1)) + np.linalg.norm(X[:3])
                  + np.max(np.linalg.norm(ap.geometry.p_PB, axis=1)))
        tolerance_force_n = max(1e3 * np.finfo(float).eps * float(np.max(kb)) * L, 1e-9)
    # Approximate Jacobian of r = tau + B u in (q_legjoints, u / scale).
    Go = G[:, index.other_v]
    Jq = -(G.T * kb) @ Go  # (nv, n_other)
    if index.series_elastic:  # the leg spring joins each nut to its platform joint B_i
        H = spring_length_jacobian(ap, context)
        Jq -= (H.T * k_leg) @ H[:, index.other_v]
    else:  # the leg spring acts on the leg joint
        Jq[index.leg_v, index.leg_in_other] -= k_leg
    scale = float(np.max(kb))
    Jfull = np.zeros((index.nv, index.other_v.size + 6))
    Jfull[:, : index.other_v.size] = Jq
    Jfull[index.act_v, index.other_v.size + np.arange(6)] = 1.0 * scale
    lu = _lu(Jfull)
    forces = MultibodyForces(p)
    Minv = np.linalg.inv(p.CalcMassMatrix(context))
    best = None
    prev = np.inf
    for it in range(max_iterations + 1):
        r = _generalized_forces(ap, context, forces)
        r[index.act_v] += u
        res = float(np.max(np.abs(r)))
        if best is None or res < best[0]:
            best = (res, q.copy(), u.copy(), r.copy(), it)
        # Stop at the round-off floor once below the tolerance.
        if res < tolerance_force_n and (res < 1e-3 * tolerance_force_n or res > 0.3 * prev):
            break
        if it == max_iterations:
            break
        prev = res
        step = _lu_solve(lu, -r)
        q[index.other_q] += step[: index.other_v.size]
        u = u + step[index.other_v.size:] * scale
        p.SetPositions(context, q)
    assert best is not None  # the loop runs at least once
    res, q, u, r, it = best
    acc = float(np.max(np.abs(Minv @ r)))
    p.SetPositions(context, q)
    if res >= tolerance_force_n:
        raise EquilibriumError(
            f"static equilibrium at pose {np.round(X, 6).tolist()}: residual force {res:.3g} N "
            f"after {max_iterations} iterations (tolerance_force_n = {tolerance_force_n:g} N)"
        )
    spring_force = -k_leg * (q[index.leg_q] - x0)
    with np.errstate(divide="ignore", invalid="ignore"):
        rest = np.where(k_leg > 0, x0 + u / np.where(k_leg > 0, k_leg, 1.0), np.nan)
    if index.series_elastic:  # the actuator force is the leg force; the spring is deflected by it
        spring_force = np.zeros(6)
        rest = q[index.leg_q] + q[ap.actuator_q_index]
    return Equilibrium(
        pose=X.copy(),
        positions=q.copy(),
        actuator_forces_n=u.copy(),
        leg_forces_n=u + spring_force,
        spring_rest_extensions_m=rest,
        residual_force=float(np.max(np.abs(r))),
        residual_acceleration=acc,
        bushing_deflections_m=ap.bushing_deflections(context),
        iterations=it,
    )


def _lu(A):
    """The inverse of the (small, fixed) Newton matrix: one factorisation reused by every iteration (numpy only)."""
    return np.linalg.inv(A)


def _lu_solve(lu, b):
    return lu @ b
