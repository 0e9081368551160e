"""Actuator sizing: what each leg's force, speed, stroke and power reach along a motion, against its limits.

Two sources, the same table (:class:`SizingResult`, :func:`SizingResult.legs`):

* **closed form** (:func:`size_motion`, :func:`size_maneuver`): the rigid-body leg forces of
  :class:`~antenna_drake.closed_form.ClosedFormModel` along the commanded motion (no controller, no
  compliance, no wind unless a wrench is given); leg speeds ``ldot = J V`` and accelerations
  ``lddot = s . a_B + l |sdot|^2`` from the kinematics.
* **closed loop** (:func:`size_logs`, :func:`load_run_folder`): the logs a ``simulate`` run
  wrote (``closed_loop.npz``, else ``closed_loop.csv``): the force the drive applied at each nut
  (``leg*_force_n``, friction included), the nut speed (series-elastic legs; the leg length rate otherwise)
  and the leg lengths.

Per leg: ``peak_force_n`` (max |F|), ``rms_force_n``, ``min_force_n`` / ``max_force_n`` (signed, positive
extends the leg) and ``tension`` (the leg pulls at some time: ``min_force_n < 0``; in a closed-loop log with the
leg springs' deflections, the spring force ``-k d - c d'`` below 0, since the logged nut force also carries the
rotor's reflected inertia and goes negative while the drive brakes), ``peak_speed_m_s``,
``stroke_min_m`` / ``stroke_max_m`` (leg length, joint centre to joint centre), ``peak_power_w`` and
``rms_power_w`` of the mechanical power ``P = F v`` delivered at the leg (negative while the leg brakes),
``motor_peak_torque_n_m`` and ``motor_peak_speed_rpm`` from the screw lead and gearing
(``omega = v 2 pi gear_ratio / lead``; torque ``(F + m_r lddot + c v + F_c sign v) lead / (2 pi gear_ratio)``
with the reflected rotor mass ``m_r`` and the screw friction of the scenario's ``actuator`` section in the
closed form; the logged nut force plus the Coulomb friction it includes in a closed-loop run). Margins are
*limit over used*: ``force_margin = limit / peak_force_n`` (with the drive's torque-speed envelope,
:mod:`antenna_drake.drive_envelope`, the smallest ``F_available(v) / |F|`` over the samples, the force
available in the direction of ``F`` at the sample's nut speed), ``speed_margin = speed_limit / peak_speed``, ``stroke_margin`` the
smaller of ``(length_max - l_0) / (stroke_max - l_0)`` and ``(l_0 - length_min) / (l_0 - stroke_min)``
about the initial length ``l_0``; ``ok`` when these three margins are at least 1. ``rms_force_margin`` is the
drive's rated (continuous) force over ``rms_force_n``, a thermal figure to judge over a representative duty
cycle (not part of ``ok``). ``within_limits`` marks every
sample (all legs inside their force, speed and stroke limits; in a closed-loop run also no drive saturated: the
applied force is clamped to the envelope, so a command beyond it shows only in the logged ``saturated``, and a
run with saturated samples is not ``ok``, ``saturated_samples`` counting them).

Loads (:func:`apply_load`): ``added_load_kg`` *adds* a rigid block to the scenario's payload,
``load_kg`` *replaces* its mass (:mod:`antenna_drake.loads`); every output names which
(:class:`LoadDefinition`), and :func:`ten_tonne_reading` says which reading of the paper's "10 t" a
sizing is.
"""

from __future__ import annotations

import dataclasses
import math
import os
import stat
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from antenna_drake import drive_envelope as de
from antenna_drake import kinematics as kin
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.maneuver import get_maneuver
from antenna_drake.config.scenario import Scenario, ScenarioError, scenario_from_yaml_string
from antenna_drake.config.validation import ConfigError
from antenna_drake.control.trajectory import evaluate_maneuver
from antenna_drake.loads import add_load, block_load, replace_payload_mass

#: Keys of one leg's row, in table order.
LEG_KEYS = ("leg", "peak_force_n", "rms_force_n", "min_force_n", "max_force_n", "tension", "peak_speed_m_s",
            "stroke_min_m", "stroke_max_m", "peak_power_w", "rms_power_w", "motor_peak_torque_n_m",
            "motor_peak_speed_rpm", "force_margin", "speed_margin", "stroke_margin", "ok", "rms_force_margin")
