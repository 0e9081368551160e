"""The actuator drives between the controller's force command and the plant (series-elastic legs).

Per leg (all C++ Drake primitives, so nothing of Python runs inside the
plant's derivative evaluations and the whole chain can be linearized)::

    actuator_force_command --Saturation(+-force_limit)--> [torque-speed envelope] --> FirstOrderLowPassFilter(
        drive_time_constant_s) --> (+ Coulomb friction -F_c sat(v_nut / v_s), MatrixGain + Saturation)
        --> plant actuation (actuator_i)

The torque-speed envelope (``actuator.drive_envelope: torque_speed``, see
:mod:`antenna_drake.drive_envelope`) clips the command to ``[F_min(v), F_max(v)]``
at the nut speed v, from C++ primitives: an AffineSystem gives the two line
values from the plant state, a Saturation clips them to ``[0, F_pk]``, and
``u - relu(u - F_max) + relu(F_min - u)`` (relu a Saturation to ``[0, inf)``)
is the clipped command.

The motor and ball screw themselves are in the MultibodyPlant (SDFormat):
the rotor inertia reflected to the nut (``drake:rotor_inertia`` x
``drake:gear_ratio``^2) and the screw's viscous friction (joint damping of
``actuator_i``). The speed limit is the drive's: controllers clip their
velocity commands to it, and the health monitor stops a run whose nut speed
exceeds it (``health.max_actuator_speed_factor``).

Coulomb friction is smoothed below ``coulomb_smoothing_speed_m_s`` (a
linear ramp) and left out of linear analyses (``coulomb=False``): at rest it
is stiction, not a damper (the ramp would read as a stiff viscous damper).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from pydrake.systems.primitives import Adder, AffineSystem, FirstOrderLowPassFilter, MatrixGain, Multiplexer, Saturation

from antenna_drake import kinematics as kin
from antenna_drake.drive_envelope import affine_line, drive_envelope  # noqa: F401 (drive_envelope: re-exported)


@dataclasses.dataclass
class DriveHandles:
    """Where a drive chain starts and ends inside a diagram."""

    command_input: Any  # input port: actuator_force_command (6, N)
    applied_force_output: Any  # output port: force on each actuator joint (6, N), friction included
    drive_force_output: Any  # output port: the drive's electromagnetic force (6, N), friction excluded
    systems: dict


def selection_matrix(rows, n: int) -> np.ndarray:
    """S (len(rows), n) picking ``rows`` of a vector of size n."""
    rows = np.asarray(rows, int)
    S = np.zeros((rows.size, n))
    S[np.arange(rows.size), rows] = 1.0
    return S


def _add_torque_speed_envelope(builder, ap, command, systems: dict):
    """The command clipped to the drive's torque-speed envelope at the nut speeds (module docstring)."""
    a, n = ap.scenario.actuator, kin.NUM_LEGS
    nq, nv = ap.plant.num_positions(), ap.plant.num_velocities()
    F_pk, slope, icpt = affine_line(a, float(ap.scenario.legs.force_limit_n))
    S_v = selection_matrix(nq + ap.actuator_v_index, nq + nv)
    # [F_max line; -F_min line] = [icpt - slope v; icpt + slope v], clipped to [0, F_pk]
    line = builder.AddSystem(AffineSystem(np.zeros((0, 0)), np.zeros((0, nq + nv)), np.zeros(0),
                                          np.zeros((2 * n, 0)), np.vstack([-slope * S_v, slope * S_v]),
                                          np.full(2 * n, icpt)))
    line.set_name("drive_torque_speed_line")
    clip = builder.AddSystem(Saturation(np.zeros(2 * n), np.full(2 * n, F_pk)))
    clip.set_name("drive_envelope_limits")
    mux = builder.AddSystem(Multiplexer([n, 2 * n]))
    mux.set_name("drive_envelope_inputs")
    eye, z = np.eye(n), np.zeros((n, n))
    excess = builder.AddSystem(MatrixGain(np.block([[eye, -eye, z], [-eye, z, -eye]])))  # [u - F_max; F_min - u]
    excess.set_name("drive_envelope_excess")
    relu = builder.AddSystem(Saturation(np.zeros(2 * n), np.full(2 * n, np.inf)))
    relu.set_name("drive_envelope_relu")
    mux2 = builder.AddSystem(Multiplexer([n, 2 * n]))
    mux2.set_name("drive_envelope_terms")
    out = builder.AddSystem(MatrixGain(np.hstack([eye, -eye, eye])))  # u - relu(u - F_max) + relu(F_min - u)
    out.set_name("drive_envelope")
    builder.Connect(ap.plant.get_state_output_port(), line.get_input_port())
    builder.Connect(line.get_output_port(), clip.get_input_port())
    builder.Connect(command, mux.get_input_port(0))
    builder.Connect(clip.get_output_port(), mux.get_input_port(1))
    builder.Connect(mux.get_output_port(), excess.get_input_port())
    builder.Connect(excess.get_output_port(), relu.get_input_port())
    builder.Connect(command, mux2.get_input_port(0))
    builder.Connect(relu.get_output_port(), mux2.get_input_port(1))
    builder.Connect(mux2.get_output_port(), out.get_input_port())
    systems.update(envelope_line=line, envelope_limits=clip, envelope=out)
    return out.get_output_port()


