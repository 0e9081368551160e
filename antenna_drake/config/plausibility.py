"""Physical plausibility: what a field-by-field range check cannot see.

:func:`antenna_drake.config.scenario.validate_scenario` checks each field
against its range. A value inside every range can still describe no
mechanism that can be analysed or simulated: a body of 1e-300 kg (Drake then
re-expresses its inertia with a failed ``mass > 0`` check and modal analysis
prints frequencies of 0 Hz), a leg of 1e-300 N/m, a bushing softer than the
leg it closes (no static equilibrium: a traceback from the solver), an
actuator whose Coulomb friction exceeds its force limit (it can never move),
a 1e9 kg m^2 body of 1 mg (a radius of gyration of 30 km), a model file that
is a FIFO (Drake's parser then waits forever), a scenario name that breaks
the XML comment of the generated model. The run checks refuse a run that
logs no sample after its start or more samples than fit in memory.

Every check raises :class:`antenna_drake.config.validation.ConfigError` (the
scenario's checks :class:`~antenna_drake.config.validation.ScenarioError`)
naming the field and its allowed range, so the command line exits with
status 2 before any work.

Examples
--------
>>> from antenna_drake.config.scenario import load_scenario
>>> check_scenario(load_scenario("paper_k1"))  # the shipped scenarios are plausible
>>> import dataclasses
>>> s = load_scenario("paper_k1")
>>> s = dataclasses.replace(s, platform=dataclasses.replace(s.platform, mass_kg=1e-300))
>>> try:
...     check_scenario(s)
... except ValueError as e:
...     print(e)
platform.mass_kg = 1e-300 kg is outside the allowed range [1e-06, 1e+06] kg (lighter than any real body)
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from antenna_drake.config import validation as v
from antenna_drake.config.yaml_io import check_regular_file
from antenna_drake.outputs.files import read_input_bytes

#: Lightest body of a real mechanism, kg (1 mg).
MIN_BODY_MASS_KG = 1.0e-6
#: Smallest principal moment of inertia of a real body, kg m^2 (a 1 mg, 1 mm body is about 1e-13).
MIN_PRINCIPAL_MOMENT_KG_M2 = 1.0e-13
#: Largest radius of gyration sqrt(I / m) of a body, m (the scenario's largest length).
MAX_GYRATION_RADIUS_M = 100.0
#: Softest leg or bushing, N/m.
MIN_STIFFNESS_N_PER_M = 1.0
#: Longest scenario name, characters.
MAX_NAME_LENGTH = 200
#: Largest model file (model.sdf_url) read, bytes.
MAX_MODEL_FILE_BYTES = 50_000_000
MODEL_SUFFIXES = (".sdf", ".urdf", ".xml")
#: Most log samples a closed-loop run keeps in memory (3600 s at the default 1 ms).
MAX_LOG_SAMPLES = 4_000_000


def _error():
    return v.ScenarioError


def check_name(value, field: str, error: type[v.ConfigError] = v.ConfigError) -> str:
    """A printable one-line name of 1 to :data:`MAX_NAME_LENGTH` characters without ``--``."""
    if not isinstance(value, str) or not value.strip():
        raise error(f"{field} = {value!r} must be a non-empty name (1 to {MAX_NAME_LENGTH} printable characters)")
    if len(value) > MAX_NAME_LENGTH:
        raise error(f"{field} is {len(value)} characters long; allowed: 1 to {MAX_NAME_LENGTH} printable characters")
    if not value.isprintable():
        raise error(f"{field} = {value!r} holds a control character (newline, tab ...); allowed: 1 to "
                    f"{MAX_NAME_LENGTH} printable characters")
    if "--" in value:
        raise error(f"{field} = {value!r} holds '--', which cannot appear in the XML comment of the generated "
                    f"model; allowed: printable characters without '--'")
    return value


def _check_body(mass, inertia, field: str, E, allow_massless: bool = False) -> None:
    m = float(mass)
    if allow_massless and m == 0.0:
        return
    if m < MIN_BODY_MASS_KG:
        raise E(f"{field}.mass_kg = {m:g} kg is outside the allowed range [{MIN_BODY_MASS_KG:g}, 1e+06] kg "
                f"(lighter than any real body)")
    values = np.asarray(inertia, float)
    if not np.any(values):
        return  # a point mass (payload), refused elsewhere where it is not allowed
    scale = float(np.max(np.abs(values)))
    eig = np.linalg.eigvalsh(v.inertia_matrix(values / scale)) * scale
    if eig[0] < MIN_PRINCIPAL_MOMENT_KG_M2:
        raise E(f"{field}.inertia_kg_m2 = {values.tolist()} kg m^2: smallest principal moment {eig[0]:.3g} kg m^2 "
                f"is below {MIN_PRINCIPAL_MOMENT_KG_M2:g} kg m^2 (smaller than any real body's)")
    r = math.sqrt(eig[-1] / m)
    if r > MAX_GYRATION_RADIUS_M:
        raise E(f"{field}.inertia_kg_m2 = {values.tolist()} kg m^2 with {field}.mass_kg = {m:g} kg: radius of "
                f"gyration sqrt(I / m) = {r:.3g} m is outside the allowed range [0, {MAX_GYRATION_RADIUS_M:g}] m "
                f"(mass and inertia do not belong to one body)")


def check_model_file(url: str, E) -> None:
    """A model file path (not ``package://``) must be a regular, bounded SDFormat/URDF file."""
    if not url or url.startswith("package://"):
        return
    field = f"model.sdf_url = '{url}'"
    path = url[len("file://"):] if url.startswith("file://") else url
    if not path.lower().endswith(MODEL_SUFFIXES):
        raise E(f"{field}: not a model file; allowed: a package:// URL or a path ending in "
                f"{', '.join(MODEL_SUFFIXES)}")
    check_regular_file(path, "model file", MAX_MODEL_FILE_BYTES, E, kind="an SDFormat file", source=field)
    _check_referenced_files(Path(path), field, E, set())


#: Deepest chain of model files including one another that is followed.
MAX_INCLUDE_DEPTH = 16


def _check_referenced_files(path: Path, field: str, E, seen: set, depth: int = 0) -> None:
    """Every local file a model file names (``<include><uri>``, ``<uri>`` of meshes, URDF ``filename``) must be a
    regular, bounded file too: Drake's parser would wait forever on a FIFO among them. Included model files are
    checked the same way, to :data:`MAX_INCLUDE_DEPTH` levels."""
    import xml.etree.ElementTree as ET

    key = os.path.realpath(path)
    if key in seen:
        return
    seen.add(key)
    try:
        root = ET.fromstring(read_input_bytes(path, f"{field}: {path}", MAX_MODEL_FILE_BYTES))
    except ET.ParseError as e:
        raise E(f"{field}: {path} cannot be parsed as an XML model file ({e})") from None
    except ValueError as e:
        raise E(str(e)) from None
    refs = [el.text.strip() for el in root.iter() if el.tag == "uri" and el.text and el.text.strip()]
    refs += [el.get("filename", "").strip() for el in root.iter() if el.get("filename")]
    for ref in refs:
        if "://" in ref and not ref.startswith("file://"):
            continue  # package:// and model:// are resolved by Drake's package map, not read from here
        target = Path(ref[len("file://"):] if ref.startswith("file://") else ref)
        if not target.is_absolute():
            target = path.parent / target
        if target.is_dir():  # an SDFormat <include> may name a model folder; its model.sdf is what is read
            target = target / "model.sdf"
        check_regular_file(target, "model file", MAX_MODEL_FILE_BYTES, E, kind="a regular file",
                           source=f"{field}: {path} refers to {ref}")
        if target.suffix.lower() in MODEL_SUFFIXES and depth < MAX_INCLUDE_DEPTH:
            _check_referenced_files(target, field, E, seen, depth + 1)


def check_scenario(s) -> None:
    """Refuse a scenario that passes every range check but describes no real mechanism (module docstring)."""
    E = _error()
    check_name(s.name, "name", E)
    if not isinstance(s.description, str) or len(s.description) > 10_000:
        raise E("description must be text of at most 10000 characters")
    for field, body in (("lower_link", s.lower_link), ("upper_link", s.upper_link), ("platform", s.platform)):
        _check_body(body.mass_kg, body.inertia_kg_m2, field, E)
    _check_body(s.payload.mass_kg, s.payload.inertia_kg_m2, "payload", E, allow_massless=True)
    k_leg = float(s.legs.stiffness_n_per_m)
    if k_leg < MIN_STIFFNESS_N_PER_M:
        raise E(f"legs.stiffness_n_per_m = {k_leg:g} N/m is outside the allowed range [{MIN_STIFFNESS_N_PER_M:g}, "
                f"1e+15] N/m")
    k_b = float(s.bushing.force_stiffness_n_per_m)
    if k_b < k_leg and k_leg > 1e10:  # legs stiffer than any bushing the shipped scenarios use: name the legs
        raise E(f"legs.stiffness_n_per_m = {k_leg:g} N/m is stiffer than the bushing that closes each leg "
                f"(bushing.force_stiffness_n_per_m = {k_b:g} N/m): with that bushing legs.stiffness_n_per_m is "
                f"allowed in [{MIN_STIFFNESS_N_PER_M:g}, {k_b:g}] N/m; for stiffer legs raise "
                f"bushing.force_stiffness_n_per_m too (a stiff spherical joint, at most 1e+15 N/m)")
    if k_b < k_leg:
        raise E(f"bushing.force_stiffness_n_per_m = {k_b:g} N/m is softer than the legs it closes "
                f"(legs.stiffness_n_per_m = {k_leg:g} N/m); a bushing stands for a stiff spherical joint: allowed "
                f"range [{k_leg:g}, 1e+15] N/m")
    f_c, f_max = float(s.actuator.coulomb_friction_n), float(s.legs.force_limit_n)
    if f_c >= f_max:
        raise E(f"actuator.coulomb_friction_n = {f_c:g} N is not below the force limit legs.force_limit_n = "
                f"{f_max:g} N (the actuator could never move); allowed range [0, {f_max:g}) N")
    check_model_file(s.model.sdf_url, E)


def check_run(run, move_duration_s: float) -> None:
    """Refuse a run (:class:`antenna_drake.config.run.RunConfig`) that logs nothing or too much.

    ``move_duration_s`` is the maneuver's duration, the run's when
    ``run.duration_s`` is None.
    """
    duration = float(move_duration_s if run.duration_s is None else run.duration_s)
    period = float(run.log_period_s)
    field = "duration_s" if run.duration_s is not None else "the maneuver's move_duration_s"
    if duration < period:
        raise v.ConfigError(f"{field} = {duration:g} s is shorter than one log period (log_period_s = {period:g} s); "
                            f"allowed range [{period:g}, 3600] s")
    samples = duration / period
    if samples > MAX_LOG_SAMPLES:
        raise v.ConfigError(
            f"log_period_s = {period:g} s over {field} = {duration:g} s gives {samples:.3g} log samples, more than "
            f"the {MAX_LOG_SAMPLES:.0e} kept in memory; allowed: log_period_s >= {duration / MAX_LOG_SAMPLES:.3g} s")
