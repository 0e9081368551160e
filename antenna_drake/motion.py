"""Roll and pitch swings and the actuator-force study of the paper's Table 2 (Figs. 7-8).

Swing profile
-------------
The paper states the amplitude (+-20 deg) but not the profile or the period
("swing index and swing period requirements"). We use a steady sinusoidal
swing about the initial position,

    theta(t) = A sin(2 pi t / T),   t in [0, T],

the standard test motion of ship-motion and antenna stabilisation platforms:
it is smooth (all derivatives continuous and periodic), passes through both
extremes +-A once per period, and its peak rate (A 2 pi / T) and peak angular
acceleration (A (2 pi / T)^2) are set by the single parameter T. Default
T = 8 s, a typical ship roll period (peak rate 15.7 deg/s, peak acceleration
12.3 deg/s^2 for A = 20 deg). The swing is taken as already running at t = 0
(no start-up transient). All numbers here are predictions for the assumed
geometry; none is fitted to Table 2.

Load cases
----------
:func:`with_load` sets the payload mass. A scenario that already carries a
payload keeps its centre of mass and has its inertia scaled by the mass ratio;
a scenario without one gets the ``paper_10t`` load geometry (centre of mass
0.5 m above C, inertia of a uniform 1.5 m x 1.5 m x 1.0 m block) at the given mass.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.scenario import PayloadParams, Scenario

AXES = {"roll": 0, "pitch": 1}
DEFAULT_AMPLITUDE_DEG = 20.0
DEFAULT_PERIOD_S = 8.0
DEFAULT_SAMPLES = 801


@dataclasses.dataclass(frozen=True)
class SwingProfile:
    """A sinusoidal swing ``theta(t) = A sin(2 pi t / T)`` about roll or pitch from the initial position."""

    # "roll" or "pitch".
    motion: str = "roll"
    # Swing amplitude A, deg.
    amplitude_deg: float = DEFAULT_AMPLITUDE_DEG
    # Swing period T, s.
    period_s: float = DEFAULT_PERIOD_S

    def __post_init__(self):
        if self.motion not in AXES:
            raise ValueError(f"motion = {self.motion!r} must be one of {sorted(AXES)}")
        a = float(self.amplitude_deg)
        if not (math.isfinite(a) and 0.0 <= a <= 60.0):
            raise ValueError(f"amplitude_deg = {self.amplitude_deg} is outside the allowed range [0, 60] deg")
        T = float(self.period_s)
        if not (math.isfinite(T) and T > 0.0):
            raise ValueError(f"period_s = {self.period_s} must be > 0 s (allowed range (0, inf) s)")

    def angle(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """theta, theta_dot, theta_ddot (rad, rad/s, rad/s^2) at times t_s, each shaped like t_s."""
        t = np.asarray(t_s, float)
        A = math.radians(self.amplitude_deg)
        w = 2.0 * math.pi / self.period_s
        return A * np.sin(w * t), A * w * np.cos(w * t), -A * w * w * np.sin(w * t)

    def trajectory(self, home_pose: np.ndarray, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Poses X, twists V and accelerations Vdot (N, 6) of the swing at times t_s (N,)."""
        th, thd, thdd = self.angle(np.atleast_1d(t_s))
        n = th.shape[0]
        k = AXES[self.motion]
        X = np.tile(np.asarray(home_pose, float), (n, 1))
        X[:, 3 + k] += th
        Xd = np.zeros((n, 6))
        Xdd = np.zeros((n, 6))
        Xd[:, 3 + k] = thd
        Xdd[:, 3 + k] = thdd
        return X, *kin.pose_rates_to_twist_and_acceleration(X, Xd, Xdd)


def with_load(scenario: Scenario, load_kg: float) -> Scenario:
    """The scenario carrying a payload of ``load_kg`` (see the module docstring for its geometry)."""
    load_kg = float(load_kg)
    if not (math.isfinite(load_kg) and load_kg >= 0.0):
        raise ValueError(f"load_kg = {load_kg} must be >= 0 kg (allowed range [0, inf) kg)")
    pl = scenario.payload
    if load_kg == pl.mass_kg:
        return scenario
    if load_kg == 0.0:
        new = PayloadParams(0.0, [0.0] * 6, [0.0, 0.0, 0.0])
    elif pl.mass_kg > 0.0:
        r = load_kg / pl.mass_kg
        new = PayloadParams(load_kg, [r * v for v in pl.inertia_kg_m2], list(pl.com_m))
    else:
        from antenna_drake.scenario import load_scenario

        ref = load_scenario("paper_10t").payload
        r = load_kg / ref.mass_kg
        new = PayloadParams(load_kg, [r * v for v in ref.inertia_kg_m2], list(ref.com_m))
    return dataclasses.replace(scenario, payload=new)


