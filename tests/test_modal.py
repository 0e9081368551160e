"""Modal analysis: Drake linearization, rigid-loop model, reduced model, CLI."""

import dataclasses
import json

import numpy as np
import pytest

from antenna_drake.analysis.modal import ModalAnalyser, modal_analysis, pose_from_angles
from antenna_drake.analysis.reduced import reduced_model
from antenna_drake.cli import main
from antenna_drake.config.scenario import ModelConfig, load_scenario
from antenna_drake.kinematics import WorkspaceError

K1, K2 = 2.0e7, 3.0e7


def light_legs(s, mass_kg=1e-3, bushing_n_per_m=None):
    link = dict(mass_kg=mass_kg, inertia_kg_m2=[1e-7, 1e-7, 1e-7, 0.0, 0.0, 0.0])
    s = dataclasses.replace(s, lower_link=dataclasses.replace(s.lower_link, **link),
                            upper_link=dataclasses.replace(s.upper_link, **link), model=ModelConfig(sdf_url=""))
    if bushing_n_per_m:
        s = dataclasses.replace(s, bushing=dataclasses.replace(s.bushing, force_stiffness_n_per_m=bushing_n_per_m))
    return s


@pytest.fixture(scope="module")
def k1():
    return ModalAnalyser(load_scenario("paper_k1"))


@pytest.fixture(scope="module")
def heavy():
    return ModalAnalyser(load_scenario("paper_10t"))


@pytest.fixture(scope="module")
def heavy_no_gravity():
    s = load_scenario("paper_10t")
    return ModalAnalyser(dataclasses.replace(s, gravity_m_s2=[0.0, 0.0, 0.0]))


@pytest.fixture(scope="module")
def massless():
    """1 g links, 1e12 N/m bushings, 10 t payload, gravity off (no preload stiffness).

    Lighter links or stiffer bushings lose digits in K = -M A_vq: the
    closure/mechanism frequency ratio becomes ~1e5 and 1e-4 relative errors
    appear (measured: 5e-4 at 0.1 g links).
    """
    s = light_legs(load_scenario("paper_10t"), mass_kg=1e-3, bushing_n_per_m=1e12)
    return ModalAnalyser(dataclasses.replace(s, gravity_m_s2=[0.0, 0.0, 0.0]))


@pytest.mark.parametrize("roll_deg", [0.0, 20.0])
@pytest.mark.parametrize("method", ["rigid_loop", "linearize"])
def test_k2_over_k1_is_sqrt_1p5_without_gravity(heavy_no_gravity, roll_deg, method):
    an = heavy_no_gravity
    X = pose_from_angles(an, roll_deg)
    f1 = an.analyse(X, leg_stiffness=K1, method=method).frequencies_hz
    f2 = an.analyse(X, leg_stiffness=K2, method=method).frequencies_hz
    np.testing.assert_allclose(f2 / f1, np.sqrt(1.5), rtol=1e-3)
    if method == "rigid_loop":  # K_r = k J^T J exactly: the ratio is exact
        np.testing.assert_allclose(f2 / f1, np.sqrt(1.5), rtol=1e-9)


def test_k2_over_k1_with_gravity_deviates_by_the_geometric_stiffness(heavy):
    """With 10 t under gravity K_g does not scale with k: the ratio moves, but stays within 1 %."""
    X = pose_from_angles(heavy, 20.0)
    f1 = heavy.analyse(X, leg_stiffness=K1, method="rigid_loop").frequencies_hz
    f2 = heavy.analyse(X, leg_stiffness=K2, method="rigid_loop").frequencies_hz
    dev = f2 / f1 / np.sqrt(1.5) - 1
    print("K2/K1 / sqrt(1.5) - 1 with gravity, 10 t, roll 20:", dev)
    assert np.max(np.abs(dev)) > 1e-6  # gravity does change it (the test would catch a missing K_g)
    assert np.max(np.abs(dev)) < 1e-2


@pytest.mark.parametrize("roll_deg", [0.0, 20.0])
def test_rigid_loop_agrees_with_linearization_within_0p1_percent(k1, roll_deg):
    X = pose_from_angles(k1, roll_deg)
    lin = k1.analyse(X, method="linearize")
    rig = k1.analyse(X, method="rigid_loop")
    rel = lin.frequencies_hz / rig.frequencies_hz - 1
    print("bushing 1e10 N/m effect on mechanism frequencies:", rel)
    assert np.all(rel < 0) and np.all(rel > -1e-3)  # series compliance lowers them, by < 0.1 %
    assert lin.separation_ratio >= 20


def test_bushing_effect_is_series_compliance(heavy):
    """A rigid loop whose legs are the series leg + bushing spring matches the bushing plant to 1e-5."""
    X = pose_from_angles(heavy, 20.0)
    kb = heavy.scenario.bushing.force_stiffness_n_per_m
    lin = heavy.analyse(X, method="linearize")
    k_series = 1.0 / (1.0 / K1 + 1.0 / kb)
    rig = heavy.analyse(X, method="rigid_loop", leg_stiffness=k_series)
    np.testing.assert_allclose(lin.frequencies_hz, rig.frequencies_hz, rtol=2e-5)


@pytest.mark.parametrize("roll_deg", [0.0, 20.0])
def test_massless_legs_drake_equals_reduced_model(massless, roll_deg):
    X = pose_from_angles(massless, roll_deg)
    lin = massless.analyse(X, method="linearize")
    red = reduced_model(massless.scenario, X, lumping="none")
    np.testing.assert_allclose(lin.frequencies_hz, red.frequencies_hz, rtol=1e-3)


