"""Rigid loads on the platform: adding one to a scenario's payload, or replacing the payload's mass.

Two meanings, two functions (never switched silently):

* :func:`add_load` puts a rigid load *on top of* the scenario's payload: the
  masses add, the centre of mass is the mass-weighted mean, and the inertia
  about the new centre of mass follows from the parallel-axis theorem
  ``I = sum_k [I_k + m_k (|d_k|^2 1 - d_k d_k^T)]``, ``d_k`` the offset of
  body k's centre of mass from the combined one.
* :func:`replace_payload_mass` sets the payload's mass: a scenario that
  carries a payload keeps its shape (centre of mass; inertia scaled by the
  mass ratio); a payload-free scenario gets the *default block*
  (:data:`DEFAULT_BLOCK_SIZE_M`, centre of mass :func:`default_com_height_m`
  above C), said in the returned :class:`LoadChange`.

The default block is an assumption of antenna-drake (the paper gives only a
mass for its load case): a uniform block of 1.5 m x 1.5 m x 1.0 m standing on
the platform with its base at the height of C, so its centre of mass is half
its height (0.5 m) above C. The shipped ``paper_10t`` scenario is this block
at 10 t.

Examples
--------
>>> from antenna_drake.config.scenario import load_scenario
>>> s = add_load(load_scenario("paper_calibrated"), block_load(10000.0, com_height_m=0.0))
>>> round(s.payload.mass_kg, 1), round(s.payload.com_m[2], 4)
(12248.7, 0.0193)
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from antenna_drake.config.scenario import PayloadParams, Scenario, ScenarioError
from antenna_drake.config.validation import inertia_matrix

#: Size of the default block load (x, y, z edge lengths), m (assumed; module docstring).
DEFAULT_BLOCK_SIZE_M = (1.5, 1.5, 1.0)


def default_com_height_m(size_m=DEFAULT_BLOCK_SIZE_M) -> float:
    """Centre-of-mass height above C of a block standing on the platform at C's height: half its height, m."""
    return 0.5 * float(size_m[2])


@dataclasses.dataclass(frozen=True)
class RigidLoad:
    """A rigid body fixed to the platform.

    mass_kg : mass, kg (> 0).
    com_m : centre of mass in the platform frame P (origin C), m.
    inertia_kg_m2 : about its own centre of mass, [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], kg m^2.
    description : how the geometry was chosen (printed in outputs).
    """

    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kg_m2: tuple[float, ...]
    description: str = ""

    def to_dict(self) -> dict:
        return {"mass_kg": self.mass_kg, "com_m": list(self.com_m), "inertia_kg_m2": list(self.inertia_kg_m2),
                "geometry": self.description}


def block_load(mass_kg: float, size_m=DEFAULT_BLOCK_SIZE_M, com_height_m: float | None = None,
               com_xy_m=(0.0, 0.0)) -> RigidLoad:
    """A uniform block of ``size_m`` (m), centre of mass ``com_height_m`` above C (default half its height).

    Raises ScenarioError for a mass outside (0, 1e6] kg, a non-positive size or a non-finite position.
    """
    m = float(mass_kg)
    if not (math.isfinite(m) and 0.0 < m <= 1e6):
        raise ScenarioError(f"load mass_kg = {mass_kg} is outside the allowed range (0, 1e+06] kg")
    a, b, c = (float(x) for x in size_m)
    if not all(math.isfinite(x) and x > 0 for x in (a, b, c)):
        raise ScenarioError(f"load size_m = {list(size_m)} must be three lengths > 0 m")
    h = default_com_height_m(size_m) if com_height_m is None else float(com_height_m)
    x, y = (float(v) for v in com_xy_m)
    if not all(math.isfinite(v) and abs(v) <= 100.0 for v in (x, y, h)):
        raise ScenarioError(f"load centre of mass [{x}, {y}, {h}] m must be finite, within +-100 m")
    inertia = (m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0, 0.0, 0.0, 0.0)
    how = (f"uniform block {a:g} x {b:g} x {c:g} m, centre of mass [{x:g}, {y:g}, {h:g}] m from C in the "
           f"platform frame" + (" (default: half its height above C, assumed)" if com_height_m is None else ""))
    return RigidLoad(m, (x, y, h), inertia, how)


def _tensor(values) -> np.ndarray:
    return inertia_matrix(values)


def add_load(scenario: Scenario, load: RigidLoad) -> Scenario:
    """``scenario`` with ``load`` added to its payload (mass-weighted centre of mass, parallel-axis inertia)."""
    pl = scenario.payload
    m0, m1 = float(pl.mass_kg), float(load.mass_kg)
    c0, c1 = np.asarray(pl.com_m, float), np.asarray(load.com_m, float)
    m = m0 + m1
    c = (m0 * c0 + m1 * c1) / m

    def shifted(I, mass, d):
        return I + mass * (float(d @ d) * np.eye(3) - np.outer(d, d))

    I = shifted(_tensor(pl.inertia_kg_m2), m0, c0 - c) + shifted(_tensor(load.inertia_kg_m2), m1, c1 - c)
    new = PayloadParams(m, [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]], c.tolist())
    return dataclasses.replace(scenario, payload=new)


@dataclasses.dataclass(frozen=True)
class LoadChange:
    """What :func:`replace_payload_mass` did: ``semantics`` and the resulting payload, said in outputs."""

    semantics: str
    payload_mass_kg: float
    description: str

    def to_dict(self) -> dict:
        return {"load_semantics": self.semantics, "payload_mass_kg": self.payload_mass_kg,
                "load_geometry": self.description}


def replace_payload_mass(scenario: Scenario, mass_kg: float) -> tuple[Scenario, LoadChange]:
    """``scenario`` with its payload mass set to ``mass_kg`` (module docstring), and what was done."""
    m = float(mass_kg)
    if not (math.isfinite(m) and m >= 0.0):
        raise ValueError(f"load_kg = {mass_kg} must be >= 0 kg (allowed range [0, inf) kg)")
    pl = scenario.payload
    if m == pl.mass_kg:
        return scenario, LoadChange("replace", m, "the scenario's payload, unchanged")
    if m == 0.0:
        return (dataclasses.replace(scenario, payload=PayloadParams(0.0, [0.0] * 6, [0.0, 0.0, 0.0])),
                LoadChange("replace", 0.0, "payload removed"))
    if pl.mass_kg > 0.0:
        r = m / pl.mass_kg
        new = PayloadParams(m, [r * v for v in pl.inertia_kg_m2], list(pl.com_m))
        return (dataclasses.replace(scenario, payload=new),
                LoadChange("replace", m, f"the scenario's payload shape (centre of mass {list(pl.com_m)} m, inertia "
                                         f"scaled by {r:.6g})"))
    block = block_load(m)
    new = PayloadParams(m, list(block.inertia_kg_m2), list(block.com_m))
    return (dataclasses.replace(scenario, payload=new),
            LoadChange("replace", m, "the scenario has no payload: the default block, " + block.description))


def with_load(scenario: Scenario, load_kg: float) -> Scenario:
    """The scenario with its payload mass set to ``load_kg`` (:func:`replace_payload_mass` without the report)."""
    return replace_payload_mass(scenario, load_kg)[0]
