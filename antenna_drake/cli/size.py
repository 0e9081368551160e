"""``antenna-drake size``: the actuators against their limits along a maneuver, a run file or a run's logs.

Sources (:mod:`antenna_drake.sizing`):

* ``--maneuver NAME`` (default ``paper``) or ``--config RUN`` (its scenario, overrides and maneuver): the
  closed-form model along the commanded motion (fast); with ``--closed-loop`` the same run is also simulated
  (the ``simulate`` closed loop: controller, sensors, the run's wind) and its logs sized.
* ``--run-dir DIR``: a finished run's folder (as ``simulate`` writes it): its logs (``closed_loop.npz`` or
  ``closed_loop.csv``) with the scenario recorded in ``metadata.json``, and the closed form along its logged
  commanded motion.

Load: ``--added-load-kg M`` adds a block to the scenario's payload, ``--load-kg M`` replaces its mass
(both: exit 2); every output says which (``load_semantics``) and which reading of the paper's "10 t" it is.
``--out DIR`` writes ``sizing.json``, ``sizing_legs.csv`` and one figure per source with the limits drawn.
A leg beyond a limit is a result (``ok: false``, exit 0), not an error.
"""

from __future__ import annotations

import json
from pathlib import Path

from antenna_drake import sizing
from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    whole_number,
)
from antenna_drake.cli.outputs import csv_text
from antenna_drake.config.maneuver import MANEUVERS
from antenna_drake.config.run import shipped_run_names
from antenna_drake.control.health import SimulationHealthError
from antenna_drake.control.resolved import resolve_run
from antenna_drake.control.simulate import simulate_run
from antenna_drake.outputs.files import atomic_write_text
from antenna_drake.outputs.folders import staged_output_dir
from antenna_drake.outputs.formats import atomic_write_json
from antenna_drake.plots.common import save_png
from antenna_drake.plots.sizing import plot_sizing
from antenna_drake.sizing import size_logs, sizing_table, ten_tonne_reading

NAME = "size"
HELP = ("actuators against their limits: per leg peak and RMS force, tension, speed, stroke, power, motor torque "
        "and speed, margins (limit over used) along a maneuver (closed form) and a closed-loop run")


