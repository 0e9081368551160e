"""Linear state-space models of the mount with named, unit-annotated signals, for MATLAB and python-control.

:func:`open_loop_model` linearizes the plant at a static equilibrium (Drake
``Linearize``):

* free actuators (series-elastic legs, the closed loop's plant): the
  MultibodyPlant with the drives; inputs are the drives' force commands;
* locked actuators (the modal model of Tables 3-4): the legs' springs rest at
  the home length; inputs are forces on the leg joints.

Both have the disturbance inputs of a wind load: a force at the centre of
pressure and a moment (world frame), and the outputs platform pose, pointing
error, leg lengths, load-cell (leg) forces and, with free actuators, the motor
encoders. :func:`closed_loop_model` is the sampled loop of
:mod:`antenna_drake.loop_analysis.loop` (discrete, ``sample_time_s`` the control
period) with inputs added to the drive commands and the wind inputs, and
outputs the controller's commands, pose and pointing error.

:meth:`LinearModel.save` writes ``.mat`` (``load FILE; sys = ss(A, B, C, D)``
or ``ss(A, B, C, D, Ts)`` when ``Ts > 0``), ``.npz`` or ``.json``, each with
the names, units, operating point and the scenario YAML.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.analysis import equilibrium as eqm
from antenna_drake.config.scenario import scenario_to_yaml
from antenna_drake.control.diagram import with_closed_loop_bushing, with_structural_damping
from antenna_drake.loop_analysis import loop as lp
from antenna_drake.loop_analysis.linearization import plant_linearization, wrench_from_force_at
from antenna_drake.outputs.files import atomic_write_bytes, atomic_write_text
from antenna_drake.outputs.formats import to_json
from antenna_drake.plant import build_plant

FORMATS = (".mat", ".npz", ".json")
_N = kin.NUM_LEGS


@dataclasses.dataclass
class LinearModel:
    """x' = A x + B u, y = C x + D u (continuous, ``sample_time_s == 0``) or x[k+1] = ... (discrete)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    sample_time_s: float
    input_names: list[str]
    input_units: list[str]
    output_names: list[str]
    output_units: list[str]
    state_names: list[str]
    kind: str  # "open_loop" or "closed_loop"
    actuators: str  # "free" or "locked"
    operating_point: dict
    scenario_yaml: str
    description: str
    #: unit of each state (before scaling); see :func:`state_units_of`.
    state_units: list[str] = dataclasses.field(default_factory=list)
    #: x_physical = state_scaling * x (elementwise): the stored states are scaled to comparable magnitudes.
    state_scaling: np.ndarray | None = None
    #: where and in which axes each disturbance input acts (see :func:`disturbance_inputs`).
    disturbance_inputs: dict = dataclasses.field(default_factory=dict)
    #: for a loop transfer (``kind == "loop_transfer"``): where the loop is broken, how to close it, margins.
    loop_break: dict = dataclasses.field(default_factory=dict)

    def poles(self) -> list[dict]:
        """Eigenvalues as (frequency_hz, damping_ratio); discrete ones mapped by s = log(z) / T."""
        lam = np.linalg.eigvals(self.A).astype(complex)
        if self.sample_time_s > 0:
            lam = lam[np.abs(lam) > 1e-12]
            lam = np.log(lam) / self.sample_time_s
        lam = lam[lam.imag >= -1e-9]
        w = np.abs(lam)
        out = [{"frequency_hz": float(wi / (2 * np.pi)),
                "damping_ratio": float(-li.real / wi) if wi > 0 else 1.0} for li, wi in zip(lam, w)]
        return sorted(out, key=lambda p: p["frequency_hz"])

    def summary(self) -> dict:
        return {"kind": self.kind, "actuators": self.actuators, "sample_time_s": self.sample_time_s,
                "num_states": int(self.A.shape[0]), "num_inputs": int(self.B.shape[1]),
                "num_outputs": int(self.C.shape[0]), "input_names": self.input_names, "input_units": self.input_units,
                "output_names": self.output_names, "output_units": self.output_units,
                "operating_point": self.operating_point, "poles": self.poles()}

    def labels(self) -> dict:
        """``InputName``, ``OutputName``, ``StateName``: one-based names with their unit, ``name [unit]``.

        A scaled state's unit carries its scale: ``[1e-06 m]`` is a state counted in micrometres.
        """
        scale = np.ones(len(self.state_names)) if self.state_scaling is None else self.state_scaling
        units = self.state_units or ["1"] * len(self.state_names)
        return {"InputName": [f"{n} [{u}]" for n, u in zip(self.input_names, self.input_units)],
                "OutputName": [f"{n} [{u}]" for n, u in zip(self.output_names, self.output_units)],
                "StateName": [f"{n} [{u}]" if k == 1.0 else f"{n} [{k:g} {u}]"
                              for n, u, k in zip(self.state_names, units, scale)]}

    def as_dict(self) -> dict:
        n = len(self.state_names)
        return {"A": self.A, "B": self.B, "C": self.C, "D": self.D, "Ts": self.sample_time_s,
                "input_names": self.input_names, "input_units": self.input_units, "output_names": self.output_names,
                "output_units": self.output_units, "state_names": self.state_names,
                "state_units": self.state_units or ["1"] * n,
                "state_scaling": np.ones(n) if self.state_scaling is None else self.state_scaling,
                **self.labels(), "kind": self.kind,
                "actuators": self.actuators, "operating_point": self.operating_point,
                "disturbance_inputs": self.disturbance_inputs, "loop_break": self.loop_break,
                "usage": usage_text(self), "scenario_yaml": self.scenario_yaml, "description": self.description}

    def save(self, path: str | Path) -> Path:
        """Write the model by the file's extension (.mat, .npz, .json), atomically."""
        path = Path(path)
        ext = path.suffix.lower()
        if ext not in FORMATS:
            raise ValueError(f"--out {path}: unknown extension '{path.suffix}'; allowed: {', '.join(FORMATS)}")
        d = self.as_dict()
        if ext == ".json":
            return atomic_write_text(path, to_json(d) + "\n")
        import io

        buf = io.BytesIO()
        if ext == ".npz":
            np.savez_compressed(buf, **{k: (np.asarray(to_json(v, indent=None)) if isinstance(v, dict)
                                            else np.asarray(v)) for k, v in d.items()})
        else:
            import scipy.io

            op = {k: np.asarray(v, float) for k, v in self.operating_point.items() if not isinstance(v, str)}
            cells = ("input_names", "input_units", "output_names", "output_units", "state_names", "state_units",
                     "InputName", "OutputName", "StateName")
            # names as cell arrays of char (row cells, as ss(..., 'InputName', InputName) takes them)
            mat = {**{k: np.asarray(v, float) for k, v in d.items() if k in ("A", "B", "C", "D", "Ts")},
                   **{k: _cell(d[k]) for k in cells},
                   "state_scaling": np.asarray(d["state_scaling"], float),
                   "kind": self.kind, "actuators": self.actuators, "operating_point": op,
                   "disturbance_inputs": _mat_struct(self.disturbance_inputs),
                   "loop_break": _mat_struct(self.loop_break), "usage": d["usage"],
                   "scenario_yaml": self.scenario_yaml, "description": self.description}
            scipy.io.savemat(buf, mat, do_compression=True, oned_as="column")
        return atomic_write_bytes(path, buf.getvalue())


