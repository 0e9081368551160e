"""A resumed sweep reuses saved chunks only of the very same sweep: same shape is not enough."""

import pytest

from antenna_drake import sweep as sw
from antenna_drake.config.scenario import load_scenario

SPEC = ["roll_deg=-10:10:11", "pitch_deg=-5:5:3"]


def _interrupted(scenario, out, after: int):
    done = []

    def stop(r):
        done.append(r)
        if len(done) == after:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sw.run_sweep(sw.make_spec(SPEC), scenario, out, chunk_size=5, progress=False, metrics=["static_forces"],
                     on_chunk_done=stop)


def test_chunks_of_another_scenario_with_the_same_shape_are_never_reused(tmp_path):
    out = tmp_path / "s.csv"
    k1, k2 = load_scenario("paper_k1"), load_scenario("paper_calibrated")
    _interrupted(k1, out, after=2)
    with pytest.raises(sw.SweepOutputError, match="different sweep"):
        sw.run_sweep(sw.make_spec(SPEC), k2, out, chunk_size=5, progress=False, metrics=["static_forces"])
    # the same scenario resumes and reuses what it saved
    res = sw.run_sweep(sw.make_spec(SPEC), k1, out, chunk_size=5, progress=False, metrics=["static_forces"])
    assert res.chunks_computed == 7 - 2