#: The paper's load case, kg ("10 t").
PAPER_LOAD_KG = 10000.0


@dataclasses.dataclass(frozen=True)
class LoadDefinition:
    """Which load a sizing carries: the scenario's payload as it is, a load added to it, or its mass replaced."""

    # "scenario", "added" or "replaced".
    semantics: str
    # Payload mass after the definition, kg.
    payload_mass_kg: float
    # The scenario's own payload mass, kg.
    scenario_payload_kg: float
    # The mass given (added_load_kg or load_kg), kg (None for "scenario").
    given_kg: float | None
    # How the load's geometry was chosen.
    description: str

    def to_dict(self) -> dict:
        return {"load_semantics": self.semantics, "payload_mass_kg": self.payload_mass_kg,
                "scenario_payload_kg": self.scenario_payload_kg,
                "added_load_kg": self.given_kg if self.semantics == "added" else None,
                "load_kg": self.given_kg if self.semantics == "replaced" else None,
                "load_description": self.description}


def apply_load(scenario: Scenario, added_load_kg: float | None = None,
               load_kg: float | None = None) -> tuple[Scenario, LoadDefinition]:
    """The scenario carrying the load asked for, and what that load is (module docstring).

    ``added_load_kg``: a uniform block (:func:`antenna_drake.loads.block_load`, centre of mass half its height
    above C) added to the payload; ``load_kg``: the payload's mass replaced
    (:func:`antenna_drake.loads.replace_payload_mass`). Both given: ValueError.
    """
    m0 = float(scenario.payload.mass_kg)
    if added_load_kg is not None and load_kg is not None:
        raise ValueError("--added-load-kg adds to the scenario's payload, --load-kg replaces it: give one of them")
    if added_load_kg is not None:
        block = block_load(added_load_kg)
        s = add_load(scenario, block)
        return s, LoadDefinition("added", float(s.payload.mass_kg), m0, float(added_load_kg),
                                 f"{added_load_kg:g} kg added to the scenario's {m0:g} kg payload: {block.description}")
    if load_kg is not None:
        s, change = replace_payload_mass(scenario, load_kg)
        return s, LoadDefinition("replaced", float(s.payload.mass_kg), m0, float(load_kg),
                                 f"payload mass replaced by {load_kg:g} kg: {change.description}")
    return scenario, LoadDefinition("scenario", m0, m0, None, f"the scenario's payload as it is ({m0:g} kg)")


def ten_tonne_reading(load: LoadDefinition) -> str:
    """Which reading of the paper's "10 t" load case a sizing uses (one sentence)."""
    if load.semantics == "added":
        return (f"10 t read as a load ADDED to the scenario's payload: {load.given_kg:g} kg on top of "
                f"{load.scenario_payload_kg:g} kg, {load.payload_mass_kg:g} kg carried"
                + ("" if load.given_kg == PAPER_LOAD_KG else " (not the paper's 10 t)"))
    if load.semantics == "replaced":
        return (f"10 t read as the whole payload: the payload mass REPLACED by {load.given_kg:g} kg"
                + ("" if load.given_kg == PAPER_LOAD_KG else " (not the paper's 10 t)"))
    if load.payload_mass_kg == PAPER_LOAD_KG:
        return ("10 t read as the whole payload, as the scenario defines it (its payload is 10000 kg; "
                "platform and links come on top)")
    return f"the scenario's own payload ({load.payload_mass_kg:g} kg), not the paper's 10 t case"


