"""Drake linearization of the plant (and its actuator drives) at a state, with the signals of the loop.

One function, :func:`plant_linearization`, used by the exported linear models
(:mod:`antenna_drake.loop_analysis.linear_model`) and the sampled loop model
(:mod:`antenna_drake.loop_analysis.loop`). The diagram holds only C++ systems,
so ``Linearize`` can convert it to AutoDiff.
"""

from __future__ import annotations

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.control.actuators import add_actuator_drive, selection_matrix
from antenna_drake.plant import build_plant

_N = kin.NUM_LEGS


def wrench_from_force_at(p_CCp_W: np.ndarray) -> np.ndarray:
    """(6, 6): [force at the centre of pressure (3), moment (3)] -> wrench about C [F, n]."""
    T = np.zeros((6, 6))
    T[:3, :3] = np.eye(3)
    T[3:, :3] = kin.skew(p_CCp_W)
    T[3:, 3:] = np.eye(3)
    return T


def plant_linearization(ap, positions, velocities, actuator_forces, *, drive_state_n=None):
    """Continuous (A, B, C, D, state_names) of plant ``ap`` (and its drives when series-elastic) at a state.

    Inputs: 6 actuator forces (drive commands, or forces on the leg joints with locked actuators), then
    the wrench about C [F (N), n (N m)] in world. Outputs: encoders (motor-side lengths, m; the leg
    lengths with locked actuators), load-cell forces (N), platform pose (m, rad), leg lengths (m).
    Drive friction enters as its small-signal equivalent at rest (the lugre model's bristle spring and damper;
    the smoothed_coulomb model's ramp is left out: see :mod:`antenna_drake.control.actuators`).
    The model is built anew from ``ap.scenario`` (a Drake diagram with only C++ systems, so
    ``Linearize`` can convert it to AutoDiff); ``ap`` itself is not modified.
    """
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, Demultiplexer, Linearize, MatrixGain


    s = ap.scenario
    se = ap.series_elastic
    b = DiagramBuilder()
    p_ap = build_plant(s, b, series_elastic=se, leg_springs=True)
    plant = p_ap.plant
    nq, nv = plant.num_positions(), plant.num_velocities()
    demux = b.AddSystem(Demultiplexer([_N, 6]))
    to_gen_w = b.AddSystem(MatrixGain(selection_matrix(p_ap.platform_v_index, nv).T))
    b.Connect(demux.get_output_port(1), to_gen_w.get_input_port())
    drive = None
    if se:
        drive = add_actuator_drive(b, p_ap, coulomb=False, small_signal_friction=True,
                                   nut_positions_m=np.asarray(positions, float)[p_ap.actuator_q_index])
        b.Connect(demux.get_output_port(0), drive.command_input)
        b.Connect(to_gen_w.get_output_port(), plant.get_applied_generalized_force_input_port())
    else:  # forces on the leg joints through the generalized-force port (the actuation port clamps at the effort)
        plant.get_actuation_input_port()  # unconnected: fixed to zero below
        to_gen_u = b.AddSystem(MatrixGain(selection_matrix(p_ap.leg_v_index, nv).T))
        add = b.AddSystem(Adder(2, nv))
        b.Connect(demux.get_output_port(0), to_gen_u.get_input_port())
        b.Connect(to_gen_u.get_output_port(), add.get_input_port(0))
        b.Connect(to_gen_w.get_output_port(), add.get_input_port(1))
        b.Connect(add.get_output_port(), plant.get_applied_generalized_force_input_port())
    k_s, c = p_ap.spring_stiffness_n_per_m, s.legs.damping_n_s_per_m
    C = np.zeros((24, nq + nv))
    S = lambda idx: selection_matrix(idx, nq + nv)  # noqa: E731
    C[:6] = S(p_ap.actuator_q_index) if se else S(p_ap.leg_q_index)
    if se:  # the spring joins the nut to B_i: its extension and rate from the platform pose and the nut
        Cq, Cv = p_ap.spring_deflection_jacobian(np.r_[positions, velocities])
        C[6:12] = -k_s * Cq - c * Cv
        C[18:24] = Cq + S(p_ap.actuator_q_index)  # the leg length, joint centre to joint centre
    else:
        C[6:12] = -k_s * S(p_ap.leg_q_index) - c * S(nq + p_ap.leg_v_index)
        C[18:24] = S(p_ap.leg_q_index)
    C[12:18] = S(p_ap.platform_q_index)
    out = b.AddSystem(MatrixGain(C))
    b.Connect(plant.get_state_output_port(), out.get_input_port())
    b.ExportInput(demux.get_input_port(), "forces_and_wrench")
    b.ExportOutput(out.get_output_port(), "signals")
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetPositions(pctx, positions)
    plant.SetVelocities(pctx, velocities)
    if not se:
        plant.get_actuation_input_port().FixValue(pctx, np.zeros(plant.num_actuators()))
    u0 = np.asarray(actuator_forces, float)
    if drive is not None:
        lag = drive.systems["force_loop"]
        lag.set_initial_output_value(lag.GetMyMutableContextFromRoot(ctx), 1e-3 * (
            u0 if drive_state_n is None else np.asarray(drive_state_n, float)))
    diagram.get_input_port(0).FixValue(ctx, np.r_[u0, np.zeros(6)])
    lin = Linearize(diagram, ctx, equilibrium_check_tolerance=1e-3)
    D = np.zeros((24, 12))
    if not se:  # the leg force of a locked actuator includes the applied force
        D[6:12, :6] = np.eye(_N)
    names = list(plant.GetStateNames())
    if drive is not None:
        names += [f"drive_force_{i + 1}_kN" for i in range(_N)]
    return lin.A(), lin.B(), lin.C(), lin.D() + D, names
