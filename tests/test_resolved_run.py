"""A run is resolved once: flags are overrides through one table, the precedence is written in one place."""

import dataclasses

import pytest

from antenna_drake.cli import command_in, main, make_parser
from antenna_drake.cli.common import UsageError
from antenna_drake.cli.run_flags import FLAGS, overrides_from_args, resolve_from_args
from antenna_drake.config.controllers import CascadeControllerConfig, WorkspaceControllerConfig, choose_controller
from antenna_drake.config.run import RunConfig, SimulationConfig, run_to_yaml
from antenna_drake.control.resolved import ResolvedRun, resolve_run


def _args(*argv):
    argv = ["simulate", "--out", "unused", *argv]
    return make_parser(command_in(argv)).parse_args(argv)


def _resolved(*argv) -> ResolvedRun:
    return resolve_from_args(_args(*argv))


# Options of simulate that do not change the run (where it goes, how it is shown) or that choose the run file.
NOT_RUN_OPTIONS = {"out", "force", "config", "progress", "json", "model", "meshcat", "overrides", "debug", "help",
                   "_module", "_parser"}


def test_every_option_that_changes_the_run_is_a_row_of_the_flag_table():
    parser = make_parser("simulate")
    sub = next(a for a in parser._actions if a.dest == "command").choices["simulate"]
    dests = {a.dest for a in sub._actions} - NOT_RUN_OPTIONS
    assert dests == {f.dest for f in FLAGS}, "add the flag to antenna_drake/cli/run_flags.py:FLAGS"


@pytest.mark.parametrize("flags,sets", [
    (["--duration", "0.25"], ["duration_s=0.25"]),
    (["--maneuver", "hold"], ["maneuver=hold"]),
    (["--wind-speed-m-s", "12.5", "--seed", "7"], ["wind.mean_speed_m_s=12.5", "wind.seed=7"]),
    (["--sensor-seed", "3", "--no-sensor-noise"], ["sensors.seed=3", "sensors.noise=false"]),
    (["--model-scale", "1.2"], ["model_scale=1.2"]),
    (["--max-saturation-time-s", "0.2", "--no-fk-check"],
     ["health.max_saturation_time_s=0.2", "health.check_forward_kinematics=false"]),
    (["--fast"], ["mode=fast"]),
    (["--controller", "pd_legs"], ["controller=!WorkspaceControllerConfig {law: pd_legs}"]),
    (["--frequency-ghz", "12"], ["antenna.frequency_ghz=12.0"]),
])
def test_a_flag_gives_the_run_of_its_set_items(flags, sets):
    a, b = _resolved(*flags), _resolved(*[x for s in sets for x in ("--set", s)])
    assert run_to_yaml(a.run) == run_to_yaml(b.run)
    assert a.scenario == b.scenario and a.maneuver == b.maneuver


def test_a_flag_and_a_set_of_the_same_field_exit_2():
    with pytest.raises(UsageError, match="--duration and --set duration_s=1 both set duration_s"):
        overrides_from_args(_args("--duration", "0.5", "--set", "duration_s=1"))
    with pytest.raises(UsageError, match="--wind-speed-m-s and --set wind=.* both set wind.mean_speed_m_s"):
        overrides_from_args(_args("--wind-speed-m-s", "5", "--set", "wind={}"))


def test_precedence_scenario_then_run_file_then_flag(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text("base_scenario: paper_k1\ncontroller: !CascadeControllerConfig {pointing_bandwidth_fraction: "
                        "0.05}\n")
    run_file = tmp_path / "run.yaml"
    run_file.write_text(f"scenario: {scenario}\nduration_s: 0.5\n")
    r = _resolved("--config", str(run_file))
    assert r.controller == CascadeControllerConfig(pointing_bandwidth_fraction=0.05)  # the scenario's
    run_file.write_text(f"scenario: {scenario}\nduration_s: 0.5\ncontroller: !CascadeControllerConfig "
                        "{pointing_bandwidth_fraction: 0.02}\n")
    r = _resolved("--config", str(run_file))
    assert r.controller.pointing_bandwidth_fraction == 0.02 and r.run.duration_s == 0.5  # the run file's
    r = _resolved("--config", str(run_file), "--controller", "cascade", "--duration", "0.25")
    assert r.controller.pointing_bandwidth_fraction == 0.02 and r.run.duration_s == 0.25  # same name: kept
    r = _resolved("--config", str(run_file), "--controller", "pd_legs")
    assert r.controller == WorkspaceControllerConfig(law="pd_legs")  # another controller: its defaults
    r = _resolved("--config", str(run_file), "--set", "controller.integral_action=false")
    assert r.controller.pointing_bandwidth_fraction == 0.02 and r.controller.integral_action is False


def test_choose_controller_is_the_one_rule():
    c1, c2 = CascadeControllerConfig(iff_tuning=0.5), WorkspaceControllerConfig(law="pd_legs")
    assert choose_controller(None, c1, c2) is c1
    assert choose_controller(None, None, c2) is c2
    assert choose_controller("pd_legs", None, c2) is c2
    assert choose_controller("cascade", None, c2) == CascadeControllerConfig()
    assert choose_controller() == CascadeControllerConfig()
    assert choose_controller(None, exact_state=True) == WorkspaceControllerConfig()


def test_the_resolved_run_is_frozen_and_complete():
    r = resolve_run("requirement_paper_calibrated")
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.scenario = None  # type: ignore[misc]
    assert r.controller is r.run.controller and r.controller is not None
    assert r.model_scenario is not None  # the requirement run's controller model is not the plant
    assert r.model_scenario.payload.mass_kg != r.scenario.payload.mass_kg
    assert r.maneuver.name == r.run.maneuver


def test_the_run_is_validated_once_per_simulate(tmp_path, monkeypatch, capsys):
    calls = []
    real = SimulationConfig.validate

    def counting(self):
        calls.append(type(self).__name__)
        return real(self)

    monkeypatch.setattr(SimulationConfig, "validate", counting)
    assert main(["simulate", "--config", "requirement_paper_calibrated", "--duration", "0.01", "--out",
                 str(tmp_path / "o"), "--no-progress"]) == 0
    assert calls == ["RunConfig"]


def test_resolve_run_refuses_base_scenario_overrides_and_bad_fields_naming_them():
    from antenna_drake.config.validation import ConfigError

    with pytest.raises(ConfigError, match="base_scenario cannot be overridden"):
        resolve_run(scenario_overrides=["base_scenario=paper_k2"])
    with pytest.raises(ConfigError, match="duration_s"):
        resolve_run(run_overrides=["duration_s=-1"])
    assert resolve_run(run=RunConfig(duration_s=0.1)).run.duration_s == 0.1
