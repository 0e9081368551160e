"""Orbits: TLE checks, look angles against skyfield, passes, the attitude of a pass and the keyhole rate."""

import datetime as dt

import numpy as np
import pytest

from antenna_drake.orbits import attitude as att
from antenna_drake.orbits.passes import find_passes
from antenna_drake.orbits.tle import TleError, check_epoch_age, checksum, load_tle_file, parse_tle_text
from antenna_drake.orbits.topocentric import Site, look_angles, parse_utc

ISS = load_tle_file("iss")[0]
GOES = load_tle_file("goes16")[0]
TOKYO = Site(35.0, 139.0, 200.0)
T0 = parse_utc("2023-09-05T00:00:00Z")


def _skyfield(tle, site, t0, t):
    import skyfield.api as sky  # in the test extras: the independent look angles never skip
    ts = sky.load.timescale(builtin=True)
    sat = sky.EarthSatellite(tle.line1, tle.line2, tle.name, ts)
    top = sky.wgs84.latlon(site.latitude_deg, site.longitude_deg, elevation_m=site.height_m)
    times = ts.from_datetimes([t0 + dt.timedelta(seconds=float(s)) for s in t])
    alt, az, d = (sat - top).at(times).altaz()
    return az.degrees, alt.degrees, d.km


@pytest.mark.parametrize("tle,site,t0", [(ISS, TOKYO, T0), (ISS, Site(-33.9, 18.4, 10.0), T0),
                                         (GOES, Site(-15.8, -47.9, 1100.0), parse_utc("2023-12-25T12:00:00Z"))])
def test_look_angles_agree_with_skyfield_within_0p01_deg(tle, site, t0):
    t = np.arange(0.0, 86400.0, 61.0)
    mine = look_angles(tle, site, t0, t)
    az, el, rng = _skyfield(tle, site, t0, t)
    up = el > 0.0
    assert up.sum() > 10
    daz = (mine.azimuth_deg - az + 180.0) % 360.0 - 180.0
    # the angle on the sky between the two directions (azimuth differences shrink by cos(elevation))
    sep = np.degrees(np.arccos(np.clip(np.sum(mine.los_E * _enu(az, el), axis=1), -1, 1)))
    assert np.max(np.abs(mine.elevation_deg - el)) < 0.01
    assert np.max(sep[up]) < 0.01
    assert np.max(np.abs(daz[up & (el < 85)])) < 0.01
    assert np.max(np.abs(mine.range_km - rng)) < 0.05


def _enu(az_deg, el_deg):
    a, e = np.radians(az_deg), np.radians(el_deg)
    return np.stack([np.sin(a) * np.cos(e), np.cos(a) * np.cos(e), np.sin(e)], axis=1)


def test_line_of_sight_rate_is_the_derivative_of_the_line_of_sight():
    t = np.linspace(1000.0, 1010.0, 2001)
    la = look_angles(ISS, TOKYO, T0, t)
    num = np.gradient(la.los_E, t, axis=0)
    assert np.allclose(num[5:-5], la.los_rate_E[5:-5], atol=1e-8)


def test_checksum_and_format_errors_name_line_and_column():
    good = (ISS.line1, ISS.line2)
    assert checksum(good[0]) == int(good[0][68]) and checksum(good[1]) == int(good[1][68])
    bad_sum = good[0][:68] + str((int(good[0][68]) + 1) % 10)
    with pytest.raises(TleError, match=r"line 1, column 69: checksum"):
        parse_tle_text(f"{bad_sum}\n{good[1]}\n", "x.tle")
    with pytest.raises(TleError, match=r"line 2, column 70"):
        parse_tle_text(f"{good[0]}\n{good[1]}0\n", "x.tle")
    broken = good[1][:8] + " 5x.6429" + good[1][16:]
    with pytest.raises(TleError, match=r"line 3, columns 9-16: inclination"):
        parse_tle_text(f"ISS\n{good[0]}\n{broken}\n", "x.tle")
    other = good[1][:2] + "25545" + good[1][7:68]
    other += str(checksum(other))
    with pytest.raises(TleError, match=r"catalogue number 25545 differs"):
        parse_tle_text(f"{good[0]}\n{other}\n", "x.tle")
    with pytest.raises(TleError, match=r"no element set"):
        parse_tle_text("\n# nothing\n", "x.tle")


def test_epoch_parsed_and_age_limits():
    assert ISS.epoch_utc == dt.datetime(2023, 9, 4, tzinfo=dt.UTC) + dt.timedelta(days=0.87296296)
    assert ISS.regime == "near_earth" and GOES.regime == "deep_space"
    assert check_epoch_age(ISS, ISS.epoch_utc + dt.timedelta(days=3)).status == "ok"
    assert check_epoch_age(ISS, ISS.epoch_utc - dt.timedelta(days=20)).status == "old"
    a = check_epoch_age(ISS, ISS.epoch_utc + dt.timedelta(days=61))
    assert a.status == "expired" and a.age_days == pytest.approx(61.0)
    assert check_epoch_age(GOES, GOES.epoch_utc + dt.timedelta(days=61)).status == "old"


