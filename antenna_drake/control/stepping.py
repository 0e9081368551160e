"""How a closed-loop run is integrated: the step rule of the reference and fast modes.

Semi-explicit (symplectic) Euler costs one derivative evaluation per step,
the fewest of Drake's schemes, and is only conditionally stable. The rule
takes the step from ALL the eigenvalues of the simulated continuous dynamics,
not from one formula: the closed-loop diagram's continuous state (plant
positions q, velocities v, and the drives' and any other continuous states z)
is linearized at the initialized state by central differences of the
diagram's own derivatives (the controller, sensors, wind and health monitor
are sampled systems, held over a step, so what is linearized is exactly what
the integrator steps: legs, bushings, drives, friction), and the step
matrix of semi-explicit Euler on that linear system::

    v+ = v + h (A_vq q + A_vv v + A_vz z)
    q+ = q + h (A_qq q + A_qv v+ + A_qz z)
    z+ = z + h (A_zq q + A_zv v + A_zz z)

must have spectral radius at most ``exp(h mu')`` at the step ``h / safety``,
``mu'`` the largest real part of the continuous eigenvalues (zero for a
stable plant) plus 1 % and ``GROWTH_RATE_ALLOWANCE``: the integrator may not
add growth the physics does not have. The step is
the control period divided by the smallest whole number ``n`` that passes, so
every control, sensor and logging instant falls on a step boundary. For a
single mode ``x'' + 2 zeta w x' + w^2 x = 0`` the test reduces to
``h w < 2 (sqrt(1 + zeta^2) - zeta)`` (:func:`stability_limit`), which seeds the
search. A plant that needs more than ``MAX_STEPS_PER_PERIOD`` steps per period
(for instance a drive whose reflected mass is so light that the nut's own
mode on the leg spring or on the friction slope is in the 100 kHz range) is
refused with the reason and the remedy, never simulated unstably.

Locked-actuator legs (``leg_model: ideal_force``) keep radau3 at fixed 1 ms
steps. A ``simulator_config`` given in the run (or the legacy
``integration_scheme``, ``accuracy``, ``max_step_s``) replaces the rule.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

#: Fraction of the explicit stability limit the step rule uses, by mode.
STEP_SAFETY = 0.9
FAST_STEP_SAFETY = 0.97
#: The fast mode's health checks: at least this period, without the forward-kinematics check.
FAST_CHECK_PERIOD_S = 0.02
#: Most steps per control period the rule accepts (beyond it the plant is too stiff for explicit steps).
MAX_STEPS_PER_PERIOD = 64
#: Relative perturbation of the central differences that linearize the continuous dynamics.
FD_STEP = 1.0e-7


@dataclasses.dataclass(frozen=True)
class FastestMode:
    """An eigenvalue of the continuous dynamics: angular frequency |lambda| (rad/s) and damping ratio (1)."""

    omega_rad_s: float
    damping_ratio: float

    @property
    def frequency_hz(self) -> float:
        return self.omega_rad_s / (2 * math.pi)


@dataclasses.dataclass
class ContinuousLinearization:
    """``xdot = A x`` of a diagram's continuous state x = [q (nq), v (nv), z (nz)] at one state."""

    A: np.ndarray
    nq: int
    nv: int
    nz: int

    @property
    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def step_matrix(self, h: float) -> np.ndarray:
        """The linear map of one semi-explicit Euler step of size h (s) (module docstring)."""
        A, nq, nv = self.A, self.nq, self.nv
        n = A.shape[0]
        iq, iv, iz = slice(0, nq), slice(nq, nq + nv), slice(nq + nv, n)
        P = np.eye(n)
        P[iv] += h * A[iv]  # v+ from the old state
        P[iz] += h * A[iz]  # z+ explicit Euler
        qrow = np.zeros((nq, n))
        qrow[:, iq] += h * A[iq, iq]
        qrow[:, iz] += h * A[iq, iz]
        qrow += h * A[iq, iv] @ P[iv]  # q+ uses v+
        P[iq] = np.eye(nq, n) + qrow
        return P

    def spectral_radius(self, h: float) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.step_matrix(h)))))


