"""Wind load on the reflector: mean wind plus seeded Kaimal gusts on a dish with tabulated aerodynamics.

Model (quasi-steady aerodynamics; every assumption documented, nothing fitted)
------------------------------------------------------------------------------
* **Wind velocity** (world frame W), horizontal: with the mean direction
  ``d_W = [cos psi, sin psi, 0]`` (``psi = direction_deg``, the direction the
  wind blows *towards*) and ``e_W = [-sin psi, cos psi, 0]`` across it,

      V_W(t) = (U + u(t)) d_W + v(t) e_W,

  ``U = mean_speed_m_s``. The longitudinal gust ``u`` and the lateral gust
  ``v`` are sums of ``num_gust_components`` harmonics at log-spaced
  frequencies ``f_k`` in ``[gust_min_frequency_hz, gust_max_frequency_hz]``
  with amplitudes ``sqrt(2 S(f_k) df_k)`` and phases uniform in [0, 2 pi)
  from ``numpy.random.default_rng(seed)`` (longitudinal first, then lateral:
  the longitudinal gust of a seed is the one earlier versions drew).
* **Spectrum**: the Kaimal spectrum in the form of IEC 61400-1 (ed. 4, 2019,
  Annex C, the Kaimal turbulence model), one-sided,

      S_k(f) = sigma_k^2 (4 L_k / U) / (1 + 6 f L_k / U)^(5/3),

  with ``sigma_u = I U`` (``I = turbulence_intensity``), ``L_u =
  integral_length_m``, ``sigma_v = lateral_turbulence_ratio sigma_u`` and
  ``L_v = lateral_length_ratio L_u`` (IEC: 0.8 and 2.7/8.1). Kaimal is kept
  (the project's choice) because it is the standard's spectrum for a point in
  the surface layer, it integrates to sigma^2 in closed form and a band
  ``[f_1, f_2]`` carries ``(1 + 6 f_1 L/U)^(-2/3) - (1 + 6 f_2 L/U)^(-2/3)`` of
  it (:func:`band_variance`). The gust is coherent over the dish (one point
  of the field, no aerodynamic admittance: assumed; it overstates the load of
  gusts shorter than the dish, i.e. above about U / D).
* **Aerodynamics** (quasi-steady, the instantaneous velocity): in the platform
  frame P, whose +z is the reflector's boresight, ``V_P = R_WP^T V_W``. The
  wind angle ``alpha = atan2(|V_P,xy|, -V_P,z)`` is the angle between the
  boresight and the direction the wind comes from (0: into the concave face,
  90 deg: edge-on, 180 deg: onto the back) and ``x_F = V_P,xy / |V_P,xy|`` is
  the wind's downwind direction in the aperture plane. With ``q = 0.5 rho
  |V|^2``, ``A = pi D^2 / 4`` and ``D = reflector_diameter_m``:

      F_P = q A (C_N(alpha) x_F - C_A(alpha) z),
      M_P = q A D C_M(alpha) (z x x_F)             (about the reference point),

  the body-axis coefficients of :class:`~antenna_drake.config.wind.DishAerodynamics`
  (defaults ASSUMED: see :data:`SOURCE`), interpolated by a periodic cubic
  spline (or linearly) and scaled by ``WindConfig.coefficient_scale()``. Side
  force and the other two moments vanish by the dish's axial symmetry. The
  wind-axis drag and lift follow from the same table (:meth:`DishCoefficients.wind_axes`).
* **Wrench** about the platform centre C, world frame, the convention of
  ``ClosedFormModel.actuator_forces(..., wrench_W)``: with the reference point
  ``p_CCp_P = center_of_pressure_m``,

      F_W = R_WP F_P,    n_C_W = (R_WP p_CCp_P) x F_W + R_WP M_P.
"""


import bisect
import dataclasses
import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from antenna_drake import kinematics as kin
from antenna_drake.config.wind import SOURCE, DishAerodynamics, WindConfig
from antenna_drake.rotations import rpy_to_rotation_one

