"""Controller pieces, wind model and the diagram's signal derivations, against independent computations."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from antenna_drake import kinematics as kin
from antenna_drake.closed_form import ClosedFormModel
from antenna_drake.config.controllers import WorkspaceControllerConfig as ControllerConfig
from antenna_drake.control.controller import WorkspaceController
from antenna_drake.control.diagram import bushing_deflections_from_state
from antenna_drake.plant import build_plant
from antenna_drake.rotations import pose_error, rotation_vector


def test_rotation_vector_matches_scipy(rng):
    axis = rng.normal(size=(50, 3))
    rv = axis / np.linalg.norm(axis, axis=1, keepdims=True) * rng.uniform(0, 3.1, (50, 1))
    R = Rotation.from_rotvec(rv).as_matrix()
    np.testing.assert_allclose(rotation_vector(R), Rotation.from_matrix(R).as_rotvec(), atol=1e-10)
    for k in range(5):  # single-sample fast path
        np.testing.assert_allclose(rotation_vector(R[k]), rv[k], atol=1e-10)
    np.testing.assert_allclose(rotation_vector(np.eye(3)), 0.0, atol=0)


def test_pose_error_is_a_world_rotation_error(rng, geometry):
    X = kin.sample_workspace_poses(geometry, 10, rng)
    dtheta = rng.normal(size=(10, 3)) * 1e-3
    R_d = Rotation.from_rotvec(dtheta).as_matrix() @ kin.rpy_to_rotation(X[:, 3:])
    X_d = X.copy()
    X_d[:, 3:] = kin.rotation_to_rpy(R_d)
    np.testing.assert_allclose(pose_error(X_d, X)[:, 3:], dtheta, atol=1e-12)


def test_saturation_is_clipped_and_reported(scenario_k1):
    model = ClosedFormModel(scenario_k1)
    ctrl = WorkspaceController(model, ControllerConfig(), force_limit_n=50.0)  # below the weight share
    ctx = ctrl.CreateDefaultContext()
    X0 = scenario_k1.home_pose
    for name, v in (("desired_pose", X0), ("desired_twist", np.zeros(6)), ("desired_acceleration", np.zeros(6)),
                    ("platform_pose", X0), ("platform_twist", np.zeros(6))):
        ctrl.GetInputPort(name).FixValue(ctx, v)
    ctx.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(ctx))
    cmd = ctrl.GetOutputPort("commanded_forces").Eval(ctx)
    np.testing.assert_allclose(cmd, model.actuator_forces(X0, np.zeros(6), np.zeros(6)), rtol=1e-12)
    np.testing.assert_allclose(ctrl.GetOutputPort("actuator_forces").Eval(ctx), np.clip(cmd, -50, 50))
    assert np.max(np.abs(cmd)) > 50.0
    assert ctrl.GetOutputPort("saturated").Eval(ctx)[0] == 1.0


def test_bad_controller_config_names_the_field():
    with pytest.raises(ValueError, match="control_period_s"):
        ControllerConfig(control_period_s=0.0).validate()
    with pytest.raises(ValueError, match="law"):
        ControllerConfig(law="lqr").validate()


def test_bushing_deflection_formula_matches_drake_frames(scenario_k1, rng):
    ap = build_plant(scenario_k1)
    ctx = ap.plant.CreateDefaultContext()
    X = kin.sample_workspace_poses(ap.geometry, 4, rng)
    for x in X:
        q = ap.assembled_positions(x) + rng.normal(size=ap.plant.num_positions()) * 1e-4
        ap.plant.SetPositions(ctx, q)
        np.testing.assert_allclose(bushing_deflections_from_state(ap, q), ap.bushing_deflections(ctx),
                                   atol=1e-12)  # 1e-4 m deflections of 1 m coordinates: rounding ~2e-13
