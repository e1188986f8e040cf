"""Certified workspace bounds of a robot: c_H, zeta and the extreme eigenvalues of H.

Each quantity is a :class:`~vimcert.bounds.workspace.sandwich.Sandwich` over the workspace's joint
box: a value attained at a reported configuration (Halton samples, branch-and-bound box
centres and L-BFGS-B ascent) and a certified bound from branch and bound
(:mod:`vimcert.bounds.bnb.maximise`) on centred interval enclosures of CasADi SX
(:mod:`vimcert.bounds.sx.centred`) with rigorous float linear algebra
(:mod:`vimcert.bounds.interval.linalg`). See those modules for exactly what makes the bounds
rigorous; the single assumption beyond IEEE 754 is that libm's sin/cos/exp are accurate to
16 ulp.

The four searches (:mod:`vimcert.bounds.workspace.quantity`) share one budget through the
work-driven scheduler of :mod:`vimcert.bounds.workspace.schedule`: rounds of boxes, shared in
proportion to each quantity's gap over its tolerance. The enclosures are chosen in
:mod:`vimcert.bounds.workspace.engines`; the result is :class:`WorkspaceBounds`
(:mod:`vimcert.bounds.workspace.result`).

Examples
--------
>>> from vimcert.dynamics import build_dynamics
>>> from vimcert.robot import Workspace, load_robot
>>> robot = load_robot("planar2")
>>> wb = workspace_bounds(build_dynamics(robot), Workspace.from_robot(robot), budget_s=20)
>>> wb.c_H.lower <= 0.25 * (1 + 2**0.5) <= wb.c_H.upper
True
"""

from __future__ import annotations

import time

from vimcert.bounds.bnb.executor import BoxExecutor
from vimcert.bounds.workspace.engines import H_enclosure, dH_enclosure
from vimcert.bounds.workspace.quantity import (
    c_h_quantity,
    h_eig_quantity,
    joint_box,
    zeta_quantity,
)
from vimcert.bounds.workspace.result import WorkspaceBounds
from vimcert.bounds.workspace.schedule import schedule
from vimcert.dynamics import Dynamics
from vimcert.progress import ProgressFn, report_progress
from vimcert.robot import Workspace

__all__ = [
    "workspace_bounds",
]


def workspace_bounds(
    dyn: Dynamics,
    ws: Workspace,
    tol: float = 0.01,
    budget_s: float = 60.0,
    progress: ProgressFn | None = None,
    *,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
    order: str = "auto",
) -> WorkspaceBounds:
    """Certified sandwiches of c_H, zeta and the extreme eigenvalues of H over a joint box.

    Parameters
    ----------
    dyn
        The robot's dynamics (:func:`vimcert.dynamics.build_dynamics`).
    ws
        The workspace; its joint box is bounded.
    tol
        Relative gap ``(upper - lower) / upper`` to reach for each quantity.
    budget_s
        Wall-clock guard in seconds for the whole run.
    progress
        Progress callback.
    max_boxes
        Work budget in boxes over all four quantities (each bounds its whole box once
        first), spent in rounds by :func:`~vimcert.bounds.workspace.schedule.schedule`: each to
        the quantity with the largest gap relative to ``tol`` per box it has used. With a box budget the
        result is the same on every machine (unless the wall-clock guard fires, which
        each sandwich reports in ``detail["stopped"]``). None: the same policy runs until
        ``budget_s`` is spent.
    executor
        Where boxes are evaluated (:class:`~vimcert.bounds.bnb.executor.DaskExecutor` for a
        cluster); the results do not depend on it.
    engine
        One of :data:`~vimcert.bounds.workspace.engines.ENGINES`.
    order
        Model order of c_H and zeta, one of :data:`~vimcert.bounds.workspace.model_order.ORDERS`.

    Returns
    -------
    WorkspaceBounds

    Notes
    -----
    Over 80 lines only with this documentation; the body (about 30 lines) builds the four
    searches, schedules them and collects the result.

    Examples
    --------
    >>> from vimcert.dynamics import build_dynamics
    >>> from vimcert.robot import Workspace, load_robot
    >>> robot = load_robot("planar2-rods")
    >>> wb = workspace_bounds(build_dynamics(robot), Workspace.from_robot(robot), budget_s=20)
    >>> wb.all_certified, round(wb.zeta.upper, 2)
    (True, 0.3)
    """
    t0 = time.perf_counter()
    lo, hi = joint_box(dyn, ws)
    enc = dH_enclosure(dyn, engine)
    quantities = [
        h_eig_quantity(
            dyn, ws, "min", tol=tol, executor=executor, enclosure=H_enclosure(dyn, 1.0, engine)
        ),
        h_eig_quantity(
            dyn, ws, "max", tol=tol, executor=executor, enclosure=H_enclosure(dyn, -1.0, engine)
        ),
        c_h_quantity(dyn, ws, tol=tol, executor=executor, enclosure=enc, order=order),
        zeta_quantity(dyn, ws, tol=tol, executor=executor, enclosure=enc, order=order),
    ]
    run = schedule(quantities, max_boxes=max_boxes, budget_s=budget_s, progress=progress, t0=t0)
    out = {q.name: q.sandwich() for q in quantities}
    report_progress(progress, 1.0, 1.0, "bounds done")
    return WorkspaceBounds(
        robot=dyn.robot.name,
        dof=dyn.n,
        q_min=lo.copy(),
        q_max=hi.copy(),
        c_H=out["c_H"],
        zeta=out["zeta"],
        H_eig_min=out["H_eig_min"],
        H_eig_max=out["H_eig_max"],
        tol=tol,
        time_s=time.perf_counter() - t0,
        boxes=run.boxes,
        stopped=run.stopped,
    )
