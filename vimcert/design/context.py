"""Loading a robot, its dynamics and workspace once, and the condition objects that need them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.conditions import condition_class
from vimcert.conditions.enclosure import FamilyMember, certify_family, member_function
from vimcert.errors import GainsError, VimcertError

__all__ = ["Context", "H_eig_max", "condition_for", "gains_context", "load_context"]


@dataclass(frozen=True)
class Context:
    """A robot with its dynamics and workspace."""

    robot: Any
    dyn: Any
    ws: Any


def load_context(
    robot: Any = None,
    urdf: str | None = None,
    *,
    q_min: Any = None,
    q_max: Any = None,
    vmax: Any = None,
    select: Any = None,
) -> Context:
    """Load (or take) a robot, build its dynamics and validate the workspace.

    Parameters
    ----------
    robot
        A :class:`vimcert.robot.RobotModel`, a built-in name, or None (``planar2`` unless
        ``urdf`` is given).
    urdf
        A URDF path.
    q_min, q_max, vmax
        Workspace overrides (scalars or per joint).
    select
        A :class:`vimcert.robot.JointSelection` (``--lock``, ``--joints``) applied to the
        robot before anything is built, or None.
    """
    from vimcert.dynamics import build_dynamics
    from vimcert.robot import Workspace, load_robot
    from vimcert.robot.selection import select_robot

    if robot is not None and not isinstance(robot, str):
        model = robot if select is None else select_robot(robot, select)
    else:
        model = load_robot(robot, urdf, select=select)
    ws = Workspace.from_robot(model, q_min=q_min, q_max=q_max, vmax=vmax)
    return Context(robot=model, dyn=build_dynamics(model), ws=ws)


def gains_context(gains_file: Any) -> Context:
    """The context a gains file was designed in: its robot, its chain, its workspace.

    A file that records a reduced chain (``selection``) is loaded with every recorded
    joint locked at its value, and the rebuilt chain must match the record.

    Raises
    ------
    GainsError
        The rebuilt chain differs from the file's record (one line naming the difference).
    """
    from vimcert.robot import load_robot

    record = gains_file.selection
    robot = load_robot(
        gains_file.robot,
        gains_file.urdf,
        select=None if record is None else record.selection(),
    )
    if record is not None:  # before the workspace, whose vectors follow the chain's joints
        record.check(robot)
    names = gains_file.workspace.get("joint_names")
    if names is not None and tuple(names) != tuple(robot.joint_names):
        # the vectors and matrices are by position: another order is another controller
        raise GainsError(
            f"workspace.joint_names {', '.join(names)} are not the joints of {robot.name} "
            f"({', '.join(robot.joint_names)}), in this order"
        )
    ctx = load_context(
        robot,
        q_min=gains_file.workspace.get("q_min"),
        q_max=gains_file.workspace.get("q_max"),
        vmax=gains_file.workspace.get("vmax"),
    )
    q_d = getattr(gains_file, "q_d", None)
    if q_d is not None and not ctx.ws.contains(q_d):
        raise GainsError(
            f"q_d {list(q_d)} is outside the joint box; the set point must be a "
            "configuration of the workspace the gains are certified on"
        )
    return ctx


def condition_for(name: str, ctx: Context, *, tol: float, budget_s: float, k_lo: Any = None) -> Any:
    """The condition object after its preparation step (eq37's ``c_H``, iss-weighted's scale).

    The preparation is the registered class's ``prepare`` (a capability of the condition),
    so nothing here knows a condition by name.
    """
    return condition_class(name).prepare(ctx, k_lo=k_lo, tol=tol, budget_s=budget_s)


def H_eig_max(ctx: Context, *, tol: float, budget_s: float) -> tuple[float, bool]:
    """Certified upper bound of ``lambda_max H(q)`` over the joint box: ``(bound, certified)``."""
    member = FamilyMember(
        member_function("minusH", ctx.dyn.q, -ctx.dyn.H_expr), np.zeros(ctx.ws.n), "-H"
    )
    try:
        res = certify_family([member], ctx.ws.q_min, ctx.ws.q_max, None, tol=tol, budget_s=budget_s)
    except VimcertError:
        raise
    return -res.lower, res.certified
