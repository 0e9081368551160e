"""Workspace maps: one sweep column arranged on a roll/pitch grid (figures: :mod:`antenna_drake.plots.workspace_maps`).

Reads the CSV written by :func:`antenna_drake.sweep.run_sweep` (or its
columns from :func:`antenna_drake.sweep.load_sweep_csv`) and arranges one
result column on the grid of two swept parameters, by default the first
natural frequency (``freq_1_hz``) and the largest actuator force
(``dynamic_force_max_abs_n`` or ``static_force_max_abs_n``) over
``roll_deg`` x ``pitch_deg``. Samples whose status is not ``ok`` (outside
the workspace, invalid, failed) are blank (NaN) in the map.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from antenna_drake.parameters import PARAMETERS
from antenna_drake.sweep.store import load_sweep_csv

#: Colour-bar labels of the usual columns.
LABELS = {
    "freq_1_hz": "first natural frequency (Hz)",
    "static_force_max_abs_n": "max |static actuator force| (N)",
    "dynamic_force_max_abs_n": "max |actuator force| in a swing (N)",
    "jacobian_condition": "Jacobian condition number (1)",
}


def _columns(data) -> dict:
    return load_sweep_csv(data) if isinstance(data, (str, Path)) else data


def grid_values(data, value: str, x: str = "roll_deg", y: str = "pitch_deg",
                where: dict | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One column of a sweep on the (x, y) grid.

    Parameters
    ----------
    data : sweep CSV path or its columns (dict of arrays).
    value : column to map, e.g. ``"freq_1_hz"``.
    x, y : the two swept parameters spanning the grid.
    where : values of the other swept parameters selecting one slice, e.g.
        ``{"payload_mass_kg": 0.0}``; required when the sweep varies more.

    Returns
    -------
    xs : (nx,) sorted grid values of ``x``.
    ys : (ny,) sorted grid values of ``y``.
    Z : (ny, nx) the column's values, NaN where the sample is not ``ok``.
    """
    d = _columns(data)
    for name, what in ((value, "value"), (x, "x"), (y, "y")):
        if name not in d:
            raise ValueError(f"{what} = '{name}' is not a column of the sweep; columns: {', '.join(d)}")
    mask = np.ones(d["status"].shape, bool)
    where = dict(where or {})
    for k, v in where.items():
        if k not in d:
            raise ValueError(f"where: '{k}' is not a column of the sweep")
        mask &= d[k] == float(v)
    if not np.any(mask):
        raise ValueError(f"where = {where}: no sample of the sweep matches")
    skip = {"sample_index", "status", "reason", x, y, *where}
    params = [c for c in d if c not in skip and c in _swept_parameters()]
    varying = [c for c in params if np.unique(d[c][mask]).size > 1]
    if varying:
        raise ValueError(f"the sweep also varies {', '.join(varying)}; choose a slice with where={{...}} "
                         f"(values: {', '.join(f'{c}: {np.unique(d[c][mask])[:5].tolist()}' for c in varying)})")
    xs, xi = np.unique(d[x][mask], return_inverse=True)
    ys, yi = np.unique(d[y][mask], return_inverse=True)
    Z = np.full((ys.size, xs.size), np.nan)
    count = np.zeros_like(Z, dtype=int)
    np.add.at(count, (yi, xi), 1)
    if np.any(count > 1):
        raise ValueError(f"({x}, {y}) does not identify the samples uniquely (duplicated grid points)")
    vals = np.where(d["status"][mask] == "ok", d[value][mask], np.nan)
    Z[yi, xi] = vals
    return xs, ys, Z


def _swept_parameters():
    return PARAMETERS


def force_column(data) -> str:
    """The largest-force column present: dynamic if the sweep has it, else static."""
    d = _columns(data)
    for c in ("dynamic_force_max_abs_n", "static_force_max_abs_n"):
        if c in d:
            return c
    raise ValueError("the sweep has no actuator-force column (run it with the static_forces or dynamic_forces metric)")
