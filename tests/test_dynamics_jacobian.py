"""The CasADi frame Jacobian against Pinocchio's, on random trees and the built-in arms."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_dynamics_random_models import _random_model

from vimcert.dynamics.jacobian import frame_jacobian_expressions
from vimcert.errors import FrameNotFound
from vimcert.robot import RobotModel, load_robot

TOL = 1e-9


def _pinocchio_jacobian(robot: RobotModel, frame: str, q: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    qp = robot.to_pinocchio_q(q)
    J = pin.computeFrameJacobian(
        robot.model, data, qp, robot.model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED
    )
    return np.asarray(J).reshape(6, robot.n)  # a one-joint model's Jacobian comes back 1-D


def _ours(robot: RobotModel, frame: str, axes: str = "world") -> ca.Function:
    jac = frame_jacobian_expressions(robot, frame, axes=axes)
    return ca.Function("J", [jac.q], [ca.vertcat(jac.Jv, jac.Jw)])


def _in_root_axes(robot: RobotModel, frame: str, q: np.ndarray) -> np.ndarray:
    """Pinocchio's Jacobian with its rows rotated into the first path joint's axes."""
    model = robot.model
    k = model.frames[model.getFrameId(frame)].parentJoint
    while k > 0 and model.parents[k] > 0:
        k = model.parents[k]
    data = model.createData()
    pin.forwardKinematics(model, data, robot.to_pinocchio_q(q))
    R = data.oMi[k].rotation if k > 0 else np.eye(3)
    J = _pinocchio_jacobian(robot, frame, q)
    return np.vstack([R.T @ J[:3], R.T @ J[3:]])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 6))
def test_random_trees_match_pinocchio(seed: int, n: int) -> None:
    model = _random_model(seed, n)
    rng = np.random.default_rng(seed + 7)
    names = []
    for k in range(1, n + 1):  # an operational frame at a random offset on every joint
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.4)
        model.addFrame(pin.Frame(f"f{k}", k, placement, pin.FrameType.OP_FRAME))
        names.append(f"f{k}")
    robot = RobotModel.from_pinocchio(model, name="random", source=f"random:{seed}")
    for frame in names:
        fn, fn_root = _ours(robot, frame), _ours(robot, frame, "root")
        for q in rng.uniform(-3, 3, (2, n)):
            ref = _pinocchio_jacobian(robot, frame, q)
            assert np.abs(fn(q).full() - ref).max() <= TOL * max(np.abs(ref).max(), 1.0)
            ref = _in_root_axes(robot, frame, q)
            assert np.abs(fn_root(q).full() - ref).max() <= TOL * max(np.abs(ref).max(), 1.0)


@pytest.mark.parametrize("name", ["planar2", "planar2-rods", "ur5"])
def test_builtin_arms_match_pinocchio(name: str) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(1)
    for frame in {robot.ee_frame, robot.joint_names[-1], robot.joint_names[0]}:
        fn = _ours(robot, frame)
        for q in rng.uniform(-3, 3, (4, robot.n)):
            ref = _pinocchio_jacobian(robot, frame, q)
            assert np.abs(fn(q).full() - ref).max() <= TOL * max(np.abs(ref).max(), 1.0)


def test_wrong_jacobian_is_caught() -> None:
    """The comparison can fail: a Jacobian of the wrong frame differs from Pinocchio's."""
    robot = load_robot("ur5")
    q = np.array([0.3, -0.7, 1.1, 0.2, 0.5, -0.4])
    wrong = _ours(robot, robot.joint_names[-2])(q).full()
    assert np.abs(wrong - _pinocchio_jacobian(robot, robot.ee_frame, q)).max() > 1e-3


def test_unknown_frame() -> None:
    with pytest.raises(FrameNotFound, match=r"no frame named 'nope'; the frames are: .*tool0"):
        frame_jacobian_expressions(load_robot("planar2"), "nope")


def test_root_axes_drop_the_root_coordinate() -> None:
    jac = frame_jacobian_expressions(load_robot("ur5"), "tool0", axes="root")
    both = ca.vertcat(jac.Jv, jac.Jw)
    assert not ca.depends_on(both, jac.q[0]) and ca.depends_on(both, jac.q[1])
    with pytest.raises(ValueError, match="axes"):
        frame_jacobian_expressions(load_robot("ur5"), "tool0", axes="local")
