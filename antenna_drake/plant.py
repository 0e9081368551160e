"""Drake model of the mechanism: a continuous-time MultibodyPlant from SDFormat.

:func:`build_plant` parses the scenario's SDFormat model (the committed
``sdf/antenna_6ups.sdf`` or ``sdf/antenna_6ups_series_elastic.sdf`` when they
describe the scenario, otherwise one generated on the fly), gives the
platform roll-pitch-yaw floating coordinates (``RpyFloatingJoint``), adds the
payload and the legs' ``PrismaticSpring`` s, and finalizes the plant.

Two leg models:

* locked actuators (``series_elastic=False``, the modal model): 24 degrees of
  freedom (6 platform, 6 x (2 universal + 1 prismatic)); each leg's
  prismatic joint ``leg_i`` carries the axial spring, resting at the home
  length, and the actuator force (with ``leg_springs=False``: an ideal force
  source on a rigid leg, the idealised closed loop);
* series-elastic legs (``series_elastic=True``, the closed loop): 30 degrees
  of freedom; per leg the actuated joint ``actuator_i`` moves the ball-screw
  nut (rotor inertia reflected to it, viscous screw friction as damping), the
  piston (upper link) slides on the nut on the free prismatic joint ``leg_i``,
  and the leg's spring and damper (a ``LinearSpringDamper`` of the leg
  stiffness and damping, free length the home length) join the nut to the
  platform joint B_i. The bushing at B_i then carries only the leg's own
  inertia and weight: the piston moves with the platform as in the rigid
  loop, no spring sits in series with a bushing, and every mode of the plant
  is the rigid mechanism's up to the bushing's small compliance
  (``docs/leg_model.md``). ``q(leg_i)`` is the spring's extension (the piston
  from the nut, equal to the spring's length change up to the bushing's axial
  deflection).

The six bushings at B_i close the loops. Generalized coordinates: the
platform joint's q = [roll, pitch, yaw, x, y, z] and v = [w_WP_W, v_WC_W];
:class:`AntennaPlant` converts to and from the project's pose
``X = [x, y, z, roll, pitch, yaw]`` and twist ``V = [v_WC_W, w_WP_W]``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import (
    ForceElementIndex,
    JointIndex,
    LinearBushingRollPitchYaw,
    LinearSpringDamper,
    PrismaticSpring,
    RotationalInertia,
    RpyFloatingJoint,
    SpatialInertia,
)
from pydrake.systems.framework import DiagramBuilder

from antenna_drake import kinematics as kin
from antenna_drake import sdf_model
from antenna_drake.config.scenario import Scenario, ScenarioError, inertia_matrix
from antenna_drake.rotations import angular_velocity_matrix, rpy_to_rotation_one


def configure_parser(parser: Parser) -> Parser:
    """Make ``package://antenna_drake/...`` resolve to the shipped models."""
    pm = parser.package_map()
    if not pm.Contains(sdf_model.PACKAGE_NAME):
        pm.Add(sdf_model.PACKAGE_NAME, str(sdf_model.sdf_package_dir()))
    return parser