__all__ = ["SOURCE", "DishAerodynamics", "WindConfig", "DishCoefficients", "GustComponents", "WindLoad",
           "band_variance", "dish_coefficients", "gust_components", "kaimal_spectrum", "wind_speed",
           "wind_velocity", "wind_wrench", "wrench_from_velocity"]

_COMPONENTS = ("longitudinal", "lateral")


def _sigma_and_length(config: WindConfig, component: str) -> tuple[float, float]:
    if component not in _COMPONENTS:
        raise ValueError(f"component = {component!r} must be one of {', '.join(_COMPONENTS)}")
    sigma = config.turbulence_intensity * config.mean_speed_m_s
    length = config.integral_length_m
    if component == "lateral":
        sigma *= config.lateral_turbulence_ratio
        length *= config.lateral_length_ratio
    return sigma, length


def kaimal_spectrum(f_hz: np.ndarray, config: WindConfig, component: str = "longitudinal") -> np.ndarray:
    """One-sided Kaimal power spectral density of a gust component, (m/s)^2/Hz.

    Parameters
    ----------
    f_hz : frequencies, Hz (any shape).
    config : the wind.
    component : ``"longitudinal"`` (along the mean wind) or ``"lateral"`` (horizontal, across it).
    """
    U = max(config.mean_speed_m_s, 1e-9)
    sigma, L = _sigma_and_length(config, component)
    x = 6.0 * np.asarray(f_hz, float) * L / U
    return sigma**2 * (4.0 * L / U) / (1.0 + x) ** (5.0 / 3.0)


def band_variance(config: WindConfig, f_lo_hz: float, f_hi_hz: float, component: str = "longitudinal") -> float:
    """The Kaimal spectrum integrated in closed form over ``[f_lo_hz, f_hi_hz]``, (m/s)^2."""
    U = max(config.mean_speed_m_s, 1e-9)
    sigma, L = _sigma_and_length(config, component)
    return sigma**2 * ((1 + 6 * f_lo_hz * L / U) ** (-2 / 3) - (1 + 6 * f_hi_hz * L / U) ** (-2 / 3))


@dataclasses.dataclass(frozen=True)
class GustComponents:
    """The gust harmonics: shared frequencies, amplitudes and seeded phases of each component."""

    frequency_hz: np.ndarray  # (K,), Hz
    amplitude_m_s: np.ndarray  # (K,), longitudinal, m/s
    phase_rad: np.ndarray  # (K,), longitudinal, rad
    lateral_amplitude_m_s: np.ndarray  # (K,), m/s
    lateral_phase_rad: np.ndarray  # (K,), rad


def gust_components(config: WindConfig) -> GustComponents:
    """Frequencies, amplitudes and seeded phases of the gust harmonics (deterministic in ``seed``)."""
    config.validate()
    return _gust_components(config)


def _gust_components(config: WindConfig) -> GustComponents:
    """:func:`gust_components` of a validated ``config``."""
    K = int(config.num_gust_components)
    edges = np.geomspace(config.gust_min_frequency_hz, config.gust_max_frequency_hz, K + 1)
    f = np.sqrt(edges[:-1] * edges[1:])
    df = np.diff(edges)
    rng = np.random.default_rng(config.seed)
    phase = rng.uniform(0.0, 2 * np.pi, K)
    lateral_phase = rng.uniform(0.0, 2 * np.pi, K)
    return GustComponents(f, np.sqrt(2.0 * kaimal_spectrum(f, config) * df), phase,
                          np.sqrt(2.0 * kaimal_spectrum(f, config, "lateral") * df), lateral_phase)