def add_actuator_drive(builder, ap, *, coulomb: bool = True) -> DriveHandles:
    """Add the drive chain of series-elastic plant ``ap`` to ``builder`` and connect it to the plant.

    ``ap`` must be built with ``series_elastic=True`` inside ``builder``.
    """
    s = ap.scenario
    a = s.actuator
    n = kin.NUM_LEGS
    lim = float(s.legs.force_limit_n)
    sat = builder.AddSystem(Saturation(np.full(n, -lim), np.full(n, lim)))
    sat.set_name("drive_saturation")
    # The lag's state is held in kN (inputs scaled by 1e-3, output by 1e3): Drake's error control
    # weighs every misc continuous state alike, and forces of kN in N would dominate it.
    to_kn = builder.AddSystem(MatrixGain(1e-3 * np.eye(n)))
    to_kn.set_name("drive_to_kN")
    lag = builder.AddSystem(FirstOrderLowPassFilter(float(a.drive_time_constant_s), n))
    lag.set_name("drive_force_loop")
    to_n = builder.AddSystem(MatrixGain(1e3 * np.eye(n)))
    to_n.set_name("drive_to_N")
    systems = {"saturation": sat, "force_loop": lag, "to_kn": to_kn, "to_n": to_n}
    limited = sat.get_output_port()
    if a.drive_envelope == "torque_speed":
        limited = _add_torque_speed_envelope(builder, ap, limited, systems)
    builder.Connect(limited, to_kn.get_input_port())
    builder.Connect(to_kn.get_output_port(), lag.get_input_port())
    builder.Connect(lag.get_output_port(), to_n.get_input_port())
    applied = to_n.get_output_port()
    if coulomb and a.coulomb_friction_n > 0:
        nq, nv = ap.plant.num_positions(), ap.plant.num_velocities()
        fc, vs = float(a.coulomb_friction_n), float(a.coulomb_smoothing_speed_m_s)
        # -F_c sat(v / v_s): the nut velocities times -F_c / v_s, clipped at +-F_c.
        gain = builder.AddSystem(MatrixGain(-fc / vs * selection_matrix(nq + ap.actuator_v_index, nq + nv)))
        gain.set_name("coulomb_slope")
        clip = builder.AddSystem(Saturation(np.full(n, -fc), np.full(n, fc)))
        clip.set_name("coulomb_friction")
        add = builder.AddSystem(Adder(2, n))
        add.set_name("drive_plus_friction")
        builder.Connect(ap.plant.get_state_output_port(), gain.get_input_port())
        builder.Connect(gain.get_output_port(), clip.get_input_port())
        builder.Connect(to_n.get_output_port(), add.get_input_port(0))
        builder.Connect(clip.get_output_port(), add.get_input_port(1))
        applied = add.get_output_port()
        systems.update(coulomb_slope=gain, coulomb_friction=clip, adder=add)
    builder.Connect(applied, ap.plant.get_actuation_input_port())
    return DriveHandles(sat.get_input_port(), applied, to_n.get_output_port(), systems)
