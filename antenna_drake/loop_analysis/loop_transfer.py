"""The loop transfer L of the sampled loop, broken where ``antenna-drake loop`` breaks it, as a linear model.

``loop_break="legN"`` (N = 1..6, numbered as ``loop`` reports ``worst_leg``): the loop of leg N cut at its drive
command with the other five closed (:func:`antenna_drake.loop_analysis.loop.leg_loop`), single input and output:

* input ``drive_command_N`` (N): what reaches leg N's drive;
* output ``negated_force_command_N`` (N): minus what the controller commands leg N, so that the loop closes with
  negative unit feedback, ``feedback(L, 1)``, and the classical gain and phase margins of L are ``loop``'s.

``loop_break="drives"``: all six drive commands cut at once, L (6 x 6) from the six drive inputs to the six negated
commands; ``feedback(L, eye(6))`` is the closed loop, and closing five of its loops gives the loop of the sixth.

The states are those of the closed-loop export (plant and drives, sensor delay line, controller), named and scaled
the same way; the model is discrete (``Ts`` the control period).
"""

from __future__ import annotations

import math
import re

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.config.scenario import scenario_to_yaml
from antenna_drake.loop_analysis import loop as lp
from antenna_drake.loop_analysis.linear_model import (
    LinearModel,
    loop_state_labels,
    power_of_ten_scaling,
    scaled,
)

_N = kin.NUM_LEGS
LOOP_BREAKS = ("drives", *(f"leg{i + 1}" for i in range(_N)))


def parse_loop_break(text: str) -> int | None:
    """None for ``drives``, the zero-based leg for ``legN`` (N = 1..6); ValueError otherwise."""
    t = str(text).strip().lower()
    if t == "drives":
        return None
    m = re.fullmatch(r"leg([1-9][0-9]*)", t)
    if m is None or not 1 <= int(m.group(1)) <= _N:
        raise ValueError(f"--loop-break {text}: allowed values are drives, leg1 ... leg{_N} (legs numbered as "
                         "antenna-drake loop reports worst_leg)")
    return int(m.group(1)) - 1


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def loop_transfer_model(scenario, X=None, controller=None, *, loop_break: str = "drives") -> LinearModel:
    """The loop transfer L at pose X (default home), see the module docstring; ValueError for a bad break."""

    leg = parse_loop_break(loop_break)
    X = scenario.home_pose if X is None else np.asarray(X, float)
    cl, ctx, setup = lp.build_loop_model(scenario, controller, pose=X)
    dl = lp.discrete_loop(cl, ctx)
    states, state_units = loop_state_labels(cl, dl)
    if leg is None:
        A_cl, _, B_v, _, C_u = dl.matrices()
        A, B, C = A_cl - B_v @ C_u, B_v, -C_u  # every drive command cut: x+ = A_cl x - B_v (C_u x) + B_v v
        legs = list(range(_N))
        inputs = [f"drive_command_{i + 1}" for i in legs]
        outputs = [f"negated_force_command_{i + 1}" for i in legs]
        how = ("The closed loop is feedback(L, eye(6)); loop-at-a-time or disk margins (MATLAB diskmargin(L), "
               "control.disk_margins per loop) of each leg; the classical margins of one leg: export "
               "--loop-break legN.")
    else:
        A, B, C, _ = lp.leg_loop(dl, leg)
        legs = [leg]
        inputs, outputs = [f"drive_command_{leg + 1}"], [f"negated_force_command_{leg + 1}"]
        how = ("The closed loop is feedback(L, 1). Margins: MATLAB/Octave margin(sys), allmargin(sys); "
               "python-control: w = 2*pi*frequency_hz; control.stability_margins(control.frd(sys, w)) and "
               "control.disk_margins(sys, w) (python-control's stability_margins(sys) on the state-space object "
               "goes through a transfer-function polynomial, which loses the answer at this order).")
    D = np.zeros((C.shape[0], B.shape[1]))
    scale = power_of_ten_scaling(A)
    A, B, C = scaled(A, B, C, scale)
    margins = {f"leg{i + 1}": {k: _finite(v) for k, v in lp.margins(dl, i).items() if isinstance(v, float)}
               for i in legs}
    f_hz = np.geomspace(0.01, 0.5 / dl.T * (1 - 1e-6), 2000)
    info = {"loop_break": "drives" if leg is None else f"leg{leg + 1}",
            "broken_at": "the drive command (actuator force command) of "
                         + ("every leg" if leg is None else f"leg {leg + 1}, the other five legs' loops closed"),
            "sign_convention": "negative feedback: the outputs are minus the controller's force commands",
            "closed_loop": "feedback(L, eye(6))" if leg is None else "feedback(L, 1)",
            "how_to_use": how,
            "frequency_hz": f_hz.tolist(),
            "margins_by_antenna_drake_loop": margins}
    op = {"pose": X, "control_period_s": dl.T, **setup, "controller": type(cl.controller).__name__}
    what = "all six drive commands" if leg is None else f"the drive command of leg {leg + 1}"
    return LinearModel(A, B, C, D, dl.T, inputs, ["N"] * len(inputs), outputs, ["N"] * len(outputs), states,
                       "loop_transfer", "free", op, scenario_to_yaml(scenario),
                       f"antenna-drake loop transfer L of scenario {scenario.name} ({type(cl.controller).__name__}) at "
                       f"pose {np.round(X, 6).tolist()} (m, rad), broken at {what}; {info['closed_loop']} is the "
                       f"closed loop",
                       state_units=state_units, state_scaling=scale, loop_break=info)
