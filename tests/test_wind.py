"""Wind model: dish aerodynamics, gust spectrum and the Drake system, against independent computations."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from antenna_drake import kinematics as kin
from antenna_drake.config.wind import DishAerodynamics
from antenna_drake.control.wind import (
    SOURCE,
    WindConfig,
    WindLoad,
    band_variance,
    dish_coefficients,
    gust_components,
    wind_speed,
    wind_velocity,
    wind_wrench,
    wrench_from_velocity,
)
from antenna_drake.plant import build_plant

RHO, D = 1.225, 1.8
AREA = math.pi * D**2 / 4


def _steady(**kw) -> WindConfig:
    return WindConfig(turbulence_intensity=0.0, **kw)


def _random_table(rng, n=13, interpolation="cubic") -> DishAerodynamics:
    a = np.r_[0.0, np.sort(rng.uniform(5.0, 175.0, n - 2)), 180.0]
    ca = rng.uniform(-1.0, 2.0, n)
    ca[0] = 1.3
    cn, cm = rng.uniform(-0.5, 0.5, n), rng.uniform(-0.3, 0.3, n)
    cn[[0, -1]] = cm[[0, -1]] = 0.0
    return DishAerodynamics(a.tolist(), ca.tolist(), cn.tolist(), cm.tolist(), interpolation)


def _pose(roll=0.0, pitch=0.0, yaw=0.0):
    return np.array([0.0, 0.0, 1.0, roll, pitch, yaw])


def _random_poses(rng, n):
    X = np.zeros((n, 6))
    X[:, :3] = rng.normal(size=(n, 3)) * 0.1
    X[:, 3:] = rng.uniform(-1.2, 1.2, (n, 3))
    return X


# ---------------------------------------------------------------------------------------------
# Coefficient table and interpolation
# ---------------------------------------------------------------------------------------------
def test_source_says_the_default_table_is_assumed():
    assert "ASSUMED" in SOURCE and "JPL Publication 78-16" in SOURCE
    assert "PR-20-01" in SOURCE


@pytest.mark.parametrize("interpolation", ["cubic", "linear"])
def test_coefficients_at_tabulated_angles_equal_the_table(rng, interpolation):
    table = _random_table(rng, interpolation=interpolation)
    cfg = dataclasses.replace(WindConfig(), aerodynamics=table, force_coefficient=2.6)
    k = dish_coefficients(cfg)
    expected = np.c_[table.axial_force_coefficient, table.normal_force_coefficient,
                     table.overturning_moment_coefficient] * (2.6 / 1.3)
    np.testing.assert_allclose(k(table.angle_deg), expected, rtol=1e-12, atol=1e-14)
    for a, e in zip(table.angle_deg, expected, strict=True):
        np.testing.assert_allclose(k.one(a), e, rtol=1e-12, atol=1e-14)
    # The default table is used as given when force_coefficient is not set.
    d = DishAerodynamics()
    np.testing.assert_allclose(dish_coefficients(WindConfig())(d.angle_deg)[:, 0], d.axial_force_coefficient,
                               rtol=1e-12)


def test_linear_interpolation_is_the_chord_between_tabulated_points(rng):
    table = _random_table(rng, interpolation="linear")
    k = dish_coefficients(dataclasses.replace(WindConfig(), aerodynamics=table))
    a = np.asarray(table.angle_deg)
    mid = 0.5 * (a[1:] + a[:-1])
    y = np.asarray(table.normal_force_coefficient)
    np.testing.assert_allclose(k(mid)[:, 1], 0.5 * (y[1:] + y[:-1]), rtol=1e-12, atol=1e-14)


def test_periodic_cubic_reproduces_smooth_even_and_odd_functions():
    """Sampled cos, sin and sin(2a) every 10 deg: the periodic continuation recovers them to O(h^4)."""
    a = np.arange(0.0, 181.0, 10.0)
    r = np.radians(a)
    table = DishAerodynamics(a.tolist(), (1.0 + 0.5 * np.cos(r)).tolist(), np.sin(r).tolist(),
                             np.sin(2 * r).tolist())
    table.normal_force_coefficient[-1] = table.overturning_moment_coefficient[-1] = 0.0
    table.overturning_moment_coefficient[9] = 0.0
    k = dish_coefficients(dataclasses.replace(WindConfig(), aerodynamics=table))
    x = np.linspace(0.0, 180.0, 721)
    xr = np.radians(x)
    c = k(x)
    h = math.radians(10.0)
    tol = 5 * h**4 * 16 / 384  # cubic-spline error bound 5/384 h^4 max|f''''| (f'''' <= 16 for sin 2a)
    np.testing.assert_allclose(c[:, 0], 1.0 + 0.5 * np.cos(xr), atol=tol)
    np.testing.assert_allclose(c[:, 1], np.sin(xr), atol=tol)
    np.testing.assert_allclose(c[:, 2], np.sin(2 * xr), atol=tol)


def test_cubic_is_smooth_through_the_axis_where_the_flow_changes_side(rng):
    """alpha = 0 and 180 deg are interior points of the flow direction's circle: C_A (even) has zero
    slope there and C_N, C_M (odd) zero curvature, for any table (not only a symmetric one)."""
    k = dish_coefficients(dataclasses.replace(WindConfig(), aerodynamics=_random_table(rng)))
    for d in (1e-4, 1e-5):
        for a0, sign in ((0.0, 1.0), (180.0, -1.0)):
            c0, c1, c2 = k(a0), k(a0 + sign * d), k(a0 + 2 * sign * d)
            assert abs(c1[0] - c0[0]) / d < 0.1 * d + 1e-9  # slope O(d), not O(1)
            curvature = (c2[1:] - 2 * c1[1:] + c0[1:]) / d**2
            assert np.all(np.abs(curvature) < 0.1 * d + 1e-6)  # O(d), not O(1)


def test_wind_axis_drag_and_lift_of_the_default_table_have_the_documented_shape():
    k = dish_coefficients(WindConfig())
    a = np.arange(0.0, 181.0, 1.0)
    cd, cl = k.wind_axes(a).T
    ca = k(a)[:, 0]
    assert ca[0] == pytest.approx(1.4) and abs(ca[90]) < 1e-12 and ca[180] < 0
    assert 85 <= a[np.argmin(cd)] <= 95  # least drag edge-on
    assert 50 <= a[np.argmax(np.abs(cl))] <= 65  # lift peaks near 50-60 deg
    assert 50 <= a[np.argmax(np.abs(k(a)[:, 2]))] <= 65  # and so does the overturning moment
    # Drag and lift are the body-axis force projected on the wind axes: |F| is the same.
    np.testing.assert_allclose(cd**2 + cl**2, ca**2 + k(a)[:, 1] ** 2, rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# Wrench: closed forms, symmetry, invariance
# ---------------------------------------------------------------------------------------------
def _flow_frame(R, d_W):
    """Independent world-frame construction: wind angle, in-plane downwind unit vector x_F (world)."""
    z = R[:, 2]
    alpha = math.degrees(math.acos(np.clip(-d_W @ z, -1.0, 1.0)))
    inplane = d_W - (d_W @ z) * z
    return alpha, inplane / np.linalg.norm(inplane), z


@pytest.mark.parametrize("alpha_deg", [0.0, 10.0, 30.0, 60.0, 90.0, 120.0, 170.0, 180.0])
def test_steady_wrench_equals_q_a_times_the_table(alpha_deg):
    """Wind along +x; the boresight pitched so the wind meets it at alpha: F = q A (C_N x_F - C_A z)."""
    U = 12.0
    cfg = _steady(mean_speed_m_s=U)
    table = cfg.aerodynamics
    X = _pose(pitch=math.radians(alpha_deg - 90.0))
    W = wind_wrench(cfg, X, 0.0)
    R = kin.rpy_to_rotation(X[3:])
    alpha, x_F, z = _flow_frame(R, np.array([1.0, 0.0, 0.0])) if 0 < alpha_deg < 180 else \
        (alpha_deg, np.array([0.0, 0.0, 1.0]), R[:, 2])
    assert alpha == pytest.approx(alpha_deg, abs=1e-9)
    i = table.angle_deg.index(alpha_deg)
    qa = 0.5 * RHO * U**2 * AREA
    F = qa * (table.normal_force_coefficient[i] * x_F - table.axial_force_coefficient[i] * z)
    M = qa * D * table.overturning_moment_coefficient[i] * np.cross(z, x_F)
    r = R @ np.asarray(cfg.center_of_pressure_m)
    np.testing.assert_allclose(W[:3], F, atol=1e-9 * qa)
    np.testing.assert_allclose(W[3:], np.cross(r, F) + M, atol=1e-9 * qa)


def test_face_on_wind_on_a_level_dish_pushes_along_the_wind():
    """Boresight horizontal, looking into the wind (from -x towards +x): F = 0.5 rho V^2 A C_A(0) x."""
    for psi in (0.0, 37.0, -120.0):
        cfg = _steady(mean_speed_m_s=15.0, direction_deg=psi)
        d = np.array([math.cos(math.radians(psi)), math.sin(math.radians(psi)), 0.0])
        X = _pose(pitch=-math.pi / 2, yaw=math.radians(psi))  # z_P = -d
        R = kin.rpy_to_rotation(X[3:])
        np.testing.assert_allclose(R[:, 2], -d, atol=1e-15)
        W = wind_wrench(cfg, X, 0.0)
        F = 0.5 * RHO * 15.0**2 * AREA * 1.4 * d
        np.testing.assert_allclose(W[:3], F, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(W[3:], np.cross(R @ [0.0, 0.0, 0.25], F), rtol=1e-12, atol=1e-9)
    # force_coefficient scales the face-on load (the former constant-coefficient meaning).
    cfg = _steady(mean_speed_m_s=15.0, force_coefficient=1.1)
    W = wind_wrench(cfg, _pose(pitch=-math.pi / 2), 0.0)
    np.testing.assert_allclose(W[:3], [0.5 * RHO * 15.0**2 * AREA * 1.1, 0, 0], rtol=1e-12, atol=1e-9)


def test_zenith_pointing_dish_sees_the_edge_on_coefficients():
    cfg = _steady(mean_speed_m_s=20.0, direction_deg=0.0)
    t = cfg.aerodynamics
    W = wind_wrench(cfg, _pose(), 0.0)
    qa = 0.5 * RHO * 400.0 * AREA
    i = t.angle_deg.index(90.0)
    F = qa * np.array([t.normal_force_coefficient[i], 0.0, -t.axial_force_coefficient[i]])
    np.testing.assert_allclose(W[:3], F, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(W[3:], np.cross([0.0, 0.0, 0.25], F) + [0, qa * D * t.overturning_moment_coefficient[i], 0],
                               rtol=1e-12, atol=1e-9)


def test_force_scales_with_the_square_of_the_speed(rng):
    X = _random_poses(rng, 20)
    W1 = wind_wrench(_steady(mean_speed_m_s=8.0, direction_deg=25.0), X, 0.0)
    W2 = wind_wrench(_steady(mean_speed_m_s=16.0, direction_deg=25.0), X, 0.0)
    np.testing.assert_allclose(W2, 4.0 * W1, rtol=1e-12, atol=1e-12 * np.abs(W2).max())
    assert np.abs(W1).max() > 10.0


def test_no_side_force_and_moment_normal_to_the_flow_plane(rng):
    """Axial symmetry: the force lies in the plane of boresight and wind; the aerodynamic moment is normal to it."""
    cfg = WindConfig(mean_speed_m_s=14.0, direction_deg=50.0, seed=3)
    X = _random_poses(rng, 50)
    t = rng.uniform(0.0, 100.0, 50)
    W = wind_wrench(cfg, X, t)
    V = wind_velocity(cfg, t)
    R = kin.rpy_to_rotation(X[:, 3:])
    z = R[:, :, 2]
    n = np.cross(z, V)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    scale = np.abs(W).max()
    np.testing.assert_allclose(np.einsum("ij,ij->i", W[:, :3], n), 0.0, atol=1e-12 * scale)
    M = W[:, 3:] - np.cross(np.einsum("nij,j->ni", R, cfg.center_of_pressure_m), W[:, :3])
    np.testing.assert_allclose(np.cross(M, n), 0.0, atol=1e-12 * scale)
    assert np.linalg.norm(M, axis=1).max() > 1.0


def test_mirrored_wind_gives_the_mirrored_wrench():
    """Reflect through the world x-z plane: forces (x, -y, z), moments (-x, y, -z); the overturning
    moment changes sign when the wind comes from the other side."""
    for pitch in (0.0, 0.3, -0.7):
        X = _pose(pitch=pitch)
        for psi in (20.0, 75.0, 140.0):
            Wa = wind_wrench(_steady(direction_deg=psi), X, 0.0)
            Wb = wind_wrench(_steady(direction_deg=-psi), X, 0.0)
            np.testing.assert_allclose(Wb, Wa * [1, -1, 1, -1, 1, -1], rtol=1e-12, atol=1e-10)
    Wp = wind_wrench(_steady(direction_deg=0.0), _pose(), 0.0)
    Wm = wind_wrench(_steady(direction_deg=180.0), _pose(), 0.0)
    np.testing.assert_allclose(Wm[[0, 4]], -Wp[[0, 4]], rtol=1e-12)
    assert abs(Wp[4]) > 1.0


def test_rotating_dish_and_wind_together_leaves_the_dish_frame_wrench_unchanged(rng):
    cfg = WindConfig(seed=11)
    X = _random_poses(rng, 30)
    t = rng.uniform(0.0, 50.0, 30)
    R = kin.rpy_to_rotation(X[:, 3:])
    V = wind_velocity(cfg, t)
    W = wrench_from_velocity(cfg, R, V)
    Q = Rotation.random(30, random_state=5).as_matrix()  # any rotation of both (wind not horizontal then)
    Wq = wrench_from_velocity(cfg, Q @ R, np.einsum("nij,nj->ni", Q, V))
    for k in (slice(0, 3), slice(3, 6)):
        np.testing.assert_allclose(np.einsum("nji,nj->ni", Q @ R, Wq[:, k]), np.einsum("nji,nj->ni", R, W[:, k]),
                                   atol=1e-11 * np.abs(W).max())
    # The public API: yawing the platform and the wind direction by the same angle.
    theta = 0.9
    Xy = X.copy()
    Xy[:, 3:] = kin.rotation_to_rpy(Rotation.from_euler("z", theta).as_matrix() @ R)
    Wy = wind_wrench(dataclasses.replace(cfg, direction_deg=math.degrees(theta)), Xy, t)
    Ry = kin.rpy_to_rotation(Xy[:, 3:])
    for k in (slice(0, 3), slice(3, 6)):
        np.testing.assert_allclose(np.einsum("nji,nj->ni", Ry, Wy[:, k]), np.einsum("nji,nj->ni", R, W[:, k]),
                                   atol=1e-10 * np.abs(W).max())


def test_spinning_the_dish_about_its_boresight_changes_nothing(rng):
    """An axisymmetric dish with the reference point on its axis: the world wrench ignores the spin."""
    cfg = WindConfig(seed=2)
    X = _random_poses(rng, 20)
    t = rng.uniform(0.0, 30.0, 20)
    R = kin.rpy_to_rotation(X[:, 3:])
    spin = Rotation.from_euler("z", rng.uniform(-np.pi, np.pi, (20, 1))).as_matrix()
    Xs = X.copy()
    Xs[:, 3:] = kin.rotation_to_rpy(R @ spin)
    np.testing.assert_allclose(wind_wrench(cfg, Xs, t), wind_wrench(cfg, X, t), atol=1e-10 * 1e3)


def test_moment_about_c_is_lever_arm_cross_force_plus_aerodynamic_moment(rng):
    """Moving the reference point by dp changes only the moment, by (R dp) x F."""
    X = _random_poses(rng, 25)
    t = rng.uniform(0.0, 20.0, 25)
    a = WindConfig(seed=4, center_of_pressure_m=[0.0, 0.0, 0.25])
    b = dataclasses.replace(a, center_of_pressure_m=[0.1, -0.2, 0.6])
    Wa, Wb = wind_wrench(a, X, t), wind_wrench(b, X, t)
    R = kin.rpy_to_rotation(X[:, 3:])
    np.testing.assert_allclose(Wb[:, :3], Wa[:, :3], rtol=1e-13)
    dp = np.einsum("nij,j->ni", R, np.subtract(b.center_of_pressure_m, a.center_of_pressure_m))
    np.testing.assert_allclose(Wb[:, 3:] - Wa[:, 3:], np.cross(dp, Wa[:, :3]), atol=1e-11 * np.abs(Wa).max())


def test_wind_wrench_generalized_force_map_matches_drake(scenario_k1, rng):
    """The diagram applies [F, n_C] as platform-joint generalized forces; Drake's spatial force must agree:
    the force at the reference point plus the aerodynamic couple."""
    from pydrake.multibody.tree import JacobianWrtVariable

    ap = build_plant(scenario_k1)
    plant = ap.plant
    ctx = plant.CreateDefaultContext()
    X = kin.sample_workspace_poses(ap.geometry, 1, rng)[0]
    ap.set_pose(ctx, X)
    cfg = WindConfig(direction_deg=30.0)
    W = wind_wrench(cfg, X, 0.3)
    F = W[:3]
    p_PCp = np.asarray(cfg.center_of_pressure_m)
    R = kin.rpy_to_rotation(X[3:])
    couple = W[3:] - np.cross(R @ p_PCp, F)
    frame = ap.platform_body.body_frame()
    Jv = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, frame, p_PCp,
                                                 plant.world_frame(), plant.world_frame())
    Jw = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, frame, np.zeros(3),
                                           plant.world_frame(), plant.world_frame())[:3]
    tau_drake = Jv.T @ F + Jw.T @ couple
    tau_ours = np.zeros(plant.num_velocities())
    tau_ours[ap.platform_v_index] = W
    np.testing.assert_allclose(tau_ours, tau_drake, atol=1e-9 * np.abs(W).max())
    assert np.linalg.norm(couple) > 1.0


# ---------------------------------------------------------------------------------------------
# Gusts
# ---------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_gust_variance_matches_the_kaimal_band_integral():
    cfg = WindConfig(num_gust_components=400, gust_min_frequency_hz=0.05, gust_max_frequency_hz=5.0)
    t = np.arange(0.0, 4000.0, 0.05)
    c = gust_components(cfg)
    V = np.concatenate([wind_velocity(cfg, part, c) for part in np.array_split(t, 10)])  # 25 MB at a time
    U, L = cfg.mean_speed_m_s, cfg.integral_length_m
    # The Kaimal spectrum integrated in closed form over the band, written out here independently.
    su2 = (cfg.turbulence_intensity * U) ** 2 * ((1 + 6 * 0.05 * L / U) ** (-2 / 3) - (1 + 6 * 5.0 * L / U) ** (-2 / 3))
    Lv = L * 2.7 / 8.1
    sv2 = (0.8 * cfg.turbulence_intensity * U) ** 2 * ((1 + 6 * 0.05 * Lv / U) ** (-2 / 3)
                                                         - (1 + 6 * 5.0 * Lv / U) ** (-2 / 3))
    assert band_variance(cfg, 0.05, 5.0) == pytest.approx(su2, rel=1e-12)
    assert band_variance(cfg, 0.05, 5.0, "lateral") == pytest.approx(sv2, rel=1e-12)
    assert abs(np.mean(V[:, 0]) - U) < 0.02 * U and abs(np.mean(V[:, 1])) < 0.02 * U
    assert abs(np.var(V[:, 0]) / su2 - 1.0) < 0.05
    assert abs(np.var(V[:, 1]) / sv2 - 1.0) < 0.05
    assert np.all(V[:, 2] == 0.0)
    np.testing.assert_allclose(wind_speed(cfg, t[:1000]), V[:1000, 0], rtol=1e-15)
    # Longitudinal and lateral gusts are uncorrelated (independent phases).
    assert abs(np.corrcoef(V[:, 0], V[:, 1])[0, 1]) < 0.1


def test_gusts_are_seeded_and_deterministic(rng):
    cfg = WindConfig(seed=9)
    X = _random_poses(rng, 200)
    t = np.linspace(0.0, 20.0, 200)
    np.testing.assert_array_equal(wind_wrench(cfg, X, t), wind_wrench(dataclasses.replace(cfg), X, t))
    other = gust_components(dataclasses.replace(cfg, seed=10))
    assert not np.allclose(gust_components(cfg).phase_rad, other.phase_rad)
    assert not np.allclose(wind_wrench(cfg, X, t), wind_wrench(dataclasses.replace(cfg, seed=10), X, t))
    # The longitudinal phases of a seed are the first draws of its generator (as before the lateral gust).
    np.testing.assert_array_equal(gust_components(cfg).phase_rad,
                                  np.random.default_rng(9).uniform(0.0, 2 * np.pi, cfg.num_gust_components))


def test_zero_turbulence_is_a_steady_wind_along_the_mean_direction():
    cfg = WindConfig(turbulence_intensity=0.0, direction_deg=30.0, mean_speed_m_s=20.0)
    V = wind_velocity(cfg, np.linspace(0, 10, 50))
    np.testing.assert_allclose(V, np.tile([20 * math.cos(math.radians(30)), 20 * math.sin(math.radians(30)), 0],
                                          (50, 1)), rtol=1e-14, atol=1e-13)


# ---------------------------------------------------------------------------------------------
# The Drake system and its single-sample path
# ---------------------------------------------------------------------------------------------
def test_single_sample_path_equals_the_batched_path(rng):
    cfg = WindConfig(mean_speed_m_s=18.0, direction_deg=-40.0, seed=5)
    load = WindLoad(cfg, 1e-3)
    X = _random_poses(rng, 300)
    X[:4, 3:] = [[0.0, -math.pi / 2, math.radians(-40.0)], [0.0, math.pi / 2, math.radians(-40.0)],
                 [0.0, 0.0, 0.0], [math.pi / 2, 0.0, 0.3]]  # face-on, back-on, edge-on
    t = np.r_[rng.uniform(0.0, 3600.0, 296), 0.0, 1e-3, 1234.567, 3599.999]
    batch = wind_wrench(cfg, X, t)
    one = np.array([load.wrench_one(x, s) for x, s in zip(X, t, strict=True)])
    np.testing.assert_allclose(one, batch, rtol=1e-12, atol=1e-12 * np.abs(batch).max())
    steady = _steady(direction_deg=-40.0)
    np.testing.assert_allclose(WindLoad(steady).wrench_one(X[0], 0.0), wind_wrench(steady, X[0], 0.0),
                               rtol=1e-12, atol=1e-12)


def test_wind_load_system_holds_the_wrench_of_the_last_update(rng):
    from pydrake.systems.analysis import Simulator

    cfg = WindConfig(seed=1)
    load = WindLoad(cfg, 0.01)
    assert load.get_input_port(0).get_name() == "platform_pose" and load.get_input_port(0).size() == 6
    assert load.GetOutputPort("wind_wrench").size() == 6
    X = _random_poses(rng, 1)[0]
    sim = Simulator(load)
    ctx = sim.get_mutable_context()
    load.GetInputPort("platform_pose").FixValue(ctx, X)
    sim.Initialize()
    np.testing.assert_allclose(load.GetOutputPort("wind_wrench").Eval(ctx), wind_wrench(cfg, X, 0.0), rtol=1e-12)
    sim.AdvanceTo(0.055)
    np.testing.assert_allclose(load.GetOutputPort("wind_wrench").Eval(ctx), wind_wrench(cfg, X, 0.05),
                               rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# Configuration
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("changes, field", [
    ({"mean_speed_m_s": -1.0}, "wind.mean_speed_m_s"),
    ({"direction_deg": 400.0}, "wind.direction_deg"),
    ({"turbulence_intensity": 1.5}, "wind.turbulence_intensity"),
    ({"lateral_turbulence_ratio": -0.1}, "wind.lateral_turbulence_ratio"),
    ({"lateral_length_ratio": 0.0}, "wind.lateral_length_ratio"),
    ({"force_coefficient": 7.0}, "wind.force_coefficient"),
    ({"center_of_pressure_m": [0.0, 0.0]}, "wind.center_of_pressure_m"),
    ({"gust_min_frequency_hz": 6.0}, "gust_min_frequency_hz"),
])
def test_bad_wind_config_names_the_field(changes, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        dataclasses.replace(WindConfig(), **changes).validate()


_BAD_TABLES = [
    ({"interpolation": "spline"}, "wind.aerodynamics.interpolation"),
    ({"angle_deg": [0.0, 90.0]}, "wind.aerodynamics.angle_deg"),
    ({"angle_deg": [0.0, 30.0, 20.0, 180.0]}, r"wind.aerodynamics.angle_deg.*strictly increasing"),
    ({"angle_deg": [0.0, 30.0, 60.0, 170.0]}, r"wind.aerodynamics.angle_deg must cover 0 to 180"),
    ({"axial_force_coefficient": [1.4, 1.0, 0.0]}, r"wind.aerodynamics.axial_force_coefficient must be a list of 4"),
    ({"axial_force_coefficient": [-1.4, 1.0, 0.0, -0.7]}, r"wind.aerodynamics.axial_force_coefficient\[0\]"),
    ({"normal_force_coefficient": [0.1, 0.2, 0.3, 0.0]}, r"wind.aerodynamics.normal_force_coefficient\[0\]"),
    ({"overturning_moment_coefficient": [0.0, -0.1, 0.1, 0.05]},
     r"wind.aerodynamics.overturning_moment_coefficient\[3\].*180 deg"),
    ({"normal_force_coefficient": [0.0, float("nan"), 0.3, 0.0]}, r"wind.aerodynamics.normal_force_coefficient\[1\]"),
    ({"overturning_moment_coefficient": [0.0, 50.0, 0.1, 0.0]},
     r"wind.aerodynamics.overturning_moment_coefficient\[1\] = 50"),
]


@pytest.mark.parametrize("changes, message", _BAD_TABLES)
def test_bad_coefficient_table_names_the_field(changes, message):
    base = DishAerodynamics([0.0, 60.0, 120.0, 180.0], [1.4, 1.0, -0.5, -0.7], [0.0, 0.2, 0.3, 0.0],
                            [0.0, -0.1, 0.1, 0.0])
    base.validate()
    cfg = WindConfig(aerodynamics=dataclasses.replace(base, **changes))
    with pytest.raises(ValueError, match=message.replace("wind.", r"wind\.")):
        cfg.validate()


def test_run_file_wind_section_loads_and_round_trips(tmp_path):
    from antenna_drake.config.run import load_run_config, run_to_yaml

    p = tmp_path / "run.yaml"
    p.write_text("wind:\n  mean_speed_m_s: 20.0\n  direction_deg: 45.0\n  turbulence_intensity: 0.1\n"
                 "  aerodynamics:\n    angle_deg: [0, 90, 180]\n    axial_force_coefficient: [1.2, 0.0, -0.6]\n"
                 "    normal_force_coefficient: [0, 0.4, 0]\n    overturning_moment_coefficient: [0, 0.1, 0]\n"
                 "    interpolation: linear\n")
    run = load_run_config(p)
    assert run.wind.mean_speed_m_s == 20.0 and run.wind.aerodynamics.interpolation == "linear"
    assert run.wind.aerodynamics.axial_force_coefficient == [1.2, 0.0, -0.6]
    q = tmp_path / "again.yaml"
    q.write_text(run_to_yaml(run))
    again = load_run_config(q)
    assert again.wind == run.wind
    bad = tmp_path / "bad.yaml"
    bad.write_text("wind:\n  aerodynamics:\n    angle_deg: [0, 90, 180]\n    axial_force_coefficent: [1, 0, -1]\n")
    with pytest.raises(ValueError, match="axial_force_coefficient"):
        load_run_config(bad)
