"""Swing profile, Table 2 study, forces CLI and the open-loop Drake check of the closed-form forces."""

import json

import numpy as np
import pytest

from antenna_drake import kinematics as kin
from antenna_drake.cli import main
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.scenario import load_scenario
from antenna_drake.kinematics import pose_rates_to_twist_and_acceleration
from antenna_drake.motion import SwingProfile, force_study, with_load
from antenna_drake.paper.forces import table2_study


def test_swing_twist_matches_finite_differences():
    """V and Vdot of the swing equal central differences of the poses (rotation) and of V."""
    home = load_scenario("paper_k1").home_pose
    for motion, shape in (("roll", "sine"), ("pitch", "sine"), ("roll", "ramp"), ("pitch", "ramp")):
        p = SwingProfile(motion, 20.0, 3.0, shape)
        t = np.linspace(0.1, p.duration_s - 0.1, 15)
        h = 1e-5
        X, V, A = p.trajectory(home, t)
        Xp, Vp, _ = p.trajectory(home, t + h)
        Xm, Vm, _ = p.trajectory(home, t - h)
        Rp, Rm, R = (kin.rpy_to_rotation(x[:, 3:]) for x in (Xp, Xm, X))
        W = np.einsum("nij,nkj->nik", (Rp - Rm) / (2 * h), R)  # [w x]
        w = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], 1)
        np.testing.assert_allclose(V[:, 3:], w, atol=1e-8)
        np.testing.assert_allclose(A, (Vp - Vm) / (2 * h), atol=1e-6)
        assert np.max(np.abs(np.degrees(X[:, 3 + ("roll", "pitch").index(motion)]))) <= 20.0 + 1e-12
    # The ramp goes one way from rest at the initial position to rest at the amplitude.
    ramp = SwingProfile("roll", 20.0, 3.0, "ramp")
    th, thd, _ = ramp.angle(np.array([0.0, ramp.duration_s]))
    np.testing.assert_allclose(np.degrees(th), [0.0, 20.0], atol=1e-12)
    np.testing.assert_allclose(thd, 0.0, atol=1e-12)
    assert np.all(np.diff(ramp.angle(np.linspace(0, ramp.duration_s, 50))[0]) > 0)


def test_general_rpy_rates_to_acceleration():
    """alpha = E rpy_dd + Edot rpy_d checked by differencing w = E(rpy(t)) rpy_d(t) for a 3-axis motion."""
    t = np.linspace(0, 1, 5)
    h = 1e-6

    def rpy(t):
        return np.stack([0.2 * np.sin(t), 0.3 * np.cos(2 * t), 0.1 * t ** 2], 1)

    def rpyd(t):
        return np.stack([0.2 * np.cos(t), -0.6 * np.sin(2 * t), 0.2 * t], 1)

    def rpydd(t):
        return np.stack([-0.2 * np.sin(t), -1.2 * np.cos(2 * t), 0.2 + 0 * t], 1)

    def X(t):
        return np.c_[np.zeros((t.size, 3)), rpy(t)]

    def twist(t):
        z = np.zeros((t.size, 3))
        return pose_rates_to_twist_and_acceleration(X(t), np.c_[z, rpyd(t)], np.c_[z, rpydd(t)])

    V, A = twist(t)
    Vp, _ = twist(t + h)
    Vm, _ = twist(t - h)
    np.testing.assert_allclose(A, (Vp - Vm) / (2 * h), atol=1e-7)


