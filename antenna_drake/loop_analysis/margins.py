"""Margins of the sampled loop broken at all six drive commands at once: disk, delay, gain interval.

The loop transfer (the negative-feedback convention of
:func:`antenna_drake.loop_analysis.loop.leg_loop`, now 6 x 6)::

    L(z) = -C_u (zI - A_o)^-1 B_v        A_o: the loop with every drive command cut

maps a command injected into the six drives to what the controller
commands in response. Its figures (definitions and formulas in
``docs/loop_margins.md``):

* **open-loop unstable poles**: eigenvalues of ``A_o`` outside the unit circle, given as
  ``s = ln(z) / T`` (1/s). A loop with P of them is stable only if the eigenloci of L
  encircle -1 P times: it is conditionally stable, so a gain margin has two bounds.
* **disk margin** (balanced, skew sigma): ``alpha = 1 / max_w mu(S - (1 - sigma)/2 I)`` with
  ``S = (I + L)^-1`` and ``mu`` the structured singular value for six independent complex
  scalars (each drive's gain and phase vary in the disk at once). ``mu`` is its D-scaled
  upper bound ``min_D sigma_max(D M D^-1)`` (exact for up to three blocks, the standard bound
  beyond, as python-control's ``disk_margins`` through SLICOT AB13MD), so alpha is a
  guaranteed margin. For sigma = 0 it gives +-``20 log10((1 + alpha/2)/(1 - alpha/2))`` dB and
  +-``2 atan(alpha/2)`` deg on all drives simultaneously.
* **gain margin interval**: the common real gain k on all six commands for which the loop stays
  stable, ``(k_low, k_high)`` around 1, from the gains at which an eigenlocus of L crosses the
  negative real axis (``-1/k`` an eigenvalue of ``L(e^{jwT})``), each bound checked by the
  closed loop's eigenvalues on both sides.
* **delay margin**: the smallest common delay on the six drive commands that destabilises the
  loop, found on the exact sampled loop with the delay (a fractional delay of a held command:
  modified z-transform) by a scan in half periods and bisection. The eigenloci estimate
  ``(angle(lambda) + pi) / w`` at the unit-circle crossings of the eigenvalues is given beside it
  with its frequency.

The grid is logarithmic from ``F_MIN_HZ`` to the Nyquist frequency and every extremum is refined
(bounded scalar search in frequency, bisection for crossings), so no figure is read off the grid.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment, minimize, minimize_scalar

from antenna_drake import kinematics as kin
from antenna_drake.loop_analysis.loop import ModalResponse, _zoh

#: Lowest frequency of the margin grid, Hz.
F_MIN_HZ = 1e-3
#: Points of the margin grid.
NUM_GRID = 1200
#: Eigenvalues within this distance of z = 1 belong to states nothing drives (kept at rest): not poles that grow.
AT_ONE_TOL = 1e-9


@dataclasses.dataclass
class DriveLoop:
    """L(z) of the loop broken at all six drive commands (balanced realization) and its closed loops.

    Attributes
    ----------
    A, B, C : the open loop ``A_o``, ``B_v`` (6 inputs: the injected commands, N) and ``-C_u`` (6 outputs,
        the controller's commands, N), after a diagonal similarity that balances A (1 x 1 for one leg).
    T : control period, s.
    loop : the :class:`~antenna_drake.loop_analysis.loop.DiscreteLoop` it was cut from.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    T: float
    loop: object

    def __post_init__(self):
        self._resp = ModalResponse(self.A, self.B, self.C, np.zeros((self.C.shape[0], self.B.shape[1])))

    def response(self, f_hz) -> np.ndarray:
        """L(e^{j 2 pi f T}) (K, 6, 6) at the frequencies ``f_hz``."""
        f = np.atleast_1d(np.asarray(f_hz, float))
        return self._resp(np.exp(2j * np.pi * f * self.T))

    def closed(self, gain: float = 1.0) -> np.ndarray:
        """The closed loop's A with a common gain ``gain`` on the cut commands (1: the nominal loop)."""
        return self.A - gain * self.B @ self.C

    def grid(self, num: int = NUM_GRID) -> np.ndarray:
        return np.geomspace(F_MIN_HZ, 0.5 / self.T * (1 - 1e-9), num)


def drive_loop(loop, leg: int | None = None) -> DriveLoop:
    """The :class:`DriveLoop` of a :class:`~antenna_drake.loop_analysis.loop.DiscreteLoop` (all six drives cut).

    ``leg``: only that leg's command cut (1 x 1, the other five closed; its classical loop).
    """
    if leg is None:
        A, _, B_v, _, C_u = loop.matrices(open_legs=range(kin.NUM_LEGS))
    else:
        A, _, B_v, _, C_u = loop.matrices(open_leg=leg)
        B_v, C_u = B_v[:, leg:leg + 1], C_u[leg:leg + 1]
    Ab, Tb = scipy.linalg.matrix_balance(A, permute=False)
    return DriveLoop(Ab, np.linalg.solve(Tb, B_v), -C_u @ Tb, float(loop.T), loop)


def growing(z: np.ndarray) -> np.ndarray:
    """The eigenvalues that can grow: all except those at z = 1 to within :data:`AT_ONE_TOL`."""
    return z[np.abs(z - 1.0) >= AT_ONE_TOL]


def spectral_radius(A: np.ndarray) -> float:
    """max |z| over the eigenvalues of A that can grow (< 1: stable)."""
    z = growing(np.linalg.eigvals(A))
    return float(np.abs(z).max()) if z.size else 0.0


def open_loop_unstable_poles(dl: DriveLoop) -> list[dict]:
    """The open loop's poles outside the unit circle: s = ln(z)/T (real part and frequency), |z|."""
    z = growing(np.linalg.eigvals(dl.A))
    z = z[(np.abs(z) > 1.0) & (z.imag >= -1e-12)]
    s = np.log(z.astype(complex)) / dl.T
    out = [{"real_1_per_s": float(si.real), "frequency_hz": float(abs(si.imag) / (2 * math.pi)),
            "magnitude_z": float(abs(zi))} for si, zi in zip(s, z)]
    return sorted(out, key=lambda p: p["real_1_per_s"])


# -- the structured singular value bound ------------------------------------------------------
def _sigma_max(M: np.ndarray) -> np.ndarray:
    return np.linalg.svd(M, compute_uv=False)[..., 0]


def mu_upper_bound(M: np.ndarray) -> tuple[float, np.ndarray]:
    """(mu, d): ``min_d sigma_max(diag(d) M diag(d)^-1)`` over positive d, for one square complex M.

    Complex scalar blocks on the diagonal: the bound is convex in ``log d``; its gradient is
    ``sigma (|u|^2 - |v|^2)`` with u, v the top singular vectors.
    """
    M = np.asarray(M, complex)
    n = M.shape[0]
    if n == 1:
        return float(abs(M[0, 0])), np.ones(1)
    x0 = np.zeros(n - 1)  # d_0 = 1 fixes the scale

    def fun(x):
        d = np.exp(np.r_[0.0, x])
        U, s, Vh = np.linalg.svd(d[:, None] * M / d[None, :])
        g = s[0] * (np.abs(U[:, 0]) ** 2 - np.abs(Vh[0]) ** 2)
        return s[0], g[1:]

    x = _osborne(M)
    if fun(x)[0] > fun(x0)[0]:
        x = x0
    r = minimize(fun, x, jac=True, method="BFGS", options={"gtol": 1e-10, "maxiter": 200})
    best = min((fun(x)[0], x), (float(r.fun), r.x), key=lambda p: p[0])
    return float(best[0]), np.exp(np.r_[0.0, best[1]])


def _osborne(M: np.ndarray, iterations: int = 20) -> np.ndarray:
    """log d (n-1,) of Osborne's balancing of |M| (row and column norms equal): a start for the bound."""
    a = np.abs(M) ** 2
    np.fill_diagonal(a, 0.0)
    x = np.zeros(M.shape[0])
    for _ in range(iterations):
        e = np.exp(x)
        row = (a * (e[:, None] / e[None, :]) ** 2).sum(axis=1)
        col = (a * (e[:, None] / e[None, :]) ** 2).sum(axis=0)
        ok = (row > 0) & (col > 0)
        x[ok] += 0.25 * np.log(col[ok] / row[ok])
    return x[1:] - x[0]


def _osborne_bound(M: np.ndarray) -> np.ndarray:
    """sigma_max of the Osborne-scaled matrices (K,): an upper bound on mu at every grid point (vectorised)."""
    a = np.abs(M) ** 2
    K, n, _ = M.shape
    a[:, np.arange(n), np.arange(n)] = 0.0
    x = np.zeros((K, n))
    for _ in range(20):
        r = np.exp(x[:, :, None] - x[:, None, :]) ** 2
        row, col = (a * r).sum(axis=2), (a * r).sum(axis=1)
        ok = (row > 0) & (col > 0)
        x[ok] += 0.25 * np.log(col[ok] / row[ok])
    e = np.exp(x)
    return np.minimum(_sigma_max(e[:, :, None] * M / e[:, None, :]), _sigma_max(M))


# -- disk margin -------------------------------------------------------------------------------
def _disk_matrix(H: np.ndarray, skew: float) -> np.ndarray:
    eye = np.eye(H.shape[-1])
    return np.linalg.inv(eye + H) + 0.5 * (skew - 1.0) * eye


def disk_gain_phase(alpha: float, skew: float = 0.0) -> tuple[float, float, float]:
    """(low dB, high dB, phase deg) of the disk of size alpha and skew sigma (python-control's formulas)."""
    g_min = (1 - 0.5 * alpha * (1 - skew)) / (1 + 0.5 * alpha * (1 + skew))
    den = 1 - 0.5 * alpha * (1 + skew)
    g_max = (1 + 0.5 * alpha * (1 - skew)) / den if den > 0 else math.inf
    lo = 20 * math.log10(g_min) if g_min > 0 else -math.inf
    hi = 20 * math.log10(g_max) if math.isfinite(g_max) else math.inf
    if not math.isfinite(g_max):
        return lo, hi, 90.0
    c = (1 + g_min * g_max) / (g_min + g_max)
    return lo, hi, math.degrees(math.acos(c)) if abs(c) < 1 else math.inf


def disk_margin(dl: DriveLoop, skew: float = 0.0, f_hz=None, structured: bool = True) -> dict:
    """Disk margin of the six drives at once: alpha, its gain (dB) and phase (deg) and the frequency.

    ``structured`` False: the unstructured bound ``1 / max_w sigma_max(M)`` (for skew 1 that is
    ``min_w sigma_min(I + L)``), a lower bound of the structured margin.
    """
    f = dl.grid() if f_hz is None else np.asarray(f_hz, float)
    H = dl.response(f)
    M = _disk_matrix(H, skew)
    bound = _osborne_bound(M) if structured else _sigma_max(M)

    def mu_at(fr: float) -> float:
        Mf = _disk_matrix(dl.response([fr]), skew)[0]
        return mu_upper_bound(Mf)[0] if structured else float(_sigma_max(Mf))

    # the peak of the bound and the other local peaks within 20 % of it: refine each in frequency
    peaks = [k for k in range(f.size) if (k == 0 or bound[k] >= bound[k - 1])
             and (k == f.size - 1 or bound[k] >= bound[k + 1]) and bound[k] >= 0.8 * bound.max()]
    best = (-math.inf, math.nan)
    for k in sorted(peaks, key=lambda i: -bound[i])[:6]:
        lo, hi = f[max(k - 1, 0)], f[min(k + 1, f.size - 1)]
        r = minimize_scalar(lambda lf: -mu_at(math.exp(lf)), bounds=(math.log(lo), math.log(hi)), method="bounded",
                            options={"xatol": 1e-7})
        cands = [(-float(r.fun), math.exp(float(r.x))), (mu_at(f[k]), float(f[k]))]
        best = max([best, *cands], key=lambda c: c[0])
    alpha = 1.0 / best[0]
    lo_db, hi_db, deg = disk_gain_phase(alpha, skew)
    return {"alpha": alpha, "frequency_hz": best[1], "gain_low_db": lo_db, "gain_high_db": hi_db,
            "phase_deg": deg, "skew": skew}


# -- eigenloci ---------------------------------------------------------------------------------
def eigenloci(H: np.ndarray) -> np.ndarray:
    """Eigenvalues (K, 6) of L at the grid frequencies, each column one continuous branch (matched in order)."""
    lam = np.linalg.eigvals(H)
    for k in range(1, lam.shape[0]):
        cost = np.abs(lam[k - 1][:, None] - lam[k][None, :])
        _, j = linear_sum_assignment(cost)
        lam[k] = lam[k][j]
    return lam


def _track(dl: DriveLoop, fa: float, fb: float, la: complex, lb: complex, fun, iterations: int = 50):
    """Bisection in frequency of the branch from (fa, la) to (fb, lb) for a sign change of ``fun(lambda)``."""
    va = fun(la)
    for _ in range(iterations):
        fm = math.sqrt(fa * fb)
        guess = la + (lb - la) * (math.log(fm / fa) / math.log(fb / fa))
        lm_all = np.linalg.eigvals(dl.response([fm])[0])
        lm = lm_all[int(np.argmin(np.abs(lm_all - guess)))]
        if np.sign(fun(lm)) == np.sign(va):
            fa, la, va = fm, lm, fun(lm)
        else:
            fb, lb = fm, lm
        if fb / fa - 1 < 1e-10:
            break
    return math.sqrt(fa * fb), 0.5 * (la + lb)


def _crossings(dl: DriveLoop, f: np.ndarray, lam: np.ndarray, fun, keep) -> list[tuple[float, complex]]:
    out = []
    v = fun(lam)
    for b in range(lam.shape[1]):
        for k in np.flatnonzero(np.sign(v[:-1, b]) * np.sign(v[1:, b]) < 0):
            if not keep(lam[k, b]) and not keep(lam[k + 1, b]):
                continue
            fc, lc = _track(dl, f[k], f[k + 1], lam[k, b], lam[k + 1, b], fun)
            if keep(lc):
                out.append((fc, lc))
    return out


def gain_margin_interval(dl: DriveLoop, f_hz=None, lam=None) -> dict:
    """The common gain interval (dB) around 1 in which the loop stays stable, with the frequencies of its bounds.

    Each finite bound is checked on the closed loop: stable 0.1 dB inside, unstable 0.1 dB outside
    (``checked``).
    """
    f = dl.grid() if f_hz is None else np.asarray(f_hz, float)
    lam = eigenloci(dl.response(f)) if lam is None else lam
    cands = [(-1.0 / lc.real, fc) for fc, lc in _crossings(dl, f, lam, np.imag, lambda x: x.real < 0)]
    ln = np.linalg.eigvals(dl.response([0.5 / dl.T])[0])  # z = -1: L is real there
    cands += [(-1.0 / x.real, 0.5 / dl.T) for x in ln if abs(x.imag) < 1e-9 * max(1.0, abs(x)) and x.real < 0]
    below = [c for c in cands if c[0] < 1.0]
    above = [c for c in cands if c[0] > 1.0]
    lo = max(below, default=(0.0, math.nan))
    hi = min(above, default=(math.inf, math.nan))
    step = 10 ** (0.1 / 20)
    checked = True
    for k, inside in ((lo[0], lo[0] * step), (hi[0], hi[0] / step)):
        if 0 < k < math.inf:
            outside = k * k / inside
            checked &= spectral_radius(dl.closed(inside)) < 1.0 <= spectral_radius(dl.closed(outside))
    db = [20 * math.log10(k) if 0 < k < math.inf else (-math.inf if k == 0 else math.inf) for k in (lo[0], hi[0])]
    return {"gain_margin_interval_db": db, "frequencies_hz": [lo[1], hi[1]], "checked": bool(checked)}


# -- delay margin ------------------------------------------------------------------------------
def delayed_loop(loop, delay_s: float) -> np.ndarray:
    """A of the closed loop with a common delay ``delay_s`` on the six drive commands (exact sampled model).

    The delay ``d T + theta`` (0 <= theta < T) of the held command splits each period: the plant
    sees ``u[k-d-1]`` for theta and ``u[k-d]`` for the rest (modified z-transform), so
    ``x[k+1] = Phi x[k] + e^{A (T - theta)} Gamma(theta) u[k-d-1] + Gamma(T - theta) u[k-d]``
    with ``Gamma(h) = int_0^h e^{A s} ds B_u``. The commands wait in a delay line in the state.
    """
    if loop.A_cont is None:
        raise ValueError("the loop carries no continuous plant (build it with discrete_loop)")
    T = loop.T
    d = int(math.floor(delay_s / T + 1e-12))
    theta = max(delay_s - d * T, 0.0)
    _, G_rest = _zoh(loop.A_cont, loop.Bu_cont, T - theta)
    E_rest = scipy.linalg.expm(loop.A_cont * (T - theta))
    _, G_head = _zoh(loop.A_cont, loop.Bu_cont, theta) if theta > 0 else (None, np.zeros_like(G_rest))
    G_prev = E_rest @ G_head
    A0, _, _, _, C_u = loop.matrices(open_legs=range(kin.NUM_LEGS))
    n, m = A0.shape[0], kin.NUM_LEGS
    n_p = loop.Phi.shape[0]
    nd = d + 1
    A = np.zeros((n + m * nd, n + m * nd))
    A[:n, :n] = A0
    line = [slice(n + m * j, n + m * (j + 1)) for j in range(nd)]  # line[j] holds u[k - j - 1]
    A[line[0], :n] = C_u
    for j in range(1, nd):
        A[line[j], line[j - 1]] = np.eye(m)
    if d == 0:
        A[:n_p, :n] += G_rest @ C_u[:, :n]
    else:
        A[:n_p, line[d - 1]] += G_rest
    A[:n_p, line[d]] += G_prev
    return A


def delay_margin(dl: DriveLoop, f_hz=None, lam=None, max_periods: int = 40, tol_s: float = 1e-7) -> dict:
    """Smallest common delay (s) on the six drive commands that destabilises the loop; None: none up to max.

    Exact on the sampled loop (:func:`delayed_loop`): scanned in half periods, then bisected to ``tol_s``.
    ``estimate_s`` and ``frequency_hz``: the eigenloci estimate and its unit-circle crossing.
    """
    loop, T = dl.loop, dl.T
    f = dl.grid() if f_hz is None else np.asarray(f_hz, float)
    lam = eigenloci(dl.response(f)) if lam is None else lam
    est = (math.inf, math.nan)
    for fc, lc in _crossings(dl, f, lam, lambda x: np.log(np.abs(x)), lambda x: True):
        w = 2 * math.pi * fc
        est = min(est, (((np.angle(lc) + math.pi) % (2 * math.pi)) / w, fc))
    if spectral_radius(dl.closed()) >= 1.0:
        return {"delay_margin_s": 0.0, "estimate_s": est[0], "frequency_hz": est[1]}
    lo, hi = 0.0, None
    for j in range(1, 2 * max_periods + 1):
        tau = 0.5 * T * j
        if spectral_radius(delayed_loop(loop, tau)) >= 1.0:
            hi = tau
            break
        lo = tau
    if hi is None:
        return {"delay_margin_s": None, "estimate_s": est[0], "frequency_hz": est[1], "stable_up_to_s": lo}
    while hi - lo > tol_s:
        mid = 0.5 * (lo + hi)
        if spectral_radius(delayed_loop(loop, mid)) >= 1.0:
            hi = mid
        else:
            lo = mid
    return {"delay_margin_s": 0.5 * (lo + hi), "estimate_s": est[0], "frequency_hz": est[1]}


def drive_margins(loop, f_hz=None) -> dict:
    """All six drives at once (JSON-ready): disk margin, delay margin, gain interval, open-loop unstable poles."""
    dl = drive_loop(loop)
    f = dl.grid() if f_hz is None else np.asarray(f_hz, float)
    lam = eigenloci(dl.response(f))
    unstable = open_loop_unstable_poles(dl)
    stable = spectral_radius(dl.closed()) < 1.0
    out: dict = {"open_loop_unstable_poles": len(unstable), "open_loop_unstable_poles_list": unstable,
                 "drives_closed_loop_stable": stable}
    if not stable:
        return {**out, "disk_margin_db": None, "disk_margin_deg": None, "disk_margin_alpha": None,
                "disk_margin_hz": None, "delay_margin_ms": 0.0, "delay_margin_hz": None,
                "gain_margin_interval_db": None, "gain_margin_interval_hz": None,
                "margins_reason": "the closed loop is unstable"}
    dm = disk_margin(dl, 0.0, f)
    gi = gain_margin_interval(dl, f, lam)
    de = delay_margin(dl, f, lam)
    ms = None if de["delay_margin_s"] is None else 1e3 * de["delay_margin_s"]
    return {**out, "disk_margin_db": dm["gain_high_db"], "disk_margin_deg": dm["phase_deg"],
            "disk_margin_alpha": dm["alpha"], "disk_margin_hz": dm["frequency_hz"],
            "delay_margin_ms": ms, "delay_margin_periods": None if ms is None else ms * 1e-3 / dl.T,
            "delay_margin_hz": de["frequency_hz"], "delay_margin_estimate_ms": 1e3 * de["estimate_s"],
            "gain_margin_interval_db": gi["gain_margin_interval_db"],
            "gain_margin_interval_hz": gi["frequencies_hz"], "gain_margin_interval_checked": gi["checked"]}