def linearize_continuous(system, context, rel_step: float = FD_STEP) -> ContinuousLinearization:
    """Central-difference Jacobian of ``system``'s continuous derivatives at ``context`` (inputs, discrete state held).

    ``context`` is restored on return. Works for diagrams holding Python systems (no AutoDiff needed).
    """
    xc = context.get_continuous_state()
    nq = xc.get_generalized_position().size()
    nv = xc.get_generalized_velocity().size()
    nz = xc.get_misc_continuous_state().size()
    x0 = xc.CopyToVector()
    der = system.AllocateTimeDerivatives()
    n = x0.size
    A = np.zeros((n, n))
    try:
        for i in range(n):
            d = rel_step * max(1.0, abs(x0[i]))
            x = x0.copy()
            x[i] += d
            context.SetContinuousState(x)
            system.CalcTimeDerivatives(context, der)
            fp = der.CopyToVector()
            x[i] = x0[i] - d
            context.SetContinuousState(x)
            system.CalcTimeDerivatives(context, der)
            A[:, i] = (fp - der.CopyToVector()) / (2 * d)
    finally:
        context.SetContinuousState(x0)
    return ContinuousLinearization(A, nq, nv, nz)


def stability_limit(damping_ratio: float) -> float:
    """Largest ``h w`` of a stable semi-explicit Euler step for a mode of damping ratio zeta (1)."""
    z = float(damping_ratio)
    return 2.0 * (math.sqrt(1.0 + z * z) - z)


def _limit(lam: complex) -> float:
    """Largest ``h |lambda|`` of a stable explicit step for one eigenvalue: the mode's bound, 2 for a real one."""
    w = abs(lam)
    if w == 0.0 or abs(lam.imag) <= 1e-9 * w:
        return 2.0
    return stability_limit(max(0.0, -lam.real / w))


def fastest_mode(lin: ContinuousLinearization) -> FastestMode:
    """The eigenvalue that limits an explicit step most (largest ``|lambda| / limit``; real ones: limit 2)."""
    lam = lin.eigenvalues
    need = np.array([abs(x) / _limit(x) for x in lam])
    i = int(np.argmax(need))
    w = float(abs(lam[i]))
    return FastestMode(w, float(max(0.0, -lam[i].real / w)) if w > 0 else 0.0)


#: Growth rate (1/s) a step may add to the plant's own slowest-growing instability (the free drives' geometric
#: softening under force commands grows at well below 10 1/s; an unstable step grows at hundreds per second).
GROWTH_RATE_ALLOWANCE = 1.0e-3


def _stable(lin: ContinuousLinearization, h: float, mu: float) -> bool:
    """Semi-explicit Euler at step h adds no growth beyond the physics' (rate mu, 1/s), within first-order error."""
    return math.log(max(lin.spectral_radius(h), 1e-300)) / h <= 1.01 * mu + GROWTH_RATE_ALLOWANCE


def steps_per_period(lin: ContinuousLinearization, control_period_s: float, safety: float = STEP_SAFETY,
                     max_steps: int = MAX_STEPS_PER_PERIOD) -> int:
    """Smallest n with semi-explicit Euler stable at the step ``T / (n safety)`` (``max_steps + 1``: none up to it)."""
    T = float(control_period_s)
    mu = max(0.0, float(np.max(lin.eigenvalues.real)))
    need = max(abs(x) / _limit(x) for x in lin.eigenvalues)
    n = max(1, math.ceil(T * need / safety - 1e-9) - 1)
    if n > max_steps:
        return max_steps + 1
    while n > 1 and _stable(lin, T / ((n - 1) * safety), mu):
        n -= 1
    while n <= max_steps and not _stable(lin, T / (n * safety), mu):
        n += 1
    return n


def fast_health_limits(limits):
    """The fast mode's health limits: checks every ``FAST_CHECK_PERIOD_S`` at least, no forward-kinematics check."""
    return dataclasses.replace(limits, check_period_s=max(limits.check_period_s, FAST_CHECK_PERIOD_S),
                               check_forward_kinematics=False)


