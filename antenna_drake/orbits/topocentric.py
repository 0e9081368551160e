"""From SGP4's TEME frame to the site: Earth-fixed coordinates, the local East-North-Up frame, look angles.

SGP4 returns positions and velocities in the True Equator Mean Equinox frame (TEME) of date. The Earth-fixed
frame used here is the pseudo Earth-fixed frame (PEF) of Vallado et al. (2006), "Revisiting Spacetrack Report
#3", Sec. 6:

    r_PEF = R3(GMST82) r_TEME,      v_PEF = R3(GMST82) v_TEME - w_E x r_PEF

with ``GMST82`` the IAU 1982 Greenwich mean sidereal time (the angle the TEME frame is defined with) and
``w_E = 7.292115146706979e-5 rad/s``. Two simplifications, stated:

* **UT1 = UTC.** |UT1 - UTC| < 0.9 s by definition; 0.9 s of Earth rotation moves a site by up to 0.42 km,
  which is up to about 0.05 deg of look angle for a satellite 500 km away (it is far smaller at the
  usual tenths of a second).
* **Polar motion neglected** (PEF taken as ITRF): the pole wanders by less than 0.5 arcsec, about 15 m at
  the surface, below 0.002 deg for a satellite 500 km away.

Sites are WGS84 geodetic coordinates; azimuth is measured from north through east, elevation above the
geodetic horizon; no refraction, no light time.
"""

from __future__ import annotations

import dataclasses
import datetime as dt

import numpy as np

#: WGS84 equatorial radius (km) and flattening.
WGS84_A_KM = 6378.137
WGS84_F = 1.0 / 298.257223563
#: Earth's rotation rate used with GMST82 (rad/s, Vallado 2006).
EARTH_ROTATION_RAD_S = 7.292115146706979e-5
#: Allowed site ranges: latitude, longitude (deg), height above the ellipsoid (m).
SITE_RANGES = {"latitude_deg": (-90.0, 90.0), "longitude_deg": (-180.0, 360.0), "height_m": (-500.0, 10_000.0)}

_J2000_JD = 2451545.0
_UNIX_EPOCH_JD = 2440587.5


@dataclasses.dataclass(frozen=True)
class Site:
    """A ground site: WGS84 geodetic latitude and longitude (deg, east positive) and height (m)."""

    latitude_deg: float
    longitude_deg: float
    height_m: float = 0.0

    def __post_init__(self):
        for name, (lo, hi) in SITE_RANGES.items():
            v = getattr(self, name)
            if not (np.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"site {name.replace('_deg', '').replace('_m', '')} = {v!r} is outside the "
                                 f"allowed range [{lo:g}, {hi:g}] {'m' if name == 'height_m' else 'deg'}")

    @property
    def ecef_km(self) -> np.ndarray:
        """Site position in the Earth-fixed frame, km, (3,)."""
        lat, lon = np.radians(self.latitude_deg), np.radians(self.longitude_deg)
        e2 = WGS84_F * (2.0 - WGS84_F)
        n = WGS84_A_KM / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
        h = self.height_m / 1000.0
        return np.array([(n + h) * np.cos(lat) * np.cos(lon), (n + h) * np.cos(lat) * np.sin(lon),
                         (n * (1.0 - e2) + h) * np.sin(lat)])

    @property
    def R_FE(self) -> np.ndarray:  # noqa: N802 - monogram notation
        """Rotation (3, 3) from East-North-Up (E) to Earth-fixed (F) coordinates: columns e, n, u."""
        lat, lon = np.radians(self.latitude_deg), np.radians(self.longitude_deg)
        sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
        return np.array([[-so, -sl * co, cl * co], [co, -sl * so, cl * so], [0.0, cl, sl]])