@dataclasses.dataclass
class AntennaPlant:
    """A finalized plant plus the handles and conversions the project needs."""

    plant: MultibodyPlant
    scene_graph: Any
    scenario: Scenario
    geometry: kin.Geometry
    sdf_source: str
    platform_body: Any
    platform_joint: RpyFloatingJoint
    universal_joints: list
    leg_joints: list  # the spring (or, locked, the actuated) prismatic joints leg_i
    bushings: list
    leg_springs: list
    payload_body: Any
    home_lengths_m: np.ndarray
    actuator_joints: list = dataclasses.field(default_factory=list)  # actuator_i (series-elastic only)
    # Stiffness of each leg's spring element, N/m (the leg's: nothing is compensated).
    spring_stiffness_n_per_m: float = 0.0

    @property
    def series_elastic(self) -> bool:
        return bool(self.actuator_joints)

    # -- index bookkeeping (computed once) ----------------------------------
    def __post_init__(self):
        s = self.platform_joint.position_start()
        self.platform_q_index = np.array([s + 3, s + 4, s + 5, s, s + 1, s + 2])
        s = self.platform_joint.velocity_start()
        self.platform_v_index = np.array([s + 3, s + 4, s + 5, s, s + 1, s + 2])
        self.leg_q_index = np.array([j.position_start() for j in self.leg_joints])
        self.leg_v_index = np.array([j.velocity_start() for j in self.leg_joints])
        self.actuator_q_index = np.array([j.position_start() for j in self.actuator_joints], dtype=int)
        self.actuator_v_index = np.array([j.velocity_start() for j in self.actuator_joints], dtype=int)
        self.universal_q_index = np.array([[j.position_start(), j.position_start() + 1] for j in self.universal_joints])
        self.universal_v_index = np.array([[j.velocity_start(), j.velocity_start() + 1] for j in self.universal_joints])
        #: v indices where the actuator forces act (actuator_i, or leg_i with locked actuators).
        self.actuated_v_index = self.actuator_v_index if self.series_elastic else self.leg_v_index
        self._nq = nq = self.plant.num_positions()
        if self.series_elastic:  # the per-sample spring path (spring_deflection_floats)
            self._float_index = ([int(i) for i in self.platform_q_index], [nq + int(i) for i in self.platform_v_index])
            self._float_legs = tuple(zip(map(tuple, np.asarray(self.geometry.p_PB, float).tolist()),
                                         map(tuple, np.asarray(self.geometry.p_WA, float).tolist()),
                                         np.asarray(self.home_lengths_m, float).tolist(),
                                         [int(i) for i in self.actuator_q_index],
                                         [nq + int(i) for i in self.actuator_v_index]))

    @property
    def actuation_matrix(self) -> np.ndarray:
        """B with generalized forces ``B u``; u = actuator forces (N) in leg order 1..6."""
        return self.plant.MakeActuationMatrix()

    # -- leg lengths --------------------------------------------------------
    def leg_lengths_from_q(self, q: np.ndarray) -> np.ndarray:
        """Leg lengths (..., 6) m from plant positions (..., nq): home + actuator + spring extension."""
        q = np.asarray(q, float)
        ext = q[..., self.leg_q_index]
        if self.series_elastic:
            ext = ext + q[..., self.actuator_q_index]
        return self.home_lengths_m + ext

    def motor_lengths_from_q(self, q: np.ndarray) -> np.ndarray:
        """Leg length on the motor side of the spring (what a motor encoder measures), (..., 6) m."""
        q = np.asarray(q, float)
        if not self.series_elastic:
            return self.leg_lengths_from_q(q)
        return self.home_lengths_m + q[..., self.actuator_q_index]

    def spring_deflections_from_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(extension (..., 6) m, its rate (..., 6) m/s) of each series-elastic leg spring, from plant states x.

        The spring joins the nut to B_i, so its extension is the leg length |p_WB - p_WA| (from the platform
        pose) minus the home length and the nut's travel, and its rate ``s . v_B - v_nut``; ``q(leg_i)``
        differs from it by the bushing's axial deflection. Vectorised over samples.
        """
        x = np.asarray(x, float)
        nq = self.plant.num_positions()
        q, v = x[..., :nq], x[..., nq:]
        X = q[..., self.platform_q_index]
        V = v[..., self.platform_v_index]
        g = self.geometry
        R = kin.rpy_to_rotation(X[..., 3:])
        r = np.einsum("...ij,kj->...ki", R, g.p_PB)  # (..., 6, 3) p_CB in world
        d = X[..., None, :3] + r - g.p_WA
        l = np.linalg.norm(d, axis=-1)
        s = d / l[..., None]
        v_B = V[..., None, :3] + np.cross(V[..., None, 3:], r)
        rate = np.einsum("...ki,...ki->...k", s, v_B) - v[..., self.actuator_v_index]
        return l - self.home_lengths_m - q[..., self.actuator_q_index], rate

    def spring_deflection_one(self, x) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`spring_deflections_from_state` for one state x (nq + nv numbers), in float arithmetic."""
        d, rate = self.spring_deflection_floats(x.tolist() if isinstance(x, np.ndarray) else list(x))
        return np.array(d), np.array(rate)

    def spring_deflection_floats(self, x: list) -> tuple[list, list]:
        """(extensions, rates) of the six springs as float lists, for one state given as a list (per-sample path)."""
        iq, iv = self._float_index
        px, py, pz, ro, pi, ya = (x[i] for i in iq[:6])
        vx, vy, vz, wx, wy, wz = (x[i] for i in iv[:6])
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rpy_to_rotation_one(ro, pi, ya)
        ext, rate = [], []
        for (bx, by, bz), (ax, ay, az), home, ia, ja in self._float_legs:
            rx = r00 * bx + r01 * by + r02 * bz
            ry = r10 * bx + r11 * by + r12 * bz
            rz = r20 * bx + r21 * by + r22 * bz
            dx, dy, dz = px + rx - ax, py + ry - ay, pz + rz - az
            l = math.sqrt(dx * dx + dy * dy + dz * dz)
            ext.append(l - home - x[ia])
            rate.append(((vx + wy * rz - wz * ry) * dx + (vy + wz * rx - wx * rz) * dy
                         + (vz + wx * ry - wy * rx) * dz) / l - x[ja])
        return ext, rate

    def spring_deflection_jacobian(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(C_q, C_v), each (6, nq + nv): the spring extensions ``~ C_q dx`` and their rates ``~ C_v dx`` about a
        state at rest (v = 0), from the leg Jacobian (``ldot = J V``) and its pose form ``dl/dX``."""
        x = np.asarray(x, float)
        nq = self._nq
        X = x[self.platform_q_index]
        J = kin.jacobian(self.geometry, X)
        E = angular_velocity_matrix(X[3:])
        A = J.copy()
        A[:, 3:] = J[:, 3:] @ E
        n = x.size
        Cq, Cv = np.zeros((6, n)), np.zeros((6, n))
        Cq[:, self.platform_q_index] = A
        Cq[np.arange(6), self.actuator_q_index] -= 1.0
        Cv[:, nq + self.platform_v_index] = J
        Cv[np.arange(6), nq + self.actuator_v_index] -= 1.0
        return Cq, Cv

    # -- state from the project's coordinates -----------------------------
    def assembled_positions(self, X: np.ndarray, spring_deflection_m: np.ndarray | None = None) -> np.ndarray:
        """Plant positions q with every joint assembled from inverse kinematics.

        ``spring_deflection_m`` (6,): extension of each leg spring (series-elastic
        legs; default 0); the actuator joints take the rest of the leg extension.
        """
        X = np.asarray(X, float).reshape(6)
        ik = kin.inverse_kinematics(self.geometry, X)
        q = np.zeros(self.plant.num_positions())
        q[self.platform_q_index] = X
        ext = ik.lengths[0] - self.home_lengths_m
        if self.series_elastic:
            d = np.zeros(kin.NUM_LEGS) if spring_deflection_m is None else np.asarray(spring_deflection_m, float)
            q[self.leg_q_index] = d
            q[self.actuator_q_index] = ext - d
        else:
            q[self.leg_q_index] = ext
        q[self.universal_q_index] = kin.universal_joint_angles(self.geometry, ik.unit)[0]
        return q

    def assembled_velocities(self, X: np.ndarray, V: np.ndarray) -> np.ndarray:
        """Plant velocities v consistent with platform twist V (loops closed, springs at rest)."""
        X = np.asarray(X, float).reshape(6)
        V = np.asarray(V, float).reshape(6)
        rates = kin.leg_rates(self.geometry, X, V)
        v = np.zeros(self.plant.num_velocities())
        v[self.platform_v_index] = V
        v[self.actuated_v_index] = rates.length_rates[0]
        v[self.universal_v_index] = rates.universal_rates[0]
        return v

    def set_pose(self, context, X: np.ndarray, V: np.ndarray | None = None, *, check_workspace: bool = True,
                 spring_deflection_m: np.ndarray | None = None):
        """Set the plant state to pose X (and twist V, default zero), loops closed.

        ``context`` is the plant's context. With ``check_workspace`` a pose
        outside the workspace raises :class:`kinematics.WorkspaceError`.
        """
        X = np.asarray(X, float).reshape(6)
        if check_workspace:
            kin.require_in_workspace(self.geometry, X)
        self.plant.SetPositions(context, self.assembled_positions(X, spring_deflection_m))
        V = np.zeros(6) if V is None else V
        self.plant.SetVelocities(context, self.assembled_velocities(X, V))

    # -- physical quantities out of a state --------------------------------
    def platform_pose(self, context) -> np.ndarray:
        return self.plant.GetPositions(context)[self.platform_q_index]

    def platform_twist(self, context) -> np.ndarray:
        return self.plant.GetVelocities(context)[self.platform_v_index]

    def leg_lengths(self, context) -> np.ndarray:
        """Leg lengths (m): home length + actuator and spring extensions."""
        return self.leg_lengths_from_q(self.plant.GetPositions(context))

    def closure_jacobian(self, context) -> np.ndarray:
        """G (18, nv): velocity of each bushing's upper-link frame C minus that of its platform frame A (B_i), world.

        Rows 3i..3i+2 belong to bushing i (leg i+1). ``G v = 0`` is the closure
        constraint of the rigid loop (the spherical joints at B_i); the
        matching bias acceleration is ``J_C_dot v - J_A_dot v`` (both measured in world).
        """
        from pydrake.multibody.tree import JacobianWrtVariable

        p = self.plant
        W = p.world_frame()
        z = np.zeros((3, 1))
        return np.vstack([
            p.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, b.frameC(), z, W, W)
            - p.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, b.frameA(), z, W, W)
            for b in self.bushings])

    def bushing_deflections(self, context) -> np.ndarray:
        """(6, 3) m: position of each upper link's joint point from B_i, in world."""
        out = np.zeros((kin.NUM_LEGS, 3))
        for i, b in enumerate(self.bushings):
            X_WA = b.frameA().CalcPoseInWorld(context)
            X_WC = b.frameC().CalcPoseInWorld(context)
            out[i] = X_WC.translation() - X_WA.translation()
        return out

    def summary(self) -> dict:
        """Bodies, joints, dimensions of the model (plain Python types)."""
        p = self.plant
        joints = [p.get_joint(JointIndex(i)) for i in range(p.num_joints())]
        return {
            "scenario": self.scenario.name,
            "sdf_source": self.sdf_source,
            "num_bodies": p.num_bodies(),
            "bodies": [p.get_body(b).name() for b in p.GetBodyIndices(self.platform_body.model_instance())],
            "joints": {j.name(): j.type_name() for j in joints},
            "num_positions": p.num_positions(),
            "num_velocities": p.num_velocities(),
            "num_actuators": p.num_actuators(),
            "num_bushings": len(self.bushings),
            "num_leg_springs": len(self.leg_springs),
            "leg_model": "series_elastic" if self.series_elastic else "locked_actuators",
            "time_step_s": p.time_step(),
        }


def series_spring_stiffness(leg_stiffness_n_per_m: float, bushing_stiffness_n_per_m: float) -> float:
    """Spring stiffness k_s with ``1/k_s + 1/k_b = 1/k``: spring and bushing in series are the leg (N/m).

    A formula for models that put a spring in series with a bushing (the
    project's plants no longer do). Requires ``k_b > k``.
    """
    k, kb = float(leg_stiffness_n_per_m), float(bushing_stiffness_n_per_m)
    if not kb > 1.01 * k:
        raise ScenarioError(f"bushing.force_stiffness_n_per_m = {kb:g} N/m must exceed the leg stiffness {k:g} N/m "
                            f"(legs.stiffness_n_per_m) to be compensated in series; allowed range ({1.01 * k:g}, inf)")
    return k * kb / (kb - k)


def _spatial_inertia_about_origin(mass: float, inertia_com: list[float], p_BoBcm) -> SpatialInertia:
    I = inertia_matrix(inertia_com)
    return SpatialInertia.MakeFromCentralInertia(
        mass, np.asarray(p_BoBcm, float), RotationalInertia(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    )


def _add_model(parser: Parser, scenario: Scenario, series_elastic: bool):
    """Parse the scenario's model (the committed file when it describes the scenario); returns (model, source)."""
    url = scenario.model.sdf_url
    if url in (sdf_model.DEFAULT_SDF_URL, sdf_model.SERIES_ELASTIC_SDF_URL) or not url:
        generated = sdf_model.generate_sdf(scenario, series_elastic)  # once: compared, and parsed if it differs
        if url and sdf_model.matches_committed_sdf(generated, series_elastic):
            url = sdf_model.SERIES_ELASTIC_SDF_URL if series_elastic else sdf_model.DEFAULT_SDF_URL
        else:
            (model,) = parser.AddModelsFromString(generated, "sdf")
            return model, "generated from scenario"
    elif series_elastic:
        raise ScenarioError(f"model.sdf_url = '{url}': a model file of your own describes locked actuators; "
                            f"series-elastic legs are generated from the scenario (leave model.sdf_url empty, or "
                            f"use leg_model: ideal_force)")
    try:
        if url.startswith("package://"):
            (model,) = parser.AddModels(url=url)
        else:
            (model,) = parser.AddModels(file_name=url)
    except Exception as e:
        raise ScenarioError(f"model.sdf_url = '{url}': cannot be parsed as an SDFormat model: {e}") from None
    return model, url


def _require_elements(plant, model, scenario, series_elastic: bool, source: str) -> None:
    """The bodies, joints and bushings the project addresses by name, or a ScenarioError naming the model file."""
    n = kin.NUM_LEGS
    bodies = ["platform"] + [f"{b}_{i + 1}" for i in range(n) for b in ("lower_link", "upper_link")]
    joints = [f"{j}_{i + 1}" for i in range(n) for j in ("universal", "leg")]
    if series_elastic:
        joints += [f"actuator_{i + 1}" for i in range(n)]
    missing = [f"body {b}" for b in bodies if not plant.HasBodyNamed(b, model)]
    missing += [f"joint {j}" for j in joints if not plant.HasJointNamed(j, model)]
    if missing:
        raise ScenarioError(f"model.sdf_url = '{scenario.model.sdf_url}' ({source}): the model lacks "
                            f"{', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}; an antenna-drake model "
                            f"has the bodies and joints of antenna-drake export-sdf (give model.sdf_url: '' to "
                            f"generate it from the scenario)")


def build_plant(
    scenario: Scenario,
    builder: DiagramBuilder | None = None,
    *,
    leg_springs: bool = True,
    series_elastic: bool = False,
    time_step: float = 0.0,
    bushing_compensation: bool = True,
) -> AntennaPlant:
    """Build and finalize the plant of ``scenario``.

    Parameters
    ----------
    scenario : a validated :class:`Scenario`.
    builder : when given, the plant and a SceneGraph are added to it
        (``AddMultibodyPlantSceneGraph``); otherwise a bare plant is made.
    leg_springs : with locked actuators, add a ``PrismaticSpring`` of
        ``legs.stiffness_n_per_m`` per leg, unstretched at the initial position.
    series_elastic : the closed-loop leg model (actuator, nut, piston, spring
        from nut to B_i); the springs are always present then.
    time_step : 0 for a continuous-time plant (the project's default).
    bushing_compensation : no effect (kept for callers): the series-elastic leg spring is no longer in
        series with the bushing, so nothing needs compensating.
    """
    geometry = scenario.geometry()  # validates
    if builder is not None:
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    else:
        plant, scene_graph = MultibodyPlant(time_step), None
    parser = configure_parser(Parser(plant))
    model, source = _add_model(parser, scenario, series_elastic)
    _require_elements(plant, model, scenario, series_elastic, source)

    platform = plant.GetBodyByName("platform", model)
    X0 = geometry.home_pose
    joint = RpyFloatingJoint("platform_floating", plant.world_frame(), platform.body_frame())
    joint = plant.AddJoint(joint)
    joint.set_default_angles(X0[3:])
    joint.set_default_translation(X0[:3])

    payload_body = None
    pl = scenario.payload
    if pl.mass_kg > 0:
        payload_body = plant.AddRigidBody(
            "payload", model, _spatial_inertia_about_origin(pl.mass_kg, pl.inertia_kg_m2, [0, 0, 0])
        )
        plant.WeldFrames(platform.body_frame(), payload_body.body_frame(), RigidTransform(np.asarray(pl.com_m, float)))

    n = kin.NUM_LEGS
    universal = [plant.GetJointByName(f"universal_{i + 1}", model) for i in range(n)]
    legs = [plant.GetJointByName(f"leg_{i + 1}", model) for i in range(n)]
    actuators = [plant.GetJointByName(f"actuator_{i + 1}", model) for i in range(n)] if series_elastic else []
    springs = []
    k_spring = float(scenario.legs.stiffness_n_per_m)
    c_leg = float(scenario.legs.damping_n_s_per_m)
    if series_elastic:
        # The leg spring and damper join the nut to the platform joint B_i (a point-to-point element
        # along the leg axis): the piston (upper link) rides on the free prismatic joint leg_i and is
        # held to B_i by the bushing alone, so it moves with the platform as in the rigid loop.
        home = kin.inverse_kinematics(geometry, X0).lengths[0]
        p_PB = np.asarray(geometry.p_PB, float)
        for i, j in enumerate(legs):
            j.set_default_damping(0.0)
            nut = plant.GetBodyByName(f"nut_{i + 1}", model)
            springs.append(plant.AddForceElement(LinearSpringDamper(
                nut, np.zeros(3), platform, p_PB[i], float(home[i]), k_spring, c_leg)))
    else:
        for j in legs:
            j.set_default_damping(c_leg)
        if leg_springs:
            for j in legs:
                springs.append(plant.AddForceElement(PrismaticSpring(j, 0.0, k_spring)))
    plant.mutable_gravity_field().set_gravity_vector(np.asarray(scenario.gravity_m_s2, float))
    plant.Finalize()

    bushings = []
    for i in range(plant.num_force_elements()):
        fe = plant.get_force_element(ForceElementIndex(i))
        if isinstance(fe, LinearBushingRollPitchYaw):
            bushings.append(fe)
    bushings.sort(key=lambda b: b.frameA().name())
    home_lengths = kin.inverse_kinematics(geometry, X0).lengths[0]
    ap = AntennaPlant(
        plant=plant,
        scene_graph=scene_graph,
        scenario=scenario,
        geometry=geometry,
        sdf_source=source,
        platform_body=platform,
        platform_joint=joint,
        universal_joints=universal,
        leg_joints=legs,
        bushings=bushings,
        leg_springs=springs,
        payload_body=payload_body,
        home_lengths_m=home_lengths,
        actuator_joints=actuators,
        spring_stiffness_n_per_m=k_spring if springs else 0.0,
    )
    if source not in ("generated from scenario", sdf_model.DEFAULT_SDF_URL, sdf_model.SERIES_ELASTIC_SDF_URL):
        _check_model_matches_scenario(ap)
    return ap


def _check_model_matches_scenario(ap: AntennaPlant, tol: float = 1e-9) -> None:
    """A model loaded from a file of the user's must be the one the scenario describes."""
    plant, s = ap.plant, ap.scenario
    ctx = plant.CreateDefaultContext()
    ap.set_pose(ctx, ap.geometry.home_pose, check_workspace=False)
    problems = []
    if len(ap.bushings) != kin.NUM_LEGS:
        problems.append(f"{len(ap.bushings)} bushings instead of 6")
    model = ap.platform_body.model_instance()

    def cmp(name, got, want):
        got, want = np.asarray(got, float), np.asarray(want, float)
        if got.shape != want.shape or not np.allclose(got, want, rtol=tol, atol=tol):
            problems.append(f"{name}: model {np.round(got, 9).tolist()} vs scenario {np.round(want, 9).tolist()}")

    cmp("platform mass", ap.platform_body.default_mass(), s.platform.mass_kg)
    for i in range(kin.NUM_LEGS):
        lower = plant.GetBodyByName(f"lower_link_{i + 1}", model)
        upper = plant.GetBodyByName(f"upper_link_{i + 1}", model)
        cmp(f"lower_link_{i + 1} mass", lower.default_mass(), s.lower_link.mass_kg)
        cmp(f"upper_link_{i + 1} mass", upper.default_mass(), s.upper_link.mass_kg)
        cmp(f"lower_link_{i + 1} centre of mass", lower.default_com(), [0, 0, s.lower_link.com_offset_m])
        cmp(f"upper_link_{i + 1} centre of mass", upper.default_com(), [0, 0, -s.upper_link.com_offset_m])
        cmp(f"A{i + 1} position", lower.EvalPoseInWorld(ctx).translation(), ap.geometry.p_WA[i])
    if ap.bushings:
        bd = ap.bushing_deflections(ctx)
        if np.max(np.abs(bd)) > 1e-9:
            problems.append(f"bushings deflected by {np.max(np.abs(bd)):.3g} m at the initial position "
                            f"(joint layout differs)")
        for b in ap.bushings:
            cmp(f"bushing {b.frameA().name()} force stiffness", b.force_stiffness_constants(),
                [s.bushing.force_stiffness_n_per_m] * 3)
            cmp(f"bushing {b.frameA().name()} force damping", b.force_damping_constants(),
                [s.bushing.force_damping_n_s_per_m] * 3)
    if problems:
        raise ScenarioError(
            f"model.sdf_url = '{s.model.sdf_url}' does not describe scenario '{s.name}': "
            + "; ".join(problems[:4])
            + ("; ..." if len(problems) > 4 else "")
            + ". Leave model.sdf_url empty to generate the model from the scenario."
        )