def _cell(names) -> np.ndarray:
    """A list of str as a MATLAB cell array of char (column, one name per row)."""
    c = np.empty((len(names), 1), dtype=object)
    for i, n in enumerate(names):
        c[i, 0] = str(n)
    return c


def _mat_struct(d: dict) -> dict:
    """A JSON-ready dict for savemat: lists of str as cell arrays, lists of dicts as cell arrays of structs."""
    out: dict = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out[k] = _mat_struct(v)
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, str) for x in v):
            out[k] = _cell(v)
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, dict) for x in v):
            c = np.empty((len(v), 1), dtype=object)
            for i, x in enumerate(v):
                c[i, 0] = _mat_struct(x)
            out[k] = c
        elif v is None:
            out[k] = np.zeros((0, 0))
        else:
            out[k] = v
    return out


def usage_text(model: LinearModel) -> str:
    """How to load the file in MATLAB / Octave and python-control (stored in every file as ``usage``)."""
    ts = ", Ts" if model.sample_time_s > 0 else ""
    mat = (f"MATLAB/Octave: load FILE.mat; sys = ss(A, B, C, D{ts}, 'InputName', InputName, 'OutputName', "
           f"OutputName, 'StateName', StateName);")
    py = ("python-control: d = scipy.io.loadmat('FILE.mat', simplify_cells=True) (or numpy.load / json); "
          "sys = control.ss(d['A'], d['B'], d['C'], d['D']" + (", d['Ts']" if ts else "") + ");")
    text = [mat, py, "x_physical = state_scaling .* x (states scaled to comparable magnitudes)."]
    if model.kind == "loop_transfer":
        text.append(model.loop_break.get("how_to_use", ""))
    return " ".join(t for t in text if t)