def _dominant_states(lin: ContinuousLinearization, names: list[str] | None, omega: float) -> str:
    if not names:
        return ""
    lam, vec = np.linalg.eig(lin.A)
    i = int(np.argmin(np.abs(np.abs(lam) - omega)))
    u = np.abs(vec[:, i])
    top = [names[j].removeprefix("antenna_6ups_") for j in np.argsort(u)[::-1][:2] if j < len(names)]
    return f" (mostly {', '.join(top)})"


def _too_stiff_reason(plant_scenario, fm: FastestMode, T: float, safety: float, where: str) -> str:
    a = plant_scenario.actuator
    k = float(plant_scenario.legs.stiffness_n_per_m)
    h = T / MAX_STEPS_PER_PERIOD * safety
    # The nut alone on the leg spring (w^2 = k / m) and on its friction slope (real eigenvalue c / m).
    c = float(a.viscous_friction_n_s_per_m) + float(a.coulomb_friction_n) / max(float(a.coulomb_smoothing_speed_m_s),
                                                                                1e-300)
    m_min = max(k * (h / 2.0) ** 2, c * h / 2.0)
    m = float(a.reflected_mass_kg) + float(a.nut_mass_kg)
    head = (f"the simulated plant is too stiff for explicit steps (more than {MAX_STEPS_PER_PERIOD} per control "
            f"period): ")
    if m < m_min:
        return head + (f"the drive's mass at the nut, {m:.3g} kg (actuator.rotor_inertia_kg_m2 (2 pi gear_ratio / "
                       f"screw_lead_m)^2 + nut_mass_kg), puts the nut's own mode at {fm.frequency_hz:.3g} Hz; allowed "
                       f"range >= {m_min:.3g} kg, or give a simulator_config (e.g. radau3) in the run")
    return head + (f"its fastest eigenvalue is {fm.frequency_hz:.4g} Hz{where}; lower bushing_stiffness_n_per_m "
                   f"or give a simulator_config (e.g. radau3) in the run")


def reference_simulator_config(closed_loop, root_context, plant_scenario, mode: str = "reference"
                               ) -> tuple[SimulatorConfig, dict]:
    """(Drake SimulatorConfig, what was chosen and why) for a closed-loop run.

    ``closed_loop``: the built :class:`~antenna_drake.control.diagram.ClosedLoop`, ``root_context``
    its initialized context (the linearization point); ``plant_scenario`` the simulated mechanism.
    ``mode``: "reference" (``STEP_SAFETY``) or "fast" (``FAST_STEP_SAFETY``).
    """
    if not closed_loop.plant.series_elastic:
        return (SimulatorConfig(integration_scheme="radau3", max_step_size=1.0e-3, accuracy=1.0e-3,
                                use_error_control=False),
                {"rule": "radau3 at fixed 1 ms steps (locked-actuator legs)"})
    safety = FAST_STEP_SAFETY if mode == "fast" else STEP_SAFETY
    T = float(closed_loop.control_period_s)
    lin = linearize_continuous(closed_loop.diagram, root_context)
    fm = fastest_mode(lin)
    n = steps_per_period(lin, T, safety)
    if n > MAX_STEPS_PER_PERIOD:
        from antenna_drake.config.validation import ConfigError

        names = list(closed_loop.plant.plant.GetStateNames())
        where = _dominant_states(lin, names[: lin.nq + lin.nv], fm.omega_rad_s)
        raise ConfigError(_too_stiff_reason(plant_scenario, fm, T, safety, where))
    h = T / n
    return (SimulatorConfig(integration_scheme="semi_explicit_euler", max_step_size=h, use_error_control=False),
            {"rule": "semi_explicit_euler, step = control period / n, n from every eigenvalue of the "
                     "linearized continuous dynamics", "mode": mode, "step_safety": safety,
             "fastest_mode_hz": fm.frequency_hz, "fastest_mode_damping_ratio": fm.damping_ratio,
             "steps_per_control_period": n, "step_s": h,
             "step_times_omega": h * fm.omega_rad_s,
             "stability_limit": 2.0 if fm.damping_ratio >= 1.0 else stability_limit(fm.damping_ratio),
             "step_matrix_spectral_radius": lin.spectral_radius(h), "num_continuous_states": int(lin.A.shape[0])})
