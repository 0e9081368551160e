"""The ``cascade`` controller: motor servos, inverse-dynamics feed-forward, pointing integral, IFF damping.

See :class:`antenna_drake.config.controllers.CascadeControllerConfig` for the
law. Why this structure (series-elastic legs, the paper's mount):

* the motor servo closes on the motor encoder (collocated with the drive
  force), so its loop sees the reflected mass on the leg spring and stays
  robust whatever the structure does; its stiffness is several times the
  leg's so the legs behave nearly as with locked actuators (Table 3 modes);
* the paper's workspace inverse dynamics (Fig. 11) gives the leg forces of
  the desired motion; fed forward (and pre-compensated for the spring's
  deflection ``f / k``) they make the servos track without error signals;
* the pose is estimated from the encoders corrected by the load cells
  (:mod:`antenna_drake.control.estimation`); a slow task-space integral on
  its error removes steady offsets (wind, model error) that the servos cannot
  see; its bandwidth is a small fraction of the first structural mode;
* integral force feedback (a leaky integral of the load-cell force error
  subtracted from the motor position command) puts a damper in series with
  each leg spring and damps the structural modes, which the leg springs
  (no material damping) leave undamped otherwise. The force error is
  high-passed first (corner ``iff_highpass_fraction`` of the first mode): a
  steady or slow force error (a model that is too heavy, the changing statics
  of a slew) would otherwise make the motor yield, and the slow pointing
  integral would have to take that back, as tracking error.

Tuning (the defaults): with all six drives broken at once two mechanisms limit
the margins. Near the servo's crossover (tens of Hz) the sensor latency, the
hold and the drive lag eat phase: a softer servo and a smaller IFF gain help.
At a few Hz, on the heavy payload, the pointing integral meets the slow, real
open-loop unstable poles (under force commands nothing holds the motors'
positions): more servo damping and a softer servo help.
The high-pass on the IFF gives back the pointing accuracy the softer servo
costs. ``antenna-drake loop --workspace-grid N`` measures the result.

The pose estimate describes the platform when the encoders sampled it
(``measurement_delay_periods`` ago): the pointing error compares it with the
desired pose of that instant (a delay line in the state), so the integral does
not wind up on the sensors' latency during a move.

State: ``[u (6), l_enc previous (6), X_est (6), eta (6), iff (6), X_d delay line (6 L),
previous IFF input (6), low-pass of the force error (6)]``.
"""

from __future__ import annotations

import math

import numpy as np

from antenna_drake.config.controllers import CascadeControllerConfig
from antenna_drake.config.validation import ConfigError
from antenna_drake.control.controllers.base import ControllerContext, SampledController
from antenna_drake.control.estimation import (
    PoseKinematics,
    cross_rows,
    leg_acceleration,
    leg_reference_batch,
)
from antenna_drake.control.trajectory import evaluate_maneuver
from antenna_drake.rotations import pose_error_one

#: Integral force feedback is used when the first locked-actuator mode is at most this fraction of the control rate.
IFF_MAX_MODE_FRACTION = 1.0 / 40.0
#: The servo's damping ratio when ``servo_damping_ratio`` is 0: with IFF (its low-frequency margin on a heavy
#: payload wants more damping) and without (a light, stiff mount: more damping costs delay margin).
SERVO_DAMPING_WITH_IFF, SERVO_DAMPING_WITHOUT_IFF = 0.9, 0.7