def julian_dates(t0_utc: dt.datetime, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(whole, fraction) Julian dates of ``t0_utc + t_s`` (s), split for SGP4's precision."""
    t0 = t0_utc.astimezone(dt.UTC)
    days = (t0 - dt.datetime(1970, 1, 1, tzinfo=dt.UTC)).total_seconds() / 86400.0
    jd0 = _UNIX_EPOCH_JD + np.floor(days)
    fr = (days - np.floor(days)) + np.asarray(t_s, float) / 86400.0
    whole = np.floor(fr)
    return jd0 + whole, fr - whole


def gmst82_rad(jd: np.ndarray, fr: np.ndarray) -> np.ndarray:
    """IAU 1982 Greenwich mean sidereal time (rad, in [0, 2 pi)) at UT1 Julian dates ``jd + fr``."""
    d = (np.asarray(jd, float) - _J2000_JD) + np.asarray(fr, float)
    T = d / 36525.0
    sec = 67310.54841 + (876600.0 * 3600.0 + 8640184.812866) * T + 0.093104 * T**2 - 6.2e-6 * T**3
    return np.mod(np.radians(np.mod(sec, 86400.0) / 240.0), 2.0 * np.pi)


def teme_to_ecef(r_teme_km: np.ndarray, v_teme_km_s: np.ndarray, jd, fr) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, 3) km and velocities (N, 3) km/s from TEME to the Earth-fixed frame (module docstring)."""
    th = gmst82_rad(jd, fr)
    c, s = np.cos(th), np.sin(th)
    r, v = np.asarray(r_teme_km, float), np.asarray(v_teme_km_s, float)
    rf = np.stack([c * r[:, 0] + s * r[:, 1], -s * r[:, 0] + c * r[:, 1], r[:, 2]], axis=1)
    vf = np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)
    vf = vf - np.cross(np.array([0.0, 0.0, EARTH_ROTATION_RAD_S]), rf)
    return rf, vf


@dataclasses.dataclass
class LookAngles:
    """The satellite seen from the site at N times.

    Attributes
    ----------
    t_s : (N,) s after ``t0_utc``.
    azimuth_deg : (N,) from north through east, [0, 360).
    elevation_deg : (N,) above the geodetic horizon.
    range_km : (N,)
    los_E : (N, 3) unit line of sight in East-North-Up.
    los_rate_E : (N, 3) its time derivative, 1/s (from SGP4's velocity; no differencing).
    """

    t0_utc: dt.datetime
    t_s: np.ndarray
    azimuth_deg: np.ndarray
    elevation_deg: np.ndarray
    range_km: np.ndarray
    los_E: np.ndarray
    los_rate_E: np.ndarray


class PropagationError(RuntimeError):
    """SGP4 reported an error (decayed orbit, eccentricity out of range, ...)."""


_SGP4_ERRORS = {1: "mean eccentricity out of range", 2: "mean motion below zero", 3: "perturbed eccentricity out "
                "of range", 4: "semi-latus rectum below zero", 6: "the orbit has decayed"}


def propagate_ecef(tle, t0_utc: dt.datetime, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Earth-fixed position (N, 3) km and velocity (N, 3) km/s of ``tle`` at ``t0_utc + t_s``."""
    t = np.atleast_1d(np.asarray(t_s, float))
    jd, fr = julian_dates(t0_utc, t)
    e, r, v = tle.satrec().sgp4_array(jd, fr)
    bad = np.flatnonzero(e)
    if bad.size:
        code = int(e[bad[0]])
        raise PropagationError(f"SGP4 cannot propagate {tle.name} at {t[bad[0]]:g} s after {t0_utc.isoformat()}: "
                               f"{_SGP4_ERRORS.get(code, f'error {code}')}")
    return teme_to_ecef(r, v, jd, fr)


def look_angles(tle, site: Site, t0_utc: dt.datetime, t_s: np.ndarray) -> LookAngles:
    """Azimuth, elevation, range and the line of sight of ``tle`` from ``site`` at ``t0_utc + t_s``."""
    t = np.atleast_1d(np.asarray(t_s, float))
    rf, vf = propagate_ecef(tle, t0_utc, t)
    R = site.R_FE
    rho_E = (rf - site.ecef_km) @ R  # (N, 3) east, north, up, km
    vel_E = vf @ R
    rng = np.linalg.norm(rho_E, axis=1)
    u = rho_E / rng[:, None]
    udot = (vel_E - u * np.einsum("ij,ij->i", vel_E, u)[:, None]) / rng[:, None]
    az = np.mod(np.degrees(np.arctan2(u[:, 0], u[:, 1])), 360.0)
    el = np.degrees(np.arcsin(np.clip(u[:, 2], -1.0, 1.0)))
    return LookAngles(t0_utc, t, az, el, rng, u, udot)


def parse_utc(text: str, field: str = "--start") -> dt.datetime:
    """An ISO 8601 UTC time (``2024-04-19T12:00:00Z``; an offset is converted); ValueError names the field."""
    s = text.strip()
    if s.endswith(("Z", "z")):
        s = s[:-1] + "+00:00"
    try:
        t = dt.datetime.fromisoformat(s)
    except ValueError:
        raise ValueError(f"{field} '{text}' is not an ISO 8601 time (e.g. 2024-04-19T12:00:00Z)") from None
    if t.tzinfo is None:
        raise ValueError(f"{field} '{text}' has no time zone: end it with Z for UTC (e.g. 2024-04-19T12:00:00Z)")
    t = t.astimezone(dt.UTC)
    if not 1957 <= t.year <= 2100:
        raise ValueError(f"{field} '{text}': year {t.year} is outside the allowed range [1957, 2100]")
    return t


def format_utc(t0_utc: dt.datetime, t_s: float) -> str:
    """ISO 8601 UTC text of ``t0_utc + t_s`` to the millisecond, ending in Z."""
    t = t0_utc + dt.timedelta(seconds=float(t_s))
    return t.astimezone(dt.UTC).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"