def test_quasi_static_swing_equals_static_forces():
    """A very slow swing needs the static forces of its poses (dynamic terms ~ 1/T^2 vanish)."""
    s = load_scenario("paper_10t")
    r = force_study(s, SwingProfile("roll", 20.0, 1.0e5), None, 41)
    static = ClosedFormModel(s).actuator_forces(r.X, np.zeros_like(r.X), np.zeros_like(r.X))
    scale = np.abs(static).max()
    np.testing.assert_allclose(r.tau_n, static, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(r.static_force_n, static[0], rtol=0, atol=1e-7 * scale)  # t = 0 is the initial position


def test_table2_study_layout_and_load_effect():
    res = table2_study(load_scenario("paper_k1"), num_samples=81)
    assert [(r.profile.motion, r.load_kg) for r in res] == [("roll", 0), ("roll", 1e4), ("pitch", 0), ("pitch", 1e4)]
    for r in res:
        assert r.paper_max_force_n is not None and len(r.paper_max_force_n) == 6
        # The maximum over the swing is at least the static force at the initial position.
        assert np.all(r.max_abs_force_n >= np.abs(r.static_force_n) - 1e-9)
    # The 10 t load's weight shared by 6 legs: the mean static force is at least m g / 6.
    assert np.mean(res[1].static_force_n) > 1e4 * 9.81 / 6


def test_with_load_geometry():
    s0 = load_scenario("paper_k1")
    s10 = load_scenario("paper_10t")
    s5 = with_load(s0, 5000.0)
    assert s5.payload.com_m == s10.payload.com_m
    np.testing.assert_allclose(s5.payload.inertia_kg_m2, 0.5 * np.array(s10.payload.inertia_kg_m2))
    assert with_load(s10, 0.0).payload.mass_kg == 0.0
    with pytest.raises(ValueError, match="load_kg"):
        with_load(s0, -1.0)
    with pytest.raises(ValueError, match="period_s"):
        SwingProfile("roll", 20.0, 0.0)
    with pytest.raises(ValueError, match="motion"):
        SwingProfile("yaw", 20.0, 1.0)


def test_forces_cli_json(capsys):
    assert main(["forces", "--motion", "pitch", "--amplitude-deg", "20", "--load-kg", "10000",
                 "--samples", "101", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["motion"] == "pitch" and d["load_kg"] == 10000.0 and len(d["max_abs_force_n"]) == 6
    assert len(d["paper_max_force_n"]) == 6 and d["period_s"] == 8.0
    assert main(["forces", "--motion", "roll", "--samples", "51"]) == 0
    assert "paper" in capsys.readouterr().out


def test_forces_cli_errors(capsys):
    with pytest.raises(SystemExit) as e:
        main(["forces", "--amplitude-deg", "90"])
    assert e.value.code == 2
    assert "--amplitude-deg = 90 is outside the allowed range" in capsys.readouterr().err
    assert main(["forces", "--amplitude-deg", "45"]) == 2
    assert "outside the workspace" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_k1", "paper_10t"])
def test_open_loop_drake_tracks_closed_form_forces(name):
    """Closed-form forces fed open loop into the Drake plant (no leg springs, bushings 1e10 N/m
    pre-deflected by the rigid-loop closure forces) keep a 0.5 s roll swing (20 deg, T = 2 s)
    within 1e-4 m and 1e-3 deg."""
    from antenna_drake.drake_dynamics import simulate_open_loop

    s = load_scenario(name)
    cf = ClosedFormModel(s)
    t = np.linspace(0.0, 0.5, 101)
    X, V, A = SwingProfile("roll", 20.0, 2.0).trajectory(cf.geometry.home_pose, t)
    tau = cf.actuator_forces(X, V, A)
    r = simulate_open_loop(s, t, tau, X, V[0], A[0])
    assert np.max(np.abs(np.degrees(X[:, 3]))) > 19.9  # the swing really reaches 20 deg
    assert r.position_error_m.max() < 1e-4
    assert r.angle_error_deg.max() < 1e-3


def test_add_load_is_the_parallel_axis_sum():
    """Adding a load: the combined inertia about the world-fixed point C equals the sum of the bodies' (computed apart)."""
    from antenna_drake.config.validation import inertia_matrix
    from antenna_drake.loads import add_load, block_load

    s = load_scenario("paper_calibrated")
    load = block_load(10000.0, (1.2, 1.4, 0.8), com_height_m=0.3, com_xy_m=(0.05, -0.02))
    c = add_load(s, load).payload

    def about_C(m, I, r):
        r = np.asarray(r, float)
        return inertia_matrix(I) + m * (r @ r * np.eye(3) - np.outer(r, r))

    pl = s.payload
    expected = about_C(pl.mass_kg, pl.inertia_kg_m2, pl.com_m) + about_C(load.mass_kg, load.inertia_kg_m2, load.com_m)
    np.testing.assert_allclose(about_C(c.mass_kg, c.inertia_kg_m2, c.com_m), expected, rtol=1e-12)
    assert c.mass_kg == pytest.approx(pl.mass_kg + 1e4)
    np.testing.assert_allclose(np.asarray(c.com_m) * c.mass_kg,
                               np.asarray(pl.com_m) * pl.mass_kg + np.asarray(load.com_m) * 1e4, rtol=1e-12)


def test_default_block_is_the_shipped_10t_load():
    """The shipped paper_10t payload is the default block at 10 t (the yaml's numbers checked by the formula)."""
    from antenna_drake.loads import block_load

    b = block_load(10000.0)
    pl = load_scenario("paper_10t").payload
    np.testing.assert_allclose(pl.inertia_kg_m2, b.inertia_kg_m2, rtol=1e-12)
    np.testing.assert_allclose(pl.com_m, b.com_m)


def test_forces_cli_says_which_load_semantics(capsys):
    assert main(["forces", "--scenario", "paper_calibrated", "--added-load-kg", "10000", "--load-com-height-m", "0.0",
                 "--profile", "ramp", "--samples", "51", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["load_semantics"] == "add" and d["added_load_kg"] == 10000.0
    assert d["added_load"]["com_m"] == [0.0, 0.0, 0.0] and "uniform block" in d["added_load"]["geometry"]
    assert d["load_kg"] == pytest.approx(12248.693, rel=1e-6)  # the payload now carried
    assert len(d["paper_max_force_n"]) == 6 and d["profile_shape"] == "ramp"
    # A payload-free scenario and --load-kg: replaced, with the default block's geometry said in the output.
    assert main(["forces", "--load-kg", "5000", "--samples", "21", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["load_semantics"] == "replace" and "default block" in d["load_geometry"]
    # --load-kg 0 on the calibrated scenario removes the payload, and says so.
    assert main(["forces", "--scenario", "paper_calibrated", "--load-kg", "0", "--samples", "21", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["load_semantics"] == "replace" and d["load_geometry"] == "payload removed"
    assert main(["forces", "--load-kg", "100", "--added-load-kg", "100"]) == 2
    assert "give one of them" in capsys.readouterr().err