@dataclasses.dataclass
class ForceStudyResult:
    """Actuator forces along one swing (closed-form model).

    t_s (N,), X/V/Vdot (N, 6), tau_n (N, 6); max_abs_force_n, time_of_max_s,
    static_force_n (6,) (forces at rest at the initial position); paper_max_force_n
    the paper's Table 2 row when one exists for this motion and load (else None).
    """

    profile: SwingProfile
    load_kg: float
    scenario_name: str
    t_s: np.ndarray
    X: np.ndarray
    V: np.ndarray
    Vdot: np.ndarray
    tau_n: np.ndarray
    max_abs_force_n: np.ndarray
    time_of_max_s: np.ndarray
    static_force_n: np.ndarray
    paper_max_force_n: list | None

    def to_dict(self) -> dict:
        p = self.profile
        return {
            "scenario": self.scenario_name,
            "motion": p.motion,
            "amplitude_deg": p.amplitude_deg,
            "period_s": p.period_s,
            "profile": "theta(t) = amplitude sin(2 pi t / period), t in [0, period]",
            "load_kg": self.load_kg,
            "num_samples": int(self.t_s.shape[0]),
            "max_abs_force_n": self.max_abs_force_n,
            "time_of_max_s": self.time_of_max_s,
            "static_force_n": self.static_force_n,
            "min_force_n": self.tau_n.min(axis=0),
            "max_force_n": self.tau_n.max(axis=0),
            "paper_max_force_n": self.paper_max_force_n,
        }


def force_study(scenario: Scenario, profile: SwingProfile, load_kg: float | None = None,
                num_samples: int = DEFAULT_SAMPLES) -> ForceStudyResult:
    """Closed-form actuator forces along one period of ``profile``.

    ``load_kg`` None keeps the scenario's payload. Raises
    :class:`kinematics.WorkspaceError` (before any dynamics) when the swing leaves the workspace.
    """
    from antenna_drake.paper_values import TABLE2_MAX_FORCE_N, TABLE2_SWING_AMPLITUDE_DEG

    if int(num_samples) != num_samples or num_samples < 2:
        raise ValueError(f"num_samples = {num_samples} must be an integer >= 2")
    sc = scenario if load_kg is None else with_load(scenario, load_kg)
    model = ClosedFormModel(sc)
    g = model.geometry
    t = np.linspace(0.0, profile.period_s, int(num_samples))
    X, V, Vd = profile.trajectory(g.home_pose, t)
    kin.require_in_workspace(g, X, what=f"{profile.motion} swing pose")
    tau = model.actuator_forces(X, V, Vd)
    k = np.argmax(np.abs(tau), axis=0)
    static = model.actuator_forces(g.home_pose, np.zeros(6), np.zeros(6))
    mass = float(sc.payload.mass_kg)
    paper = None
    if abs(profile.amplitude_deg - TABLE2_SWING_AMPLITUDE_DEG) < 1e-9:
        paper = TABLE2_MAX_FORCE_N.get((profile.motion, mass))
    return ForceStudyResult(profile, mass, sc.name, t, X, V, Vd, tau, np.abs(tau).max(axis=0), t[k], static,
                            paper)


def table2_study(scenario: Scenario, amplitude_deg: float = DEFAULT_AMPLITUDE_DEG,
                 period_s: float = DEFAULT_PERIOD_S, loads_kg=(0.0, 10000.0),
                 num_samples: int = DEFAULT_SAMPLES) -> list[ForceStudyResult]:
    """The four cases of Table 2 (roll and pitch, each without and with the 10 t load)."""
    out = []
    for motion in ("roll", "pitch"):
        for m in loads_kg:
            out.append(force_study(scenario, SwingProfile(motion, amplitude_deg, period_s), m, num_samples))
    return out


def format_table(results: list[ForceStudyResult]) -> str:
    """Maximum absolute force per leg per case, laid out like Table 2, the paper's values beside ours."""
    head = f"{'movement':<14}{'load':>10}  {'':<6}" + "".join(f"{'leg ' + str(i + 1):>10}" for i in range(6))
    lines = [head, "-" * len(head)]
    for r in results:
        p = r.profile
        label = f"{p.motion} ({p.amplitude_deg:g} deg)"
        lines.append(f"{label:<14}{r.load_kg:>8.0f}kg  {'ours':<6}" +
                     "".join(f"{v:>10.1f}" for v in r.max_abs_force_n))
        if r.paper_max_force_n is not None:
            lines.append(f"{'':<14}{'':>10}  {'paper':<6}" + "".join(f"{v:>10.1f}" for v in r.paper_max_force_n))
    lines.append("")
    lines.append("forces in N (maximum of |tau_i| over one period); profile theta = A sin(2 pi t / T), "
                 f"T = {results[0].profile.period_s:g} s; paper values (Table 2) printed for comparison only, "
                 "with an unstated profile and geometry")
    return "\n".join(lines)
