"""Whole-scenario metrics for uncertainty studies, evaluated on the sweep engine.

Each metric computes named columns from one scenario (a Monte Carlo draw or a
finite-difference point) and the study parameters of that draw. They subclass
:class:`antenna_drake.sweep.Metric`, so :func:`antenna_drake.sweep.evaluate_samples`
runs them on local processes or a Dask cluster; a scenario group's value is
broadcast to its samples (the metrics do not depend on the sample pose).

Study parameters (quantities that are not scenario fields, such as the swing
period) reach a metric through :meth:`StudyMetric.with_study_table`: a table
from each draw's scenario-parameter values to its study values, shipped with
the metric to the workers (the sweep engine passes a metric only the
scenario and the poses).

Metrics
-------
:class:`ModalCasesMetric`     natural frequencies and harmonic-response peaks at given poses and leg stiffnesses
:class:`SwingForcesMetric`    maximum actuator force per leg along roll/pitch swings, per load case
:class:`ReachableRangeMetric` reachable roll and pitch from the home pose
:class:`ClosedLoopMetric`     closed-loop tracking metrics of a maneuver (:func:`closed_loop_metrics`)
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake import motion
from antenna_drake.analysis.frf import harmonic_response
from antenna_drake.analysis.modal import ModalAnalyser
from antenna_drake.config.model_error import ModelErrorConfig
from antenna_drake.config.run import SimulationConfig
from antenna_drake.config.sensors import SensorsConfig
from antenna_drake.control.simulate import simulate_closed_loop
from antenna_drake.kinematics import pose_from_rpy_deg, reachable_angle_range_deg
from antenna_drake.loads import add_load, block_load, replace_payload_mass
from antenna_drake.parameters import get_parameter
from antenna_drake.sweep import Metric
from antenna_drake.uncertainty.model_error import STUDY_PARAMETERS, model_error_from_values


def scenario_key(scenario, names) -> tuple:
    """The values of registry parameters ``names`` in ``scenario`` (exact floats), the key of a study table."""
    return tuple(float(get_parameter(scenario, n)) for n in names)


class StudyMetric(Metric):
    """A metric of a whole scenario with study parameters (module docstring).

    Subclasses set :attr:`columns` and :attr:`study_parameters` (name ->
    nominal value) and implement :meth:`compute`.
    """

    name = "study"
    study_parameters: dict[str, float]

    def __init__(self):
        self.study_parameters = {}
        self._key_names: tuple[str, ...] = ()
        self._table: dict[tuple, tuple] = {}

    def compute(self, scenario, values: dict[str, float]) -> dict[str, float]:  # pragma: no cover
        raise NotImplementedError

    def with_study_table(self, key_names, table: dict[tuple, tuple]) -> StudyMetric:
        """A copy that looks up its study values by the scenario's values of ``key_names``."""
        m = copy.copy(self)
        m._key_names, m._table = tuple(key_names), dict(table)
        return m

    def values_for(self, scenario) -> dict[str, float]:
        values = dict(self.study_parameters)
        if self._table:
            found = self._table.get(scenario_key(scenario, self._key_names))
            if found is None:
                raise KeyError("no study values for this scenario (study table key not found)")
            values.update(zip(self.study_parameters, found))
        return values

    def evaluate(self, ctx, X):
        out = self.compute(ctx.scenario, self.values_for(ctx.scenario))
        n = X.shape[0]
        return {c: np.full(n, float(out.get(c, math.nan))) for c in self.columns}


@dataclasses.dataclass(frozen=True)
class ModalCase:
    """A pose (roll and pitch from home, deg) and a leg stiffness (N/m; None: the scenario's)."""

    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    leg_stiffness_n_per_m: float | None = None


