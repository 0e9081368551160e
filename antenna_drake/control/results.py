"""Writing a closed-loop run to files (apart from the simulation): npz, csv, metadata, summary, figures.

Every file is written atomically into a folder that already exists (normally
the staging folder of :func:`antenna_drake.outputs.folders.staged_output_dir`). A result
that stopped early (``result.failure``) is marked in every file:
``"complete": false`` and ``"failure"`` (condition, time_s, value, limit,
message) in ``summary.json`` and ``metadata.json``; a first line
``# INCOMPLETE: <message>`` in ``closed_loop.csv`` (before the column names);
``complete = False`` in ``closed_loop.npz``; a file ``INCOMPLETE.txt``; a red
note on the figures (drawn by the caller: :func:`antenna_drake.plots.control.closed_loop_figures`).
"""

from __future__ import annotations

import dataclasses
import io
import warnings
from pathlib import Path

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.control.sensor_table import is_built_in, sensors
from antenna_drake.outputs.files import atomic_write_bytes, atomic_write_text
from antenna_drake.outputs.formats import atomic_write_json
from antenna_drake.outputs.metadata import run_metadata

N = kin.NUM_LEGS
_LABELS = {
    "desired_pose": ["x_d_m", "y_d_m", "z_d_m", "roll_d_rad", "pitch_d_rad", "yaw_d_rad"],
    "platform_pose": ["x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"],
    "position_error_m": ["ex_m", "ey_m", "ez_m"],
    "rpy_error_rad": ["e_roll_rad", "e_pitch_rad", "e_yaw_rad"],
    "leg_lengths_m": [f"leg{i + 1}_length_m" for i in range(N)],
    "actuator_forces_n": [f"leg{i + 1}_force_n" for i in range(N)],
    "commanded_forces_n": [f"leg{i + 1}_command_n" for i in range(N)],
    # the built-in sensors' columns (antenna_drake.control.sensor_table), in the table's order
    **{s.log: list(s.columns) for s in sensors() if s.columns and is_built_in(s)},
    "estimated_pose": ["x_est_m", "y_est_m", "z_est_m", "roll_est_rad", "pitch_est_rad", "yaw_est_rad"],
    "actuator_speed_m_s": [f"leg{i + 1}_nut_speed_m_s" for i in range(N)],
    "spring_deflection_m": [f"leg{i + 1}_spring_m" for i in range(N)],
    "wind_wrench": ["wind_fx_n", "wind_fy_n", "wind_fz_n", "wind_nx_n_m", "wind_ny_n_m", "wind_nz_n_m"],
    # last, so that the columns before keep their places
    "boresight_error_rad": ["boresight_error_rad"],
    "polarization_error_rad": ["polarization_error_rad"],
}


def csv_columns(logs: dict) -> tuple[list[str], np.ndarray]:
    """Column names (units in the names) and the (T, columns) table of a run's logs (sensors outside the
    package last, so that the columns of the built-in ones keep their places)."""
    names, cols = ["time_s"], [logs["time_s"][:, None]]
    plugins = {s.log: list(s.columns) for s in sensors() if s.columns and not is_built_in(s)}
    for key, lab in {**_LABELS, **plugins}.items():
        if key in logs:
            names += lab
            cols.append(np.reshape(logs[key], (logs["time_s"].shape[0], -1)))
        if key == "actuator_forces_n":
            names += [f"bushing{i + 1}_deflection_m" for i in range(N)] + ["saturated"]
            cols += [np.linalg.norm(logs["bushing_deflection_m"], axis=-1), logs["saturated"][:, None]]
    return names, np.hstack(cols)


