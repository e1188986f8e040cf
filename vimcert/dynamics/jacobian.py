"""The geometric Jacobian of a named frame, in CasADi SX, next to H and g.

Forward kinematics down the tree, with the same joint motions ``X_J(q_k)`` and constant
placements as :mod:`vimcert.dynamics.crba`: the world pose of joint k is
``oM_k = oM_parent * placement_k * X_J(q_k)``, and the frame's is
``oM_f = oM_parentJoint * frame.placement``. The Jacobian is Pinocchio's
``LOCAL_WORLD_ALIGNED`` one at the frame's origin (velocities of the frame origin,
expressed in world axes):

- linear part ``J_v = d p_f / d q`` (CasADi's symbolic derivative of the frame position);
- angular part: column k is the world joint axis ``R_k a_k`` for a revolute or continuous
  joint on the path from the root to the frame, 0 for a prismatic joint or a joint off
  that path.

A wrench ``w = (f, m)`` applied at the frame origin (world axes) acts on the joints as
``tau = J^T w = J_v^T f + J_w^T m``. Rotating the axes (``LOCAL`` instead) rotates both
blocks' rows and leaves ``||J_v||_2`` and ``||J_w||_2`` unchanged.

Examples
--------
>>> import casadi as ca, numpy as np
>>> from vimcert.robot import load_robot
>>> jac = frame_jacobian_expressions(load_robot("planar2"), "tool0")
>>> J = ca.Function("J", [jac.q], [jac.Jv])(np.zeros(2)).full()
>>> (np.round(J, 6) + 0.0).tolist()  # two 0.5 m links along x: the tip moves along y
[[0.0, 0.0], [1.0, 0.5], [0.0, 0.0]]
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from vimcert.dynamics import spatial
from vimcert.dynamics.crba import joint_motion
from vimcert.errors import FrameNotFound
from vimcert.robot.model import RobotModel

__all__ = ["FrameJacobian", "frame_jacobian_expressions"]


@dataclass(frozen=True)
class FrameJacobian:
    """SX expressions of a frame's geometric Jacobian (``LOCAL_WORLD_ALIGNED``).

    Attributes
    ----------
    frame
        The frame's name.
    q
        The joint coordinates (n x 1 SX symbol).
    Jv
        Linear part (3 x n): ``d p_frame / d q`` [m/rad, or 1 for a prismatic joint].
    Jw
        Angular part (3 x n) [rad/rad, or rad/m = 0 for a prismatic joint].
    rotating
        The revolute and continuous joints on the path from the root to the frame: the
        unit columns of ``Jw``, so ``||Jw||_2 <= ||Jw||_F = sqrt(rotating)``.
    """

    frame: str
    q: ca.SX
    Jv: ca.SX
    Jw: ca.SX
    rotating: int = 0


def _mat_mul(a: spatial.Mat3, b: spatial.Mat3) -> spatial.Mat3:
    cols = [spatial.mat_vec(a, [b[0][j], b[1][j], b[2][j]]) for j in range(3)]
    return [[cols[j][i] for j in range(3)] for i in range(3)]


def _as_sx(v: spatial.Vec3) -> ca.SX:
    return ca.vertcat(*[ca.SX(x) if isinstance(x, float) else x for x in v])


def frame_jacobian_expressions(
    robot: RobotModel, frame: str, q: ca.SX | None = None, *, axes: str = "world"
) -> FrameJacobian:
    """Build the geometric Jacobian of ``frame`` as SX expressions.

    Parameters
    ----------
    robot
        The robot (its Pinocchio model is read, not modified).
    frame
        The name of a frame of ``robot.model`` (a link, joint or fixed frame).
    q
        Symbols to use (n x 1); fresh ``q`` symbols by default.
    axes
        ``"world"``: rows in world axes (Pinocchio's ``LOCAL_WORLD_ALIGNED``). ``"root"``:
        rows in the axes of the first joint on the frame's path, after its motion, i.e.
        ``R_root(q)^T J``. Both blocks' norms are the same, but the root-axes expressions
        do not contain that joint's coordinate at all, which makes their enclosures over a
        joint box tighter (one dimension less).

    Returns
    -------
    FrameJacobian

    Raises
    ------
    FrameNotFound
        ``frame`` is not a frame of the model; the message lists the frames.
    """
    model = robot.model
    if not model.existFrame(frame):
        raise FrameNotFound(frame, [f.name for f in model.frames])
    if axes not in ("world", "root"):
        raise ValueError(f"axes must be 'world' or 'root', got {axes!r}")
    n = robot.n
    qs = ca.SX.sym("q", n) if q is None else q
    parents = [int(p) for p in model.parents]
    idx = [-1] + [int(model.joints[j].idx_v) for j in range(1, model.njoints)]
    kinds = ("", *robot.joint_kinds)
    joint_axes = [np.zeros(3), *list(robot.joint_axes)]
    fr = model.frames[model.getFrameId(frame)]
    joint = int(fr.parentJoint)
    path = []  # the joints from the frame's joint up to the root
    k = joint
    while k > 0:
        path.append(k)
        k = parents[k]
    root = path[-1] if (axes == "root" and path) else -1
    rot: list[spatial.Mat3] = [spatial.const_mat(np.eye(3))]
    pos: list[spatial.Vec3] = [[0.0, 0.0, 0.0]]
    for k in range(1, model.njoints):
        if k == root:  # the origin: the root joint's frame after its motion
            rot.append(spatial.const_mat(np.eye(3)))
            pos.append([0.0, 0.0, 0.0])
            continue
        placement = model.jointPlacements[k]
        r0 = spatial.const_mat(np.asarray(placement.rotation))
        p0 = spatial.const_vec(np.asarray(placement.translation))
        rj, tj = joint_motion(kinds[k], joint_axes[k], qs[idx[k]])
        r_par, p_par = rot[parents[k]], pos[parents[k]]
        r_fixed = _mat_mul(r_par, r0)
        rot.append(_mat_mul(r_fixed, rj))
        offset = [spatial.add(a, b) for a, b in zip(p0, spatial.mat_vec(r0, tj), strict=True)]
        pos.append(
            [spatial.add(a, b) for a, b in zip(p_par, spatial.mat_vec(r_par, offset), strict=True)]
        )
    p_f = [
        spatial.add(a, b)
        for a, b in zip(
            pos[joint],
            spatial.mat_vec(rot[joint], spatial.const_vec(np.asarray(fr.placement.translation))),
            strict=True,
        )
    ]
    p_sx = _as_sx(p_f)
    Jv = ca.jacobian(p_sx, qs) if n else ca.SX.zeros(3, 0)
    Jw = ca.SX.zeros(3, n)
    rotating = 0
    for k in path:
        a: spatial.Vec3 = [spatial.clean(float(x)) for x in joint_axes[k]]
        if k == root:  # p_f no longer depends on it: its column by hand, in its own axes
            Jv[:, idx[k]] = _as_sx(a if kinds[k] == "prismatic" else spatial.cross(a, p_f))
        if kinds[k] != "prismatic":
            Jw[:, idx[k]] = _as_sx(spatial.mat_vec(rot[k], a))
            rotating += 1
    return FrameJacobian(frame=frame, q=qs, Jv=Jv, Jw=Jw, rotating=rotating)