@dataclasses.dataclass(frozen=True)
class ActuatorLimits:
    """A leg's limits and transmission, from the scenario (``legs`` and ``actuator`` sections)."""

    # Largest |force| of the drive, N (its peak force at standstill: the drive envelope's, at most the leg's limit).
    force_limit_n: float
    # Largest nut speed of the drive, m/s.
    speed_limit_m_s: float
    # Shortest and longest leg, m.
    length_min_m: float
    length_max_m: float
    # Leg length at the initial position, m (6,).
    home_length_m: tuple
    # Motor angle per nut travel, rad/m (2 pi gear_ratio / screw_lead_m).
    transmission_rad_per_m: float
    # Rotor inertia reflected to the nut, kg.
    reflected_mass_kg: float
    # Screw friction at the nut: viscous (N s/m) and Coulomb (N).
    viscous_friction_n_s_per_m: float
    coulomb_friction_n: float
    # The drive's rated (continuous) force at the nut, N (its peak force when no rated torque is given).
    rated_force_n: float = math.inf
    # The drive's envelope (antenna_drake.drive_envelope): "force_limit" (constant) or "torque_speed".
    force_limit_source: str = "force_limit"
    # (F_min, F_max) in N at signed nut speeds (m/s), vectorised; None: -+force_limit_n at every speed.
    envelope: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = dataclasses.field(
        default=None, compare=False, repr=False)

    def force_range_at(self, speed_m_s) -> tuple[np.ndarray, np.ndarray]:
        """(F_min, F_max), N: the forces the drive can give at signed nut speeds ``speed_m_s`` (any shape)."""
        v = np.asarray(speed_m_s, float)
        if self.envelope is None:
            return np.full(v.shape, -self.force_limit_n), np.full(v.shape, self.force_limit_n)
        lo, hi = self.envelope(v)
        return np.broadcast_to(lo, v.shape), np.broadcast_to(hi, v.shape)

    def force_margin(self, force_n, speed_m_s) -> np.ndarray:
        """Per sample, the available force in the direction of ``force_n`` over its size (limit over used; inf
        where the force is 0), same shape."""
        F = np.asarray(force_n, float)
        lo, hi = self.force_range_at(speed_m_s)
        avail = np.where(F >= 0, hi, -lo)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(F != 0, avail / np.abs(F), np.inf)

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "envelope"}
        d["home_length_m"] = list(self.home_length_m)
        return d


def actuator_limits(scenario: Scenario) -> ActuatorLimits:
    """The leg limits of ``scenario``, with its drive's torque-speed envelope
    (:func:`antenna_drake.drive_envelope.drive_envelope`; ``actuator.drive_envelope``)."""
    g = scenario.geometry()
    a = scenario.actuator
    F_lim = float(scenario.legs.force_limit_n)
    kind = str(getattr(a, "drive_envelope", "force_limit"))
    envelope = None if kind == "force_limit" else (lambda v: de.drive_envelope(a, F_lim, v))
    return ActuatorLimits(float(de.peak_force_n(a, F_lim)), float(a.speed_limit_m_s),
                          float(scenario.legs.length_min_m), float(scenario.legs.length_max_m),
                          tuple(float(x) for x in kin.leg_lengths(g, g.home_pose)),
                          float(a.transmission_rad_per_m), float(a.reflected_mass_kg),
                          float(a.viscous_friction_n_s_per_m), float(a.coulomb_friction_n),
                          float(de.rated_force_n(a, F_lim)), kind, envelope)