def _plain(obj):
    """A JSON-ready dict of a configuration (dataclasses and Drake structs such as SimulatorConfig)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if hasattr(obj, "__fields__") and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in obj.__fields__}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def _savez_fast(buf, arrays: dict) -> None:
    """``np.savez_compressed`` at zlib level 1: the same ``np.load`` file, 2x faster, 2 % larger (a 2 s run)."""
    import zipfile

    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        for name, value in arrays.items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(value), allow_pickle=False)


def _png(fig) -> bytes:
    import matplotlib.pyplot as plt

    b = io.BytesIO()
    fig.savefig(b, format="png", dpi=110)
    plt.close(fig)
    return b.getvalue()


def write_results(result, out_dir, scenario, extra_metadata: dict | None = None, plots: bool = True,
                  run_yaml: str | None = None, figures: dict | None = None) -> dict:
    """Write ``closed_loop.npz``, ``closed_loop.csv``, ``metadata.json``, ``summary.json`` (and the figures).

    ``run_yaml``: the fully resolved run configuration (``metadata.json`` key
    ``run_config_yaml``; ``simulate --config`` of it reruns the run).
    ``figures``: {file stem: matplotlib figure} drawn by the caller (e.g.
    :func:`antenna_drake.plots.control.closed_loop_figures`), written as
    ``STEM.png`` when ``plots`` is true; this module draws nothing. Returns
    {file kind: path}.
    """

    out = Path(out_dir)
    buf = io.BytesIO()
    _savez_fast(buf, {**result.logs, "complete": np.bool_(result.complete)})
    files = {"npz": atomic_write_bytes(out / "closed_loop.npz", buf.getvalue())}
    names, table = csv_columns(result.logs)
    sbuf = io.StringIO()
    failure = result.failure
    if failure is not None:
        sbuf.write(f"# INCOMPLETE: {failure.message}\n")
    np.savetxt(sbuf, table, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    files["csv"] = atomic_write_text(out / "closed_loop.csv", sbuf.getvalue())
    cfg = result.config
    seed = {"wind": None if cfg.wind is None else cfg.wind.seed, "sensors": cfg.sensors.seed}
    simulation = _plain(cfg)
    integrator = result.setup.get("integrator") or {}
    if simulation.get("simulator_config") is None and "simulator_config" in integrator:
        simulation["simulator_config"] = integrator["simulator_config"]  # as chosen by the step rule
    meta = run_metadata(scenario, seed=seed["wind"] if cfg.wind is not None else seed["sensors"], extra={
        "seeds": seed,
        "simulation": simulation,
        "maneuver": dataclasses.asdict(result.maneuver),
        "leg_model": result.setup.get("leg_model"),
        "controller": result.setup.get("controller"),
        "setup": result.setup,
        "integrator_statistics": result.integrator_statistics,
        "health_limits": result.health_limits,
        "complete": result.complete,
        "failure": None if failure is None else failure.as_dict(),
        "summary": result.summary,
        "run_config_yaml": run_yaml,
        "tracking_error_definition": "true platform pose from the plant state (never the sensors); position: "
                                     "p_d - p (world); rotation: E(rpy_d)^-1 log(R_d R^T), deg per roll/pitch/yaw",
        "pointing_error_definition": "boresight: angle between the commanded and the actual dish axis (the "
                                     "scenario's antenna.boresight_axis in the platform frame); polarization: the "
                                     "rotation about that axis; final: mean over the last antenna.final_window_s",
        **(extra_metadata or {}),
    })
    files["metadata"] = atomic_write_json(out / "metadata.json", meta)
    files["summary"] = atomic_write_json(out / "summary.json", result.summary)
    if failure is not None:
        files["incomplete"] = atomic_write_text(
            out / "INCOMPLETE.txt", f"This run is INCOMPLETE: it stopped at t = {failure.time_s:.6g} s "
                                    f"(condition {failure.condition}).\n{failure.message}\n")
    if plots and figures is None:
        warnings.warn("antenna_drake.control.results.write_results draws no figures any more; pass figures="
                      "antenna_drake.plots.control.closed_loop_figures(result) (or plots=False)", DeprecationWarning,
                      stacklevel=2)
    for name, fig in (figures or {}).items() if plots else ():
        files[name] = atomic_write_bytes(out / f"{name}.png", _png(fig))
    return {k: str(v) for k, v in files.items()}


def write_animation_html(meshcat, path) -> str:
    """Write the recorded Meshcat animation as one self-contained HTML file (atomic)."""
    return str(atomic_write_text(path, meshcat.StaticHtml()))
