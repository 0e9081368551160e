"""A wrong --model-error value is named by the flag the user gave, with the type it takes."""

import pytest

from antenna_drake.cli import main


@pytest.mark.parametrize("item, says", [("leg_stiffness=abc", "leg_stiffness takes a number, got 'abc'"),
                                        ("joint_position_seed=1.5", "joint_position_seed takes a whole number"),
                                        ("friction=", "give KEY=VALUE")])
def test_a_wrong_model_error_value_names_the_flag(tmp_path, capsys, item, says):
    out = tmp_path / "run"
    assert main(["simulate", "--maneuver", "hold", "--duration", "0.01", "--model-error", item,
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"--model-error {item}" in err[0] and says in err[0] and "--set" not in err[0]
    assert not out.exists()