@dataclasses.dataclass
class SizingResult:
    """Leg usage along one motion (module docstring). Arrays (N, 6) over the samples ``t_s`` (N,)."""

    # "closed_form" or "closed_loop".
    source: str
    # What was sized (maneuver name, run folder).
    what: str
    scenario_name: str
    load: LoadDefinition
    limits: ActuatorLimits
    t_s: np.ndarray
    force_n: np.ndarray
    speed_m_s: np.ndarray
    length_m: np.ndarray
    motor_torque_n_m: np.ndarray
    note: str = ""
    # The leg (spring) force where it differs from force_n, N (N, 6): a closed-loop log's nut force also carries
    # the rotor's reflected inertia, so the leg's tension is judged on this (None: on force_n).
    leg_force_n: np.ndarray | None = None
    # (N,) True where a closed-loop run's drive command was beyond its envelope (the logged ``saturated``): the
    # applied force is clamped there, so only this flag shows the drive short of force (None: not logged).
    saturated: np.ndarray | None = None

    @property
    def power_w(self) -> np.ndarray:
        """Mechanical power delivered at each leg, ``F v`` (W), (N, 6)."""
        return self.force_n * self.speed_m_s

    @property
    def motor_speed_rpm(self) -> np.ndarray:
        return self.speed_m_s * self.limits.transmission_rad_per_m * 60.0 / (2.0 * math.pi)

    def sample_within_limits(self) -> np.ndarray:
        """(N,) True where every leg is inside its force (at its speed), speed and stroke limits."""
        lim = self.limits
        lo, hi = lim.force_range_at(self.speed_m_s)
        f_ok = (self.force_n >= lo) & (self.force_n <= hi)
        v_ok = np.abs(self.speed_m_s) <= lim.speed_limit_m_s
        l_ok = (self.length_m >= lim.length_min_m) & (self.length_m <= lim.length_max_m)
        inside = np.all(f_ok & v_ok & l_ok, axis=1)
        return inside if self.saturated is None else inside & ~self.saturated

    def legs(self) -> list[dict]:
        """One row per leg (keys :data:`LEG_KEYS`)."""
        lim = self.limits
        F, v, L, P = self.force_n, self.speed_m_s, self.length_m, self.power_w
        absF, absv = np.abs(F), np.abs(v)
        f_margin = np.min(lim.force_margin(F, v), axis=0)
        rows = []
        for i in range(F.shape[1]):
            l0 = lim.home_length_m[i]
            ext, ret = float(L[:, i].max()) - l0, l0 - float(L[:, i].min())
            stroke_margin = min((lim.length_max_m - l0) / ext if ext > 0 else math.inf,
                                (l0 - lim.length_min_m) / ret if ret > 0 else math.inf)
            peak_v = float(absv[:, i].max())
            row = {
                "leg": i + 1,
                "peak_force_n": float(absF[:, i].max()),
                "rms_force_n": float(np.sqrt(np.mean(F[:, i] ** 2))),
                "min_force_n": float(F[:, i].min()),
                "max_force_n": float(F[:, i].max()),
                "tension": bool((F if self.leg_force_n is None else self.leg_force_n)[:, i].min() < 0.0),
                "peak_speed_m_s": peak_v,
                "stroke_min_m": float(L[:, i].min()),
                "stroke_max_m": float(L[:, i].max()),
                "peak_power_w": float(np.abs(P[:, i]).max()),
                "rms_power_w": float(np.sqrt(np.mean(P[:, i] ** 2))),
                "motor_peak_torque_n_m": float(np.abs(self.motor_torque_n_m[:, i]).max()),
                "motor_peak_speed_rpm": float(np.abs(self.motor_speed_rpm[:, i]).max()),
                "force_margin": float(f_margin[i]),
                "speed_margin": lim.speed_limit_m_s / peak_v if peak_v > 0 else math.inf,
                "stroke_margin": float(stroke_margin),
            }
            rms = row["rms_force_n"]
            row["rms_force_margin"] = lim.rated_force_n / rms if rms > 0 else math.inf
            row["ok"] = bool(min(row["force_margin"], row["speed_margin"], row["stroke_margin"]) >= 1.0
                             and lim.length_min_m <= row["stroke_min_m"] and row["stroke_max_m"] <= lim.length_max_m)
            rows.append(row)
        return rows

    def to_dict(self) -> dict:
        legs = self.legs()
        inside = self.sample_within_limits()
        worst = {k: min(r[k] for r in legs) for k in ("force_margin", "speed_margin", "stroke_margin")}
        return {"source": self.source, "what": self.what, "scenario": self.scenario_name, **self.load.to_dict(),
                "ten_tonne_reading": ten_tonne_reading(self.load), "limits": self.limits.to_dict(),
                "saturated_samples": None if self.saturated is None else int(np.sum(self.saturated)),
                "num_samples": int(self.t_s.size), "duration_s": float(self.t_s[-1] - self.t_s[0]) if self.t_s.size
                else 0.0, "legs": legs,
                "ok": all(r["ok"] for r in legs) and (self.saturated is None or not np.any(self.saturated)), **{f"min_{k}": v for k, v in worst.items()},
                "samples_beyond_limits": int(np.sum(~inside)), "tension_legs": [r["leg"] for r in legs if r["tension"]],
                "peak_force_n": max(r["peak_force_n"] for r in legs),
                "peak_speed_m_s": max(r["peak_speed_m_s"] for r in legs),
                "peak_power_w": max(r["peak_power_w"] for r in legs),
                "total_peak_power_w": float(np.abs(self.power_w.sum(axis=1)).max()) if self.t_s.size else 0.0,
                "note": self.note}


def leg_accelerations(geometry: kin.Geometry, X: np.ndarray, V: np.ndarray, Vdot: np.ndarray) -> np.ndarray:
    """Leg length accelerations ``lddot = s . a_B + l |sdot|^2`` (m/s^2), (N, 6), for poses, twists and
    accelerations (N, 6) (``Vdot = [a_WC_W, alpha_WP_W]``)."""
    ik = kin.inverse_kinematics(geometry, X)
    r = ik.p_PoB_W  # (N, 6, 3)
    w, al = V[:, None, 3:], Vdot[:, None, 3:]
    v_B = V[:, None, :3] + np.cross(w, r)
    a_B = Vdot[:, None, :3] + np.cross(al, r) + np.cross(w, np.cross(w, r))
    ldot = np.einsum("nki,nki->nk", ik.unit, v_B)
    sdot = (v_B - ldot[..., None] * ik.unit) / ik.lengths[..., None]
    return np.einsum("nki,nki->nk", ik.unit, a_B) + ik.lengths * np.einsum("nki,nki->nk", sdot, sdot)


