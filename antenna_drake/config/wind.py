"""Wind on the reflector: mean speed, direction, turbulence and the dish's aerodynamics (config only).

The load model itself (gust synthesis, coefficient interpolation, the Drake
system) is :mod:`antenna_drake.control.wind`. Nothing here imports Drake.

The default coefficient table (:class:`DishAerodynamics`) is ASSUMED: see
:data:`SOURCE` for what was searched, what was found and where each number
comes from.
"""


import dataclasses
from dataclasses import field

from antenna_drake.config import validation as v

#: Where the default aerodynamic coefficients come from (read it before sizing anything with them).
SOURCE = """\
Default aerodynamic coefficients of the reflector: ASSUMED (a smooth table of the documented shape),
not measured and not fitted to any data set.

Searched for reproducible, angle-resolved numbers (search corpora pages/docs/code):
  * N. Levy and D. Kurtz, "Compilation of Wind Tunnel Coefficients for Parabolic Reflectors",
    JPL Publication 78-16, Jet Propulsion Laboratory (1978): the standard compilation; no copy of its
    figures or tables was found in the stored material.
  * J. A. Peterka and R. G. Derickson, "Wind Load Design Methods for Ground-Based Heliostats and
    Parabolic Dish Collectors", Sandia report SAND92-7009 (1992): only the cover pages were stored.
  * ESDU 82031, "Paraboloidal antennas: wind loading. Part 1: mean forces and moments" (1982): only the
    catalogue description (f/D 0.15-0.5, solid and porous dishes, body-axis coefficients) was stored.
  * W. Gawronski, B. Bienkiewicz and R. E. Hill, "Pointing-Error Simulations of the DSS-13 Antenna Due
    to Wind Disturbances", TDA Progress Report 42-108 (15 Feb 1992); W. Gawronski and J. A. Mellstrom,
    "Field Verification of the Wind Tunnel Coefficients", TDA Progress Report 42-119 (15 Nov 1994, NTRS
    19950010876; field torques within 10 % of the wind-tunnel coefficients): abstracts only.
  * Andrew Corporation, "Wind Forces and Loads Produced by Parabolic Antennas" (bulletin, 1987;
    coefficients plotted for wind angles 0-180 deg): cited in a mailing-list message, not stored.
The only numbers found: Andrew Corporation publication PR-20-01 (12 March 1993), Figure 8, "Maximum Wind
Forces and Moments, 8-ft Antenna, 125 mph Wind", standard antenna without radome: axial force Fa max
3460 lb, side force Fs max 950 lb, twisting moment Mt max 3940 ft-lb (maxima over all wind angles,
given). With A = pi (8 ft)^2 / 4 = 50.3 ft^2 and q = 0.00256 V^2 psf = 40.0 psf (1915 Pa, the
standard-air pressure of US practice) they are, derived here: max |C_A| = 3460 / (40.0 * 50.3) = 1.72,
max |C_N| = 950 / 2011 = 0.47 and max |C_M| = 3940 / (2011 * 8) = 0.245 (moment about the vertex).

So the default table is a smooth curve of the shape the compilations describe, with these three maxima
as its amplitudes. Every tabulated number is ASSUMED; the reasons:
  * C_A(0) = 1.40: the project's face-on drag coefficient of a solid dish (before this table).
  * C_A rises to its maximum 1.72 (amplitude from PR-20-01) at 60 deg, falls through 0 at 90 deg
    (edge-on) and is negative from behind (convex side into the wind, -0.76 at 180 deg: assumed about
    half the face-on magnitude, as for a shallow convex cap).
  * C_N (the normal, "side" force in the aperture plane) is 0 at 0 and 180 deg (axial symmetry),
    peaks at 0.47 (amplitude from PR-20-01) at 90 deg, when the dish meets the wind edge-on.
  * C_M (overturning moment about the reference point) is 0 at 0 and 180 deg (axial symmetry), peaks
    at -0.245 (amplitude from PR-20-01) at 60 deg with the sign of an inclined flat plate (the load's
    centre lies on the upwind half: the moment turns the aperture towards the wind), crosses 0 at
    90 deg and is positive, at most 0.10, from behind.
  * The angles of the peaks and every intermediate value: assumed (smooth curves).
Replace the table (wind.aerodynamics) with measured values for the real reflector before relying on
absolute numbers; the model's structure (body-axis coefficients of an axisymmetric dish versus the
angle alpha) does not change.
"""

#: Wind angles alpha of the default table, deg (0: wind into the concave face; 180: onto the back).
DEFAULT_ANGLES_DEG = tuple(float(a) for a in range(0, 181, 10))
#: Axial force coefficient C_A(alpha), 1 (ASSUMED, see SOURCE).
DEFAULT_AXIAL = (1.40, 1.42, 1.46, 1.53, 1.62, 1.70, 1.72, 1.42, 0.78, 0.00,
                 -0.40, -0.55, -0.63, -0.68, -0.71, -0.73, -0.75, -0.76, -0.76)
