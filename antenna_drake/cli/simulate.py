"""``antenna-drake simulate``: a headless closed-loop run (paper Sec. 5, Figs. 11-12).

The run is a :class:`antenna_drake.config.run.RunConfig`: from ``--config
RUN.yaml`` (a whole run: scenario, maneuver, controller, wind, sensors,
simulator config, health limits), then the flags, which override the file
(only flags actually given), then ``--set KEY=VALUE`` (a run field such as
``controller.integral_action=false`` or ``wind.mean_speed_m_s=15``, or else a
scenario field such as ``legs.stiffness_n_per_m=3e7``).

Output folder and exit status
-----------------------------
Everything is written into a hidden staging folder beside ``--out`` and put
in place only at the end, so an existing ``--out`` is never half-overwritten;
a non-empty ``--out`` is refused without ``--force`` (then replaced as a whole).

* 0: the run reached its duration; results in ``--out``.
* 2: usage error (bad option, refused folder, infeasible maneuver); nothing written.
* 3: a health check stopped the run (see ``antenna_drake.control.health``):
  the reason (condition, time, limit) is printed on stderr and the partial
  results, marked incomplete, are written to ``--out`` if it is new or empty,
  else to ``<out>.incomplete`` (or ``.incomplete.2``, ...), leaving the
  previous results in ``--out`` untouched.
* 130 / 143: interrupted by SIGINT / SIGTERM during the simulation: the
  partial results are written like a health failure (condition
  ``interrupted``). A signal before or after the simulation aborts at once
  and writes nothing; ``--out`` keeps its previous contents in every case.

``--out`` is checked before any work (:func:`antenna_drake.outputs.folders.check_output_dir`):
``--force`` replaces only a folder antenna-drake wrote, and a second run on
the same ``--out`` while one is running exits 2 naming its PID.
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path

from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    nonempty_text,
    with_empty_platform_note,
)
from antenna_drake.cli.pointing_args import POINTING_KEYS, add_frequency_argument, pointing_lines
from antenna_drake.cli.run_flags import resolve_from_args
from antenna_drake.config.controllers import controller_names
from antenna_drake.config.maneuver import MANEUVERS
from antenna_drake.config.model_error import FIELDS as MODEL_ERROR_FIELDS
from antenna_drake.config.run import run_to_yaml, shipped_run_names
from antenna_drake.config.scenario import LEG_MODELS
from antenna_drake.control.health import SimulationHealthError, SimulationInterrupted, StopRequest, stop_on_signals
from antenna_drake.control.results import write_animation_html, write_results
from antenna_drake.control.simulate import simulate_run
from antenna_drake.outputs.folders import check_output_dir, dir_has_content, free_sibling, staged_output_dir
from antenna_drake.plots.control import closed_loop_figures
from antenna_drake.progress import SimulatedTimeProgress, add_progress_arguments, progress_enabled

#: Exit status of a run stopped by a health check (2 is a usage error, 128 + N a signal N).
EXIT_HEALTH_FAILURE = 3

NAME = "simulate"
HELP = ("run a closed loop (series-elastic legs, sensors, the cascade controller by default) on a pointing "
        "maneuver; write logs (.npz, .csv), metadata.json (and with --plots the plots) to --out")


def add_arguments(parser):
    add_scenario_argument(parser)

    parser.add_argument("--config", default=None, metavar="RUN.yaml", type=nonempty_text("--config", "a run file"),
                        help="a run file (scenario, maneuver, controller, wind, sensors, simulator_config, health) "
                             f"or a shipped run's name ({', '.join(shipped_run_names())}); flags override it")
    parser.add_argument("--maneuver", default=None, choices=list(MANEUVERS),
                        help="pointing maneuver (default: paper, the assumed 2 s roll/pitch/yaw slew)")
    parser.add_argument("--duration", type=finite_float("--duration", 0.0, 3600.0, lo_open=True), default=None,
                        metavar="T", help="simulated time in s, (0, 3600] (default: the maneuver's duration)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (must be empty unless --force)")
    parser.add_argument("--force", action="store_true", help="write into a non-empty --out folder")
    parser.add_argument("--controller", default=None, choices=controller_names(), metavar="NAME",
                        help="controller (default cascade): " + ", ".join(controller_names()))
    parser.add_argument("--law", choices=["inverse_dynamics", "pd_legs"], default=None,
                        help="the same as --controller inverse_dynamics|pd_legs (kept for scripts)")
    parser.add_argument("--leg-model", choices=list(LEG_MODELS), default=None,
                        help="series_elastic (default: actuator in series with the leg spring) or ideal_force "
                             "(the idealised force source on a rigid leg)")
    parser.add_argument("--exact-state", action="store_true",
                        help="ideal_force legs only: the idealised controller reading the exact plant state "
                             "(an idealisation, for comparison)")
    parser.add_argument("--wind", action="store_true", help="apply the wind load (default 10 m/s plus seeded gusts)")
    parser.add_argument("--wind-speed-m-s", type=finite_float("--wind-speed-m-s", 0.0, 60.0), default=None,
                        metavar="V", help="mean wind speed, m/s, [0, 60] (implies --wind)")
    parser.add_argument("--wind-direction-deg", type=finite_float("--wind-direction-deg", -360.0, 360.0),
                        default=None, metavar="D",
                        help="direction the wind blows towards, from world x about z, deg, [-360, 360] (implies --wind)")
    parser.add_argument("--turbulence-intensity", type=finite_float("--turbulence-intensity", 0.0, 1.0), default=None,
                        metavar="I", help="gust standard deviation / mean speed, [0, 1] (implies --wind)")
    parser.add_argument("--seed", type=_seed("--seed"), default=None, help="seed of the wind gusts (default 0)")
    parser.add_argument("--sensor-seed", type=_seed("--sensor-seed"), default=None,
                        help="seed of the sensor noise (default 0)")
    parser.add_argument("--no-sensor-noise", action="store_true",
                        help="sensors without random noise (quantisation and latency stay)")
    parser.add_argument("--model-scale", type=finite_float("--model-scale", 0.1, 10.0), default=None,
                        help="scale of the controller's platform/payload mass and inertia (model error), [0.1, 10]")
    parser.add_argument("--model-error", action="append", default=None, metavar="KEY=VALUE", dest="model_error",
                        help="a term of the controller's model error (repeatable), e.g. leg_stiffness=-0.1, "
                             "joint_position_m=5e-5, payload_mass=0.2, leg_temperature_difference_k=5; keys: "
                             + ", ".join(MODEL_ERROR_FIELDS) + " (docs/model_error_and_friction.md)")
    parser.add_argument("--bushing-stiffness", type=finite_float("--bushing-stiffness", 1e6, 1e13), default=None,
                        metavar="N_PER_M", help="bushing stiffness of the simulated plant, N/m, [1e6, 1e13] "
                                                "(default: chosen from the model by the closure-separation rule)")
    parser.add_argument("--max-saturation-time-s", type=finite_float("--max-saturation-time-s", 0.0, 3600.0),
                        default=None, metavar="T",
                        help="stop when a leg force command stays beyond the force limit longer than T s, "
                             "[0, 3600] (default 0.1)")
    parser.add_argument("--max-bushing-deflection-m", type=finite_float("--max-bushing-deflection-m", 1e-12, 1.0),
                        default=None, metavar="D",
                        help="stop when a bushing (loop closure) deflects more than D m, [1e-12, 1] (default: "
                             "2 x force limit / bushing stiffness)")
    parser.add_argument("--fk-tolerance-m", type=finite_float("--fk-tolerance-m", 1e-15, 1.0), default=None,
                        metavar="D",
                        help="stop when forward kinematics from the leg lengths misses the platform position by "
                             "more than D m (and the attitude by more than D rad), [1e-15, 1] (default 1e-4)")
    parser.add_argument("--no-fk-check", action="store_true", help="skip the forward-kinematics health check")
    parser.add_argument("--fast", action="store_true",
                        help="fast mode: the explicit step closer to its stability bound, health checks every "
                             "20 ms without the forward-kinematics check (see benchmarks/README.md for what it "
                             "gains and costs)")
    parser.add_argument("--plots", dest="plots", action="store_true", default=None,
                        help="also write the PNG plots tracking_error.png, actuator_forces.png (matplotlib, slower; "
                             "default: no, or the run file's 'plots')")
    parser.add_argument("--no-plots", dest="plots", action="store_false", help="no PNG plots (the default)")
    add_frequency_argument(parser)
    add_progress_arguments(parser, progress_help="show the simulated time, the speed against real time and the "
                                                  "time left on stderr even when it is not a terminal (a line every "
                                                  "0.1 s of simulated time; default: a bar on a terminal, unless "
                                                  "--json)")
    parser.add_argument("--model", choices=["full", "linear"], default="full",
                        help="full: the Drake simulation (default); linear: the sampled loop linearized along the "
                             "maneuver, far faster, with the nonlinear terms it leaves out listed in its output")
    parser.add_argument("--meshcat", action="store_true",
                        help="add a Meshcat visualizer and write animation.html to --out (off by default)")
    add_json_argument(parser)


def _seed(option: str):
    def parse(text: str) -> int:
        import argparse

        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be a whole number in [0, 2^63); got '{text}'") from None
        if not 0 <= v < 2**63:
            raise argparse.ArgumentTypeError(f"{option} = {v} is outside the allowed range [0, 2^63)")
        return v

    return parse


def resolve_run(args):
    """(RunConfig, scenario) of the command line, resolved once (kept for scripts; :func:`run` uses the
    :class:`~antenna_drake.control.resolved.ResolvedRun` of :func:`antenna_drake.cli.run_flags.resolve_from_args`)."""
    r = resolve_from_args(args)
    return r.run, r.scenario


def run(args) -> CommandResult:
    check_output_dir(args.out, args.force)  # before loading anything (again under its lock below)

    resolved = resolve_from_args(args)
    cfg, scenario, maneuver = resolved.run, resolved.scenario, resolved.maneuver
    if getattr(args, "model", "full") == "linear":
        from antenna_drake.cli.simulate_linear import run_linear

        return run_linear(args, cfg, scenario, maneuver)
    options = {k: v for k, v in vars(args).items() if not k.startswith("_")}
    bar = SimulatedTimeProgress(None, enabled=progress_enabled(args))
    progress = bar.update_time if bar.enabled else None

    failure = None
    stop = StopRequest()
    out = Path(args.out)
    had_content = dir_has_content(out)
    stage = None
    try:
        with stop_on_signals(stop), staged_output_dir(out, args.force, command="simulate") as stage:
            meshcat = None
            if args.meshcat:
                from pydrake.geometry import StartMeshcat

                meshcat = StartMeshcat()
            try:
                result = simulate_run(resolved, meshcat=meshcat, stop=stop, progress=progress)
                bar.update_time(float(result.summary.get("simulated_time_s", bar.done)))
            except (SimulationHealthError, SimulationInterrupted) as e:
                result, failure = e.result, e.failure
            finally:
                bar.close()
            if failure is not None and had_content:
                stage.target = free_sibling(out, ".incomplete")  # never replace results by an incomplete run
            names = write_results(result, stage.path, scenario, plots=cfg.plots, run_yaml=run_to_yaml(cfg),
                                  figures=closed_loop_figures(result) if cfg.plots else None,
                                  extra_metadata={"model_scale": cfg.model_scale,
                                                  "model_error": cfg.model_error.as_dict(), "command": "simulate",
                                                  "options": options})
            if meshcat is not None:
                names["animation"] = write_animation_html(meshcat, stage.path / "animation.html")
    except KeyboardInterrupt as e:
        signum = stop.signum or _signal_named_in(e)
        name = signal.Signals(signum).name
        if stage is not None and stage.committed:
            what = f"the results were written to {stage.target} before it"
        else:
            what = f"nothing written, {out} unchanged"
        print(f"antenna-drake simulate: error: interrupted: {name} received outside the simulation; {what}",
              file=sys.stderr, flush=True)
        raise SystemExit(128 + signum) from None
    dest = Path(stage.target)
    files = {k: str(dest / Path(v).name) for k, v in names.items()}
    return with_empty_platform_note(_report(result, failure, cfg, scenario, maneuver, dest, files, stop), NAME,
                                    scenario)


def _signal_named_in(e: KeyboardInterrupt) -> int:
    """The signal a KeyboardInterrupt stands for: the main() handler names it ("SIGTERM"), Ctrl-C otherwise."""
    text = str(e)
    return signal.SIGTERM if text.startswith("SIGTERM") else signal.SIGINT


def _report(result, failure, cfg, scenario, maneuver, dest, files, stop) -> CommandResult:
    s = result.summary
    setup = result.setup
    keys = ("max_tracking_error_deg", "final_tracking_error_deg", "max_position_error_m", "final_position_error_m",
            "max_actuator_force_n", "max_commanded_force_n", "saturated", "wall_time_s", "real_time_factor",
            "max_tracking_error_rpy_deg", "final_tracking_error_rpy_deg", "simulated_time_s",
            "max_actuator_speed_m_s", "max_spring_deflection_m", "max_estimation_error_deg",
            "bushing_stiffness_n_per_m", "saturated_fraction", "limit_cycle", *POINTING_KEYS)
    data = {k: s[k] for k in keys if k in s}
    wind = cfg.wind
    data.update({"scenario": scenario.name, "maneuver": maneuver.name, "leg_model": setup["leg_model"],
                 "controller": setup["controller"], "law": setup["controller"], "wind": wind is not None,
                 "wind_speed_m_s": None if wind is None else wind.mean_speed_m_s, "model_scale": cfg.model_scale,
                 "model_error": cfg.model_error.as_dict(),
                 "sensor_noise": cfg.sensors.noise, "derived_gains": setup.get("derived_gains", {}),
                 "mode": s.get("mode"), "integrator": setup.get("integrator"),
                 "complete": failure is None, "failure": None if failure is None else failure.as_dict(),
                 "output_dir": str(dest), "files": files})
    lines = [
        f"scenario {scenario.name}, maneuver {maneuver.name} ({maneuver.description}), controller "
        f"{setup['controller']}, legs {setup['leg_model']}"
        + ("" if wind is None else f", wind {wind.mean_speed_m_s:g} m/s"),
        *pointing_lines(s),
        "max tracking error    roll/pitch/yaw " + " / ".join(f"{v:.3g}" for v in s["max_tracking_error_rpy_deg"])
        + " deg (largest component " + f"{s['max_tracking_error_deg']:.3g} deg)",
        f"final tracking error {s['final_tracking_error_deg']:.3g} deg (largest component, last sample)",
        f"max position error   {1e3 * s['max_position_error_m']:.4g} mm",
        f"max actuator force   {s['max_actuator_force_n']:.6g} N" + ("  (SATURATED)" if s["saturated"] else ""),
        f"wall time            {s['wall_time_s']:.3g} s for {s['simulated_time_s']:.3g} s simulated "
        f"(real-time factor {s['real_time_factor']:.3g})",
        f"wrote                {', '.join(sorted(files.values()))}",
    ]
    if not cfg.plots:
        lines.append("plots                not written (pass --plots for tracking_error.png and actuator_forces.png)")
    exit_code = 0
    if failure is not None:
        lines.insert(0, f"INCOMPLETE: {failure.message}")
        exit_code = 128 + (stop.signum or signal.SIGINT) if failure.condition == "interrupted" else EXIT_HEALTH_FAILURE
        print(f"antenna-drake simulate: error: {failure.message}; partial results (marked incomplete) in {dest}",
              file=sys.stderr, flush=True)
    return CommandResult(data, "\n".join(lines), exit_code)


__all__ = ["EXIT_HEALTH_FAILURE", "NAME", "HELP", "add_arguments", "run", "resolve_run", "UsageError"]
