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

Friction (``actuator.friction_model``)
--------------------------------------
``smoothed_coulomb``
    ``-F_c sat(v / v_s)`` from a MatrixGain and a Saturation (``v_s`` =
    ``coulomb_smoothing_speed_m_s``). It never sticks: below ``v_s`` it is a
    damper of ``F_c / v_s`` (3e5 N s/m with the shipped values). Linear
    analyses leave it out (they see only the screw's viscous friction).
``lugre``
    The LuGre model (Canudas de Wit et al., 1995) per nut, a
    SymbolicVectorSystem (C++) with the bristle deflection z (m) as state::

        g(v)  = F_c + (F_s - F_c) exp(-(v / v_st)^2)          Stribeck curve, N
        dz/dt = v - sigma_0 |v| z / g(v)
        F     = -(sigma_0 z + sigma_1 dz/dt)                  on the nut, N

    (``F_s`` = ``stiction_friction_n``, ``v_st`` = ``stribeck_speed_m_s``,
    ``sigma_0`` / ``sigma_1`` the bristle stiffness and damping; the viscous
    part is the screw's joint damping). It sticks: below breakaway the nut
    only deflects the bristles (presliding, ``F / sigma_0``); in steady sliding
    ``F = -g(v) sgn(v)``. Its small-signal equivalent at rest (z = 0, v = 0) is a
    spring ``sigma_0`` in parallel with a damper ``sigma_1`` to ground
    (``dz/dt = v``, ``F = -(sigma_0 z + sigma_1 v)``, :func:`lugre_small_signal`).
    Since ``dz/dt`` is the nut's own speed there, ``z`` is the nut's travel from
    the operating point, and linear analyses include the equivalent without a
    state of its own: ``F = -sigma_0 (x_nut - x_nut0) - sigma_1 v`` (a separate
    integrator would add a pole at exactly z = 1). In sliding, ``dz/dt`` relaxes at
    ``sigma_0 |v| / g(v)`` (1/s): an explicit integrator needs steps below
    ``2 g / (sigma_0 |v|)`` (0.48 ms at 0.25 m/s with the shipped values).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from pydrake.systems.primitives import (
    Adder,
    AffineSystem,
    FirstOrderLowPassFilter,
    MatrixGain,
    Multiplexer,
    Saturation,
    SymbolicVectorSystem,
)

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


FRICTION_MODELS = ("smoothed_coulomb", "lugre")


def lugre_small_signal(actuator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) per drive, 6 at once: the LuGre friction linearised at rest (z = 0, v = 0).

    State the bristle deflection in micrometres (as :func:`lugre_system`), input the nut speed v (m/s), output
    the friction force on the nut (N): ``dz/dt = v``, ``F = -sigma_0 z - sigma_1 v``.
    """
    n = kin.NUM_LEGS
    s0, s1 = float(actuator.bristle_stiffness_n_per_m), float(actuator.bristle_damping_n_s_per_m)
    return np.zeros((n, n)), BRISTLE_STATE_SCALE * np.eye(n), -s0 / BRISTLE_STATE_SCALE * np.eye(n), -s1 * np.eye(n)


#: The bristle state is held in micrometres (z_state = 1e6 z): Drake's error control weighs every misc state
#: alike, and deflections of 1e-5 m would be lost under its tolerances.
BRISTLE_STATE_SCALE = 1.0e6


def lugre_system(actuator) -> SymbolicVectorSystem:
    """The LuGre friction of the six nuts (module docstring): input the nut speeds (6, m/s), state the bristle
    deflections (6, um), output the friction forces on the nuts (6, N)."""
    from pydrake.symbolic import MakeVectorContinuousVariable
    from pydrake.symbolic import abs as sym_abs
    from pydrake.symbolic import exp as sym_exp

    n, c = kin.NUM_LEGS, BRISTLE_STATE_SCALE
    w = MakeVectorContinuousVariable(n, "z_um")
    v = MakeVectorContinuousVariable(n, "v")
    fc, fs = float(actuator.coulomb_friction_n), float(actuator.stiction_friction_n)
    vst, s0, s1 = float(actuator.stribeck_speed_m_s), float(actuator.bristle_stiffness_n_per_m), \
        float(actuator.bristle_damping_n_s_per_m)
    # dz/dt = v - sigma_0 |v| z / g(v), in um/s
    zdot = [v[i] - s0 * sym_abs(v[i]) * (w[i] / c) / (fc + (fs - fc) * sym_exp(-(v[i] / vst) ** 2)) for i in range(n)]
    force = [-(s0 * (w[i] / c) + s1 * zdot[i]) for i in range(n)]
    return SymbolicVectorSystem(state=w, input=v, dynamics=[c * zd for zd in zdot], output=force)


def lugre_steady_force_n(actuator, speed_m_s) -> np.ndarray:
    """The LuGre model's steady sliding friction on the nut at constant speed, N: ``-g(v) sgn(v)``."""
    v = np.asarray(speed_m_s, float)
    fc, fs, vst = actuator.coulomb_friction_n, actuator.stiction_friction_n, actuator.stribeck_speed_m_s
    return -(fc + (fs - fc) * np.exp(-(v / vst) ** 2)) * np.sign(v)


def _add_friction(builder, ap, drive_force, systems: dict, *, small_signal: bool, nut_positions_m=None):
    """The drive force plus the nut friction of ``actuator.friction_model`` (module docstring)."""
    a, n = ap.scenario.actuator, kin.NUM_LEGS
    nq, nv = ap.plant.num_positions(), ap.plant.num_velocities()
    S_v = selection_matrix(nq + ap.actuator_v_index, nq + nv)
    if a.friction_model == "lugre" and small_signal:
        # F = -sigma_0 (x - x0) - sigma_1 v on the plant state (module docstring)
        s0, s1 = float(a.bristle_stiffness_n_per_m), float(a.bristle_damping_n_s_per_m)
        S_q = selection_matrix(ap.actuator_q_index, nq + nv)
        x0 = np.zeros(n) if nut_positions_m is None else np.asarray(nut_positions_m, float)
        fr = builder.AddSystem(AffineSystem(np.zeros((0, 0)), np.zeros((0, nq + nv)), np.zeros(0),
                                            np.zeros((n, 0)), -s0 * S_q - s1 * S_v, s0 * x0))
        fr.set_name("lugre_friction_small_signal")
        builder.Connect(ap.plant.get_state_output_port(), fr.get_input_port())
        friction = fr.get_output_port()
        systems.update(lugre_friction=fr)
    elif a.friction_model == "lugre":
        speed = builder.AddSystem(MatrixGain(S_v))
        speed.set_name("nut_speed")
        fr = builder.AddSystem(lugre_system(a))
        fr.set_name("lugre_friction")
        builder.Connect(ap.plant.get_state_output_port(), speed.get_input_port())
        builder.Connect(speed.get_output_port(), fr.get_input_port(0))
        friction = fr.get_output_port(0)
        systems.update(nut_speed=speed, lugre_friction=fr)
    else:
        if small_signal:  # the ramp is left out of linear analyses (module docstring)
            return drive_force
        fc, vs = float(a.coulomb_friction_n), float(a.coulomb_smoothing_speed_m_s)
        # -F_c sat(v / v_s): the nut velocities times -F_c / v_s, clipped at +-F_c.
        gain = builder.AddSystem(MatrixGain(-fc / vs * S_v))
        gain.set_name("coulomb_slope")
        clip = builder.AddSystem(Saturation(np.full(n, -fc), np.full(n, fc)))
        clip.set_name("coulomb_friction")
        builder.Connect(ap.plant.get_state_output_port(), gain.get_input_port())
        builder.Connect(gain.get_output_port(), clip.get_input_port())
        friction = clip.get_output_port()
        systems.update(coulomb_slope=gain, coulomb_friction=clip)
    add = builder.AddSystem(Adder(2, n))
    add.set_name("drive_plus_friction")
    builder.Connect(drive_force, add.get_input_port(0))
    builder.Connect(friction, add.get_input_port(1))
    systems["adder"] = add
    return add.get_output_port()


def add_actuator_drive(builder, ap, *, coulomb: bool = True, small_signal_friction: bool = False,
                       nut_positions_m=None) -> DriveHandles:
    """Add the drive chain of series-elastic plant ``ap`` to ``builder`` and connect it to the plant.

    ``ap`` must be built with ``series_elastic=True`` inside ``builder``. ``coulomb``: include the nut
    friction of ``actuator.friction_model`` (module docstring); ``small_signal_friction`` (with
    ``coulomb=False``): its small-signal equivalent at rest instead, for linear analyses (the lugre model's
    bristle spring, about the nut positions ``nut_positions_m`` (6, m; the operating point), and damper;
    nothing for smoothed_coulomb).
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
        applied = _add_friction(builder, ap, applied, systems, small_signal=False)
    elif small_signal_friction and a.coulomb_friction_n > 0:
        applied = _add_friction(builder, ap, applied, systems, small_signal=True, nut_positions_m=nut_positions_m)
    builder.Connect(applied, ap.plant.get_actuation_input_port())
    return DriveHandles(sat.get_input_port(), applied, to_n.get_output_port(), systems)
