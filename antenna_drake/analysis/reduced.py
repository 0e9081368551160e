"""Independent reduced modal model in task space (numpy only, no Drake).

Coordinates: the platform twist displacement ``xi = [dp_C, dtheta]`` (m, rad,
world axes), the same as the rigid-loop model of :mod:`modal`.

Stiffness: ``K = J^T diag(k) J`` with the leg Jacobian J (ldot = J V): the
legs' axial springs only (no gravity or preload geometric stiffness).

Mass: the spatial inertia of platform + payload about C, plus a lumping of
each leg's mass at its platform joint B_i:

``lumping="kinetic"`` (default)
    The exact kinetic energy of a leg whose links do not spin about the
    leg axis. For a velocity v_B of B_i, with s the leg direction, l the leg
    length, the lower link rotating about A_i and the upper link sliding and
    rotating with it:

        T_i = 1/2 v_B^T [ m2 s s^T + (m1 c1^2 + I1 + m2 (l - c2)^2 + I2) / l^2 (1 - s s^T) ] v_B

    (I1, I2 the links' transverse inertias about their COM, c1 measured
    from A_i, c2 from B_i). What it leaves out: the axial spin that a
    universal joint forces on the leg, the links' inertia
    products, gravity and preload stiffness.
``lumping="none"``
    Massless legs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config.scenario import inertia_matrix

LUMPINGS = ("kinetic", "none")


@dataclasses.dataclass
class ReducedModel:
    """Mass and stiffness of the reduced model at one pose (twist coordinates).

    Attributes
    ----------
    M : (6, 6) kg, kg m, kg m^2.  K : (6, 6) N/m, N, N m.
    frequencies_hz : (6,) ascending, Hz.  mode_shapes : (6, 6) columns, unnormalised.
    """

    M: np.ndarray
    K: np.ndarray
    frequencies_hz: np.ndarray
    mode_shapes: np.ndarray


def generalized_eigh(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(w2 ascending, Phi) of ``K Phi = M Phi diag(w2)`` for symmetric K and positive definite M, ``Phi^T M Phi = I``.

    numpy only (Cholesky reduction to a standard symmetric problem), the result of ``scipy.linalg.eigh(K, M)``.
    """
    L_inv = np.linalg.inv(np.linalg.cholesky(M))
    C = L_inv @ K @ L_inv.T
    w2, V = np.linalg.eigh(0.5 * (C + C.T))
    return w2, L_inv.T @ V


def rigid_body_mass_matrix(mass_kg: float, I_com_W: np.ndarray, p_CoBcm_W: np.ndarray) -> np.ndarray:
    """6x6 spatial inertia about C for twist [v_C, w] (world coordinates).

    T = 1/2 m |v + w x p|^2 + 1/2 w^T I_com w, with p the COM position from C.
    """
    S = kin.skew(p_CoBcm_W)
    M = np.zeros((6, 6))
    M[:3, :3] = mass_kg * np.eye(3)
    M[:3, 3:] = -mass_kg * S
    M[3:, :3] = mass_kg * S
    M[3:, 3:] = I_com_W - mass_kg * S @ S
    return M


def leg_lumped_masses(scenario, X, ik=None) -> tuple[np.ndarray, np.ndarray]:
    """(M_B (6, 3, 3) kg, T (6, 3, 6)): each leg's kinetic lumping at B_i and ``v_B = T V`` at pose X.

    ``M_B = m2 s s^T + (m1 c1^2 + I1 + m2 (l - c2)^2 + I2) / l^2 (1 - s s^T)`` (module docstring).
    """
    ik = kin.inverse_kinematics(scenario.geometry(), np.asarray(X, float).reshape(6)) if ik is None else ik
    lo, up = scenario.lower_link, scenario.upper_link
    m1, c1, I1 = lo.mass_kg, lo.com_offset_m, 0.5 * (lo.inertia_kg_m2[0] + lo.inertia_kg_m2[1])
    m2, c2, I2 = up.mass_kg, up.com_offset_m, 0.5 * (up.inertia_kg_m2[0] + up.inertia_kg_m2[1])
    s, l, r = ik.unit[0], ik.lengths[0], ik.p_PoB_W[0]
    ss = np.einsum("ki,kj->kij", s, s)
    m_perp = (m1 * c1**2 + I1 + m2 * (l - c2) ** 2 + I2) / l**2
    M_B = m2 * ss + m_perp[:, None, None] * (np.eye(3) - ss)
    T = np.concatenate([np.broadcast_to(np.eye(3), (kin.NUM_LEGS, 3, 3)), -np.stack([kin.skew(ri) for ri in r])],
                       axis=2)
    return M_B, T


def reduced_model(scenario, X, leg_stiffness=None, lumping: str = "kinetic") -> ReducedModel:
    """Reduced model at pose X (6,) of ``scenario``.

    Parameters
    ----------
    scenario : Scenario.
    X : (6,) pose, m and rad.
    leg_stiffness : N/m, default ``scenario.legs.stiffness_n_per_m``.
    lumping : "kinetic" or "none" (module docstring).
    """
    if lumping not in LUMPINGS:
        raise ValueError(f"lumping = {lumping!r}: allowed values are {', '.join(LUMPINGS)}")
    k = float(scenario.legs.stiffness_n_per_m if leg_stiffness is None else leg_stiffness)
    if not np.isfinite(k) or k <= 0:
        raise ValueError(f"leg_stiffness = {leg_stiffness} N/m must be > 0 (allowed range (0, inf) N/m)")
    g = scenario.geometry()
    X = np.asarray(X, float).reshape(6)
    ik = kin.inverse_kinematics(g, X)
    R = ik.R_WP[0]
    J = kin.jacobian(g, X)
    K = k * J.T @ J

    pl = scenario.platform
    M = rigid_body_mass_matrix(pl.mass_kg, R @ inertia_matrix(pl.inertia_kg_m2) @ R.T, np.zeros(3))
    if scenario.payload.mass_kg > 0:
        py = scenario.payload
        M += rigid_body_mass_matrix(py.mass_kg, R @ inertia_matrix(py.inertia_kg_m2) @ R.T,
                                    R @ np.asarray(py.com_m, float))
    if lumping == "kinetic":
        M_B, T = leg_lumped_masses(scenario, X, ik)
        M += np.einsum("kji,kjl,klm->im", T, M_B, T)
    w2, Phi = generalized_eigh(K, M)
    return ReducedModel(M=M, K=K, frequencies_hz=np.sqrt(np.maximum(w2, 0)) / (2 * np.pi), mode_shapes=Phi)