class ModalCasesMetric(StudyMetric):
    """Natural frequencies (Hz) and optionally harmonic-response peaks at each :class:`ModalCase`.

    Columns per case k: ``c{k}_f{j}_hz`` (j = 1..num_modes); with ``harmonic``
    (keyword arguments of :func:`antenna_drake.analysis.frf.harmonic_response`,
    e.g. amplitude, damping ratio, range) per direction d in x, y, z:
    ``c{k}_{d}_peak_mm``, ``c{k}_{d}_peak_hz`` (exact peak) and
    ``c{k}_{d}_grid_mm``, ``c{k}_{d}_grid_hz`` (the logarithmic comparison grid).
    """

    name = "modal_cases"

    def __init__(self, cases, num_modes: int = 6, method: str = "linearize", harmonic: dict | None = None):
        super().__init__()
        self.cases = [c if isinstance(c, ModalCase) else ModalCase(*c) for c in cases]
        self.num_modes, self.method = int(num_modes), str(method)
        self.harmonic = None if harmonic is None else dict(harmonic)
        cols = []
        for k in range(len(self.cases)):
            cols += [f"c{k}_f{j + 1}_hz" for j in range(self.num_modes)]
            if self.harmonic is not None:
                cols += [f"c{k}_{d}_{q}" for d in "xyz" for q in ("peak_mm", "peak_hz", "grid_mm", "grid_hz")]
        self.columns = tuple(cols)

    def compute(self, scenario, values):

        an = ModalAnalyser(scenario)
        out = {}
        for k, c in enumerate(self.cases):
            X = pose_from_rpy_deg(c.roll_deg, c.pitch_deg, 0.0, an.home_pose)
            r = an.analyse(X, leg_stiffness=c.leg_stiffness_n_per_m, method=self.method)
            for j in range(self.num_modes):
                out[f"c{k}_f{j + 1}_hz"] = float(r.frequencies_hz[j])
            if self.harmonic is not None:
                h = harmonic_response(r, num_frequencies=2, **self.harmonic)
                for i, d in enumerate("xyz"):
                    out[f"c{k}_{d}_peak_mm"] = float(h.peak_amplitude_mm[i])
                    out[f"c{k}_{d}_peak_hz"] = float(h.peak_frequency_hz[i])
                    out[f"c{k}_{d}_grid_mm"] = float(h.grid_peak_amplitude_mm[i])
                    out[f"c{k}_{d}_grid_hz"] = float(h.grid_peak_frequency_hz[i])
        return out


@dataclasses.dataclass(frozen=True)
class SwingCase:
    """One swing and load case of :class:`SwingForcesMetric`.

    motion "roll" or "pitch"; amplitude_deg; shape "sine" or "ramp"
    (:class:`antenna_drake.motion.SwingProfile`); load_kg (0: the scenario as
    it is); load_semantics "add" (a uniform block added to the payload, its
    centre of mass at the study parameter ``added_load_com_z_m`` above C) or
    "replace" (:func:`antenna_drake.loads.replace_payload_mass`).
    """

    motion: str = "roll"
    amplitude_deg: float = 20.0
    shape: str = "sine"
    load_kg: float = 0.0
    load_semantics: str = "add"


class SwingForcesMetric(StudyMetric):
    """Largest absolute actuator force per leg (N) along each :class:`SwingCase` (closed-form model).

    Columns per case k: ``c{k}_leg{i}_n`` (i = 1..6, the scenario's leg
    numbering) and ``c{k}_max_n``. Study parameters: ``swing_period_s``
    (period T of the swing, s) and ``added_load_com_z_m`` (centre-of-mass
    height of an added load above C, m).
    """

    name = "swing_forces"

    def __init__(self, cases, swing_period_s: float, added_load_com_z_m: float, num_samples: int = 201):
        super().__init__()
        self.cases = [c if isinstance(c, SwingCase) else SwingCase(**c) for c in cases]
        self.study_parameters = {"swing_period_s": float(swing_period_s),
                                 "added_load_com_z_m": float(added_load_com_z_m)}
        self.num_samples = int(num_samples)
        self.columns = tuple(f"c{k}_{c}" for k in range(len(self.cases))
                             for c in [*(f"leg{i + 1}_n" for i in range(kin.NUM_LEGS)), "max_n"])

    def compute(self, scenario, values):

        out = {}
        for k, c in enumerate(self.cases):
            sc = scenario
            if c.load_kg > 0 and c.load_semantics == "add":
                sc = add_load(scenario, block_load(c.load_kg, com_height_m=values["added_load_com_z_m"]))
            elif c.load_semantics == "replace":
                sc = replace_payload_mass(scenario, c.load_kg)[0]
            prof = motion.SwingProfile(c.motion, c.amplitude_deg, values["swing_period_s"], c.shape)
            r = motion.force_study(sc, prof, None, self.num_samples)
            for i in range(kin.NUM_LEGS):
                out[f"c{k}_leg{i + 1}_n"] = float(r.max_abs_force_n[i])
            out[f"c{k}_max_n"] = float(np.max(r.max_abs_force_n))
        return out


