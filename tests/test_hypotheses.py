"""The hypotheses about the paper's Table 2: independent checks of what each one predicts."""

import numpy as np
import pytest

from antenna_drake.paper import hypotheses as hy


def test_added_centred_load_raises_every_leg_by_its_weight_share():
    """H2's prediction: a load at C adds m g / (6 s_z) to each leg at the initial position (s_z: the legs' vertical
    direction cosine, from the geometry; the links do not enter)."""
    from antenna_drake import kinematics as kin
    from antenna_drake.config.scenario import load_scenario

    s = load_scenario("paper_calibrated")
    g = s.geometry()
    s_z = kin.inverse_kinematics(g, g.home_pose).unit[0, :, 2]
    np.testing.assert_allclose(s_z, s_z[0], rtol=1e-12)  # symmetric layout: one inclination
    res = hy.evaluate_hypotheses(num_samples=41)
    h2 = next(h for h in res["hypotheses"] if h.key == "H2")
    assert h2.detail["increment_n"] == pytest.approx(1e4 * 9.81 / (6 * s_z[0]), rel=1e-9)


def test_one_way_move_keeps_the_start_force_of_a_leg_that_unloads():
    """H3's structural prediction, checked on our model: in a one-way move some legs' maximum is the start force,
    in a +-20 deg sine swing none is."""
    from antenna_drake.closed_form import ClosedFormModel
    from antenna_drake.config.scenario import load_scenario

    s = load_scenario("paper_calibrated")
    start = ClosedFormModel(s).actuator_forces(s.home_pose, np.zeros(6), np.zeros(6))
    ramp = hy.swing_maxima(s, "ramp", period_s=1e4, num_samples=81)  # slow: no dynamics
    sine = hy.swing_maxima(s, "sine", period_s=1e4, num_samples=81)
    for row in ramp:
        assert np.sum(np.isclose(row, np.abs(start), rtol=1e-6)) >= 2
    assert not np.any(np.isclose(sine, np.abs(start), rtol=1e-3))


def test_numbering_is_recovered_from_rows_made_with_it():
    """rank_numberings finds a known numbering when the 'paper' rows are ours renumbered."""
    rng = np.random.default_rng(3)
    ours = {(1.0, 1.0): rng.uniform(3e3, 8e3, (2, 6)), (-1.0, 1.0): rng.uniform(3e3, 8e3, (2, 6))}
    ten = {k: v + 2e4 for k, v in ours.items()}
    truth = hy.circular_numberings()[8]
    paper0 = ours[(-1.0, 1.0)][:, list(truth)]
    paper10 = ten[(-1.0, 1.0)][:, list(truth)]
    best = hy.rank_numberings(ours, ten, paper0, paper10)[0]
    assert best.ours == truth and best.signs == (-1.0, 1.0) and best.no_load_rms == 0.0
    perms = hy.circular_numberings()
    assert len(set(perms)) == 12 and all(sorted(p) == list(range(6)) for p in perms)


def test_hypotheses_table_lists_every_hypothesis_with_a_residual():
    res = hy.evaluate_hypotheses(num_samples=41)
    keys = [h.key for h in res["hypotheses"]]
    assert keys == ["H0", "H1", "H2", "H3", "H4"]
    for h in res["hypotheses"]:
        assert np.isfinite(h.residual_unused) and h.uses and h.tested_on
    t = hy.hypotheses_table(res)
    assert len(t.rows) == 5 and "residual on data not used" in t.columns