def test_site_and_time_ranges():
    with pytest.raises(ValueError, match=r"latitude = 91.0 is outside the allowed range \[-90, 90\]"):
        Site(91.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="height"):
        Site(0.0, 0.0, 20000.0)
    with pytest.raises(ValueError, match="no time zone"):
        parse_utc("2023-09-05T00:00:00")
    with pytest.raises(ValueError, match="not an ISO 8601"):
        parse_utc("yesterday")


def test_passes_start_and_end_on_the_horizon_and_culminate_at_the_highest_elevation():
    passes = find_passes(ISS, TOKYO, T0, 86400.0)
    assert len(passes) >= 4
    for p in passes:
        el = look_angles(ISS, TOKYO, T0, np.array([p.aos_s, p.los_s, p.tca_s - 1.0, p.tca_s, p.tca_s + 1.0]))
        assert np.allclose(el.elevation_deg[:2], 0.0, atol=1e-3)
        assert el.elevation_deg[3] == pytest.approx(p.max_elevation_deg, abs=1e-6)
        assert el.elevation_deg[3] >= el.elevation_deg[2] and el.elevation_deg[3] >= el.elevation_deg[4]
        assert 60.0 < p.duration_s < 800.0


def test_swing_points_the_dish_axis_with_no_twist():
    rng = np.random.default_rng(1)
    u = rng.normal(size=(50, 3))
    u[:, 2] = np.abs(u[:, 2]) + 0.2
    u /= np.linalg.norm(u, axis=1)[:, None]
    R = att.swing_rotation(u)
    assert np.allclose(R[:, :, 2], u, atol=1e-12)
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-12)
    # the rotation axis is horizontal (perpendicular to z and u): no component about z or about u
    ax = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    assert np.allclose(ax[:, 2], 0.0, atol=1e-12) and np.allclose(np.sum(ax * u, axis=1), 0.0, atol=1e-12)


def test_tilted_base_axis_points_at_the_tilt_direction():
    R = att.base_rotation(30.0, 120.0)
    z = R[:, 2]
    assert np.degrees(np.arcsin(z[2])) == pytest.approx(60.0)
    assert np.degrees(np.arctan2(z[0], z[1])) % 360 == pytest.approx(120.0)


def _high_pass():
    p = max(find_passes(ISS, TOKYO, T0, 2 * 86400.0), key=lambda q: q.max_elevation_deg)
    t = np.linspace(p.aos_s, p.los_s, 4001)
    return p, t, look_angles(ISS, TOKYO, T0, t)


def test_pedestal_azimuth_rate_peaks_at_the_culmination_closed_form():
    """At the highest elevation E the line of sight moves only in azimuth: |daz/dt| = |du/dt| / cos E.

    Checked three ways: the analytic rate against differenced azimuths, the peak against the closed form
    evaluated from SGP4's velocity at TCA, and that form against the near-zenith limit omega / (90 - E).
    """
    p, t, la = _high_pass()
    pa = att.pass_attitude(la, _geometry(), np.eye(3))
    az = np.unwrap(np.radians(pa.pedestal_azimuth_deg))
    num = np.degrees(np.gradient(az, t))
    peak = np.max(np.abs(pa.pedestal_azimuth_rate_deg_s))
    assert np.max(np.abs(num[2:-2] - pa.pedestal_azimuth_rate_deg_s[2:-2])) < 0.01 * peak
    tca = look_angles(ISS, TOKYO, T0, np.array([p.tca_s]))
    omega = np.degrees(np.linalg.norm(tca.los_rate_E[0]))
    closed = omega / np.cos(np.radians(p.max_elevation_deg))
    assert p.max_elevation_deg > 85.0
    assert peak == pytest.approx(closed, rel=0.01)
    assert abs(t[np.argmax(np.abs(pa.pedestal_azimuth_rate_deg_s))] - p.tca_s) < 2.0
    assert closed == pytest.approx(omega / np.radians(90.0 - p.max_elevation_deg), rel=0.01)


def _geometry():
    from antenna_drake.config.scenario import load_scenario

    return load_scenario("paper_calibrated").geometry()


def test_hexapod_tracks_only_inside_its_tilt_cone_and_leg_speeds_stay_finite_at_the_keyhole():
    p, t, la = _high_pass()
    g = _geometry()
    pa = att.pass_attitude(la, g, np.eye(3))
    i0, i1 = pa.tracked_interval()
    tilt = np.degrees(np.arccos(np.clip(pa.u_W[:, 2], -1, 1)))
    assert np.all(tilt[i0:i1 + 1] <= 20.0 * np.sqrt(2) + 1e-9)
    assert not pa.trackable[tilt > 20.0 * np.sqrt(2) + 1e-6].any()
    assert i0 < np.argmin(np.abs(t - p.tca_s)) < i1
    sp = att.leg_speeds(g, t[i0:i1 + 1], pa.poses[i0:i1 + 1])
    ld = att.leg_speeds(g, t[i0:i1 + 1], pa.poses[i0:i1 + 1])
    assert np.isfinite(sp).all() and np.allclose(sp, ld)
    # the leg speeds stay of the order of (platform radius) x (sky rate), far below the keyhole's azimuth rate
    omega = np.max(np.linalg.norm(la.los_rate_E, axis=1))
    assert np.max(np.abs(sp)) < 2.0 * 0.6 * omega
    assert np.max(np.abs(pa.pedestal_azimuth_rate_deg_s)) > 10 * np.degrees(omega)
