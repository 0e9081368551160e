"""The controller port contract, the context a controller is built with, and a base class.

Port contract
-------------
A controller is any Drake ``System`` whose input ports are named from the
lists below (any subset) and which has the output port
``actuator_force_command``. :func:`antenna_drake.control.diagram.build_closed_loop`
connects the ports by name; a controller never sees the plant state.

=========================  ====  ========================================================
input port                 size  meaning (units)
=========================  ====  ========================================================
``desired_pose``           6     X_d = [x, y, z, roll, pitch, yaw] (m, rad)
``desired_twist``          6     V_d = [v_WC_W, w_WP_W] (m/s, rad/s)
``desired_acceleration``   6     [a_WC_W, alpha_WP_W] (m/s^2, rad/s^2)
``encoder_leg_lengths``    6     motor-side leg lengths (m), see :mod:`antenna_drake.control.sensors`
``load_cell_forces``       6     leg spring forces (N, positive pushes the platform)
``imu_attitude``           2     dish roll, pitch (rad)
``imu_angular_velocity``   3     dish angular velocity, platform frame (rad/s)
``disturbance_wrench``     6     [F (N), n about C (N m)], world: a measured disturbance, for
                                 feed-forward studies only (connected when a wind load exists)
=========================  ====  ========================================================

=============================  ====  ====================================================
output port                    size  meaning
=============================  ====  ====================================================
``actuator_force_command``     6     force command of each leg's drive (N, positive extends)
``estimated_pose``             6     optional: the controller's pose estimate (logged)
=============================  ====  ====================================================

:class:`SampledController` implements the contract for controllers whose
update is a pure function of (state, inputs, time), evaluated every control
period and held (zero-order hold). It also gives their exact linearization
about an operating point (central differences of the pure update, which is
smooth there), used by :mod:`antenna_drake.loop_analysis.loop`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from pydrake.systems.framework import LeafSystem

from antenna_drake import kinematics as kin
from antenna_drake.analysis.modal import home_frequencies_hz
from antenna_drake.control.sensor_table import sensor_ports

REFERENCE_PORTS = {"desired_pose": 6, "desired_twist": 6, "desired_acceleration": 6}
SENSOR_PORTS = sensor_ports()  # the table's (antenna_drake.control.sensor_table)
OPTIONAL_PORTS = {"disturbance_wrench": 6}
INPUT_PORTS = {**REFERENCE_PORTS, **SENSOR_PORTS, **OPTIONAL_PORTS}
COMMAND_PORT = "actuator_force_command"


@dataclasses.dataclass
class ControllerContext:
    """What a controller builder knows about the mount it controls.

    Attributes
    ----------
    scenario : the mechanism as the controller believes it to be (its model; may
        differ from the simulated plant, e.g. 20 % heavy).
    model : :class:`antenna_drake.closed_form.ClosedFormModel` of ``scenario`` (or any object with its
        ``actuator_forces(X, V, Vdot)`` for N samples and ``actuator_forces_single`` for one).
    geometry : kinematic data.
    home_lengths_m : (6,) leg lengths at the initial position.
    control_period_s : the controller's sample time, s.
    force_limit_n : drive force limit, N.
    series_elastic : legs with an actuator in series with the spring (else
        locked-actuator legs driven by an ideal force source).
    leg_stiffness_n_per_m, leg_damping_n_s_per_m : the leg spring.
    reflected_mass_kg, viscous_friction_n_s_per_m, coulomb_friction_n,
    coulomb_smoothing_speed_m_s, speed_limit_m_s, drive_time_constant_s : the actuator.
    first_mode_hz : lowest natural frequency of the locked-actuator mechanism at home (Hz).
    initial_pose : (6,) the pose the run starts at (m, rad).
    measurement_delay_periods : age of the encoder readings when the controller reads them, in
        control periods (the sensors' latency; >= 1).
    maneuver : the maneuver the desired-motion ports will carry, when known in advance (controllers
        may tabulate their feed-forward on the control grid; they must still follow the ports).
    """

    scenario: Any
    model: Any
    geometry: kin.Geometry
    home_lengths_m: np.ndarray
    control_period_s: float
    force_limit_n: float
    series_elastic: bool
    leg_stiffness_n_per_m: float
    leg_damping_n_s_per_m: float
    reflected_mass_kg: float
    viscous_friction_n_s_per_m: float
    coulomb_friction_n: float
    coulomb_smoothing_speed_m_s: float
    speed_limit_m_s: float
    drive_time_constant_s: float
    first_mode_hz: float
    initial_pose: np.ndarray
    measurement_delay_periods: int = 1
    maneuver: Any = None


def make_context(scenario, model, control_period_s: float, series_elastic: bool,
                 initial_pose=None, sensors=None, maneuver=None) -> ControllerContext:
    """A :class:`ControllerContext` for ``scenario`` (its lowest locked-actuator mode computed here)."""
    g = scenario.geometry()
    a = scenario.actuator
    f1 = float(home_frequencies_hz(scenario)[0])
    return ControllerContext(
        scenario=scenario, model=model, geometry=g,
        home_lengths_m=kin.inverse_kinematics(g, g.home_pose).lengths[0],
        control_period_s=float(control_period_s), force_limit_n=float(scenario.legs.force_limit_n),
        series_elastic=bool(series_elastic), leg_stiffness_n_per_m=float(scenario.legs.stiffness_n_per_m),
        leg_damping_n_s_per_m=float(scenario.legs.damping_n_s_per_m), reflected_mass_kg=float(a.reflected_mass_kg),
        viscous_friction_n_s_per_m=float(a.viscous_friction_n_s_per_m), coulomb_friction_n=float(a.coulomb_friction_n),
        coulomb_smoothing_speed_m_s=float(a.coulomb_smoothing_speed_m_s), speed_limit_m_s=float(a.speed_limit_m_s),
        drive_time_constant_s=float(a.drive_time_constant_s), first_mode_hz=f1,
        initial_pose=np.array(g.home_pose if initial_pose is None else initial_pose, float),
        measurement_delay_periods=1 if sensors is None else max(1, int(round(
            sensors.encoders.latency_samples * sensors.encoders.sample_period_s / float(control_period_s)))),
        maneuver=maneuver,
    )


class LazyInputs(dict):
    """name -> value of the connected input ports, each port evaluated when first read (a dict otherwise).

    For controllers that read some inputs only sometimes (:attr:`SampledController.LAZY_INPUTS`); an
    unconnected name raises ``KeyError`` as in the plain dict. ``in``, ``len`` and iteration see only the
    inputs read so far.
    """

    __slots__ = ("_ports", "_context")

    def __init__(self, ports: dict, context):
        super().__init__()
        self._ports, self._context = ports, context

    def __missing__(self, name):
        value = self[name] = self._ports[name].Eval(self._context)
        return value


class SampledController(LeafSystem):
    """A controller whose update is a pure function, evaluated every period and held.

    Subclasses set :attr:`INPUTS` (names from :data:`INPUT_PORTS`) and
    :attr:`STATE_SIZE` (the first 6 entries are the held force command), and
    implement :meth:`update` and :meth:`initial_state`.
    """

    INPUTS: tuple[str, ...] = ()
    STATE_SIZE: int = 6
    #: read_inputs returns a :class:`LazyInputs` (ports evaluated on first read) instead of a dict of all.
    LAZY_INPUTS: bool = False

    def __init__(self, context: ControllerContext, name: str):
        super().__init__()
        self.set_name(name)
        self.ctx = context
        self.period_s = float(context.control_period_s)
        ports = {**INPUT_PORTS, **sensor_ports()}  # a sensor registered after this module was imported too
        self._inputs = {n: self.DeclareVectorInputPort(n, ports[n]) for n in self.INPUTS}
        self._connected: list | None = None
        self._connected_ports: dict = {}
        self._xi = self.DeclareDiscreteState(int(self.STATE_SIZE))
        # Outputs are copies of slices of the state in groups of their own, so that Drake serves them
        # without calling Python (DeclareStateOutputPort).
        self._mirrors: list[tuple[int, slice]] = []
        self.state_output(COMMAND_PORT, slice(0, 6))
        self.DeclarePeriodicDiscreteUpdateEvent(self.period_s, 0.0, self._do_update)
        self.declare_extra_outputs()

    # -- to implement -----------------------------------------------------------
    def update(self, x: np.ndarray, u: dict, t: float) -> np.ndarray:  # pragma: no cover - abstract
        """The next state from the state ``x`` and the inputs ``u`` (name -> array) at time t (pure)."""
        raise NotImplementedError

    def initial_state(self, u0: dict) -> np.ndarray:  # pragma: no cover - abstract
        """The state at the operating point where the inputs are ``u0`` (the command holding it still)."""
        raise NotImplementedError

    def state_labels(self) -> list[tuple[str, str]]:
        """(name, SI unit) of each state entry, one-based names (linear-model exports); subclasses name theirs."""
        return ([(f"force_command_{i + 1}", "N") for i in range(6)]
                + [(f"state_{i + 1}", "1") for i in range(6, int(self.STATE_SIZE))])

    def declare_extra_outputs(self) -> None:
        """Hook for optional outputs such as ``estimated_pose`` (read them from the discrete state)."""

    def state_scales(self):
        """Typical size of each state entry (scalar or (STATE_SIZE,)), the floor of :meth:`linearize`'s steps.

        A state that sits at zero at the operating point but holds forces of kN gets a step of that size,
        so the update's rounding (large terms cancel) does not swamp the difference.
        """
        return 1.0

    # -- Drake plumbing ---------------------------------------------------------
    def state_output(self, name: str, sl: slice):
        """Declare output ``name`` as the slice ``sl`` of the discrete state (kept in a group of its own)."""
        size = len(range(*sl.indices(int(self.STATE_SIZE))))
        gi = self.DeclareDiscreteState(size)
        self._mirrors.append((gi, sl))
        self.DeclareStateOutputPort(name, gi)

    def read_inputs(self, context) -> dict:
        """The connected inputs by name (which ports are connected is fixed once the diagram is built)."""
        if self._connected is None:
            self._connected = [(n, p) for n, p in self._inputs.items() if p.HasValue(context)]
            self._connected_ports = dict(self._connected)
        if self.LAZY_INPUTS:
            return LazyInputs(self._connected_ports, context)
        return {n: p.Eval(context) for n, p in self._connected}

    def _do_update(self, context, discrete_state):
        x = context.get_discrete_state(self._xi).get_value()
        x_next = self.update(np.array(x), self.read_inputs(context), context.get_time())
        discrete_state.set_value(self._xi, x_next)  # set_value copies, with less overhead than SetFromVector
        for gi, sl in self._mirrors:
            discrete_state.set_value(gi, x_next[sl])

    def set_state(self, context, x) -> None:
        """Write the controller state into its (sub)context."""
        x = np.asarray(x, float)
        context.get_mutable_discrete_state(self._xi).SetFromVector(x)
        for gi, sl in self._mirrors:
            context.get_mutable_discrete_state(gi).SetFromVector(x[sl])

    # -- linearization ----------------------------------------------------------
    def linearize(self, x0: np.ndarray, u0: dict, t: float = 0.0, step: float = 1e-7):
        """(A, B) of ``x[k+1] = A x[k] + sum_n B[n] u_n[k]`` about (x0, u0), central differences.

        Steps are relative to each entry's scale (``step * max(s, |x|)``, ``s`` from :meth:`state_scales` for
        the state, 1 for the inputs).
        """
        x0 = np.asarray(x0, float)
        scales = np.broadcast_to(np.asarray(self.state_scales(), float), x0.shape)
        f0 = self.update(x0.copy(), {k: v.copy() for k, v in u0.items()}, t)
        n = x0.size

        def col(fun, base, scale=None):
            J = np.zeros((n, base.size))
            for j in range(base.size):
                h = step * max(1.0 if scale is None else float(scale[j]), abs(float(base[j])))
                e = np.zeros(base.size)
                e[j] = h
                J[:, j] = (fun(base + e) - fun(base - e)) / (2 * h)
            return J

        A = col(lambda xx: self.update(xx, {k: v.copy() for k, v in u0.items()}, t), x0, scales)
        B = {}
        for name, val in u0.items():
            B[name] = col(lambda uu, name=name: self.update(x0.copy(), {**u0, name: uu}, t), np.asarray(val, float))
        return A, B, f0
