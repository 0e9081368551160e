"""``antenna-drake track``: follow a satellite pass from orbital elements, closed loop with wind.

The element set (a TLE file, or a shipped sample by name: ``iss``, ``goes16``) is propagated with SGP4 to
the site; the passes in ``[--start, --start + --duration-s]`` (or the next pass after ``--start``) are
mapped to platform attitudes on the (possibly tilted) base, the trackable part of each is flown by the
closed loop, and the pointing is judged at the beam (see docs/track.md).

Exit status: 0 with results in ``--out`` (also when no pass enters the workspace: the JSON says so);
2 for bad input (a malformed or expired TLE, a site or date out of range), before any work.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from antenna_drake.cli.common import (
    CommandResult,
    UsageError,
    add_json_argument,
    add_scenario_argument,
    finite_float,
    load_scenario_arg,
)
from antenna_drake.cli.pointing_args import add_frequency_argument
from antenna_drake.config.antenna import pointing_requirement
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.wind import WindConfig
from antenna_drake.orbits.passes import NEXT_PASS_SEARCH_S, find_passes, next_pass
from antenna_drake.orbits.tle import TleError, check_epoch_age, load_tle_file
from antenna_drake.orbits.topocentric import Site, parse_utc
from antenna_drake.orbits.tracking import TrackSetup, fly, pass_track, path_of
from antenna_drake.outputs.folders import check_output_dir, staged_output_dir
from antenna_drake.outputs.metadata import run_metadata
from antenna_drake.progress import SimulatedTimeProgress, progress_enabled

NAME = "track"
HELP = ("follow a satellite from a TLE over a site: passes, the part inside the workspace flown closed loop "
        "with wind, pointing at the beam and the azimuth rate an az-el pedestal would need; write --out")

#: Longest window of --duration-s, s.
MAX_WINDOW_S = 7 * 86400.0


def add_arguments(parser):
    parser.add_argument("--tle", required=True, metavar="FILE",
                        help="TLE file (2- or 3-line sets; the first is used) or a shipped sample: iss, goes16")
    parser.add_argument("--site", required=True, metavar="LAT,LON,HEIGHT_M",
                        help="site latitude [-90, 90] deg, longitude [-180, 360] deg (east), height [-500, 10000] m")
    parser.add_argument("--start", required=True, metavar="ISO8601Z", help="start of the window, UTC (e.g. 2023-09-05T20:40:00Z)")
    parser.add_argument("--duration-s", type=finite_float("--duration-s", 0.0, MAX_WINDOW_S, lo_open=True),
                        default=None, metavar="S",
                        help=f"window length, s, (0, {MAX_WINDOW_S:g}] (default: the next pass after --start)")
    parser.add_argument("--base-tilt-deg", type=finite_float("--base-tilt-deg", 0.0, 90.0, hi_open=True), default=0.0,
                        metavar="D", help="tilt of the base from the local vertical, deg, [0, 90) (default 0)")
    parser.add_argument("--base-tilt-azimuth-deg", type=finite_float("--base-tilt-azimuth-deg", -360.0, 360.0),
                        default=0.0, metavar="A", help="azimuth the base is tilted towards, deg from north through east")
    add_frequency_argument(parser)
    parser.add_argument("--wind-speed-m-s", type=finite_float("--wind-speed-m-s", 0.0, 60.0), default=10.0,
                        metavar="V", help="mean wind speed, m/s, [0, 60] (default 10, with seeded gusts)")
    parser.add_argument("--model", choices=["full", "linear"], default="full",
                        help="full: the Drake closed loop; linear: the sampled loop linearized along the path (fast)")
    parser.add_argument("--max-flown-s", type=finite_float("--max-flown-s", 0.0, 86400.0, lo_open=True), default=None,
                        metavar="T", help="fly at most T s of each pass's tracked part (default: all of it)")
    add_scenario_argument(parser)
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (must be empty unless --force)")
    parser.add_argument("--force", action="store_true", help="replace a folder antenna-drake wrote")
    add_json_argument(parser)


def parse_site(text: str):
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise UsageError(f"--site '{text}' must be LAT,LON,HEIGHT_M (three numbers, e.g. 35.0,139.0,200)")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise UsageError(f"--site '{text}' must be LAT,LON,HEIGHT_M (three numbers, e.g. 35.0,139.0,200)") from None
    try:
        return Site(*vals)
    except ValueError as e:
        raise UsageError(f"--site: {e}") from None


def _inputs(args):
    """Everything checked before any work: (tle, site, t0, epoch age, scenario, window)."""

    site = parse_site(args.site)
    try:
        t0 = parse_utc(args.start, "--start")
    except ValueError as e:
        raise UsageError(str(e)) from None
    try:
        tle = load_tle_file(args.tle)[0]
    except TleError as e:
        raise UsageError(f"--tle: {e}") from None
    age = check_epoch_age(tle, t0)
    if age.status == "expired":
        raise UsageError(f"--tle: the element set of {tle.name} (epoch {tle.epoch_utc:%Y-%m-%dT%H:%M:%SZ}) is "
                         f"{age.age_days:.1f} days from --start, beyond the limit of {age.limit_days:g} days for a "
                         f"{tle.regime.replace('_', '-')} orbit; use a newer element set")
    for item in (args.overrides or []) if args.frequency_ghz is not None else []:
        key = ".".join(part.strip() for part in item.split("=", 1)[0].strip().split("."))
        if key in ("antenna", "antenna.frequency_ghz"):
            raise UsageError(f"--frequency-ghz and --set {item} both set antenna.frequency_ghz; give one of them")
    scenario = load_scenario_arg(args)
    if not np.allclose(scenario.antenna.axis_P, [0.0, 0.0, 1.0]):
        raise UsageError(f"antenna.boresight_axis = {list(scenario.antenna.axis_P)}: track points the platform z axis "
                         "at the satellite; use the default boresight axis [0, 0, 1]")
    try:
        requirement = pointing_requirement(scenario.antenna, args.frequency_ghz)
    except ValueError as e:
        raise UsageError(str(e)) from None
    return tle, site, t0, age, scenario, requirement


def run(args) -> CommandResult:
    check_output_dir(args.out, args.force)
    tle, site, t0, age, scenario, requirement = _inputs(args)
    warnings = []
    if age.status == "old":
        warnings.append(f"the element set of {tle.name} is {age.age_days:.1f} days from --start (more than "
                        f"{age.warn_days:g} days): SGP4's position error grows with the age")
    for w in warnings:
        print(f"antenna-drake track: warning: {w}", file=sys.stderr, flush=True)

    if args.duration_s is not None:
        passes = find_passes(tle, site, t0, args.duration_s)
    else:
        p = next_pass(tle, site, t0)
        if p is not None and p.aos_clipped and p.los_clipped:
            raise UsageError(f"{tle.name} stays above the horizon for the whole {NEXT_PASS_SEARCH_S / 86400:g}-day "
                             "search after --start: give --duration-s")
        passes = [] if p is None else [p]

    setup = TrackSetup(args.base_tilt_deg, args.base_tilt_azimuth_deg, model=args.model, max_flown_s=args.max_flown_s)
    geometry = scenario.geometry()
    tracks = [pass_track(tle, site, p, geometry, setup) for p in passes]
    config = SimulationConfig(wind=WindConfig(mean_speed_m_s=args.wind_speed_m_s))
    for k, tr in enumerate(tracks):
        if tr.interval is not None:
            path = path_of(tr, setup, f"{tle.name} pass {k + 1}")
            config.duration_s = path.move_duration_s
            bar = SimulatedTimeProgress(path.move_duration_s, f"track: pass {k + 1}", enabled=progress_enabled(args))
            tr.flown = fly(scenario, path, config, args.model, progress=bar.update_time if bar.enabled else None)
            if bar.enabled:
                bar.close()
    data = _summary(args, tle, site, t0, age, tracks, warnings, requirement)
    out = Path(args.out).absolute()
    data["output_dir"] = str(out)
    with staged_output_dir(Path(args.out), args.force, command="track") as stage:
        _write(stage.path, data, tracks, out, scenario)
    return CommandResult(data, _text(data), 0)


def _summary(args, tle, site, t0, age, tracks, warnings, requirement) -> dict:
    bw, req = requirement["beamwidth_deg"], requirement["pointing_requirement_deg"]
    basis = (f"{requirement['beamwidth_fraction']:g} of the half-power beamwidth ({requirement['beamwidth_formula']}, "
             f"D = {requirement['dish_diameter_m']:g} m)" if bw is not None else "the paper's 0.05 deg (no frequency given)")
    flown = [tr.flown for tr in tracks if tr.flown is not None]
    peak = max((float(np.max(np.abs(tr.attitude.pedestal_azimuth_rate_deg_s))) for tr in tracks), default=None)
    err = max((f["max_boresight_error_deg"] for f in flown), default=None)
    data = {
        "satellite": tle.name, "catalog_number": tle.catalog_number,
        "tle_epoch_utc": tle.epoch_utc.strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z",
        "tle_epoch_age_days": age.age_days, "tle_epoch_status": age.status, "warnings": warnings,
        "site": {"latitude_deg": site.latitude_deg, "longitude_deg": site.longitude_deg, "height_m": site.height_m},
        "start_utc": args.start, "duration_s": args.duration_s,
        "base_tilt_deg": args.base_tilt_deg, "base_tilt_azimuth_deg": args.base_tilt_azimuth_deg,
        "model": args.model, "wind_speed_m_s": args.wind_speed_m_s,
        "passes": [tr.record() for tr in tracks],
        "any_pass_trackable": bool(flown),
        "frequency_ghz": requirement["frequency_ghz"], "dish_diameter_m": requirement["dish_diameter_m"],
        "beamwidth_deg": bw, "pointing_requirement_deg": req, "requirement_source": requirement["requirement_source"],
        "pointing_requirement_basis": basis,
        "max_boresight_error_deg": err,
        "max_leg_speed_m_s": max((f["max_leg_speed_m_s"] for f in flown), default=None),
        "max_actuator_force_n": max((f["max_actuator_force_n"] for f in flown), default=None),
        "meets_requirement": None if err is None else bool(err <= req),
        "azel_peak_azimuth_rate_deg_s": peak,
    }
    if not tracks:
        data["note"] = "no pass above the horizon in the window"
    elif not flown:
        data["note"] = "no pass enters the workspace (roll/pitch within +-20 deg and the stroke): nothing to fly"
    return data


def _write(folder: Path, data: dict, tracks, out: Path, scenario) -> None:
    files = {"summary": "track.json"}
    first = next((tr for tr in tracks if tr.flown is not None), None)
    if first is not None:  # the first flown pass as a run folder: antenna-drake size --run-dir reads it
        np.savez(folder / "closed_loop.npz", **first.flown["logs"], complete=np.bool_(True))
        meta = run_metadata(scenario, extra={"command": "track", "model": data["model"],
                                             "flown_pass": tracks.index(first) + 1})
        (folder / "metadata.json").write_text(json.dumps(_jsonable(meta), indent=2) + "\n")
        (folder / "summary.json").write_text(json.dumps({"complete": True, "command": "track"}) + "\n")
        files.update({"npz": "closed_loop.npz", "metadata": "metadata.json"})
    for k, tr in enumerate(tracks, 1):
        a = tr.attitude
        cols = np.column_stack([tr.t_s, a.pedestal_azimuth_deg, a.pedestal_elevation_deg,
                                a.pedestal_azimuth_rate_deg_s, a.pedestal_elevation_rate_deg_s,
                                np.degrees(a.poses[:, 3:]), a.trackable.astype(float),
                                _row_max(tr.hexapod_leg_speed_m_s)])
        name = f"pass_{k}.csv"
        np.savetxt(folder / name, cols, delimiter=",", fmt="%.9g", comments="",
                   header="time_s,azimuth_deg,elevation_deg,azimuth_rate_deg_s,elevation_rate_deg_s,roll_deg,"
                          "pitch_deg,yaw_deg,trackable,hexapod_max_leg_speed_m_s")
        files[f"pass_{k}"] = name
        if tr.flown is not None:
            f = tr.flown
            name = f"flown_{k}.npz"
            np.savez(folder / name, time_s=f["time_s"], boresight_error_deg=f["boresight_error_deg"],
                     actuator_forces_n=f["actuator_forces_n"], actuator_speed_m_s=f["actuator_speed_m_s"])
            files[f"flown_{k}"] = name
    data["files"] = {k: str(out / v) for k, v in files.items()}
    (folder / "track.json").write_text(json.dumps(_jsonable(data), indent=2) + "\n")


def _row_max(a):
    """Largest |value| of each row; NaN where the row is all NaN (outside the tracked part)."""
    a = np.abs(np.asarray(a, float))
    return np.where(np.all(np.isnan(a), axis=1), np.nan, np.max(np.where(np.isnan(a), -np.inf, a), axis=1))


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def _text(d: dict) -> str:
    lines = [f"{d['satellite']} from {d['site']['latitude_deg']:g}, {d['site']['longitude_deg']:g} "
             f"({d['tle_epoch_age_days']:.1f} days from the element set's epoch), base tilt {d['base_tilt_deg']:g} deg"]
    for i, p in enumerate(d["passes"], 1):
        lines.append(f"pass {i}: AOS {p['aos_utc']}  TCA {p['tca_utc']}  LOS {p['los_utc']}  max elevation "
                     f"{p['max_elevation_deg']:.2f} deg, pedestal azimuth rate {p['pedestal_peak_azimuth_rate_deg_s']:.3g} deg/s")
        if p["enters_workspace"]:
            lines.append(f"        tracked {p['tracked_start_utc']} to {p['tracked_end_utc']} "
                         f"({100 * p['trackable_fraction']:.1f} % of the pass)")
        else:
            lines.append("        never enters the workspace")
    if d.get("note"):
        lines.append(d["note"])
    if d["max_boresight_error_deg"] is not None:
        ok = "meets" if d["meets_requirement"] else "MISSES"
        lines.append(f"max boresight error {d['max_boresight_error_deg']:.4g} deg ({d['model']} model): {ok} the "
                     f"requirement {d['pointing_requirement_deg']:.4g} deg ({d['pointing_requirement_basis']})")
        lines.append(f"max leg speed {d['max_leg_speed_m_s']:.4g} m/s, max actuator force "
                     f"{d['max_actuator_force_n']:.6g} N")
    lines.append(f"wrote {d['output_dir']}")
    return "\n".join(lines)


__all__ = ["NAME", "HELP", "add_arguments", "run", "parse_site"]