def size_motion(scenario: Scenario, t_s, X, V, Vdot, *, what: str = "motion", load: LoadDefinition | None = None,
                wrench_W=None) -> SizingResult:
    """Closed-form sizing of ``scenario`` along poses X, twists V, accelerations Vdot (N, 6) at times t_s (N,).

    ``wrench_W``: an external wrench at C ``[F, n]`` (N, N m; (6,) or (N, 6)), e.g. a wind load.
    Raises :class:`~antenna_drake.kinematics.WorkspaceError` where the motion leaves the workspace.
    """
    X, V, Vdot = (np.atleast_2d(np.asarray(a, float)) for a in (X, V, Vdot))
    g = scenario.geometry()
    kin.require_in_workspace(g, X, what=f"{what} pose")
    model = ClosedFormModel(scenario)
    F = model.actuator_forces(X, V, Vdot, wrench_W)
    v = kin.leg_rates(g, X, V).length_rates
    a = leg_accelerations(g, X, V, Vdot)
    lim = actuator_limits(scenario)
    drive = F + lim.reflected_mass_kg * a + lim.viscous_friction_n_s_per_m * v + lim.coulomb_friction_n * np.sign(v)
    torque = drive / lim.transmission_rad_per_m
    return SizingResult("closed_form", what, scenario.name,
                        load or LoadDefinition("scenario", float(scenario.payload.mass_kg),
                                               float(scenario.payload.mass_kg), None, "the scenario's payload"),
                        lim, np.asarray(t_s, float), F, v, kin.leg_lengths(g, X), torque,
                        "closed-form rigid-body leg forces along the commanded motion (no controller, no compliance"
                        + (", no wind)" if wrench_W is None else ", the wrench given)"))


def size_maneuver(scenario: Scenario, maneuver="paper", *, samples: int = 2001, load: LoadDefinition | None = None,
                  duration_s: float | None = None) -> SizingResult:
    """Closed-form sizing along a maneuver (a :class:`~antenna_drake.config.maneuver.Maneuver` or a shipped
    name), ``samples`` points over ``duration_s`` (default its move)."""

    m = get_maneuver(maneuver) if isinstance(maneuver, str) else maneuver
    T = m.move_duration_s if duration_s is None else float(duration_s)
    t = np.linspace(0.0, T, int(samples))
    X, V, Vdot = evaluate_maneuver(m, scenario.home_pose, t)
    return size_motion(scenario, t, X, V, Vdot, what=f"maneuver {m.name}", load=load)


def size_logs(scenario: Scenario, logs: dict, *, what: str = "closed-loop run",
              load: LoadDefinition | None = None) -> SizingResult:
    """Sizing from a closed-loop run's logs (the arrays of ``closed_loop.npz``; ``scenario`` the run's own).

    Uses ``time_s``, ``actuator_forces_n`` (the force the drive applied at each nut, friction included),
    ``leg_lengths_m`` and ``actuator_speed_m_s`` (nut speed; without it the leg length rate).
    """
    t = np.asarray(logs["time_s"], float)
    F = np.asarray(logs["actuator_forces_n"], float)
    L = np.asarray(logs["leg_lengths_m"], float)
    if t.size < 2:
        raise ConfigError(f"{what}: the logs hold {t.size} sample(s); sizing needs at least 2")
    if "actuator_speed_m_s" in logs:
        v = np.asarray(logs["actuator_speed_m_s"], float)
        speed_note = "nut speed"
    else:
        v = np.gradient(L, t, axis=0)
        speed_note = "leg length rate (ideal-force legs: no nut)"
    leg_force = None
    if "spring_deflection_m" in logs:  # the spring's force -k d - c d' (the nut force adds the rotor's inertia)
        d = np.asarray(logs["spring_deflection_m"], float)
        leg_force = -float(scenario.legs.stiffness_n_per_m) * d
        if float(scenario.legs.damping_n_s_per_m) > 0.0:
            leg_force -= float(scenario.legs.damping_n_s_per_m) * np.gradient(d, t, axis=0)
    saturated = np.asarray(logs["saturated"], float) > 0 if "saturated" in logs else None
    lim = actuator_limits(scenario)
    smooth = float(scenario.actuator.coulomb_smoothing_speed_m_s)
    torque = (F + lim.coulomb_friction_n * np.clip(v / smooth, -1.0, 1.0)) / lim.transmission_rad_per_m
    m0 = float(scenario.payload.mass_kg)
    return SizingResult("closed_loop", what, scenario.name,
                        load or LoadDefinition("scenario", m0, m0, None, f"the run's own payload ({m0:g} kg)"),
                        lim, t, F, v, L, torque,
                        f"closed-loop run: logged drive force at the nut (friction included), {speed_note}"
                        + ("; tension from the leg springs" if leg_force is not None else "")
                        + (f"; the drive SATURATED (command beyond its envelope) in {int(saturated.sum())} samples"
                           if saturated is not None and saturated.any() else ""), leg_force, saturated)