#: Normal force coefficient C_N(alpha), 1 (ASSUMED, see SOURCE).
DEFAULT_NORMAL = (0.00, 0.03, 0.06, 0.10, 0.15, 0.21, 0.28, 0.36, 0.43, 0.47,
                  0.46, 0.42, 0.36, 0.29, 0.22, 0.15, 0.09, 0.04, 0.00)
#: Overturning moment coefficient C_M(alpha), 1 (ASSUMED, see SOURCE).
DEFAULT_MOMENT = (0.000, -0.040, -0.080, -0.130, -0.180, -0.230, -0.245, -0.200, -0.110, 0.000,
                  0.060, 0.090, 0.100, 0.100, 0.090, 0.070, 0.050, 0.025, 0.000)
#: Interpolation schemes between the tabulated angles.
INTERPOLATIONS = ("cubic", "linear")
#: Largest magnitude accepted for a coefficient, 1.
_COEFFICIENT_BOUND = 10.0


@dataclasses.dataclass
class DishAerodynamics:
    """Body-axis aerodynamic coefficients of an axisymmetric reflector versus the wind angle alpha.

    alpha is the angle between the boresight (+z of the platform frame P) and the direction the wind
    comes from: 0 deg blows into the concave face, 90 deg meets the dish edge-on, 180 deg blows onto
    its convex back. With q = 0.5 rho V^2, A = pi D^2 / 4 and D the reflector diameter, the load is an
    axial force ``q A C_A`` along -z of P, a normal force ``q A C_N`` in the aperture plane along the
    wind's in-plane (downwind) direction, and an overturning moment ``q A D C_M`` about the axis
    z x (in-plane downwind direction), through the reference point ``center_of_pressure_m``. Side
    force, rolling and yawing moments vanish by the dish's axial symmetry. The defaults are ASSUMED
    (see :data:`SOURCE`).
    """

    # Tabulated wind angles alpha, deg: strictly increasing from 0 to 180.
    angle_deg: list[float] = field(default_factory=lambda: list(DEFAULT_ANGLES_DEG))
    # Axial force coefficient C_A at each angle, 1 (force q A C_A along -z of P).
    axial_force_coefficient: list[float] = field(default_factory=lambda: list(DEFAULT_AXIAL))
    # Normal force coefficient C_N at each angle, 1 (0 at 0 and 180 deg).
    normal_force_coefficient: list[float] = field(default_factory=lambda: list(DEFAULT_NORMAL))
    # Overturning moment coefficient C_M at each angle, 1 (moment q A D C_M; 0 at 0 and 180 deg).
    overturning_moment_coefficient: list[float] = field(default_factory=lambda: list(DEFAULT_MOMENT))
    # Interpolation between the tabulated angles: "cubic" (periodic cubic spline of the
    # coefficients continued over the full circle of the flow angle, C_A even and C_N, C_M odd about
    # 0 and 180 deg) or "linear" (piecewise linear).
    interpolation: str = "cubic"

    def validate(self, p: str = "wind.aerodynamics") -> None:
        """Raise ConfigError naming the first field outside its allowed range."""
        v.choice(self.interpolation, f"{p}.interpolation", INTERPOLATIONS)
        angles = self.angle_deg
        if not isinstance(angles, (list, tuple)) or not 3 <= len(angles) <= 721:
            raise v.ConfigError(f"{p}.angle_deg must be a list of 3 to 721 angles from 0 to 180 deg; "
                                f"got {angles!r}")
        n = len(angles)
        a = v.vector(angles, f"{p}.angle_deg", n, bound=180.0, unit="deg")
        if a[0] != 0.0 or a[-1] != 180.0:
            raise v.ConfigError(f"{p}.angle_deg must cover 0 to 180 deg (first 0, last 180); "
                                f"got first {a[0]:g}, last {a[-1]:g} deg")
        for i in range(1, n):
            if not a[i] > a[i - 1]:
                raise v.ConfigError(f"{p}.angle_deg must be strictly increasing; "
                                    f"angle_deg[{i}] = {a[i]:g} deg follows {a[i - 1]:g} deg")
        for name in ("axial_force_coefficient", "normal_force_coefficient", "overturning_moment_coefficient"):
            values = getattr(self, name)
            if not isinstance(values, (list, tuple)) or len(values) != n:
                got = len(values) if isinstance(values, (list, tuple)) else repr(values)
                raise v.ConfigError(f"{p}.{name} must be a list of {n} numbers, one per entry of "
                                    f"{p}.angle_deg; got {got}")
            v.vector(values, f"{p}.{name}", n, bound=_COEFFICIENT_BOUND)
        for name in ("normal_force_coefficient", "overturning_moment_coefficient"):
            values = getattr(self, name)
            for i, at in ((0, 0), (n - 1, 180)):
                if values[i] != 0.0:
                    raise v.ConfigError(
                        f"{p}.{name}[{i}] = {values[i]:g} must be 0 at {at} deg (allowed range [0, 0]): with "
                        f"the wind along its axis an axisymmetric dish has no normal force or moment")
        if not self.axial_force_coefficient[0] > 0.0:
            raise v.ConfigError(f"{p}.axial_force_coefficient[0] = {self.axial_force_coefficient[0]:g} must be "
                                f"> 0 (allowed range (0, {_COEFFICIENT_BOUND:g}]): the wind blowing into the "
                                f"concave face pushes the dish downwind")