def add_arguments(parser):
    add_scenario_argument(parser)
    parser.add_argument("--maneuver", default=None, choices=list(MANEUVERS),
                        help="maneuver sized (default: the run file's, else paper)")
    parser.add_argument("--config", default=None, metavar="RUN.yaml",
                        help="a run file or a shipped run's name (" + ", ".join(shipped_run_names()) + "): its "
                             "scenario and maneuver (and with --closed-loop its whole closed loop)")
    parser.add_argument("--run-dir", default=None, metavar="DIR",
                        help="size a finished closed-loop run: a folder with closed_loop.npz (or closed_loop.csv) and "
                             "metadata.json, as simulate writes (its logs and recorded scenario); refuses "
                             "--scenario/--set/--config/--maneuver and the load options")
    parser.add_argument("--closed-loop", action="store_true",
                        help="also simulate the run (as simulate --config RUN would, no files) and size its logs")
    parser.add_argument("--added-load-kg", type=finite_float("--added-load-kg", 0.0, 1e6, lo_open=True), default=None,
                        metavar="M", help="ADD a rigid block of M kg, (0, 1e6], to the scenario's payload (uniform "
                                          "1.5 x 1.5 x 1.0 m, centre of mass 0.5 m above C, assumed)")
    parser.add_argument("--load-kg", type=finite_float("--load-kg", 0.0, 1e6), default=None, metavar="M",
                        help="REPLACE the scenario's payload mass by M kg, [0, 1e6] (its shape kept; a scenario "
                             "without payload gets the default block)")
    parser.add_argument("--samples", type=whole_number("--samples", 2, 1_000_000), default=None, metavar="N",
                        help="closed-form samples over the maneuver, [2, 1000000] (default 2001)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="write sizing.json, sizing_legs.csv and the figures to DIR (new or empty unless --force)")
    parser.add_argument("--force", action="store_true", help="replace a --out folder antenna-drake wrote")
    add_json_argument(parser)


def _check_args(args) -> None:
    if args.added_load_kg is not None and args.load_kg is not None:
        raise UsageError("--added-load-kg adds to the scenario's payload, --load-kg replaces it: give one of them")
    if args.run_dir is not None:
        given = [f for f, v in (("--scenario", args.scenario), ("--set", args.overrides or None),
                                ("--config", args.config), ("--maneuver", args.maneuver),
                                ("--added-load-kg", args.added_load_kg), ("--load-kg", args.load_kg),
                                ("--closed-loop", args.closed_loop or None), ("--samples", args.samples))
                 if v is not None]
        if given:
            raise UsageError(f"--run-dir sizes a finished run with its own scenario, load and motion (sampled as "
                             f"logged); {given[0]} cannot change it (give one of them)")
        d = Path(args.run_dir)
        if not d.is_dir():
            raise UsageError(f"--run-dir {d}: not a folder (give a folder simulate wrote)")
        if not ((d / "closed_loop.npz").is_file() or (d / "closed_loop.csv").is_file()):
            raise UsageError(f"--run-dir {d}: no closed_loop.npz or closed_loop.csv (not a simulate output folder)")
        if not (d / "metadata.json").is_file():
            raise UsageError(f"--run-dir {d}: no metadata.json (the run's scenario and limits are recorded there)")
        if args.out is not None:
            out, run_dir = Path(args.out).resolve(), d.resolve()
            if out == run_dir or out in run_dir.parents:  # replacing --out would delete the run being sized
                raise UsageError(f"--out {args.out} holds --run-dir {d}: writing it would replace the run's own logs; "
                                 f"choose another --out")


def _resolve_run(args):
    """(RunConfig, scenario, maneuver) of --config / --scenario / --maneuver / --set, resolved once
    (:func:`antenna_drake.control.resolved.resolve_run`; every --set item is a scenario field here)."""
    items = [] if args.scenario is None else [f"scenario={json.dumps(args.scenario)}"]
    if args.maneuver is not None:
        items += [f"maneuver={json.dumps(args.maneuver)}", "custom_maneuver=null"]
    r = resolve_run(args.config, items, list(args.overrides or []))
    return r.run, r.scenario, r.maneuver


def _closed_loop(run, scenario, maneuver, load):
    try:
        result = simulate_run(run, scenario, maneuver)
        note = ""
    except SimulationHealthError as e:
        result, note = e.result, f"; the run is INCOMPLETE ({e.failure.message}): the logged part only"
    r = size_logs(scenario, result.logs, what=f"closed loop of maneuver {maneuver.name}", load=load)
    r.note += note
    return r


def run(args) -> CommandResult:
    _check_args(args)
    if args.out is not None:
        from antenna_drake.outputs.folders import check_output_dir

        check_output_dir(args.out, args.force)  # before any work (again under its lock when writing)
    results = []
    if args.run_dir is not None:
        loop = sizing.load_run_folder(args.run_dir)
        load = loop.load
        logs = sizing.read_run_logs(args.run_dir)
        if "desired_pose" in logs:
            t, X, V, Vdot = sizing.desired_motion_of_logs(logs)
            results.append(sizing.size_motion(sizing.run_folder_scenario(args.run_dir), t, X, V, Vdot,
                                              what=f"commanded motion of run {args.run_dir}", load=load))
        results.append(loop)
    else:
        run_cfg, scenario, maneuver = _resolve_run(args)
        try:
            scenario, load = sizing.apply_load(scenario, args.added_load_kg, args.load_kg)
        except ValueError as e:
            raise UsageError(str(e)) from None
        from antenna_drake.control.trajectory import check_maneuver_in_workspace

        check_maneuver_in_workspace(scenario.geometry(), maneuver)
        results.append(sizing.size_maneuver(scenario, maneuver, samples=args.samples or 2001, load=load))
        if run_cfg.wind is not None:  # the closed form carries no wind load: say so where the run has one
            results[-1].note += (f"; the run's {run_cfg.wind.mean_speed_m_s:g} m/s wind is NOT in it (the closed loop "
                                 f"of --closed-loop carries it)")
        if args.closed_loop:
            results.append(_closed_loop(run_cfg, scenario, maneuver, load))
    data = _data(results, load)
    text = sizing.format_sizing(results, load)
    if args.out is not None:
        files = _write(args, results, data)
        data["files"] = files
        text += "\nwrote " + ", ".join(sorted(files.values()))
    return CommandResult(data, text)


def _data(results, load) -> dict:
    by = {r.source: r.to_dict() for r in results}
    return {**load.to_dict(), "ten_tonne_reading": ten_tonne_reading(load),
            "closed_form": by.get("closed_form"), "closed_loop": by.get("closed_loop"),
            "ok": all(d["ok"] for d in by.values()),
            "samples_beyond_limits": {k: d["samples_beyond_limits"] for k, d in by.items()}}


def _write(args, results, data) -> dict:
    cols, rows = sizing_table(results)
    with staged_output_dir(args.out, args.force, command="size") as stage:
        names = {"json": atomic_write_json(stage.path / "sizing.json", data),
                 "csv": atomic_write_text(stage.path / "sizing_legs.csv", csv_text(cols, rows))}
        for r in results:
            names[f"figure_{r.source}"] = save_png(plot_sizing(r), stage.path / f"sizing_{r.source}.png")
    return {k: str(Path(stage.target) / Path(v).name) for k, v in names.items()}


__all__ = ["HELP", "NAME", "add_arguments", "run"]
