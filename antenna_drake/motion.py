"""Roll and pitch swings and the actuator forces along them (the general part of the paper's Table 2 study).

Swing profiles
--------------
``shape="sine"`` (default): a steady sinusoidal swing about the initial position,

    theta(t) = A sin(2 pi t / T),   t in [0, T],

the standard test motion of ship-motion and antenna stabilisation platforms:
smooth (all derivatives continuous and periodic), through both extremes +-A
once per period; peak rate A 2 pi / T and peak angular acceleration
A (2 pi / T)^2. ``shape="ramp"``: a one-directional move from the initial
position to A, rest to rest (the first half of a cosine swing),

    theta(t) = A (1 - cos(2 pi t / T)) / 2,   t in [0, T/2],

peak rate A pi / T, peak acceleration A 2 pi^2 / T^2. Default A = 20 deg,
T = 8 s (a typical ship roll period: peak rate 15.7 deg/s and acceleration
12.3 deg/s^2 for the sine). The profile a study uses is its assumption; the
paper layer (:mod:`antenna_drake.paper.forces`) says which and why.

Loads
-----
:func:`force_study` takes the scenario's payload as it is, or with
``load_kg`` its mass replaced (:func:`antenna_drake.loads.replace_payload_mass`,
which says what it did in :attr:`ForceStudyResult.load_change`). To *add* a
load, use :func:`antenna_drake.loads.add_load` on the scenario first.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.scenario import Scenario
from antenna_drake.loads import LoadChange, replace_payload_mass, with_load

AXES = {"roll": 0, "pitch": 1}
SHAPES = ("sine", "ramp")
DEFAULT_AMPLITUDE_DEG = 20.0
DEFAULT_PERIOD_S = 8.0
DEFAULT_SAMPLES = 801


@dataclasses.dataclass(frozen=True)
class SwingProfile:
    """A swing about roll or pitch from the initial position (``shape``: module docstring)."""

    # "roll" or "pitch".
    motion: str = "roll"
    # Swing amplitude A, deg.
    amplitude_deg: float = DEFAULT_AMPLITUDE_DEG
    # Swing period T, s.
    period_s: float = DEFAULT_PERIOD_S
    # "sine" (A sin(2 pi t / T) over [0, T]) or "ramp" (0 to A, rest to rest, over [0, T/2]).
    shape: str = "sine"

    def __post_init__(self):
        if self.motion not in AXES:
            raise ValueError(f"motion = {self.motion!r} must be one of {sorted(AXES)}")
        a = float(self.amplitude_deg)
        if not (math.isfinite(a) and 0.0 <= a <= 60.0):
            raise ValueError(f"amplitude_deg = {self.amplitude_deg} is outside the allowed range [0, 60] deg")
        T = float(self.period_s)
        if not (math.isfinite(T) and T > 0.0):
            raise ValueError(f"period_s = {self.period_s} must be > 0 s (allowed range (0, inf) s)")
        if self.shape not in SHAPES:
            raise ValueError(f"shape = {self.shape!r} must be one of {list(SHAPES)}")

    @property
    def duration_s(self) -> float:
        """Length of the motion, s: T for the sine, T/2 for the ramp."""
        return self.period_s if self.shape == "sine" else 0.5 * self.period_s

    @property
    def formula(self) -> str:
        if self.shape == "sine":
            return "theta(t) = amplitude sin(2 pi t / period), t in [0, period]"
        return "theta(t) = amplitude (1 - cos(2 pi t / period)) / 2, t in [0, period / 2]"

    def angle(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """theta, theta_dot, theta_ddot (rad, rad/s, rad/s^2) at times t_s, each shaped like t_s."""
        t = np.asarray(t_s, float)
        A = math.radians(self.amplitude_deg)
        w = 2.0 * math.pi / self.period_s
        if self.shape == "ramp":
            h = 0.5 * A
            return h * (1.0 - np.cos(w * t)), h * w * np.sin(w * t), h * w * w * np.cos(w * t)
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


@dataclasses.dataclass
class ForceStudyResult:
    """Actuator forces along one swing (closed-form model).

    t_s (N,), X/V/Vdot (N, 6), tau_n (N, 6); max_abs_force_n, time_of_max_s,
    static_force_n (6,) (forces at rest at the initial position); load_change: what
    ``load_kg`` did to the payload (None when it was kept); paper_max_force_n: a
    reference row to print beside ours (set by the paper layer, else None).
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
    load_change: LoadChange | None = None
    paper_max_force_n: list | None = None
    # The payload mass the platform carried in this study, kg (load_kg may name a load case instead).
    payload_kg: float | None = None

    def to_dict(self) -> dict:
        p = self.profile
        return {
            "scenario": self.scenario_name,
            "motion": p.motion,
            "amplitude_deg": p.amplitude_deg,
            "period_s": p.period_s,
            "profile": p.formula,
            "profile_shape": p.shape,
            "load_kg": self.load_kg,
            "num_samples": int(self.t_s.shape[0]),
            "max_abs_force_n": self.max_abs_force_n,
            "time_of_max_s": self.time_of_max_s,
            "static_force_n": self.static_force_n,
            "min_force_n": self.tau_n.min(axis=0),
            "max_force_n": self.tau_n.max(axis=0),
            "paper_max_force_n": self.paper_max_force_n,
            **({} if self.load_change is None else self.load_change.to_dict()),
        }


def force_study(scenario: Scenario, profile: SwingProfile, load_kg: float | None = None,
                num_samples: int = DEFAULT_SAMPLES) -> ForceStudyResult:
    """Closed-form actuator forces along ``profile``.

    ``load_kg`` None keeps the scenario's payload; a number *replaces* its mass
    (:func:`antenna_drake.loads.replace_payload_mass`). Raises
    :class:`kinematics.WorkspaceError` (before any dynamics) when the swing leaves the workspace.
    """
    if int(num_samples) != num_samples or num_samples < 2:
        raise ValueError(f"num_samples = {num_samples} must be an integer >= 2")
    change = None
    sc = scenario
    if load_kg is not None:
        sc, change = replace_payload_mass(scenario, load_kg)
    model = ClosedFormModel(sc)
    g = model.geometry
    t = np.linspace(0.0, profile.duration_s, int(num_samples))
    X, V, Vd = profile.trajectory(g.home_pose, t)
    kin.require_in_workspace(g, X, what=f"{profile.motion} swing pose")
    tau = model.actuator_forces(X, V, Vd)
    k = np.argmax(np.abs(tau), axis=0)
    static = model.actuator_forces(g.home_pose, np.zeros(6), np.zeros(6))
    return ForceStudyResult(profile, float(sc.payload.mass_kg), sc.name, t, X, V, Vd, tau, np.abs(tau).max(axis=0),
                            t[k], static, change, payload_kg=float(sc.payload.mass_kg))


__all__ = ["AXES", "DEFAULT_AMPLITUDE_DEG", "DEFAULT_PERIOD_S", "DEFAULT_SAMPLES", "SHAPES", "ForceStudyResult",
           "SwingProfile", "force_study", "with_load"]