def _gusts(c: GustComponents, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    omega = 2 * np.pi * c.frequency_hz
    u = np.cos(t[..., None] * omega + c.phase_rad) @ c.amplitude_m_s
    v = np.cos(t[..., None] * omega + c.lateral_phase_rad) @ c.lateral_amplitude_m_s
    return u, v


def wind_speed(config: WindConfig, t: np.ndarray, components: GustComponents | None = None) -> np.ndarray:
    """Wind speed U + u(t) along the mean wind direction, m/s; same shape as t (s)."""
    c = gust_components(config) if components is None else components
    return config.mean_speed_m_s + _gusts(c, np.asarray(t, float))[0]


def wind_velocity(config: WindConfig, t: np.ndarray, components: GustComponents | None = None) -> np.ndarray:
    """Wind velocity V_W(t) in world, m/s, shape t.shape + (3,) (horizontal: the z entry is 0)."""
    c = gust_components(config) if components is None else components
    u, v = _gusts(c, np.asarray(t, float))
    along = config.mean_speed_m_s + u
    psi = math.radians(config.direction_deg)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.stack([along * cp - v * sp, along * sp + v * cp, np.zeros_like(along)], axis=-1)


class DishCoefficients:
    """The aerodynamic table as piecewise cubics on [0, 180] deg: ``C_A, C_N, C_M`` of the wind angle.

    Built once per configuration; :meth:`__call__` evaluates batches,
    :meth:`one` a single angle with plain floats (the same arithmetic, so both
    agree to rounding). The coefficients include ``WindConfig.coefficient_scale()``.
    """

    def __init__(self, table: DishAerodynamics, scale: float = 1.0):
        a = np.asarray(table.angle_deg, float)
        ys = [scale * np.asarray(getattr(table, n), float) for n in
              ("axial_force_coefficient", "normal_force_coefficient", "overturning_moment_coefficient")]
        n = a.size
        coef = np.zeros((n - 1, 3, 4))  # per interval and coefficient: c0 dx^3 + c1 dx^2 + c2 dx + c3
        if table.interpolation == "linear":
            for j, y in enumerate(ys):
                coef[:, j, 2] = np.diff(y) / np.diff(a)
                coef[:, j, 3] = y[:-1]
        else:
            from scipy.interpolate import CubicSpline

            # Continue the table over the full circle of the flow direction: alpha -> 360 - alpha is the
            # same flow seen from the other side, C_A even, C_N and C_M odd (x_F flips); a periodic spline
            # of that continuation has the right end conditions at 0 and 180 deg.
            a_full = np.r_[a, 360.0 - a[-2::-1]]
            for j, (y, parity) in enumerate(zip(ys, (1.0, -1.0, -1.0), strict=True)):
                y_full = np.r_[y, parity * y[-2::-1]]
                if parity < 0:
                    y_full[-1] = y_full[0]  # 0 = -0 (validated zero at 0 and 180 deg)
                coef[:, j, :] = CubicSpline(a_full, y_full, bc_type="periodic").c[:, : n - 1].T
        self.angle_deg = a
        self.coefficients = coef
        self._angles = a.tolist()
        self._coef = coef.tolist()
        self._last = n - 2

    def __call__(self, alpha_deg) -> np.ndarray:
        """``[C_A, C_N, C_M]`` at the wind angles ``alpha_deg`` (deg, clipped to [0, 180]), shape (..., 3)."""
        alpha = np.clip(np.asarray(alpha_deg, float), 0.0, 180.0)
        i = np.clip(np.searchsorted(self.angle_deg, alpha, side="right") - 1, 0, self._last)
        dx = (alpha - self.angle_deg[i])[..., None]
        c = self.coefficients[i]
        return ((c[..., 0] * dx + c[..., 1]) * dx + c[..., 2]) * dx + c[..., 3]

    def one(self, alpha_deg: float) -> tuple[float, float, float]:
        """:meth:`__call__` for one angle (deg), as three floats."""
        alpha = min(max(alpha_deg, 0.0), 180.0)
        i = min(max(bisect.bisect_right(self._angles, alpha) - 1, 0), self._last)
        dx = alpha - self._angles[i]
        ca, cn, cm = self._coef[i]
        return ((((ca[0] * dx + ca[1]) * dx + ca[2]) * dx + ca[3]),
                (((cn[0] * dx + cn[1]) * dx + cn[2]) * dx + cn[3]),
                (((cm[0] * dx + cm[1]) * dx + cm[2]) * dx + cm[3]))

    def wind_axes(self, alpha_deg) -> np.ndarray:
        """Wind-axis ``[C_D, C_L]`` at ``alpha_deg``, shape (..., 2).

        Drag along the wind, ``C_D = C_A cos(alpha) + C_N sin(alpha)``; lift across it in the plane
        of the boresight and the wind, positive along ``cos(alpha) x_F + sin(alpha) z`` (towards the
        boresight's side): ``C_L = C_N cos(alpha) - C_A sin(alpha)``.
        """
        c = self(alpha_deg)
        a = np.radians(np.clip(np.asarray(alpha_deg, float), 0.0, 180.0))
        ca, sa = np.cos(a), np.sin(a)
        return np.stack([c[..., 0] * ca + c[..., 1] * sa, c[..., 1] * ca - c[..., 0] * sa], axis=-1)


def dish_coefficients(config: WindConfig) -> DishCoefficients:
    """The interpolated coefficient table of ``config`` (validated), scaled by ``coefficient_scale()``."""
    config.validate()
    return DishCoefficients(config.aerodynamics, config.coefficient_scale())


def wrench_from_velocity(config: WindConfig, R_WP: np.ndarray, V_W: np.ndarray,
                         coefficients: DishCoefficients | None = None) -> np.ndarray:
    """Wind wrench ``[F_W, n_C_W]`` (N, N m; world, about C) of the wind velocity V_W on the dish.

    Parameters
    ----------
    config : the wind (density, diameter, reference point, coefficients).
    R_WP : rotation of the platform frame in world, (..., 3, 3).
    V_W : wind velocity in world, m/s, (..., 3) (any direction).
    coefficients : :func:`dish_coefficients` of ``config`` (computed when None).

    Returns
    -------
    (..., 6) array: force (N) and moment about C (N m), world frame.
    """
    k = dish_coefficients(config) if coefficients is None else coefficients
    R = np.asarray(R_WP, float)
    V_P = np.einsum("...ji,...j->...i", R, np.asarray(V_W, float))
    s = np.hypot(V_P[..., 0], V_P[..., 1])
    alpha = np.degrees(np.arctan2(s, -V_P[..., 2]))
    area = math.pi * config.reflector_diameter_m**2 / 4.0
    qa = 0.5 * config.air_density_kg_m3 * area * (s * s + V_P[..., 2] ** 2)
    coef = k(alpha)
    safe = np.where(s > 0.0, s, 1.0)
    xf, yf = np.where(s > 0.0, V_P[..., 0] / safe, 1.0), np.where(s > 0.0, V_P[..., 1] / safe, 0.0)
    fn = qa * coef[..., 1]
    mm = qa * config.reflector_diameter_m * coef[..., 2]
    F_P = np.stack([fn * xf, fn * yf, -qa * coef[..., 0]], axis=-1)
    M_P = np.stack([-mm * yf, mm * xf, np.zeros_like(mm)], axis=-1)
    F_W = np.einsum("...ij,...j->...i", R, F_P)
    p_W = np.einsum("...ij,j->...i", R, np.asarray(config.center_of_pressure_m, float))
    return np.concatenate([F_W, np.cross(p_W, F_W) + np.einsum("...ij,...j->...i", R, M_P)], axis=-1)


def wind_wrench(config: WindConfig, X: np.ndarray, t: np.ndarray,
                components: GustComponents | None = None,
                coefficients: DishCoefficients | None = None) -> np.ndarray:
    """Wind wrench ``[F_W, n_C_W]`` (N, N m; world, about C) for poses X (..., 6) at times t (...), (..., 6).

    X = [x, y, z, roll, pitch, yaw] (m, rad); X[..., :-1] and t broadcast. See the module docstring.
    """
    X = np.asarray(X, float)
    V_W = wind_velocity(config, t, components)
    return wrench_from_velocity(config, kin.rpy_to_rotation(X[..., 3:]), V_W, coefficients)


class WindLoad(LeafSystem):
    """Wind wrench on the reflector, sampled with a zero-order hold.

    The wrench is recomputed every ``update_period_s`` (and at initialization)
    from the time and the platform pose, and held in between: gusts above a
    few Hz carry no energy, so a 1 kHz hold changes nothing physically but
    keeps Python out of the plant's derivative evaluations.

    Input ports
    -----------
    platform_pose : 6, [x, y, z, roll, pitch, yaw] (m, rad)

    Output ports
    ------------
    wind_wrench : 6, [F_W (N), n_C_W (N m)], world, about C
    """

    def __init__(self, config: WindConfig, update_period_s: float = 1e-3):
        super().__init__()
        config.validate()
        self.set_name("wind")
        self._config = config
        self._components = c = _gust_components(config)  # (validated above)
        self._coefficients = DishCoefficients(config.aerodynamics, config.coefficient_scale())
        # Constants of the per-update evaluation (the same formulas as wind_wrench, one sample).
        omega = 2 * np.pi * c.frequency_hz
        K = omega.size
        self._omega2 = np.r_[omega, omega]
        self._phase2 = np.r_[c.phase_rad, c.lateral_phase_rad]
        amp = np.zeros((2 * K, 2))
        amp[:K, 0], amp[K:, 1] = c.amplitude_m_s, c.lateral_amplitude_m_s
        self._amp2 = amp
        self._U = float(config.mean_speed_m_s)
        psi = math.radians(config.direction_deg)
        self._cp, self._sp = math.cos(psi), math.sin(psi)
        self._qa = 0.5 * float(config.air_density_kg_m3) * math.pi * float(config.reflector_diameter_m) ** 2 / 4
        self._D = float(config.reflector_diameter_m)
        self._p_CCp_P = [float(x) for x in config.center_of_pressure_m]
        self._pose = self.DeclareVectorInputPort("platform_pose", 6)
        idx = self.DeclareDiscreteState(6)
        self.DeclareStateOutputPort("wind_wrench", idx)
        self.DeclarePeriodicDiscreteUpdateEvent(update_period_s, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)

    @property
    def config(self) -> WindConfig:
        return self._config

    def wrench_one(self, X, t: float) -> np.ndarray:
        """:func:`wind_wrench` for one pose X (6,) and time t (s), with less per-call overhead, (6,)."""
        gu, gv = (np.cos(self._omega2 * t + self._phase2) @ self._amp2).tolist()
        along = self._U + gu
        Vx, Vy = along * self._cp - gv * self._sp, along * self._sp + gv * self._cp  # V_W (z = 0)
        _, _, _, roll, pitch, yaw = X.tolist() if isinstance(X, np.ndarray) else X
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rpy_to_rotation_one(roll, pitch, yaw)
        vx, vy, vz = r00 * Vx + r10 * Vy, r01 * Vx + r11 * Vy, r02 * Vx + r12 * Vy  # V_P = R^T V_W
        s = math.hypot(vx, vy)
        c_a, c_n, c_m = self._coefficients.one(math.degrees(math.atan2(s, -vz)))
        qa = self._qa * (s * s + vz * vz)
        xf, yf = (vx / s, vy / s) if s > 0.0 else (1.0, 0.0)
        fn, mm = qa * c_n, qa * self._D * c_m
        fx, fy, fz = fn * xf, fn * yf, -qa * c_a  # F_P
        mx, my = -mm * yf, mm * xf  # M_P (z entry 0)
        Fx, Fy, Fz = r00 * fx + r01 * fy + r02 * fz, r10 * fx + r11 * fy + r12 * fz, r20 * fx + r21 * fy + r22 * fz
        px, py, pz = self._p_CCp_P
        rx, ry, rz = r00 * px + r01 * py + r02 * pz, r10 * px + r11 * py + r12 * pz, r20 * px + r21 * py + r22 * pz
        return np.array([Fx, Fy, Fz,
                         ry * Fz - rz * Fy + r00 * mx + r01 * my,
                         rz * Fx - rx * Fz + r10 * mx + r11 * my,
                         rx * Fy - ry * Fx + r20 * mx + r21 * my])

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(0).SetFromVector(
            self.wrench_one(self._pose.Eval(context), context.get_time()))
