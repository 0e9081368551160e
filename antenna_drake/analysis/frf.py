"""Harmonic response of the platform (paper Sec. 2.4, 4.2, Table 4, Figs. 9-10).

A harmonic force of amplitude F (N, default 500) along world x, y or z acts
at a point of the platform (default the platform centre C); the response is
the displacement amplitude (mm) of a platform point (default the same
point) along the force direction, over excitation frequency.

Damping
-------
``damping="modal"`` (default): a damping ratio zeta (default 0.02) on every
undamped mode of the model (all of them, closure modes included, so the
response at 0 Hz is the static compliance exactly):

    H(w) = S_out Phi diag(1 / (w_i^2 - w^2 + 2 j zeta w_i w)) Phi^T S_in^T

``damping="physical"``: the model's own damping matrix D (leg dampers and,
for the linearization, the bushing dampers), by complex modal
superposition of the first-order system.

Phase
-----
The phase of the collocated response is ``angle(H)`` in degrees, in
(-180, 180]: the displacement lags the force by ``-phase``. For a force and
response at the same point it lies in [-180, 0] (0 at 0 Hz, -90 at an
isolated undamped natural frequency).

Peaks
-----
Every resonance peak inside the range is located exactly (a vectorised zoom
on |H| around each natural frequency, not limited by the grid). The paper's
Table 4 is reproduced by taking the largest value on a logarithmic grid of
50 points per decade, reported beside it. When the largest
response of the range lies at its upper end (or at a lower end above 0 Hz)
the response may go on rising outside it: :meth:`FrfResult.range_end_warnings`
says so.

Range
-----
:func:`default_f_max_hz` is the range the ``frf`` command uses when no
``--f-max-hz`` is given: twice the highest mechanism mode at that pose,
rounded up to two significant digits (the six mechanism resonances and
their fall-off lie inside it; the closure modes far above do not).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.analysis.defaults import GRID_POINTS_PER_DECADE, HARMONIC_FORCE_N, MODAL_DAMPING_RATIO

DIRECTIONS = ("x", "y", "z")
DAMPING_MODELS = ("modal", "physical")


@dataclasses.dataclass
class FrfResult:
    """Harmonic response amplitudes.

    Attributes
    ----------
    frequencies_hz : (n,) excitation frequencies, Hz.
    directions : the force directions, subset of ("x", "y", "z").
    amplitude_mm : (len(directions), n) displacement amplitude along the force, mm.
    phase_deg : (len(directions), n) phase of that displacement relative to the
        force, deg in (-180, 180] (module docstring).
    peaks : per direction, list of {"frequency_hz", "amplitude_mm"} of every
        exact resonance peak inside the range, largest first.
    peak_frequency_hz, peak_amplitude_mm : (len(directions),) the largest
        response inside the range (exact; a range end when no peak is higher).
    grid_peak_frequency_hz, grid_peak_amplitude_mm : (len(directions),) the
        largest value on the 50-points-per-decade grid (the paper's method).
    static_mm : (len(directions),) response at 0 Hz, mm.
    amplitude_n, damping, damping_ratio : the excitation and damping used.
    """

    frequencies_hz: np.ndarray
    directions: tuple
    amplitude_mm: np.ndarray
    phase_deg: np.ndarray
    peaks: list
    peak_frequency_hz: np.ndarray
    peak_amplitude_mm: np.ndarray
    grid_peak_frequency_hz: np.ndarray
    grid_peak_amplitude_mm: np.ndarray
    static_mm: np.ndarray
    amplitude_n: float
    damping: str
    damping_ratio: float

    def range_end_warnings(self) -> list[str]:
        """One message per direction whose largest response lies at an end of the range.

        The upper end always counts; the lower end only above 0 Hz (at 0 Hz
        the static response is a true end of the spectrum). Such a "peak" is
        the range's edge, not a resonance: the response may rise beyond it.
        """
        f = self.frequencies_hz
        out = []
        for d, fp in zip(self.directions, self.peak_frequency_hz):
            if fp == f[-1] or (fp == f[0] and f[0] > 0):
                end = "upper" if fp == f[-1] else "lower"
                out.append(f"direction {d}: the largest response lies at the {end} end of the range "
                           f"({fp:g} Hz), not at a resonance; the response may rise beyond it: widen the range")
        return out


def default_f_max_hz(modal) -> float:
    """Twice the highest mechanism natural frequency of ``modal`` (Hz), rounded up to two significant digits.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> default_f_max_hz(SimpleNamespace(frequencies_hz=np.array([66.4, 174.37])))
    350.0
    """
    f = 2.0 * float(np.max(modal.frequencies_hz))
    if not (np.isfinite(f) and f > 0):
        raise ValueError(f"the highest mechanism mode ({f / 2:g} Hz) must be a positive number")
    step = 10.0 ** (np.floor(np.log10(f)) - 1)
    return float(np.ceil(f / step * (1 - 1e-12)) * step)


def paper_grid_hz(f_min_hz: float = 1.0, f_max_hz: float = 100.0, points_per_decade: int = GRID_POINTS_PER_DECADE) -> np.ndarray:
    """Logarithmic grid 10^(k / points_per_decade) within [f_min, f_max] (Hz), the paper's load steps."""
    k0 = int(np.ceil(np.log10(f_min_hz) * points_per_decade - 1e-9))
    k1 = int(np.floor(np.log10(f_max_hz) * points_per_decade + 1e-9))
    return 10.0 ** (np.arange(k0, k1 + 1) / points_per_decade)


def _point_map(X, p_P) -> np.ndarray:
    """(3, 6) map from twist displacement [dp_C, dtheta] to displacement of platform point p_P."""
    r = kin.rpy_to_rotation(np.asarray(X, float)[3:]) @ np.asarray(p_P, float)
    return np.hstack([np.eye(3), -kin.skew(r)])


class HarmonicModel:
    """Receptance of one modal result, evaluated fast at many frequencies.

    Parameters
    ----------
    modal : ModalResult (either method).
    force_point_P, response_point_P : (3,) points in the platform frame P (m),
        default the platform centre C.
    damping : "modal" or "physical".
    damping_ratio : zeta for every mode with ``damping="modal"``, in [0, 1).
    """

    def __init__(self, modal, *, force_point_P=(0.0, 0.0, 0.0), response_point_P=None,
                 damping: str = "modal", damping_ratio: float = MODAL_DAMPING_RATIO):
        if damping not in DAMPING_MODELS:
            raise ValueError(f"damping = {damping!r}: allowed values are {', '.join(DAMPING_MODELS)}")
        zeta = float(damping_ratio)
        if not (np.isfinite(zeta) and 0.0 <= zeta < 1.0):
            raise ValueError(f"damping_ratio = {damping_ratio} is outside the allowed range [0, 1)")
        fp = np.asarray(force_point_P, float)
        rp = fp if response_point_P is None else np.asarray(response_point_P, float)
        for name, v in (("force_point_P", fp), ("response_point_P", rp)):
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be 3 finite numbers (m, platform frame); got {v!r}")
        self.modal, self.damping, self.zeta = modal, damping, zeta
        self._LR = None
        T_in = _point_map(modal.pose, fp) @ modal.S  # (3, n) force -> generalized force is T_in^T
        T_out = _point_map(modal.pose, rp) @ modal.S
        if damping == "modal":
            Phi, w = modal.Phi, modal.omega_rad_s
            self._L = T_out @ Phi  # (3, n)
            self._R = Phi.T @ T_in.T  # (n, 3)
            self._w = w
        else:
            n = modal.M.shape[0]
            Minv = np.linalg.inv(modal.M)
            lam, V = np.linalg.eig(modal.A)
            Bx = np.vstack([np.zeros((n, 3)), Minv @ T_in.T])
            Cx = np.hstack([T_out, np.zeros((3, n))])
            self._lam = lam
            self._L = Cx @ V
            self._R = np.linalg.solve(V, Bx)

    def receptance(self, frequencies_hz) -> np.ndarray:
        """Complex receptance H (n_f, 3, 3), m/N: displacement i per force j."""
        w = 2 * np.pi * np.atleast_1d(np.asarray(frequencies_hz, float))
        if self.damping == "modal":
            wi = self._w
            den = wi[None, :] ** 2 - w[:, None] ** 2 + 2j * self.zeta * wi[None, :] * w[:, None]
        else:
            den = 1j * w[:, None] - self._lam[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):  # an undamped resonance hit exactly: infinite
            return np.einsum("in,fn,nj->fij", self._L, 1.0 / den, self._R)

    def _inv_den(self, f_hz: np.ndarray) -> np.ndarray:
        w = 2 * np.pi * f_hz.reshape(-1, 1)
        if self.damping == "modal":
            wi = self._w
            den = (wi**2)[None, :] - w**2 + (2j * self.zeta * wi)[None, :] * w
        else:
            den = 1j * w - self._lam[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):  # an undamped resonance hit exactly: infinite
            return 1.0 / den

    def collocated_receptance_m_per_n(self, frequencies_hz) -> np.ndarray:
        """H_dd (complex, m/N) for d = x, y, z at once: (n_f, 3), the diagonal of :meth:`receptance`."""
        f = np.asarray(frequencies_hz, float).ravel()
        if self._LR is None:
            self._LR = np.ascontiguousarray((self._L * self._R.T).T, dtype=complex)  # (n_modes, 3)
        with np.errstate(invalid="ignore", over="ignore"):  # inf (an undamped resonance) times a zero share
            return self._inv_den(f) @ self._LR

    def amplitude_m_per_n(self, frequencies_hz, direction: int) -> np.ndarray:
        """|H_dd| (m/N) for direction index d; frequencies of any shape (Hz), same shape out."""
        f = np.asarray(frequencies_hz, float)
        LR = np.ascontiguousarray(self._L[direction] * self._R[:, direction], dtype=complex)
        with np.errstate(invalid="ignore", over="ignore"):
            return np.abs(self._inv_den(f) @ LR).reshape(f.shape)

    def collocated_amplitudes_m_per_n(self, frequencies_hz) -> np.ndarray:
        """|H_dd| (m/N) for d = x, y, z at once: (n_f, 3)."""
        return np.abs(self.collocated_receptance_m_per_n(frequencies_hz))

    def resonance_frequencies_hz(self) -> np.ndarray:
        if self.damping == "modal":
            return self._w / (2 * np.pi)
        lam = self._lam[self._lam.imag > 0]
        return np.sort(np.abs(lam)) / (2 * np.pi)

    def exact_peaks(self, direction: int, f_min_hz: float, f_max_hz: float,
                    points: int = 17, iterations: int = 12) -> list:
        """Every local maximum of |H_dd| inside (f_min, f_max): list of (f_hz, |H| m/N), largest first.

        Around each natural frequency (bracket +-3 zeta) the maximum is
        located by a vectorised zoom: ``points`` samples, keep the two
        neighbours of the best, repeat; the bracket shrinks by
        ``(points - 1) / 2`` per iteration (8^12 ~ 7e10 here), far below any
        frequency grid.
        """
        zeta_b = max(self.zeta, 2e-3) if self.damping == "modal" else 0.05
        fn = self.resonance_frequencies_hz()
        fn = fn[(fn * (1 + 3 * zeta_b) > f_min_hz) & (fn * (1 - 3 * zeta_b) < f_max_hz) & (fn > 0)]
        if fn.size == 0:
            return []
        lo = np.maximum(f_min_hz, fn * (1 - 3 * zeta_b))
        hi = np.minimum(f_max_hz, fn * (1 + 3 * zeta_b))
        lo0, hi0 = lo.copy(), hi.copy()
        t = np.linspace(0.0, 1.0, points)
        rows = np.arange(fn.size)
        for _ in range(iterations):
            grid = lo[:, None] + (hi - lo)[:, None] * t[None, :]
            a = self.amplitude_m_per_n(grid, direction)
            k = np.argmax(a, axis=1)
            f_best = grid[rows, k]
            lo = grid[rows, np.maximum(k - 1, 0)]
            hi = grid[rows, np.minimum(k + 1, points - 1)]
        a_best = self.amplitude_m_per_n(f_best, direction)
        # A local maximum strictly inside its first bracket and the range.
        tol = 1e-9 * f_best
        interior = (f_best - lo0 > 1e3 * tol) & (hi0 - f_best > 1e3 * tol)
        interior &= (f_best > f_min_hz + tol) & (f_best < f_max_hz - tol)
        out: list[tuple[float, float]] = []
        for f, a_ in sorted(zip(f_best[interior], a_best[interior]), key=lambda p: -p[1]):
            if not any(abs(f - g) < 1e-6 * f for g, _ in out):
                out.append((float(f), float(a_)))
        return out


def harmonic_response(
    modal,
    *,
    directions=DIRECTIONS,
    amplitude_n: float = HARMONIC_FORCE_N,
    damping_ratio: float = MODAL_DAMPING_RATIO,
    damping: str = "modal",
    f_min_hz: float = 0.0,
    f_max_hz: float = 100.0,
    num_frequencies: int = 1001,
    force_point_P=(0.0, 0.0, 0.0),
    response_point_P=None,
    points_per_decade: int = GRID_POINTS_PER_DECADE,
) -> FrfResult:
    """Displacement amplitude (mm) against frequency for a harmonic force along x, y, z.

    Parameters
    ----------
    modal : ModalResult from :func:`antenna_drake.analysis.modal.modal_analysis`.
    directions : force directions, any of "x", "y", "z".
    amplitude_n : force amplitude (N), > 0.
    damping_ratio : modal damping ratio in [0, 1) (``damping="modal"``).
    damping : "modal" or "physical" (the model's damping matrix).
    f_min_hz, f_max_hz : frequency range (Hz), 0 <= f_min < f_max.
    num_frequencies : points of the uniform output grid, >= 2.
    force_point_P, response_point_P : platform-frame points (m), default C.
    points_per_decade : the comparison grid (paper: 50), >= 1.

    Returns
    -------
    FrfResult
    """
    dirs = tuple(directions)
    for d in dirs:
        if d not in DIRECTIONS:
            raise ValueError(f"direction = {d!r}: allowed values are x, y, z")
    if not dirs:
        raise ValueError("directions must name at least one of x, y, z")
    F = float(amplitude_n)
    if not (np.isfinite(F) and F > 0):
        raise ValueError(f"amplitude_n = {amplitude_n} N must be > 0 (allowed range (0, inf) N)")
    f0, f1 = float(f_min_hz), float(f_max_hz)
    if not (np.isfinite(f0) and np.isfinite(f1) and 0.0 <= f0 < f1):
        raise ValueError(f"frequency range [{f_min_hz}, {f_max_hz}] Hz must be non-empty and non-negative "
                         f"(0 <= f_min_hz < f_max_hz)")
    if int(num_frequencies) < 2:
        raise ValueError(f"num_frequencies = {num_frequencies} must be >= 2")
    if int(points_per_decade) < 1:
        raise ValueError(f"points_per_decade = {points_per_decade} must be >= 1")
    hm = HarmonicModel(modal, force_point_P=force_point_P, response_point_P=response_point_P,
                       damping=damping, damping_ratio=damping_ratio)
    f = np.linspace(f0, f1, int(num_frequencies))
    grid = paper_grid_hz(max(f0, 10 ** (-3)), f1, int(points_per_decade))
    k = [DIRECTIONS.index(d) for d in dirs]
    amp = np.empty((len(k), f.size))
    peaks, pf, pa, gf, ga, st = [], [], [], [], [], []
    H_all = hm.collocated_receptance_m_per_n(f)
    A_all = np.abs(H_all)
    phase = np.degrees(np.angle(H_all[:, k].T))
    A_grid = hm.collocated_amplitudes_m_per_n(grid) if grid.size else None
    A_0 = hm.collocated_amplitudes_m_per_n([0.0])[0]
    for row, d in enumerate(k):
        a = A_all[:, d]
        amp[row] = a * F * 1e3
        pk = hm.exact_peaks(d, f0, f1)
        peaks.append([{"frequency_hz": fp, "amplitude_mm": ap_ * F * 1e3} for fp, ap_ in pk])
        ends = [(f0, a[0]), (f1, a[-1])]
        best = max(pk + ends, key=lambda t: t[1])
        pf.append(best[0])
        pa.append(best[1] * F * 1e3)
        if A_grid is not None:
            ag = A_grid[:, d]
            gf.append(grid[int(np.argmax(ag))])
            ga.append(float(np.max(ag)) * F * 1e3)
        else:
            gf.append(np.nan)
            ga.append(np.nan)
        st.append(A_0[d] * F * 1e3)
    return FrfResult(
        frequencies_hz=f, directions=dirs, amplitude_mm=amp, phase_deg=phase, peaks=peaks,
        peak_frequency_hz=np.array(pf), peak_amplitude_mm=np.array(pa),
        grid_peak_frequency_hz=np.array(gf), grid_peak_amplitude_mm=np.array(ga),
        static_mm=np.array(st), amplitude_n=F, damping=damping, damping_ratio=float(damping_ratio),
    )