def _regular(path: Path) -> bool:
    """True for a regular file (following links); a FIFO, socket or device is never opened (its reader waits)."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False


def _read_csv_logs(csv: Path) -> dict:
    try:
        lines = [ln for ln in csv.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
        if not lines:
            raise ValueError("the file is empty")
        names = lines[0].split(",")
        tab = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    except (OSError, ValueError, UnicodeDecodeError) as e:
        raise ConfigError(f"{csv}: cannot be read as a run's logs ({e})") from None
    col = {n: tab[:, i] for i, n in enumerate(names) if i < tab.shape[1]}

    def legs(fmt):
        keys = [fmt.format(i + 1) for i in range(kin.NUM_LEGS)]
        return np.stack([col[k] for k in keys], axis=1) if all(k in col for k in keys) else None

    logs = {"time_s": col.get("time_s"), "actuator_forces_n": legs("leg{}_force_n"),
            "leg_lengths_m": legs("leg{}_length_m"), "actuator_speed_m_s": legs("leg{}_nut_speed_m_s"),
            "spring_deflection_m": legs("leg{}_spring_m"), "saturated": col.get("saturated")}
    return {k: v for k, v in logs.items() if v is not None}


def read_run_logs(folder: str | Path) -> dict:
    """The logs of a ``simulate`` output folder: ``closed_loop.npz``, else ``closed_loop.csv``.

    Raises FileNotFoundError naming what is missing and ConfigError (a ValueError) for a file that cannot be read,
    lacks the needed arrays, has them in the wrong shape or holds non-finite values.
    """
    d = Path(folder)
    npz, csv = d / "closed_loop.npz", d / "closed_loop.csv"
    if _regular(npz):
        try:
            with np.load(npz, allow_pickle=False) as z:
                logs = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
            raise ConfigError(f"{npz}: cannot be read as a run's logs ({e})") from None
        src = npz
    elif _regular(csv):
        logs, src = _read_csv_logs(csv), csv
    else:
        raise FileNotFoundError(f"{d}: no closed_loop.npz or closed_loop.csv (give a folder simulate wrote)")
    missing = [k for k in ("time_s", "actuator_forces_n", "leg_lengths_m") if k not in logs]
    if missing:
        raise ConfigError(f"{src}: the run's logs lack {', '.join(missing)}")
    n = np.asarray(logs["time_s"]).shape
    for k in ("time_s", "actuator_forces_n", "leg_lengths_m", "actuator_speed_m_s", "spring_deflection_m", "saturated"):
        if k not in logs:
            continue
        a = np.asarray(logs[k])
        want = n if k in ("time_s", "saturated") else (*n, kin.NUM_LEGS)
        if a.shape != want or len(n) != 1:
            raise ConfigError(f"{src}: {k} has shape {a.shape}, expected {want} (one row per logged sample)")
        if not np.issubdtype(a.dtype, np.number) or not np.all(np.isfinite(a)):
            raise ConfigError(f"{src}: {k} holds values that are not finite numbers")
    if not np.all(np.diff(logs["time_s"]) > 0):
        raise ConfigError(f"{src}: time_s is not strictly increasing (one row per logged sample, in time order)")
    return logs


def run_folder_scenario(folder: str | Path) -> Scenario:
    """The scenario a run folder was simulated with (``metadata.json``'s ``scenario_yaml``)."""
    import json

    meta_path = Path(folder) / "metadata.json"
    try:
        if not _regular(meta_path):
            raise OSError("not a regular file")
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError) as e:
        raise ConfigError(f"{meta_path}: cannot be read ({e}); the run's scenario (its limits) is "
                          f"recorded there") from None
    text = meta.get("scenario_yaml") if isinstance(meta, dict) else None
    if not isinstance(text, str):
        raise ScenarioError(f"{meta_path}: no scenario_yaml recorded")
    return scenario_from_yaml_string(text)


