"""The composite rigid body algorithm and generalized gravity, in CasADi SX.

A port of the algorithms Pinocchio runs numerically (``crba``,
``computeGeneralizedGravity``) to symbolic joint coordinates, reading everything from
Pinocchio's parsed model: ``model.parents``, ``model.jointPlacements``, ``model.inertias``
and the joint axes found by :func:`vimcert.robot.model.classify_joints`.

For joint k with parent frame transform ``parent_M_k(q_k) = placement_k * X_J(q_k)``:

1. backward pass: composite inertia ``Yc_k = I_k + sum_children parent_M_c . Yc_c``;
2. ``F = Yc_k S_k``, ``H[k, k] = S_k . F``; transport ``F`` up the ancestors j and set
   ``H[k, j] = S_j . F`` (only the ancestors of k couple with it; the rest stays 0);
3. gravity: ``g_k = R_k^T g_parent`` down the tree, ``g(q)_k = -S_k . (Yc_k gravity wrench)``.

Continuous joints use the angle ``theta`` (``cos``/``sin`` appear only through ``X_J``).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from vimcert.dynamics import spatial
from vimcert.robot.model import RobotModel

__all__ = ["RigidBodyExpressions", "crba_expressions"]


@dataclass(frozen=True)
class RigidBodyExpressions:
    """SX expressions of the mass matrix and the generalized gravity.

    Attributes
    ----------
    q
        The joint coordinates (n x 1 SX symbol).
    H
        Mass matrix (n x n, symmetric by construction: (i, j) and (j, i) share one node).
    g
        Generalized gravity (n x 1).
    """

    q: ca.SX
    H: ca.SX
    g: ca.SX


def joint_motion(kind: str, axis: np.ndarray, theta: ca.SX) -> tuple[spatial.Mat3, spatial.Vec3]:
    """``X_J(theta)`` as ``(R, p)``: a rotation for revolute/continuous, a shift otherwise."""
    if kind == "prismatic":
        eye = spatial.const_mat(np.eye(3))
        return eye, [spatial.mul(spatial.clean(float(a)), theta) for a in axis]
    return spatial.rodrigues(axis, ca.cos(theta), ca.sin(theta)), [0.0, 0.0, 0.0]


def crba_expressions(robot: RobotModel, q: ca.SX | None = None) -> RigidBodyExpressions:
    """Build H(q) and g(q) for ``robot`` as SX expressions.

    Parameters
    ----------
    robot
        The robot (its Pinocchio model is read, not modified).
    q
        Symbols to use (n x 1); fresh ``q`` symbols by default.

    Returns
    -------
    RigidBodyExpressions
    """
    model = robot.model
    n = robot.n
    qs = ca.SX.sym("q", n) if q is None else q
    nj = model.njoints
    parents = [int(p) for p in model.parents]
    # Coordinate index of each joint (nv = 1 per supported joint).
    idx = [-1] + [int(model.joints[j].idx_v) for j in range(1, nj)]
    kinds = ("", *robot.joint_kinds)
    axes = [np.zeros(3), *list(robot.joint_axes)]

    # Per joint: X_J = (rj, tj) then the constant placement (r0, p0); frame k -> parent.
    rj: list[spatial.Mat3] = [spatial.const_mat(np.eye(3))]
    tj: list[spatial.Vec3] = [[0.0, 0.0, 0.0]]
    r0: list[spatial.Mat3] = [spatial.const_mat(np.eye(3))]
    p0: list[spatial.Vec3] = [[0.0, 0.0, 0.0]]
    for k in range(1, nj):
        r, t = joint_motion(kinds[k], axes[k], qs[idx[k]])
        rj.append(r)
        tj.append(t)
        placement = model.jointPlacements[k]
        r0.append(spatial.const_mat(np.asarray(placement.rotation)))
        p0.append(spatial.const_vec(np.asarray(placement.translation)))

    def to_parent_inertia(k: int, y: spatial.Inertia) -> spatial.Inertia:
        return spatial.inertia_apply(r0[k], p0[k], spatial.inertia_apply(rj[k], tj[k], y))

    def to_parent_force(
        k: int, f: spatial.Vec3, m: spatial.Vec3
    ) -> tuple[spatial.Vec3, spatial.Vec3]:
        f, m = spatial.force_apply(rj[k], tj[k], f, m)
        return spatial.force_apply(r0[k], p0[k], f, m)

    def s_dot(k: int, f: spatial.Vec3, m: spatial.Vec3) -> spatial.Num:
        a = [spatial.clean(float(x)) for x in axes[k]]
        return spatial.dot(a, f) if kinds[k] == "prismatic" else spatial.dot(a, m)

    composite: list[spatial.Inertia] = [
        spatial.inertia_from_pinocchio(model.inertias[k]) for k in range(nj)
    ]
    entries: dict[tuple[int, int], spatial.Num] = {}
    for k in range(nj - 1, 0, -1):
        m_k, h_k, i_k = composite[k]
        a = [spatial.clean(float(x)) for x in axes[k]]
        if kinds[k] == "prismatic":
            f: spatial.Vec3 = [spatial.mul(m_k, x) for x in a]
            mom: spatial.Vec3 = spatial.cross(h_k, a)
        else:
            f = spatial.cross(a, h_k)
            mom = spatial.mat_vec(i_k, a)
        entries[(k, k)] = s_dot(k, f, mom)
        j = k
        while parents[j] > 0:
            f, mom = to_parent_force(j, f, mom)
            j = parents[j]
            entries[(k, j)] = s_dot(j, f, mom)
        if parents[k] >= 0:
            composite[parents[k]] = spatial.inertia_add(
                composite[parents[k]], to_parent_inertia(k, composite[k])
            )

    H = ca.SX.zeros(n, n)
    for (k, j), value in entries.items():
        H[idx[k], idx[j]] = value
        H[idx[j], idx[k]] = value

    # Gravity vector in each joint frame, from the root down (parents precede children).
    g0 = np.asarray(model.gravity.linear, dtype=float)
    grav: list[spatial.Vec3] = [spatial.const_vec(g0)]
    for k in range(1, nj):
        g_par = grav[parents[k]]
        grav.append(spatial.mat_t_vec(rj[k], spatial.mat_t_vec(r0[k], g_par)))
    g = ca.SX.zeros(n, 1)
    for k in range(1, nj):
        m_k, h_k, _ = composite[k]
        f = [spatial.mul(m_k, x) for x in grav[k]]
        mom = spatial.cross(h_k, grav[k])
        g[idx[k]] = spatial.neg(s_dot(k, f, mom))
    return RigidBodyExpressions(q=qs, H=H, g=g)