class ReachableRangeMetric(StudyMetric):
    """Reachable roll and pitch from the home pose (deg; stroke, joint angles, conditioning; search limit 60 deg)."""

    name = "reachable_range"
    columns = ("roll_min_deg", "roll_max_deg", "pitch_min_deg", "pitch_max_deg")

    def __init__(self, limit_deg: float = 60.0, resolution_deg: float = 0.01):
        super().__init__()
        self.limit_deg, self.resolution_deg = float(limit_deg), float(resolution_deg)

    def compute(self, scenario, values):
        g = scenario.geometry()
        out = {}
        for axis, nm in enumerate(("roll", "pitch")):
            lo, hi = reachable_angle_range_deg(g, axis, self.limit_deg, self.resolution_deg)
            out[f"{nm}_min_deg"], out[f"{nm}_max_deg"] = lo, hi
        return out


#: Columns of :func:`closed_loop_metrics`.
CLOSED_LOOP_COLUMNS = ("max_boresight_error_deg", "max_tracking_error_deg", "max_position_error_m",
                       "max_actuator_force_n")


def closed_loop_metrics(scenario, maneuver="paper", duration_s: float | None = None,
                        controller_scenario=None, *, wind=None, sensors=None, model_error=None) -> dict[str, float]:
    """Closed-loop metrics of the plant ``scenario`` flying ``maneuver`` (a name or a Maneuver).

    The one place that runs the loop here.

    ``simulate``'s default closed loop (series-elastic legs, sensors, the cascade controller) on the
    plant ``scenario``. The controller is designed for ``controller_scenario`` (default: the plant
    itself): its gains, derived from that scenario's modes, and its model both come from it, as for a
    controller designed for the assumed values flying the drawn mechanism; ``model_error`` (a
    :class:`~antenna_drake.config.model_error.ModelErrorConfig`, default none) is applied over it.
    ``wind``: a :class:`~antenna_drake.config.wind.WindConfig` (default none); ``sensors``: a
    :class:`~antenna_drake.config.sensors.SensorsConfig` (default: noise on, seed 0). The boresight error
    is the run summary's (about the scenario's boresight axis).
    """

    cfg = SimulationConfig(duration_s=duration_s, wind=wind, sensors=SensorsConfig() if sensors is None else sensors,
                           model_error=ModelErrorConfig() if model_error is None else model_error)
    r = simulate_closed_loop(scenario, maneuver, cfg, controller_scenario=controller_scenario)
    sm = r.summary
    return {"max_boresight_error_deg": float(sm["max_boresight_error_deg"]),
            "max_tracking_error_deg": float(sm["max_tracking_error_deg"]),
            "max_position_error_m": float(sm["max_position_error_m"]),
            "max_actuator_force_n": float(sm["max_actuator_force_n"])}


class ClosedLoopMetric(StudyMetric):
    """The :func:`closed_loop_metrics` of each drawn plant, the controller's model ``controller_scenario``
    (None: each plant's own) with the draw's model error (the ``model_error_*`` study parameters of
    :mod:`antenna_drake.uncertainty.model_error`). Seconds per evaluation."""

    name = "closed_loop"
    columns = CLOSED_LOOP_COLUMNS

    def __init__(self, maneuver: str = "paper", duration_s: float | None = None, controller_scenario=None):
        super().__init__()
        self.maneuver, self.duration_s = str(maneuver), duration_s
        self.controller_scenario = controller_scenario
        self.study_parameters = {k: float(p.nominal) for k, p in STUDY_PARAMETERS.items()}

    def compute(self, scenario, values):
        return closed_loop_metrics(scenario, self.maneuver, self.duration_s, self.controller_scenario,
                                   model_error=model_error_from_values(values))