def test_real_legs_reduced_model_lumping(heavy, k1):
    """Real links: the kinetic lumping is within 0.1 % of Drake; ignoring leg mass is not (no-load case)."""
    X = pose_from_angles(k1, 20.0)
    rig = k1.analyse(X, method="rigid_loop").frequencies_hz
    kin = reduced_model(k1.scenario, X, lumping="kinetic").frequencies_hz
    none = reduced_model(k1.scenario, X, lumping="none").frequencies_hz
    print("reduced (kinetic lumping) / Drake - 1:", kin / rig - 1, "massless legs:", none / rig - 1)
    np.testing.assert_allclose(kin, rig, rtol=1e-3)
    assert np.max(np.abs(none / rig - 1)) > 0.03


def test_heave_frequency_closed_form(massless):
    """Symmetric layout, initial position, massless legs: f_z = sqrt(k sum s_z^2 / m) / 2 pi (gravity-free)."""
    s = massless.scenario
    r = massless.analyse(method="linearize")
    from antenna_drake.kinematics import inverse_kinematics

    sz = inverse_kinematics(s.geometry(), s.home_pose).unit[0, :, 2]
    m = s.platform.mass_kg + s.payload.mass_kg
    f_z = np.sqrt(K1 * np.sum(sz**2) / m) / (2 * np.pi)
    j = r.labels.index("z")
    np.testing.assert_allclose(r.frequencies_hz[j], f_z, rtol=2e-4)
    assert r.participation[2, j] > 0.999


def axisymmetric_inertias(s):
    """The paper's masses with Ixx = Iyy for platform and links (the layout is already 3-fold symmetric)."""
    def sym(inertia):
        a = 0.5 * (inertia[0] + inertia[1])
        return [a, a, inertia[2], 0.0, 0.0, 0.0]

    return dataclasses.replace(
        s, platform=dataclasses.replace(s.platform, inertia_kg_m2=sym(s.platform.inertia_kg_m2)),
        lower_link=dataclasses.replace(s.lower_link, inertia_kg_m2=sym(s.lower_link.inertia_kg_m2)),
        upper_link=dataclasses.replace(s.upper_link, inertia_kg_m2=sym(s.upper_link.inertia_kg_m2)),
        model=ModelConfig(sdf_url=""))


@pytest.mark.parametrize("name", ["paper_k1", "paper_10t"])
def test_symmetric_first_pair_degenerate_then_splits_at_roll_20(name):
    an = ModalAnalyser(axisymmetric_inertias(load_scenario(name)))
    f0 = an.analyse(method="rigid_loop").frequencies_hz
    f20 = an.analyse(pose_from_angles(an, 20.0), method="rigid_loop").frequencies_hz
    assert f0[1] / f0[0] - 1 < 1e-6  # exactly degenerate by symmetry
    assert f20[1] / f20[0] - 1 > 0.05


@pytest.mark.parametrize("name", ["paper_k1", "paper_10t"])
def test_paper_inertias_first_pair_near_degenerate(name, k1, heavy):
    """The paper's platform inertia (Ixx 17.0 vs Iyy 10.3 kg m^2) splits the pair slightly at home."""
    an = {"paper_k1": k1, "paper_10t": heavy}[name]
    f0 = an.analyse(method="linearize").frequencies_hz
    f20 = an.analyse(pose_from_angles(an, 20.0), method="linearize").frequencies_hz
    print(name, "first-pair split at home", f0[1] / f0[0] - 1, "at roll 20", f20[1] / f20[0] - 1)
    assert f0[1] / f0[0] - 1 < 0.02
    assert f20[1] / f20[0] - 1 > 3 * (f0[1] / f0[0] - 1)


def test_mode_shapes_normalised_and_labelled(heavy):
    r = heavy.analyse(method="linearize")
    w = np.array([1, 1, 1] + [heavy.geometry.characteristic_length_m] * 3)[:, None]
    np.testing.assert_allclose(np.linalg.norm(r.mode_shapes * w, axis=0), 1.0, rtol=1e-12)
    np.testing.assert_allclose(r.participation.sum(axis=0), 1.0, rtol=1e-12)
    assert r.labels[0] in ("x", "y") and r.labels[1] in ("x", "y") and r.labels[5] == "z"
    assert np.all(np.diff(r.frequencies_hz) >= 0)
    # Closure modes near sqrt(k_b / m_link) / 2 pi (upper link 2.35 kg, 1e10 N/m: ~10 kHz).
    m2 = heavy.scenario.upper_link.mass_kg
    f_est = np.sqrt(heavy.scenario.bushing.force_stiffness_n_per_m / m2) / (2 * np.pi)
    assert 0.3 * f_est < r.lowest_closure_mode_hz < 3 * f_est


def test_bad_arguments_named(k1):
    with pytest.raises(ValueError, match="method"):
        k1.analyse(method="fem")
    with pytest.raises(ValueError, match="leg_stiffness"):
        k1.analyse(leg_stiffness=-1.0)
    with pytest.raises(WorkspaceError):
        k1.analyse(pose_from_angles(k1, 60.0))
    assert modal_analysis(k1, method="rigid_loop").frequencies_hz.shape == (6,)


def test_cli_modal_json(capsys):
    assert main(["modal", "--scenario", "paper_10t", "--roll-deg", "20", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    f = np.array(d["frequencies_hz"])
    assert f.shape == (6,) and np.all(np.diff(f) >= 0)
    assert len(d["damping_ratios"]) == 6 and len(d["mode_labels"]) == 6
    assert d["lowest_closure_mode_hz"] > 20 * f[-1]


def test_cli_modal_errors(capsys):
    assert main(["modal", "--roll-deg", "60"]) == 2
    assert "outside the workspace" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["modal", "--leg-stiffness", "0"])
    assert e.value.code == 2
    assert "--leg-stiffness" in capsys.readouterr().err
