"""Random revolute trees and Pinocchio's mass matrix: the oracle robots of the bounds tests.

The trees mix joints about x, y, z and unaligned axes, random placements and random
(physical) inertias, and branch with probability 0.2, so a bound that relies on a chain,
aligned axes or a particular inertia shape is caught. A seed fixes the robot.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from vimcert.robot import RobotModel

__all__ = ["crba", "random_revolute_tree"]


def random_revolute_tree(seed: int, n: int, prismatic: bool = False) -> RobotModel:
    """A random tree of ``n`` revolute joints (the last one prismatic with ``prismatic``)."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    parent = 0
    for k in range(1, n + 1):
        axis = rng.normal(size=3)
        kinds = [
            pin.JointModelRX(),
            pin.JointModelRY(),
            pin.JointModelRZ(),
            pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis)),
        ]
        joint = pin.JointModelPZ() if prismatic and k == n else kinds[int(rng.integers(4))]
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.3)
        jid = model.addJoint(parent, joint, placement, f"j{k}")
        a = rng.normal(size=(3, 3))
        model.appendBodyToJoint(
            jid,
            pin.Inertia(float(rng.uniform(0.1, 3.0)), rng.normal(size=3) * 0.2, a @ a.T * 0.05),
            pin.SE3.Identity(),
        )
        parent = jid if rng.uniform() < 0.8 else int(rng.integers(0, jid + 1))
    return RobotModel.from_pinocchio(model, name="random", source=f"random:{seed}")


def crba(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """Pinocchio's joint-space inertia matrix H(q), both triangles filled."""
    data = robot.model.createData()
    upper = np.array(pin.crba(robot.model, data, robot.to_pinocchio_q(q)))
    return np.triu(upper) + np.triu(upper, 1).T