def load_run_folder(folder: str | Path) -> SizingResult:
    """Closed-loop sizing of a run folder (its logs and its recorded scenario)."""
    import json

    scenario = run_folder_scenario(folder)
    logs = read_run_logs(folder)
    result = size_logs(scenario, logs, what=f"run {Path(folder)}")
    summary = Path(folder) / "summary.json"
    try:
        complete = json.loads(summary.read_text()).get("complete", True) if _regular(summary) else True
    except (OSError, ValueError, AttributeError):
        complete = True
    if not complete:
        result.note += "; the run is INCOMPLETE (it stopped early): the sizing covers the logged part only"
    return result


def desired_motion_of_logs(logs: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Times, commanded poses, twists and accelerations (N, 6) of a run's ``desired_pose`` log
    (rates by second-order finite differences of the logged poses)."""
    t = np.asarray(logs["time_s"], float)
    X = np.asarray(logs["desired_pose"], float)
    Xd = np.gradient(X, t, axis=0, edge_order=2)
    Xdd = np.gradient(Xd, t, axis=0, edge_order=2)
    V, Vdot = kin.pose_rates_to_twist_and_acceleration(X, Xd, Xdd)
    return t, X, V, Vdot


def sizing_table(results) -> tuple[list[str], list[list]]:
    """Columns and rows of a sizing table (one row per source and leg), for reports and notebooks."""
    cols = ["source", *LEG_KEYS]
    rows = [[r.source, *[row[k] for k in LEG_KEYS]] for r in results for row in r.legs()]
    return cols, rows


def format_sizing(results, load: LoadDefinition | None = None) -> str:
    """A plain-text sizing table (one block per source) with the limits and the load reading."""
    lines = []
    for r in results:
        lim = r.limits
        lines.append(f"{r.source} ({r.what}, scenario {r.scenario_name}): {r.note}")
        lines.append(f"  limits: force {lim.force_limit_n:g} N (drive envelope {lim.force_limit_source}), speed "
                     f"{lim.speed_limit_m_s:g} m/s, stroke [{lim.length_min_m:g}, {lim.length_max_m:g}] m")
        lines.append("  leg  peak F (N)  RMS F (N)   min F (N) tension  peak v (m/s)  stroke (m)       "
                     "peak P (W)  motor T (N m)  motor rpm  F/V/stroke margin  ok")
        for row in r.legs():
            lines.append(
                f"  {row['leg']:>3} {row['peak_force_n']:>11.1f} {row['rms_force_n']:>10.1f} {row['min_force_n']:>11.1f}"
                f" {'yes' if row['tension'] else 'no':>7} {row['peak_speed_m_s']:>13.4f}  "
                f"{row['stroke_min_m']:.4f}-{row['stroke_max_m']:.4f} {row['peak_power_w']:>11.1f} "
                f"{row['motor_peak_torque_n_m']:>14.2f} {row['motor_peak_speed_rpm']:>10.1f}  "
                f"{row['force_margin']:.3g}/{row['speed_margin']:.3g}/{row['stroke_margin']:.3g}"
                f"  {'ok' if row['ok'] else 'BEYOND LIMIT'}")
        n_out = int(np.sum(~r.sample_within_limits()))
        lines.append(f"  samples beyond a limit: {n_out} of {r.t_s.size}")
    ld = load or (results[0].load if results else None)
    if ld is not None:
        lines.append(f"load: {ld.description}")
        lines.append(f"reading of the paper's 10 t: {ten_tonne_reading(ld)}")
    return "\n".join(lines)


__all__ = ["ActuatorLimits", "LEG_KEYS", "LoadDefinition", "SizingResult", "actuator_limits", "apply_load",
           "desired_motion_of_logs", "format_sizing", "leg_accelerations", "load_run_folder", "read_run_logs",
           "run_folder_scenario", "size_logs", "size_maneuver", "size_motion", "sizing_table", "ten_tonne_reading"]