class CascadeController(SampledController):
    """See the module docstring; ports per :mod:`antenna_drake.control.controllers.base`."""

    INPUTS = ("desired_pose", "desired_twist", "desired_acceleration", "encoder_leg_lengths", "load_cell_forces")
    LAZY_INPUTS = True  # the desired twist and acceleration are read only when the table does not apply
    BASE_STATE_SIZE = 30

    def __init__(self, config: CascadeControllerConfig, context: ControllerContext):
        config.validate()
        if not context.series_elastic:
            raise ConfigError("controller cascade: needs series-elastic legs (leg_model: series_elastic); "
                              "for locked-actuator legs use inverse_dynamics or pd_legs")
        self.config = config
        c = context
        k, m_a, b = c.leg_stiffness_n_per_m, c.reflected_mass_kg, c.viscous_friction_n_s_per_m
        w1 = 2 * math.pi * c.first_mode_hz
        self.iff_active = bool(config.active_damping and c.first_mode_hz <= IFF_MAX_MODE_FRACTION / c.control_period_s)
        self.zeta = config.servo_damping_ratio or (SERVO_DAMPING_WITH_IFF if self.iff_active
                                                   else SERVO_DAMPING_WITHOUT_IFF)
        self.kp = config.servo_kp_n_per_m or config.servo_stiffness_ratio * k
        self.kv = config.servo_kv_n_s_per_m or max(2 * self.zeta * math.sqrt((self.kp + k) * m_a) - b, 0.0)
        self.ki = (config.integral_gain_1_per_s or config.pointing_bandwidth_fraction * w1) \
            if config.integral_action else 0.0
        self.g_iff = config.iff_tuning * w1 / k if self.iff_active else 0.0
        self.w_leak = config.iff_leak_fraction * w1
        self.w_hp = config.iff_highpass_fraction * w1 if self.iff_active else 0.0
        self._k, self._m, self._b = k, m_a, b
        self._fc, self._vs, self._vmax = c.coulomb_friction_n, c.coulomb_smoothing_speed_m_s, c.speed_limit_m_s
        self._pk = PoseKinematics(c.geometry)
        self._dynamics = c.model.actuator_forces_single
        self._delay = int(c.measurement_delay_periods)
        self.STATE_SIZE = self.BASE_STATE_SIZE + 6 * self._delay + 12
        super().__init__(context, "cascade_controller")
        self._servo = self._servo_matrix()
        self._tabulate()

    def declare_extra_outputs(self) -> None:
        self.state_output("estimated_pose", slice(12, 18))

    def state_scales(self) -> np.ndarray:
        """Forces (the command, the previous IFF input, the low-pass) on the scale of the drive force limit, N."""
        s = np.ones(int(self.STATE_SIZE))
        n_line = 30 + 6 * self._delay
        f = max(1.0, float(self.ctx.force_limit_n))  # the law is linear in these: a large step is exact
        s[0:6] = f
        s[n_line:] = f
        return s

    def gains(self) -> dict:
        """The gains in use (derived or given), with units in the keys."""
        return {"servo_kp_n_per_m": self.kp, "servo_kv_n_s_per_m": self.kv, "servo_damping_ratio": self.zeta,
                "integral_gain_1_per_s": self.ki,
                "iff_gain_m_per_n_s": self.g_iff, "iff_leak_rad_s": self.w_leak, "iff_highpass_rad_s": self.w_hp,
                "first_mode_hz": self.ctx.first_mode_hz, "reflected_mass_kg": self._m}

    # -- the reference: leg-space quantities of the desired motion ----------------
    def _servo_feedforward(self, f_ff, l_d, ldot_d, lddot_d):
        """(x_ff, v_ff, u_ff): motor position and velocity commands and the force feed-forward of the reference.

        ``x_ff = l_d + f_ff / k`` (the spring's deflection pre-compensated), ``v_ff = ldot_d`` within the
        speed limit, ``u_ff = f_ff + m_a lddot_d + b v_ff + F_c sat(v_ff / v_s)`` (works on one sample or many).
        """
        v_ff = np.minimum(np.maximum(ldot_d, -self._vmax), self._vmax)
        u_ff = f_ff + self._m * lddot_d + self._b * v_ff + self._fc * np.minimum(np.maximum(v_ff / self._vs, -1.0), 1.0)
        return l_d + f_ff / self._k, v_ff, u_ff

    def _reference_direct(self, X_d, V_d, A_d):
        """(f_ff, J_d, A_d^-1, x_ff, v_ff, u_ff) for one desired sample (A = dl/dX, the FK matrix)."""
        if self.config.inverse_dynamics_feedforward:
            f_ff = self._dynamics(X_d, V_d, A_d)
        else:
            z = np.zeros(6)
            f_ff = self._dynamics(X_d, z, z)
        legs_d = self._pk.legs(X_d)
        l_d, s, r = legs_d
        J_d = np.hstack([s, cross_rows(r, s)])
        ldot_d, lddot_d = leg_acceleration(self._pk, X_d, V_d, A_d, legs_d)
        A = J_d.copy()
        b, g = X_d[4], X_d[5]
        cb, sb, cg, sg = math.cos(b), math.sin(b), math.cos(g), math.sin(g)
        A[:, 3:] = J_d[:, 3:] @ np.array([[cb * cg, -sg, 0.0], [cb * sg, cg, 0.0], [-sb, 0.0, 1.0]])
        return (f_ff, J_d, np.linalg.inv(A), *self._servo_feedforward(f_ff, l_d, ldot_d, lddot_d))

    def _tabulate(self) -> None:
        """The reference on the control grid of the known maneuver (vectorised; one lookup per update)."""
        man = self.ctx.maneuver
        self._table = None
        if man is None:
            return
        T = self.period_s
        n = int(math.ceil(man.move_duration_s / T)) + 2
        t = np.arange(n) * T
        X, V, A = evaluate_maneuver(man, self.ctx.geometry.home_pose, t)
        if self.config.inverse_dynamics_feedforward:
            f_ff = self.ctx.model.actuator_forces(X, V, A)
        else:
            f_ff = self.ctx.model.actuator_forces(X, np.zeros_like(V), np.zeros_like(A))
        l_d, J_d, ldot_d, lddot_d, A_d = leg_reference_batch(self.ctx.geometry, X, V, A)
        self._table = (X.tolist(), [f_ff, J_d, np.linalg.inv(A_d), *self._servo_feedforward(f_ff, l_d, ldot_d, lddot_d)])

    def _reference(self, X_d, V_d, A_d, t: float):
        """The tabulated reference when the ports carry the known maneuver's sample (else computed)."""
        return self._reference_of({"desired_pose": X_d, "desired_twist": V_d, "desired_acceleration": A_d}, t)

    def _reference_of(self, u, t: float):
        """:meth:`_reference` of the inputs ``u``, reading the desired twist and acceleration only when needed."""
        X_d = u["desired_pose"]
        tab = self._table
        if tab is not None:
            rows = tab[0]
            k = min(int(round(t / self.period_s)), len(rows) - 1)
            if (all(abs(a - b) < 1e-12 for a, b in zip(rows[k], X_d.tolist()))
                    and (k < len(rows) - 1 or not np.any(u["desired_twist"]))):
                return [col[k] for col in tab[1]]
        return self._reference_direct(X_d, u["desired_twist"], u["desired_acceleration"])

    def _estimate(self, l_est, X_prev, A_inv):
        """Forward kinematics by chord iterations with the reference's dl/dX (smooth in the readings)."""
        X = X_prev - A_inv @ (self._pk.lengths(X_prev) - l_est)
        return X - A_inv @ (self._pk.lengths(X) - l_est)  # two steps: converged to ~1e-12 within a period

    def update(self, x, u, t):
        T = self.period_s
        l_enc, f_lc = u["encoder_leg_lengths"], u["load_cell_forces"]
        f_ff, J_d, A_inv, x_ff, v_ff, u_ff = self._reference_of(u, t)
        X_est = self._estimate(l_enc - f_lc / self._k, x[12:18], A_inv)  # estimate_leg_lengths, inlined
        n_line = 30 + 6 * self._delay
        line = x[30:n_line]  # desired poses of the last L periods, oldest first
        eta = x[18:24] + (self.ki * T) * pose_error_one(line[:6], X_est)
        # The servo law (see _servo_matrix) in one product with the reference, readings and state.
        cmd_iff_df = self._servo @ np.concatenate([l_enc, f_lc, f_ff, x_ff, u_ff, v_ff, x[6:12], x[24:30],
                                                   x[n_line:n_line + 6], J_d @ eta, x[n_line + 6:]])
        return np.concatenate([cmd_iff_df[:6], l_enc, X_est, eta, cmd_iff_df[6:12], line[6:], u["desired_pose"],
                               cmd_iff_df[12:]])

    def state_labels(self) -> list[tuple[str, str]]:
        """(name, unit) of the state (module docstring), one-based."""
        pose = [("x", "m"), ("y", "m"), ("z", "m"), ("roll", "rad"), ("pitch", "rad"), ("yaw", "rad")]
        legs = range(1, 7)
        out = [(f"force_command_{i}", "N") for i in legs]
        out += [(f"previous_encoder_length_{i}", "m") for i in legs]
        out += [(f"estimated_pose_{a}", u) for a, u in pose]
        out += [(f"pointing_integral_{a}", u) for a, u in pose]
        out += [(f"iff_length_{i}", "m") for i in legs]
        for k in range(self._delay):
            out += [(f"desired_pose_delay_{self._delay - k}_{a}", u) for a, u in pose]
        out += [(f"previous_force_error_{i}", "N") for i in legs]
        return out

    def _servo_matrix(self) -> np.ndarray:
        """(24, 66) M with [u, iff, e, lp] = M [l_enc, f_lc, f_ff, x_ff, u_ff, v_ff, l_prev, iff_prev, e_prev, J eta,
        lp_prev].

        Per leg (T the period, g the IFF gain, w the leak, w_h the high-pass corner)::

            df    = f_lc - f_ff                          load-cell force error
            e     = df - lp_prev                         what the IFF sees: df high-passed (w_h = 0: df itself)
            lp    = lp_prev + T w_h (df - lp_prev)       the low-pass the high-pass takes away (w_h = 0: lp = 0)
            v_iff = -g e - w iff_prev                    IFF: the motor yields to the force error (a damper in
            iff   = iff_prev + T v_iff                   series with the leg spring), as position, velocity
            a_iff = -g (e - e_prev) / T                  and acceleration commands through the servo
            u     = u_ff + m_a a_iff + kp (x_ff + J eta + iff - l_enc) + kv (v_ff + v_iff - (l_enc - l_prev) / T)
        """
        T, g, w, m, kp, kv, wh = self.period_s, self.g_iff, self.w_leak, self._m, self.kp, self.kv, self.w_hp
        cols = ("l_enc", "f_lc", "f_ff", "x_ff", "u_ff", "v_ff", "l_prev", "iff_prev", "df_prev", "J_eta", "lp_prev")
        c = {n: i for i, n in enumerate(cols)}
        coef_df = {"f_lc": 1.0, "f_ff": -1.0, "lp_prev": -1.0}  # e
        # without the high-pass the low-pass state stays at zero (not an integrator that nothing drives)
        coef_lp = {"lp_prev": 1.0 - T * wh, "f_lc": T * wh, "f_ff": -T * wh} if wh > 0 else {}
        coef_v_iff = {k: -g * v for k, v in coef_df.items()}
        coef_v_iff["iff_prev"] = -w
        coef_iff = {k: T * v for k, v in coef_v_iff.items() if k != "iff_prev"}
        coef_iff["iff_prev"] = 1.0 - T * w
        coef_u: dict[str, float] = {"u_ff": 1.0, "df_prev": m * g / T, "x_ff": kp, "J_eta": kp,
                                    "l_enc": -kp - kv / T, "v_ff": kv, "l_prev": kv / T}
        for k, v in coef_df.items():
            coef_u[k] = coef_u.get(k, 0.0) - m * g / T * v
        for k, v in coef_iff.items():
            coef_u[k] = coef_u.get(k, 0.0) + kp * v
        for k, v in coef_v_iff.items():
            coef_u[k] = coef_u.get(k, 0.0) + kv * v
        M = np.zeros((24, 66))
        eye = np.eye(6)
        for row, coefs in ((0, coef_u), (1, coef_iff), (2, coef_df), (3, coef_lp)):
            for k, v in coefs.items():
                M[6 * row:6 * row + 6, 6 * c[k]:6 * c[k] + 6] += v * eye
        return M

    def initial_state(self, u0: dict) -> np.ndarray:
        X_d = u0["desired_pose"]
        z = np.zeros(6)
        f_ff = self._reference(X_d, u0["desired_twist"], u0["desired_acceleration"], 0.0)[0]
        df0 = u0["load_cell_forces"] - f_ff
        lp0 = df0 if self.w_hp > 0 else z  # the high-pass settled on the static force error
        x = np.concatenate([z, u0["encoder_leg_lengths"], X_d, z, z, np.tile(X_d, self._delay), df0 - lp0, lp0])
        # The servo holding the static load: one update from the rest state (the encoder reading repeated).
        return self.update(x, u0, 0.0)


def build(config: CascadeControllerConfig, context: ControllerContext) -> CascadeController:
    return CascadeController(config, context)