@dataclasses.dataclass
class WindConfig:
    """Wind-load parameters (assumed values for a 1.8 m dish in a fresh breeze)."""

    # Mean (steady) wind speed U, m/s.
    mean_speed_m_s: float = 10.0
    # Turbulence intensity sigma_u / U of the longitudinal gust, 1.
    turbulence_intensity: float = 0.15
    # Kaimal integral length scale L_u of the longitudinal gust, m.
    integral_length_m: float = 50.0
    # Direction the wind blows towards, measured from the world x axis about z, deg.
    direction_deg: float = 0.0
    # Lateral gust (horizontal, across the mean wind): sigma_v / sigma_u, 1 (IEC 61400-1 Kaimal: 0.8;
    # 0: the wind keeps its mean direction).
    lateral_turbulence_ratio: float = 0.8
    # Integral length scale of the lateral gust over that of the longitudinal one, L_v / L_u, 1
    # (IEC 61400-1 Kaimal: 2.7 / 8.1 = 1/3).
    lateral_length_ratio: float = 2.7 / 8.1
    # Air density rho, kg/m^3.
    air_density_kg_m3: float = 1.225
    # Reflector aperture diameter D (reference length of the moments), m; reference area pi D^2 / 4.
    reflector_diameter_m: float = 1.8
    # Face-on axial force coefficient C_A(0), 1 (None: the table's own). When given, every tabulated
    # coefficient is scaled by force_coefficient / aerodynamics.axial_force_coefficient[0], so a file
    # that set the former constant face-on drag coefficient keeps its face-on load.
    force_coefficient: float | None = None
    # Aerodynamic reference point in the platform frame P (origin at C), m: the point the wind wrench
    # is applied at and the moment coefficient is taken about (the reflector vertex in the wind-tunnel
    # convention).
    center_of_pressure_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.25])
    # Gust band [f_min, f_max], Hz, and the number of harmonics per gust component.
    gust_min_frequency_hz: float = 0.02
    gust_max_frequency_hz: float = 5.0
    num_gust_components: int = 64
    # Seed of the gust phases.
    seed: int = 0
    # Aerodynamic coefficients of the reflector versus the wind angle (ASSUMED defaults, see SOURCE).
    aerodynamics: DishAerodynamics = field(default_factory=DishAerodynamics)

    def coefficient_scale(self) -> float:
        """Factor applied to every tabulated coefficient (``force_coefficient`` over the table's C_A(0)), 1."""
        if self.force_coefficient is None:
            return 1.0
        return float(self.force_coefficient) / float(self.aerodynamics.axial_force_coefficient[0])

    def validate(self) -> None:
        """Raise ConfigError (a ValueError) naming the first field outside its allowed range."""
        p = "wind"
        v.in_range(self.mean_speed_m_s, f"{p}.mean_speed_m_s", 0.0, 60.0, "m/s")
        v.in_range(self.turbulence_intensity, f"{p}.turbulence_intensity", 0.0, 1.0)
        v.in_range(self.integral_length_m, f"{p}.integral_length_m", 1e-3, 1e4, "m")
        v.in_range(self.direction_deg, f"{p}.direction_deg", -360.0, 360.0, "deg")
        v.in_range(self.lateral_turbulence_ratio, f"{p}.lateral_turbulence_ratio", 0.0, 2.0)
        v.in_range(self.lateral_length_ratio, f"{p}.lateral_length_ratio", 1e-3, 10.0)
        v.in_range(self.air_density_kg_m3, f"{p}.air_density_kg_m3", 0.0, 2.0, "kg/m^3")
        v.in_range(self.reflector_diameter_m, f"{p}.reflector_diameter_m", 0.0, 20.0, "m")
        if self.force_coefficient is not None:
            v.in_range(self.force_coefficient, f"{p}.force_coefficient", 0.0, 5.0)
        v.vector(self.center_of_pressure_m, f"{p}.center_of_pressure_m", 3, bound=20.0, unit="m")
        lo = v.in_range(self.gust_min_frequency_hz, f"{p}.gust_min_frequency_hz", 0.0, 1e3, "Hz", lo_open=True)
        hi = v.in_range(self.gust_max_frequency_hz, f"{p}.gust_max_frequency_hz", 0.0, 1e3, "Hz", lo_open=True)
        if not lo < hi:
            raise v.ConfigError(
                f"wind gust band [{lo:g}, {hi:g}] Hz must satisfy 0 < gust_min_frequency_hz < "
                f"gust_max_frequency_hz <= 1000")
        v.integer(self.num_gust_components, f"{p}.num_gust_components", 1, 10000)
        v.integer(self.seed, f"{p}.seed", 0, 2**63 - 1)
        if not isinstance(self.aerodynamics, DishAerodynamics):
            raise v.ConfigError(f"{p}.aerodynamics must be a mapping of "
                                f"{', '.join(f.name for f in dataclasses.fields(DishAerodynamics))}")
        self.aerodynamics.validate(f"{p}.aerodynamics")
