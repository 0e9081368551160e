"""Closed-form Newton-Euler inverse dynamics of the 6-UPS mount (paper Sec. 2, Eqs. 1-16).

Plain numpy, independent of Drake, vectorised over N samples (no Python loop
over samples). The model is exact for the mechanism as modelled in
:mod:`antenna_drake.plant`: rigid platform (plus an optional rigid payload whose
centre of mass is offset from C), and per leg a lower link joined to the base
by a universal joint (first axis fixed in the base) and an upper link sliding
along it, joined to the platform at B_i by a spherical joint.

Derivation (what replaces the paper's Eqs. 5-15)
------------------------------------------------
Notation per leg i (world coordinates, index i dropped): ``s`` leg unit vector,
``l`` length, ``u1`` base-fixed U-joint axis, ``u2 = (s x u1)/cos q1`` the
second U-joint axis, ``n = u1 x u2 = (s - (u1.s) u1)/cos q1`` the normal to
both axes (``n.s = cos q1``, ``u1.s = sin q1``), ``r_B = R_WP p_PB`` and
``a_B = a_C + alpha x r_B + w x (w x r_B)``.

1. *Leg kinematics.* ``ldot = s.v_B``, ``sdot = (v_B - ldot s)/l``. Both links
   share the angular velocity ``w_L = q0d u1 + q1d u2``. Its part normal to the
   leg is ``s x sdot``; its axial part follows from ``w_L . n = 0``:
   ``w_L = s x sdot + lam s`` with ``lam = -n.(s x sdot)/cos q1`` (equal to
   ``q0d sin q1``, the spin that spherical-spherical derivations drop).
   With ``sddot = alpha_L x s + w_L x sdot``: the normal part of ``alpha_L`` is
   ``s x (sddot - w_L x sdot) = s x ((a_B - 2 ldot sdot)/l - w_L x sdot)``, and
   ``alpha_L = q0dd u1 + q1dd u2 + q0d q1d n`` gives ``alpha_L . n = q0d q1d``,
   which fixes the axial part ``mu = (q0d q1d - n.alpha_perp)/cos q1``.
   ``lddot = s.a_B + l |sdot|^2``, ``sddot = (a_B - lddot s - 2 ldot sdot)/l``;
   COM accelerations ``a_1 = c_1 sddot`` and ``a_2 = a_B - c_2 sddot``.
2. *Whole-leg moment balance about A* (the paper's Eqs. 5 and 7 added, taken
   about the fixed point A so the base reaction force drops out). With ``f_B``
   the force the leg exerts on the platform at B and ``t`` the U-joint
   reaction torque (along ``n``)::

       t n - l s x f_B + G_A = D,
       D   = sum_k [I_k alpha_L + w_L x I_k w_L + m_k r_k x a_k],
       G_A = (m_1 c_1 + m_2 (l - c_2)) s x g,

   ``r_1 = c_1 s``, ``r_2 = (l - c_2) s``, ``I_k`` the links' central
   inertias in world (link frame ``[u2 x s, u2, s]``, i.e.
   ``R_WF Rx(q0) Ry(q1)``). The axial projection gives
   ``t = s.(D - G_A)/cos q1``; then ``s x f_B = (t n + G_A - D)/l`` and the
   transverse force ``f_perp = (s x f_B) x s``.
3. *Upper link, axial force balance* (prismatic joint: no axial constraint
   force): ``s.f_B = tau + m_2 (g - a_2).s``, so
   ``f_B = tau s + b`` with ``b = m_2 ((g - a_2).s) s + f_perp``.
   (The paper's Eq. 9 mixes the two links' masses and drops the axial spin.)
4. *Platform Newton-Euler about C* (Eq. 1, with the payload making the
   centre of mass ``r = R_WP r_cm`` offset from C)::

       sum f_B + m g + F_d = m (a_C + alpha x r + w x (w x r))
       sum r_B x f_B + r x m g + n_d = I_C alpha + w x I_C w + m r x a_C

   so ``J^T tau + [F_d; n_d] = Q(X, V, Vdot)`` with ``Q`` the platform's inertial
   wrench minus its weight wrench minus ``sum_i [b_i; r_B,i x b_i]``. This is
   Eq. 16, ``M(X) Vdot + h(X, V) = J^T tau + wrench``. The paper's Eq. 13
   carries a stray factor: with the leg's intermediate coordinates
   ``x_i`` and ``xdot_i = J_i Xdot`` it should read
   ``J_i^T F_pi = (J_i^T M_pi J_i) Xddot + (J_i^T M_pi Jdot_i + J_i^T C_pi J_i) Xdot + J_i^T G_pi``,
   and Eq. 14 accordingly ``M_i = J_i^T M_pi J_i`` (not ``J^T F_pi (J^T M_pi J)``),
   ``C_i = J_i^T M_pi Jdot_i + J_i^T C_pi J_i``, ``G_i = J_i^T G_pi``. Here the legs
   enter exactly through ``b_i``, which is affine in ``Vdot``; summed with the
   platform terms they give the same M, C Xdot and G.
5. ``Q`` is affine in ``Vdot``; :meth:`ClosedFormModel.task_space_terms` obtains
   ``h = Q(X, V, 0)`` and ``M[:, j] = Q(X, V, e_j) - h`` from one batched call of
   the same code with seven accelerations per pose (exact up to rounding).

Leg springs and leg damping are not part of this model: ``tau`` is the total
axial force each leg must deliver.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config.scenario import Scenario, inertia_matrix

__all__ = ["ClosedFormModel", "LegReactions"]


# Samples per block of the vectorised evaluation: small enough for the working
# arrays (3, block, 6) to stay in the CPU cache.
_BLOCK = 1024

# Vdot = 0 and the six unit accelerations (task_space_terms_single).
_UNIT_ACCELERATIONS = [[0.0] * 6] + [[1.0 if i == j else 0.0 for i in range(6)] for j in range(6)]


def _cross(a, b):
    """Cross product of component-first arrays (3, ...)."""
    shape = np.broadcast_shapes(a.shape, b.shape)
    out = np.empty(shape)
    np.multiply(a[1], b[2], out=out[0])
    out[0] -= a[2] * b[1]
    np.multiply(a[2], b[0], out=out[1])
    out[1] -= a[0] * b[2]
    np.multiply(a[0], b[1], out=out[2])
    out[2] -= a[1] * b[0]
    return out


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _matvec(I, v):
    """Constant 3x3 matrix times component-first vectors (3, ...)."""
    return np.array([I[r, 0] * v[0] + I[r, 1] * v[1] + I[r, 2] * v[2] for r in range(3)])


@dataclasses.dataclass
class LegReactions:
    """Joint reactions of the legs for a batch of N samples (world coordinates).

    Attributes
    ----------
    tau : (N, 6) N, actuator forces (positive extends the leg).
    f_B : (N, 6, 3) N, force each leg exerts on the platform at B_i.
    f_A : (N, 6, 3) N, force the base exerts on each leg at A_i.
    universal_torque : (N, 6) N m, U-joint reaction torque on the leg along
        ``n_i = u1 x u2`` (the normal to both joint axes).
    n : (N, 6, 3) the unit vectors n_i.
    """

    tau: np.ndarray
    f_B: np.ndarray
    f_A: np.ndarray
    universal_torque: np.ndarray
    n: np.ndarray


class ClosedFormModel:
    """Closed-form Newton-Euler model (paper Eqs. 1-16), numpy only, independent of Drake.

    Parameters
    ----------
    scenario : Scenario
        Uses ``scenario.geometry()``, the lower/upper link masses, inertias and
        centre-of-mass offsets, the platform and payload inertias and
        ``gravity_m_s2``.

    Notes
    -----
    Pose ``X = [x, y, z, roll, pitch, yaw]``, twist ``V = [v_WC_W, w_WP_W]``,
    ``Vdot = [a_WC_W, alpha_WP_W]``; wrenches ``[F, n about C]`` in world.
    See the module docstring for the derivation.
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.geometry: kin.Geometry = scenario.geometry()
        g = self.geometry
        lo, up = scenario.lower_link, scenario.upper_link
        self.m1, self.c1 = float(lo.mass_kg), float(lo.com_offset_m)
        self.m2, self.c2 = float(up.mass_kg), float(up.com_offset_m)
        # Both links rotate together: their central inertias in the link frame add.
        self.I_links_L = inertia_matrix(lo.inertia_kg_m2) + inertia_matrix(up.inertia_kg_m2)
        self.gravity_W = np.asarray(scenario.gravity_m_s2, float)
        pl = scenario.payload
        m_p, m_l = float(scenario.platform.mass_kg), float(pl.mass_kg)
        r_l = np.asarray(pl.com_m, float)
        self.mass = m_p + m_l
        self.p_PoPcm_P = m_l * r_l / self.mass  # centre of mass of platform + payload, in P
        I_l = inertia_matrix(pl.inertia_kg_m2) if m_l > 0 else np.zeros((3, 3))
        self.I_C_P = (inertia_matrix(scenario.platform.inertia_kg_m2) + I_l
                      + m_l * (r_l @ r_l * np.eye(3) - np.outer(r_l, r_l)))
        self._p_WA = g.p_WA.T[:, None, :].copy()  # (3, 1, 6)
        self._p_PB = g.p_PB.copy()
        self._u1 = kin.universal_joint_frames(g)[:, :, 0].T[:, None, :].copy()  # (3, 1, 6)

    # ------------------------------------------------------------------
    @staticmethod
    def _batch(a, name: str, n: int | None = None):
        a = np.asarray(a, dtype=float)
        single = a.ndim == 1
        a2 = np.atleast_2d(a)
        if a2.ndim != 2 or a2.shape[1] != 6:
            raise ValueError(f"{name} must have shape (6,) or (N, 6); got {a.shape}")
        if n is not None and a2.shape[0] != n:
            if a2.shape[0] == 1:
                a2 = np.broadcast_to(a2, (n, 6))
            else:
                raise ValueError(f"{name} has {a2.shape[0]} samples, expected {n} (like the pose X)")
        if not np.all(np.isfinite(a2)):
            raise ValueError(f"{name} contains NaN or infinite values")
        return a2, single

    def _q_blocked(self, X, V, Vdot):
        """:meth:`_q` over cache-sized blocks of samples: Q (N, 6) and J^T (N, 6, 6)."""
        n = X.shape[0]
        if n <= _BLOCK:
            Q, JT, _ = self._q(X, V, Vdot)
            return Q, JT
        Q = np.empty((n, 6))
        JT = np.empty((n, 6, 6))
        for i in range(0, n, _BLOCK):  # blocks of samples, not single samples
            sl = slice(i, i + _BLOCK)
            Q[sl], JT[sl], _ = self._q(X[sl], V[sl], Vdot[sl])
        return Q, JT

    def _q(self, X, V, Vdot, want_detail=False):
        """Q(X, V, Vdot) (N, 6) with ``J^T tau + wrench = Q``, J^T (N, 6, 6), and leg data."""
        g = self.gravity_W
        R = kin.rpy_to_rotation(X[:, 3:])  # (N, 3, 3)
        r_B = np.einsum("nij,kj->ink", R, self._p_PB)  # (3, N, 6)
        v = V[:, :3].T[:, :, None]
        w = V[:, 3:].T[:, :, None]
        a = Vdot[:, :3].T[:, :, None]
        al = Vdot[:, 3:].T[:, :, None]
        L = X[:, :3].T[:, :, None] + r_B - self._p_WA
        l = np.sqrt(_dot(L, L))
        s = L / l
        w_rB = _cross(w, r_B)
        v_B = v + w_rB
        a_B = a + _cross(al, r_B) + _cross(w, w_rB)
        ld = _dot(s, v_B)
        sd = (v_B - ld * s) / l
        u1 = self._u1
        su1 = _dot(s, u1)
        cq1 = np.sqrt(1.0 - su1 * su1)
        n = (s - su1 * u1) / cq1
        u2 = _cross(s, u1) / cq1
        w_perp = _cross(s, sd)
        wL = w_perp - (_dot(n, w_perp) / cq1) * s
        q0d = _dot(wL, u1)
        q1d = _dot(wL, u2)
        al_perp = _cross(s, (a_B - 2.0 * ld * sd) / l - _cross(wL, sd))
        alL = al_perp + ((q0d * q1d - _dot(n, al_perp)) / cq1) * s
        ldd = _dot(s, a_B) + l * _dot(sd, sd)
        sdd = (a_B - ldd * s - 2.0 * ld * sd) / l
        a1 = self.c1 * sdd
        a2 = a_B - self.c2 * sdd
        # Rotational part of D in the link frame [u2 x s, u2, s].
        xL = _cross(u2, s)
        w_loc = np.array([_dot(wL, xL), _dot(wL, u2), _dot(wL, s)])
        al_loc = np.array([_dot(alL, xL), _dot(alL, u2), _dot(alL, s)])
        I = self.I_links_L
        h_loc = _matvec(I, al_loc) + _cross(w_loc, _matvec(I, w_loc))
        D = xL * h_loc[0] + u2 * h_loc[1] + s * h_loc[2]
        D = D + (self.m1 * self.c1) * _cross(s, a1) + (self.m2 * (l - self.c2)) * _cross(s, a2)
        gW = g[:, None, None]
        G_A = (self.m1 * self.c1 + self.m2 * (l - self.c2)) * _cross(s, gW)
        DG = D - G_A
        t = _dot(s, DG) / cq1
        m_vec = (t * n - DG) / l  # = s x f_B
        f_perp = _cross(m_vec, s)
        b = (self.m2 * _dot(gW - a2, s)) * s + f_perp  # f_B = tau s + b
        # Platform (+ payload) Newton-Euler about C.
        r = np.einsum("nij,j->in", R, self.p_PoPcm_P)  # (3, N)
        I_W = np.einsum("nij,jk,nlk->nil", R, self.I_C_P, R)
        w0, a0, al0 = w[..., 0], a[..., 0], al[..., 0]
        m = self.mass
        F_in = m * (a0 + _cross(al0, r) + _cross(w0, _cross(w0, r)))
        Iw = np.einsum("nij,jn->in", I_W, w0)
        N_in = np.einsum("nij,jn->in", I_W, al0) + _cross(w0, Iw) + m * _cross(r, a0)
        Q_F = F_in - m * g[:, None] - b.sum(axis=-1)
        Q_N = N_in - m * _cross(r, g[:, None]) - _cross(r_B, b).sum(axis=-1)
        Q = np.concatenate([Q_F, Q_N], axis=0).T  # (N, 6)
        JT = np.concatenate([s, _cross(r_B, s)], axis=0).transpose(1, 0, 2)  # (N, 6, 6): columns legs
        if not want_detail:
            return Q, JT, None
        detail = dict(s=s, b=b, n=n, t=t, m_leg_a=self.m1 * a1 + self.m2 * a2)
        return Q, JT, detail

    # ------------------------------------------------------------------
    def actuator_forces(self, X, V, Vdot, wrench_W=None) -> np.ndarray:
        """Leg forces tau (N) realising the motion; shapes (N,6)->(N,6), (6,)->(6,).

        Parameters
        ----------
        X : (N, 6) or (6,) poses [m, rad].
        V : twists [v_WC_W, w_WP_W] (m/s, rad/s), same shape as X (or (6,) broadcast).
        Vdot : their time derivatives [a_WC_W, alpha_WP_W] (m/s^2, rad/s^2).
        wrench_W : external wrench ``[F_d, n_d about C]`` on the platform in world
            (N, N m), (N, 6) or (6,); default zero (the paper's wind load).

        Returns
        -------
        tau : (N, 6) or (6,) N, positive extends the leg.
        """
        X2, single = self._batch(X, "X")
        n = X2.shape[0]
        V2, _ = self._batch(V, "V", n)
        A2, _ = self._batch(Vdot, "Vdot", n)
        Q, JT = self._q_blocked(X2, V2, A2)
        if wrench_W is not None:
            W2, _ = self._batch(wrench_W, "wrench_W", n)
            Q = Q - W2
        tau = np.linalg.solve(JT, Q[..., None])[..., 0]
        return tau[0] if single else tau

    def leg_reactions(self, X, V, Vdot, wrench_W=None) -> LegReactions:
        """Actuator forces plus the joint reaction forces of every leg (see :class:`LegReactions`).

        Always batched: returns arrays with a leading N (N = 1 for a single sample).
        """
        X2, _ = self._batch(X, "X")
        n = X2.shape[0]
        V2, _ = self._batch(V, "V", n)
        A2, _ = self._batch(Vdot, "Vdot", n)
        Q, JT, d = self._q(X2, V2, A2, want_detail=True)
        if wrench_W is not None:
            Q = Q - self._batch(wrench_W, "wrench_W", n)[0]
        tau = np.linalg.solve(JT, Q[..., None])[..., 0]
        f_B = tau * d["s"] + d["b"]  # (3, N, 6)
        f_A = f_B + d["m_leg_a"] - (self.m1 + self.m2) * self.gravity_W[:, None, None]
        return LegReactions(tau=tau, f_B=f_B.transpose(1, 2, 0), f_A=f_A.transpose(1, 2, 0),
                            universal_torque=d["t"], n=d["n"].transpose(1, 2, 0))

    def task_space_terms(self, X, V) -> tuple[np.ndarray, np.ndarray]:
        """(M, h) with M(X) Vdot + h(X, V) = J(X)^T tau + wrench_W; h = C(X,V) V + G(X).

        Shapes (N,6,6), (N,6) (unbatched (6,6), (6,) for a single pose). M is
        obtained exactly from the affine map Vdot -> Q by evaluating it for
        Vdot = 0 and the six unit accelerations in one batched call.
        """
        X2, single = self._batch(X, "X")
        n = X2.shape[0]
        V2, _ = self._batch(V, "V", n)
        A = np.concatenate([np.zeros((1, 6)), np.eye(6)])  # (7, 6)
        Xr = np.repeat(X2, 7, axis=0)
        Vr = np.repeat(V2, 7, axis=0)
        Ar = np.tile(A, (n, 1))
        Q, _ = self._q_blocked(Xr, Vr, Ar)
        Q = Q.reshape(n, 7, 6)
        h = Q[:, 0]
        M = (Q[:, 1:] - h[:, None, :]).transpose(0, 2, 1)  # M[:, :, j] = Q(e_j) - h
        return (M[0], h[0]) if single else (M, h)

    # ------------------------------------------------------------------
    # Single-pose path (the 1 kHz controller): plain float arithmetic
    # ------------------------------------------------------------------
    def _single_constants(self):
        """Per-call constants of the single-pose path, read from the (public) model attributes.

        Read on every call (about 1 us) so that a model whose attributes were
        changed after construction gives the same answer on both paths.
        """
        legs = tuple(zip(self._p_WA[:, 0, :].T.tolist(), self._p_PB.tolist(), self._u1[:, 0, :].T.tolist()))
        return (legs, self.I_links_L.tolist(), self.I_C_P.tolist(), self.p_PoPcm_P.tolist(),
                self.gravity_W.tolist())

    def _q_single(self, X, V, Vdot_list):
        """Q and J rows for one pose and one or more accelerations (plain floats).

        Parameters
        ----------
        X, V : sequences of 6 Python floats.
        Vdot_list : list of sequences of 6 floats (the accelerations).

        Returns
        -------
        Q_list : list of [6 floats] per acceleration (``J^T tau + wrench = Q``).
        J_rows : list of 6 rows ``[s_i, r_B,i x s_i]`` (the Jacobian J, rows legs).

        The same equations as :meth:`_q` (see the module docstring), split into a
        part that depends on the state only and a part affine in the acceleration
        ``a_B`` of each joint point B_i, which is evaluated once per acceleration.
        """
        sqrt = math.sqrt
        legs, I, I_C, r_cm, g = self._single_constants()
        m1, c1, m2, c2, m = self.m1, self.c1, self.m2, self.c2, self.mass
        I00, I01, I02 = I[0]
        I10, I11, I12 = I[1]
        I20, I21, I22 = I[2]
        gx, gy, gz = g
        px, py, pz, ro, pi, ya = X
        vx, vy, vz, wx, wy, wz = V
        ca, sa, cb, sb, cg, sg = math.cos(ro), math.sin(ro), math.cos(pi), math.sin(pi), math.cos(ya), math.sin(ya)
        R00, R01, R02 = cb * cg, sa * sb * cg - ca * sg, ca * sb * cg + sa * sg
        R10, R11, R12 = cb * sg, sa * sb * sg + ca * cg, ca * sb * sg - sa * cg
        R20, R21, R22 = -sb, sa * cb, ca * cb
        nacc = len(Vdot_list)
        # Per acceleration: running sums of b_i and r_B,i x b_i.
        sum_b = [[0.0] * 6 for _ in range(nacc)]
        J_rows = []
        for (Ax, Ay, Az), (Bx, By, Bz), (ux, uy, uz) in legs:
            # --- state-only part ---
            rx = R00 * Bx + R01 * By + R02 * Bz
            ry = R10 * Bx + R11 * By + R12 * Bz
            rz = R20 * Bx + R21 * By + R22 * Bz
            Lx, Ly, Lz = px + rx - Ax, py + ry - Ay, pz + rz - Az
            l = sqrt(Lx * Lx + Ly * Ly + Lz * Lz)
            il = 1.0 / l
            sx, sy, sz = Lx * il, Ly * il, Lz * il
            J_rows.append([sx, sy, sz, ry * sz - rz * sy, rz * sx - rx * sz, rx * sy - ry * sx])
            wrx, wry, wrz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx  # w x r_B
            vBx, vBy, vBz = vx + wrx, vy + wry, vz + wrz
            ld = sx * vBx + sy * vBy + sz * vBz
            sdx, sdy, sdz = (vBx - ld * sx) * il, (vBy - ld * sy) * il, (vBz - ld * sz) * il
            su1 = sx * ux + sy * uy + sz * uz
            cq1 = sqrt(1.0 - su1 * su1)
            icq = 1.0 / cq1
            nx, ny, nz = (sx - su1 * ux) * icq, (sy - su1 * uy) * icq, (sz - su1 * uz) * icq
            u2x, u2y, u2z = (sy * uz - sz * uy) * icq, (sz * ux - sx * uz) * icq, (sx * uy - sy * ux) * icq
            wpx, wpy, wpz = sy * sdz - sz * sdy, sz * sdx - sx * sdz, sx * sdy - sy * sdx  # s x sdot
            lam = (nx * wpx + ny * wpy + nz * wpz) * icq
            wLx, wLy, wLz = wpx - lam * sx, wpy - lam * sy, wpz - lam * sz
            q0q1 = (wLx * ux + wLy * uy + wLz * uz) * (wLx * u2x + wLy * u2y + wLz * u2z)
            xLx, xLy, xLz = u2y * sz - u2z * sy, u2z * sx - u2x * sz, u2x * sy - u2y * sx  # u2 x s
            # Gyroscopic moment of the links, link frame [u2 x s, u2, s].
            w0 = wLx * xLx + wLy * xLy + wLz * xLz
            w1 = wLx * u2x + wLy * u2y + wLz * u2z
            w2 = wLx * sx + wLy * sy + wLz * sz
            Iw0 = I00 * w0 + I01 * w1 + I02 * w2
            Iw1 = I10 * w0 + I11 * w1 + I12 * w2
            Iw2 = I20 * w0 + I21 * w1 + I22 * w2
            gy0, gy1, gy2 = w1 * Iw2 - w2 * Iw1, w2 * Iw0 - w0 * Iw2, w0 * Iw1 - w1 * Iw0
            cwx, cwy, cwz = wLy * sdz - wLz * sdy, wLz * sdx - wLx * sdz, wLx * sdy - wLy * sdx  # wL x sdot
            # w x (w x r_B): the centripetal part of a_B.
            aBcx, aBcy, aBcz = wy * wrz - wz * wry, wz * wrx - wx * wrz, wx * wry - wy * wrx
            sdsd = sdx * sdx + sdy * sdy + sdz * sdz
            k2 = 2.0 * ld
            mlc = m2 * (l - c2)
            kG = m1 * c1 + mlc
            Gx, Gy, Gz = kG * (sy * gz - sz * gy), kG * (sz * gx - sx * gz), kG * (sx * gy - sy * gx)  # G_A
            for k in range(nacc):
                ax, ay, az, alx, aly, alz = Vdot_list[k]
                # --- part affine in a_B ---
                aBx = ax + (aly * rz - alz * ry) + aBcx
                aBy = ay + (alz * rx - alx * rz) + aBcy
                aBz = az + (alx * ry - aly * rx) + aBcz
                ppx, ppy, ppz = (aBx - k2 * sdx) * il, (aBy - k2 * sdy) * il, (aBz - k2 * sdz) * il
                tx, ty, tz = ppx - cwx, ppy - cwy, ppz - cwz
                apx, apy, apz = sy * tz - sz * ty, sz * tx - sx * tz, sx * ty - sy * tx  # alpha_perp
                mu = (q0q1 - (nx * apx + ny * apy + nz * apz)) * icq
                alx_, aly_, alz_ = apx + mu * sx, apy + mu * sy, apz + mu * sz  # alpha_L
                ldd = sx * aBx + sy * aBy + sz * aBz + l * sdsd
                f = ldd * il
                sddx, sddy, sddz = ppx - f * sx, ppy - f * sy, ppz - f * sz
                a1x, a1y, a1z = c1 * sddx, c1 * sddy, c1 * sddz
                a2x, a2y, a2z = aBx - c2 * sddx, aBy - c2 * sddy, aBz - c2 * sddz
                e0 = alx_ * xLx + aly_ * xLy + alz_ * xLz
                e1 = alx_ * u2x + aly_ * u2y + alz_ * u2z
                e2 = alx_ * sx + aly_ * sy + alz_ * sz
                h0 = I00 * e0 + I01 * e1 + I02 * e2 + gy0
                h1 = I10 * e0 + I11 * e1 + I12 * e2 + gy1
                h2 = I20 * e0 + I21 * e1 + I22 * e2 + gy2
                k1 = m1 * c1
                # D - G_A
                Dx = (xLx * h0 + u2x * h1 + sx * h2 + k1 * (sy * a1z - sz * a1y) + mlc * (sy * a2z - sz * a2y)) - Gx
                Dy = (xLy * h0 + u2y * h1 + sy * h2 + k1 * (sz * a1x - sx * a1z) + mlc * (sz * a2x - sx * a2z)) - Gy
                Dz = (xLz * h0 + u2z * h1 + sz * h2 + k1 * (sx * a1y - sy * a1x) + mlc * (sx * a2y - sy * a2x)) - Gz
                t = (sx * Dx + sy * Dy + sz * Dz) * icq
                mx, my, mz = (t * nx - Dx) * il, (t * ny - Dy) * il, (t * nz - Dz) * il  # s x f_B
                fa = m2 * ((gx - a2x) * sx + (gy - a2y) * sy + (gz - a2z) * sz)
                bx = fa * sx + (my * sz - mz * sy)
                by = fa * sy + (mz * sx - mx * sz)
                bz = fa * sz + (mx * sy - my * sx)
                acc = sum_b[k]
                acc[0] += bx
                acc[1] += by
                acc[2] += bz
                acc[3] += ry * bz - rz * by
                acc[4] += rz * bx - rx * bz
                acc[5] += rx * by - ry * bx
        # Platform (+ payload) about C: r = R r_cm, I_W x = R I_C R^T x.
        cx, cy, cz = r_cm
        rcx = R00 * cx + R01 * cy + R02 * cz
        rcy = R10 * cx + R11 * cy + R12 * cz
        rcz = R20 * cx + R21 * cy + R22 * cz
        (C00, C01, C02), (C10, C11, C12), (C20, C21, C22) = I_C

        def I_W(x0, x1, x2):
            y0 = R00 * x0 + R10 * x1 + R20 * x2  # R^T x
            y1 = R01 * x0 + R11 * x1 + R21 * x2
            y2 = R02 * x0 + R12 * x1 + R22 * x2
            z0 = C00 * y0 + C01 * y1 + C02 * y2
            z1 = C10 * y0 + C11 * y1 + C12 * y2
            z2 = C20 * y0 + C21 * y1 + C22 * y2
            return (R00 * z0 + R01 * z1 + R02 * z2, R10 * z0 + R11 * z1 + R12 * z2, R20 * z0 + R21 * z1 + R22 * z2)

        Iw0, Iw1, Iw2 = I_W(wx, wy, wz)
        gyx, gyy, gyz = wy * Iw2 - wz * Iw1, wz * Iw0 - wx * Iw2, wx * Iw1 - wy * Iw0  # w x I_W w
        wrx, wry, wrz = wy * rcz - wz * rcy, wz * rcx - wx * rcz, wx * rcy - wy * rcx  # w x r
        ccx, ccy, ccz = wy * wrz - wz * wry, wz * wrx - wx * wrz, wx * wry - wy * wrx  # w x (w x r)
        # Weight wrench: [m g, r x m g].
        WGx, WGy, WGz = m * gx, m * gy, m * gz
        WNx, WNy, WNz = rcy * WGz - rcz * WGy, rcz * WGx - rcx * WGz, rcx * WGy - rcy * WGx
        Q_list = []
        for k in range(nacc):
            ax, ay, az, alx, aly, alz = Vdot_list[k]
            sb_ = sum_b[k]
            Fx = m * (ax + (aly * rcz - alz * rcy) + ccx)
            Fy = m * (ay + (alz * rcx - alx * rcz) + ccy)
            Fz = m * (az + (alx * rcy - aly * rcx) + ccz)
            Ia0, Ia1, Ia2 = I_W(alx, aly, alz)
            Nx = Ia0 + gyx + m * (rcy * az - rcz * ay)
            Ny = Ia1 + gyy + m * (rcz * ax - rcx * az)
            Nz = Ia2 + gyz + m * (rcx * ay - rcy * ax)
            Q_list.append([Fx - WGx - sb_[0], Fy - WGy - sb_[1], Fz - WGz - sb_[2],
                           Nx - WNx - sb_[3], Ny - WNy - sb_[4], Nz - WNz - sb_[5]])
        return Q_list, J_rows

    @staticmethod
    def _floats6(a, name):
        """The 6 entries of ``a`` as Python floats (fast arithmetic), or ValueError naming ``name``."""
        try:
            vals = a.tolist() if isinstance(a, np.ndarray) else [float(x) for x in a]
            ok = len(vals) == 6 and not isinstance(vals[0], list)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"{name} must have shape (6,) for the single-pose path; got {np.shape(a)}")
        return vals

    def _raise_non_finite(self, **arrays):
        for name, a in arrays.items():
            if a is not None and not np.all(np.isfinite(np.asarray(a, float))):
                raise ValueError(f"{name} contains NaN or infinite values")
        raise ValueError("the single-pose inverse dynamics is not finite at this pose (singular Jacobian "
                         "or a leg along its universal joint's first axis)")

    def actuator_forces_single(self, X, V, Vdot, wrench_W=None) -> np.ndarray:
        """Leg forces tau (6,) N for ONE pose: the low-overhead path of :meth:`actuator_forces`.

        Same equations and conventions as :meth:`actuator_forces` (which stays
        the vectorised reference; the two agree to rounding), written in plain
        float arithmetic for the 1 kHz controller (tens of microseconds instead
        of about 0.4 ms for numpy on (1, 6) arrays).

        Parameters
        ----------
        X : (6,) pose [m, rad].
        V : (6,) twist [v_WC_W, w_WP_W] (m/s, rad/s).
        Vdot : (6,) [a_WC_W, alpha_WP_W] (m/s^2, rad/s^2).
        wrench_W : (6,) external wrench [F_d, n_d about C] (N, N m), world; default zero.

        Returns
        -------
        tau : (6,) N, positive extends the leg.

        Raises
        ------
        ValueError : an input is not 6 numbers, or the result is not finite
            (non-finite input, or a singular pose).
        """
        Xl, Vl, Al = self._floats6(X, "X"), self._floats6(V, "V"), self._floats6(Vdot, "Vdot")
        (Q,), J_rows = self._q_single(Xl, Vl, [Al])
        if wrench_W is not None:
            Wl = self._floats6(wrench_W, "wrench_W")
            Q = [Q[i] - Wl[i] for i in range(6)]
        tau = np.linalg.solve(np.array(J_rows).T, np.array(Q))
        if not math.isfinite(float(tau.sum())):
            self._raise_non_finite(X=X, V=V, Vdot=Vdot, wrench_W=wrench_W)
        return tau

    def task_space_terms_single(self, X, V) -> tuple[np.ndarray, np.ndarray]:
        """(M (6, 6), h (6,)) for ONE pose: the low-overhead path of :meth:`task_space_terms`.

        ``M Vdot + h = J^T tau + wrench_W``. The state-only part of the
        computation is done once and the part affine in the accelerations is
        evaluated for Vdot = 0 and the six unit accelerations (exact up to rounding).
        """
        Xl, Vl = self._floats6(X, "X"), self._floats6(V, "V")
        Q, _ = self._q_single(Xl, Vl, _UNIT_ACCELERATIONS)
        Q = np.array(Q)  # (7, 6)
        h = Q[0]
        M = (Q[1:] - h).T
        if not math.isfinite(float(M.sum() + h.sum())):
            self._raise_non_finite(X=X, V=V)
        return M, h

    def jacobian_transpose(self, X) -> np.ndarray:
        """J(X)^T, (N, 6, 6) or (6, 6): maps leg forces to the wrench on the platform about C."""
        J = kin.jacobian(self.geometry, X)
        return np.swapaxes(J, -1, -2)
