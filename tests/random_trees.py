"""Random revolute trees and their mass matrix from Pinocchio: the oracles of the bounds tests.

The trees mix joints about x, y, z and unaligned axes, random placements and random
(physical) inertias, and branch with probability 0.2, so a bound that relies on a chain,
aligned axes or a particular inertia shape is caught. A seed fixes the robot. A branch
starts at the last joint or one of its ancestors, so joints come in depth-first order, as
``RobotModel.from_pinocchio`` requires (every tree shape has such a numbering).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from vimcert.robot import RobotModel

__all__ = ["crba", "dH_pinocchio", "mass_matrix_by_rnea", "random_revolute_tree"]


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
        if rng.uniform() < 0.8:
            parent = jid
        else:  # branch off the path from the root to the last joint: depth first
            path = [jid]
            while path[-1] != 0:
                path.append(int(model.parents[path[-1]]))
            parent = path[int(rng.integers(0, len(path)))]
    return RobotModel.from_pinocchio(model, name="random", source=f"random:{seed}")


def crba(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """H(q) column by column from Pinocchio's RNEA with gravity off: ``H e_i = rnea(q, 0, e_i)``.

    Not ``pin.crba``: it fills only each joint's contiguous subtree block, which assumes the
    joints were added depth first (a child of joint 1 added after joint 2's branch gets a
    zero ``H[0, 3]`` from ``crba``). The trees here are depth first, and ``from_pinocchio``
    refuses others, but RNEA makes no such assumption, so it stays the oracle.
    """
    return mass_matrix_by_rnea(robot.model, robot.to_pinocchio_q(q))


def mass_matrix_by_rnea(model: pin.Model, qp: np.ndarray) -> np.ndarray:
    """H at Pinocchio configuration ``qp`` of any Pinocchio model, by RNEA columns (see
    :func:`crba`)."""
    model = pin.Model(model)
    model.gravity.setZero()
    data = model.createData()
    zero = np.zeros(model.nv)
    return np.column_stack([pin.rnea(model, data, qp, zero, e) for e in np.eye(model.nv)])


def dH_pinocchio(robot: RobotModel, q: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """``(n, n, n)``: ``dH/dq_i`` at ``q``, five-point differences of the RNEA H (:func:`crba`).

    Not ``computeCoriolisMatrix`` (``Hdot = C + C^T``) nor ``computeRNEADerivatives``: like
    ``pin.crba`` they assume joints added depth first (on seed 143438, n = 3, parents 0, 0, 1
    of the older non-depth-first trees their dH/dq was off by 0.06). H is a trigonometric
    polynomial of low degree, so the stencil's error is below 1e-12 relative (measured on
    123 trees: 7e-13).
    """
    out = []
    for e in np.eye(robot.n):
        f = [crba(robot, q + s * h * e) for s in (-2.0, -1.0, 1.0, 2.0)]
        out.append((f[0] - 8.0 * f[1] + 8.0 * f[2] - f[3]) / (12.0 * h))
    return np.array(out)