#: Drake's state-name suffixes -> unit (qx: an angle, x: a position, wx: an angular rate, vx / v: a speed).
def state_units_of(names) -> list[str]:
    """The SI unit of each plant state from its Drake name (``..._qx`` rad, ``..._x`` m, ``..._wx`` rad/s,
    ``..._v`` m/s, ``drive_force_i_kN`` kN)."""
    out = []
    for n in names:
        tail = str(n).rsplit("_", 1)[-1]
        if tail == "kN":
            out.append("kN")
        elif tail.startswith("q"):
            out.append("rad")
        elif tail.startswith("w"):
            out.append("rad/s")
        elif tail.startswith("v"):
            out.append("m/s")
        elif tail in ("x", "y", "z"):
            out.append("m")
        else:
            out.append("1")
    return out


def power_of_ten_scaling(A: np.ndarray) -> np.ndarray:
    """Diagonal state scaling s (x = s * x_scaled) that balances A (rows and columns of comparable norm),
    each entry rounded to a power of ten so that a scaled state reads in a decimal multiple of its unit."""
    import scipy.linalg

    n = A.shape[0]
    if n == 0:
        return np.ones(0)
    _, T = scipy.linalg.matrix_balance(np.asarray(A, float), permute=False)
    return 10.0 ** np.round(np.log10(np.diag(T)))


def scaled(A, B, C, s):
    """(A, B, C) in the scaled states x = s * x_scaled: A_s = S^-1 A S, B_s = S^-1 B, C_s = C S."""
    return (A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :])


def disturbance_inputs(center_of_pressure_m, X, first_input: int) -> dict:
    """Where the wind inputs act: a force at the centre of pressure (given in the platform frame P, components in
    world axes W) and a moment about the platform centre C (world axes); ``first_input`` one-based."""
    p = [float(v) for v in np.asarray(center_of_pressure_m, float)]
    R = kin.rpy_to_rotation(np.asarray(X, float)[3:])
    return {"inputs": list(range(first_input, first_input + 6)),
            "point_p_CCp_P_m": p,
            "point_p_CCp_W_m": [float(v) for v in R @ np.asarray(p)],
            "force_axes": "world (W): x, y horizontal, z up",
            "moment_about": "platform centre C", "moment_axes": "world (W)",
            "description": (f"inputs {first_input}-{first_input + 2}: force (N) on the platform at the centre of "
                            f"pressure Cp, p_CCp_P = {p} m from the platform centre C in platform axes (up the dish "
                            f"axis), components in world axes; inputs {first_input + 3}-{first_input + 5}: moment "
                            f"(N m) about C in world axes. A force at Cp also makes the moment p_CCp_W x F about C: "
                            f"the static compliance to a force at C itself is not this input's DC gain.")}


def load(path: str | Path) -> dict:
    """Read a saved model back (.npz, .json or .mat) as a dict with A, B, C, D, Ts and the names."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext == ".json":
        d = json.loads(path.read_text())
        return {**d, **{k: np.asarray(d[k], float) for k in ("A", "B", "C", "D")}}
    if ext == ".npz":
        z = np.load(path, allow_pickle=False)
        out = {k: (z[k] if z[k].dtype.kind in "fc" else z[k].tolist()) for k in z.files}
        for k in ("operating_point", "disturbance_inputs", "loop_break"):  # dicts are stored as JSON text
            if k in out:
                out[k] = json.loads(out[k])
        return out
    import scipy.io

    m = scipy.io.loadmat(path, simplify_cells=True)
    return {k: m[k] for k in m if not k.startswith("__")}


# ----------------------------------------------------------------------
# Building
# ----------------------------------------------------------------------
def _signal_names(se: bool):
    inputs = ([f"actuator_force_command_{i + 1}" if se else f"actuator_force_{i + 1}" for i in range(_N)]
              + ["disturbance_force_x", "disturbance_force_y", "disturbance_force_z",
                 "disturbance_moment_x", "disturbance_moment_y", "disturbance_moment_z"])
    in_units = ["N"] * 9 + ["N m"] * 3
    outputs = ([f"encoder_length_{i + 1}" if se else f"leg_length_{i + 1}" for i in range(_N)]
               + [f"load_cell_force_{i + 1}" for i in range(_N)]
               + ["platform_x", "platform_y", "platform_z", "platform_roll", "platform_pitch", "platform_yaw"]
               + [f"joint_distance_{i + 1}" for i in range(_N)]
               + ["pointing_error_roll", "pointing_error_pitch", "pointing_error_yaw"])
    out_units = ["m"] * 6 + ["N"] * 6 + ["m"] * 3 + ["rad"] * 3 + ["m"] * 6 + ["rad"] * 3
    return inputs, in_units, outputs, out_units


def open_loop_model(scenario, X=None, *, actuators: str | None = None, center_of_pressure_m=(0.0, 0.0, 0.25),
                    structural_damping_ratio: float = 0.02) -> LinearModel:
    """The plant linearized at the static equilibrium at pose X (default home); see the module docstring.

    ``actuators``: "free" (series-elastic legs, as simulated: the closed-loop bushing, the structural
    damping; docs/leg_model.md) or "locked" (the modal model, the scenario's own bushings);
    default from ``scenario.leg_model``.
    """

    actuators = actuators or ("free" if scenario.leg_model == "series_elastic" else "locked")
    if actuators not in ("free", "locked"):
        raise ValueError(f"actuators = {actuators!r}: allowed values are free, locked")
    X = scenario.home_pose if X is None else np.asarray(X, float)
    se = actuators == "free"
    s = scenario
    if se:
        s, _ = with_closed_loop_bushing(s)
        s, _ = with_structural_damping(s, structural_damping_ratio)
    ap = build_plant(s, series_elastic=se)
    ctx = ap.plant.CreateDefaultContext()
    eq = eqm.solve_equilibrium(ap, ctx, X)
    A, B, C, D, names = plant_linearization(ap, ap.plant.GetPositions(ctx), np.zeros(ap.plant.num_velocities()),
                                            eq.actuator_forces_n)
    T = wrench_from_force_at(kin.rpy_to_rotation(X[3:]) @ np.asarray(center_of_pressure_m, float))
    B = np.hstack([B[:, :6], B[:, 6:] @ T])
    D = np.hstack([D[:, :6], D[:, 6:] @ T])
    C = np.vstack([C, -C[15:18]])
    D = np.vstack([D, -D[15:18]])
    inputs, in_units, outputs, out_units = _signal_names(se)
    op = {"pose": X, "actuator_forces_n": eq.actuator_forces_n, "leg_forces_n": eq.leg_forces_n,
          "state": ap.plant.GetPositionsAndVelocities(ctx), "center_of_pressure_m": np.asarray(center_of_pressure_m),
          "bushing_stiffness_n_per_m": s.bushing.force_stiffness_n_per_m}
    return LinearModel(A, B, C, D, 0.0, inputs, in_units, outputs, out_units, names, "open_loop", actuators, op,
                       scenario_to_yaml(scenario),
                       f"antenna-drake open-loop plant of scenario {scenario.name}, {actuators} actuators, "
                       f"linearized at pose {np.round(X, 6).tolist()} (m, rad)",
                       state_units=state_units_of(names),
                       disturbance_inputs=disturbance_inputs(center_of_pressure_m, X, _N + 1))


def closed_loop_model(scenario, X=None, controller=None, *, center_of_pressure_m=(0.0, 0.0, 0.25)) -> LinearModel:
    """The sampled closed loop at pose X (discrete, Ts = control period), see :mod:`antenna_drake.loop_analysis.loop`.

    Inputs: additive drive-command disturbances (6, N), disturbance force at the centre of pressure and
    moment (world). Outputs: the controller's commands (6, N), platform pose (6), pointing error (3).
    """

    X = scenario.home_pose if X is None else np.asarray(X, float)
    cl, ctx, setup = lp.build_loop_model(scenario, controller, pose=X)
    dl = lp.discrete_loop(cl, ctx)
    A, B_w, B_v, C_pose, C_u = dl.matrices()
    T = wrench_from_force_at(kin.rpy_to_rotation(X[3:]) @ np.asarray(center_of_pressure_m, float))
    B = np.hstack([B_v, B_w @ T])
    C = np.vstack([C_u, C_pose, -C_pose[3:]])
    D = np.zeros((C.shape[0], B.shape[1]))
    states, state_units = loop_state_labels(cl, dl)
    scale = power_of_ten_scaling(A)
    A, B, C = scaled(A, B, C, scale)
    inputs = [f"drive_command_disturbance_{i + 1}" for i in range(_N)] + _signal_names(True)[0][6:]
    in_units = ["N"] * 9 + ["N m"] * 3
    outputs = ([f"actuator_force_command_{i + 1}" for i in range(_N)]
               + ["platform_x", "platform_y", "platform_z", "platform_roll", "platform_pitch", "platform_yaw"]
               + ["pointing_error_roll", "pointing_error_pitch", "pointing_error_yaw"])
    out_units = ["N"] * 6 + ["m"] * 3 + ["rad"] * 6
    op = {"pose": X, "control_period_s": dl.T, **setup,
          "center_of_pressure_m": np.asarray(center_of_pressure_m),
          "controller": type(cl.controller).__name__}
    return LinearModel(A, B, C, D, dl.T, inputs, in_units, outputs, out_units, states, "closed_loop", "free", op,
                       scenario_to_yaml(scenario),
                       f"antenna-drake sampled closed loop of scenario {scenario.name} "
                       f"({type(cl.controller).__name__}) at pose {np.round(X, 6).tolist()} (m, rad); the loop of "
                       f"leg i broken at its drive command is L_i = -T_ii / (1 + T_ii) with T_ii from "
                       f"drive_command_disturbance_i to actuator_force_command_i (or export it with "
                       f"antenna-drake linearize --closed-loop --loop-break legN)",
                       state_units=state_units, state_scaling=scale,
                       disturbance_inputs=disturbance_inputs(center_of_pressure_m, X, _N + 1))


def loop_state_labels(closed_loop, dl) -> tuple[list[str], list[str]]:
    """One-based names and units of the sampled loop's states: plant (Drake's names) and drives, the sensor delay
    line (L blocks of the 12 readings, oldest first), the controller (its ``state_labels()`` when it has one)."""
    plant = closed_loop.plant.plant
    names = list(plant.GetStateNames())
    units = state_units_of(names) + ["kN"] * _N
    names += [f"drive_force_{i + 1}" for i in range(_N)]
    n_p, n_z, n_c = dl.sizes
    if len(names) != n_p:  # the linearization's plant is built like the loop's; a mismatch would mislabel
        names = [f"plant_state_{i + 1}" for i in range(n_p)]
        units = ["1"] * n_p
    readings = ([(f"encoder_length_{i + 1}", "m") for i in range(_N)]
                + [(f"load_cell_force_{i + 1}", "N") for i in range(_N)])
    for k in range(n_z // len(readings)):
        age = n_z // len(readings) - k  # oldest first
        names += [f"sensor_delay_{age}_{r}" for r, _ in readings]
        units += [u for _, u in readings]
    labels = getattr(closed_loop.controller, "state_labels", None)
    ctrl = list(labels()) if callable(labels) else []
    if len(ctrl) != n_c:
        ctrl = [(f"force_command_{i + 1}", "N") for i in range(min(6, n_c))] + \
               [(f"state_{i + 1}", "1") for i in range(6, n_c)]
    names += [f"controller_{n}" for n, _ in ctrl]
    units += [u for _, u in ctrl]
    return names, units
