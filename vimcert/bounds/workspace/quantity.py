"""Each workspace quantity as a resumable branch and bound, and each bounded on its own.

A :class:`Quantity` is a named :class:`~vimcert.bounds.bnb.maximise.Maximiser` with its tolerance
and the way its branch-and-bound result reads as a
:class:`~vimcert.bounds.workspace.sandwich.Sandwich`. :func:`c_h_quantity`, :func:`zeta_quantity` and
:func:`h_eig_quantity` build them; the workspace scheduler
(:mod:`vimcert.bounds.workspace.schedule`) interleaves their steps, and :func:`bound_c_H`,
:func:`bound_zeta` and :func:`bound_H_eig` run one to its end. See
:mod:`vimcert.bounds.workspace.c_h_zeta` and :mod:`vimcert.bounds.lambda_min` for what makes
each certified side rigorous.

Examples
--------
>>> from vimcert.dynamics import build_dynamics
>>> from vimcert.robot import Workspace, load_robot
>>> robot = load_robot("planar2")
>>> s = bound_c_H(build_dynamics(robot), Workspace.from_robot(robot), budget_s=20)
>>> s.certified and s.lower <= 0.25 * (1 + 2**0.5) <= s.upper
True
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.bnb.executor import BoxExecutor
from vimcert.bounds.bnb.maximise import BnBResult, Maximiser
from vimcert.bounds.interval.arith import rup
from vimcert.bounds.lambda_min import lambda_min_result, lambda_min_search
from vimcert.bounds.sx.stack import StackEnclosure
from vimcert.bounds.workspace.c_h_zeta import (
    c_h_bound,
    c_h_value,
    zeta_bound,
    zeta_point,
    zeta_value,
)
from vimcert.bounds.workspace.cost_model import quantity_cost
from vimcert.bounds.workspace.engines import H_enclosure, dH_enclosure, folded_box, reduced_box
from vimcert.bounds.workspace.model_order import resolve_order
from vimcert.bounds.workspace.result import METHODS
from vimcert.bounds.workspace.sandwich import Sandwich
from vimcert.dynamics import Dynamics
from vimcert.errors import WorkspaceError
from vimcert.progress import ProgressFn
from vimcert.robot import Workspace

__all__ = [
    "Quantity",
    "bound_H_eig",
    "bound_H_eigs",
    "bound_c_H",
    "bound_zeta",
    "c_h_quantity",
    "h_eig_quantity",
    "joint_box",
    "zeta_quantity",
]

Arr = NDArray[np.float64]


@dataclass
class Quantity:
    """A workspace quantity's resumable search.

    Attributes
    ----------
    name
        ``"c_H"``, ``"zeta"``, ``"H_eig_min"`` or ``"H_eig_max"``.
    search
        The branch and bound (of ``-lambda_min`` for the eigenvalue quantities).
    tol
        Its relative tolerance.
    read
        Its branch-and-bound result as a sandwich.
    cost
        Counted operations per box (:func:`~vimcert.bounds.workspace.cost_model.quantity_cost`; a
        static estimate from the enclosure's structure, never a clock).
    """

    name: str
    search: Maximiser
    tol: float
    read: Callable[[BnBResult], Sandwich]
    cost: float = 1.0

    def __post_init__(self) -> None:
        self.search.cost_us = self.cost  # sizes the executor's batches, never a result

    @property
    def priority(self) -> float:
        """Gap over tolerance per unit of work spent, from the bound state and the static
        cost only (the scheduler's key).

        The work spent is the boxes bounded times :attr:`cost`. A non-finite gap counts
        as 2, the largest finite relative gap.
        """
        return min(self.search.gap, 2.0) / self.tol / (max(self.search.boxes, 1) * self.cost)

    def sandwich(self) -> Sandwich:
        """The sandwich now."""
        return self.read(self.search.result())


def joint_box(dyn: Dynamics, ws: Workspace) -> tuple[Arr, Arr]:
    """The workspace's joint box as float arrays, checked against the robot's joints."""
    lo = np.asarray(ws.q_min, dtype=np.float64)
    hi = np.asarray(ws.q_max, dtype=np.float64)
    if lo.size != dyn.n:
        raise WorkspaceError(f"workspace has {lo.size} joints but the robot has {dyn.n}")
    return lo, hi


def _kernel(enc: Any) -> str:
    """What computed the enclosures: ``"c"`` (:mod:`vimcert.bounds.trig.kernel`) or ``"numpy"``."""
    return str(getattr(enc, "kernel", "numpy"))


def _max_sandwich(res: BnBResult, name: str, detail: dict[str, Any]) -> Sandwich:
    return Sandwich(
        lower=res.lower,
        upper=res.upper,
        argmax=res.argmax,
        certified=bool(np.isfinite(res.upper)),
        method=METHODS[name],
        gap=res.gap,
        boxes=res.boxes,
        time_s=res.time_s,
        converged=res.converged,
        sense="max",
        detail={"stopped": res.stopped, **detail},
    )


@dataclass(frozen=True)
class _Bound:
    """``fn(enc, lo, hi, *extra)`` as a picklable callable (shipped to Dask workers)."""

    fn: Callable[..., Any]
    enc: StackEnclosure
    extra: tuple[Any, ...] = ()
    #: Added (rounded up) to the bound, the first output: a folded box's slack.
    slack: float = 0.0

    def __call__(self, *args: Arr) -> Any:
        out = self.fn(self.enc, *args, *self.extra)
        if self.slack == 0.0:
            return out
        ub, score = out
        return rup(np.asarray(ub, dtype=np.float64) + self.slack), score


def _dH_quantity(
    name: str,
    bound: Callable[..., tuple[Arr, Arr]],
    value: Callable[[StackEnclosure, Arr], Arr],
    dyn: Dynamics,
    ws: Workspace,
    tol: float,
    enclosure: StackEnclosure | None,
    executor: BoxExecutor | None,
    engine: str,
    order: str,
) -> tuple[Maximiser, StackEnclosure, str, list[str]]:
    """The search of a ``dH/dq`` quantity over the workspace box, periodically reduced and
    folded by the proven symmetries (their lines are returned for the sandwich's detail)."""
    lo, hi = joint_box(dyn, ws)
    enc = enclosure or dH_enclosure(dyn, engine)
    used = resolve_order(order, name, enc)
    lo, hi = reduced_box(enc, lo, hi)
    fold = folded_box(enc, lo, hi)
    search = Maximiser(
        _Bound(bound, enc, (used,), fold.slack),
        _Bound(value, enc),
        fold.lo,
        fold.hi,
        tol=tol,
        label=name,
        executor=executor,
    )
    return search, enc, used, fold.describe()


def c_h_quantity(
    dyn: Dynamics,
    ws: Workspace,
    *,
    tol: float = 0.01,
    enclosure: StackEnclosure | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
    order: str = "auto",
) -> Quantity:
    """``c_H = sup_q sum_i ||dH/dq_i(q)||_2`` as a :class:`Quantity`.

    Parameters
    ----------
    dyn
        The robot's dynamics.
    ws
        The workspace (only the joint box is used).
    tol
        Relative gap to reach.
    enclosure
        A prebuilt enclosure of the ``dH/dq_i`` (shared with zeta), e.g.
        :func:`~vimcert.bounds.workspace.engines.dH_enclosure`.
    executor
        Where boxes are evaluated (:mod:`vimcert.bounds.bnb.executor`; serial by default).
    engine
        One of :data:`~vimcert.bounds.workspace.engines.ENGINES` (when no enclosure is given).
    order
        One of :data:`~vimcert.bounds.workspace.model_order.ORDERS`; the order used is in the
        sandwich's ``detail["order"]``.
    """
    args = (dyn, ws, tol, enclosure, executor, engine, order)
    search, enc, used, folds = _dH_quantity("c_H", c_h_bound, c_h_value, *args)
    detail = {"order": used, "kernel": _kernel(enc), "folds": folds}
    return Quantity(
        "c_H",
        search,
        tol,
        lambda res: _max_sandwich(res, "c_H", detail),
        quantity_cost("c_H", enc, used),
    )


def zeta_quantity(
    dyn: Dynamics,
    ws: Workspace,
    *,
    tol: float = 0.01,
    enclosure: StackEnclosure | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
    order: str = "auto",
) -> Quantity:
    """``zeta = sup ||Hdot(q, qdot)||_2 / ||qdot||_2`` as a :class:`Quantity`.

    Parameters are those of :func:`c_h_quantity`. The maximising unit ``qdot`` direction
    is reported in ``detail["qd_direction"]``.
    """
    args = (dyn, ws, tol, enclosure, executor, engine, order)
    search, enc, used, folds = _dH_quantity("zeta", zeta_bound, zeta_value, *args)

    def read(res: BnBResult) -> Sandwich:
        _, u = zeta_point(enc.points(res.argmax[None, :]))
        detail = {
            "order": used,
            "qd_direction": u[0].tolist(),
            "kernel": _kernel(enc),
            "folds": folds,
        }
        return _max_sandwich(res, "zeta", detail)

    return Quantity("zeta", search, tol, read, quantity_cost("zeta", enc, used))


def h_eig_quantity(
    dyn: Dynamics,
    ws: Workspace,
    which: str = "min",
    *,
    tol: float = 0.01,
    enclosure: StackEnclosure | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
) -> Quantity:
    """``min_q lambda_min(H(q))`` (``which="min"``) or ``max_q lambda_max(H(q))``.

    ``lambda_max(H) = -lambda_min(-H)``, so both are
    :func:`~vimcert.bounds.lambda_min.lambda_min_search`; ``enclosure`` encloses ``+H``
    for ``"min"`` and ``-H`` for ``"max"``. Other parameters are those of
    :func:`c_h_quantity` (the model order does not apply).
    """
    if which not in ("min", "max"):
        raise WorkspaceError(f"which must be 'min' or 'max', not {which!r}")
    lo, hi = joint_box(dyn, ws)
    sign = 1.0 if which == "min" else -1.0
    name = f"H_eig_{which}"
    enclosure = enclosure or H_enclosure(dyn, sign, engine)
    # the search folds its box itself; the folds are recorded beside the sandwich
    folds = folded_box(enclosure, *reduced_box(enclosure, lo, hi)).describe()
    search = lambda_min_search(
        None,
        lo,
        hi,
        tol=tol,
        label=f"{which} eig H",
        executor=executor,
        enclosure=enclosure,
    )

    def read(res: BnBResult) -> Sandwich:
        r = lambda_min_result(res)
        lower, upper = (r.lower, r.sampled_min) if sign > 0 else (-r.sampled_min, -r.lower)
        return Sandwich(
            lower=lower,
            upper=upper,
            argmax=r.argmin,
            certified=r.certified,
            method=METHODS[name],
            gap=r.gap,
            boxes=r.boxes,
            time_s=r.time_s,
            converged=r.converged,
            sense="min" if sign > 0 else "max",
            detail={"stopped": r.stopped, "kernel": _kernel(enclosure), "folds": folds},
        )

    return Quantity(name, search, tol, read, quantity_cost(name, enclosure))


def _alone(
    q: Quantity, budget_s: float, max_boxes: int | None, progress: ProgressFn | None
) -> Sandwich:
    return q.read(q.search.run(budget_s, max_boxes, progress))


def bound_c_H(
    dyn: Dynamics,
    ws: Workspace,
    *,
    tol: float = 0.01,
    budget_s: float = 60.0,
    progress: ProgressFn | None = None,
    enclosure: StackEnclosure | None = None,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
    order: str = "auto",
) -> Sandwich:
    """Sandwich ``c_H`` over the workspace box (:func:`c_h_quantity` run to its end).

    ``budget_s`` is the wall-clock guard in seconds, ``max_boxes`` the work budget in
    boxes (None: only the guard), ``progress`` a progress callback; the other parameters
    are those of :func:`c_h_quantity`.
    """
    q = c_h_quantity(
        dyn, ws, tol=tol, enclosure=enclosure, executor=executor, engine=engine, order=order
    )
    return _alone(q, budget_s, max_boxes, progress)


def bound_zeta(
    dyn: Dynamics,
    ws: Workspace,
    *,
    tol: float = 0.01,
    budget_s: float = 60.0,
    progress: ProgressFn | None = None,
    enclosure: StackEnclosure | None = None,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
    order: str = "auto",
) -> Sandwich:
    """Sandwich ``zeta`` over the workspace box (:func:`zeta_quantity` run to its end).

    Parameters are those of :func:`bound_c_H`.
    """
    q = zeta_quantity(
        dyn, ws, tol=tol, enclosure=enclosure, executor=executor, engine=engine, order=order
    )
    return _alone(q, budget_s, max_boxes, progress)


def bound_H_eig(
    dyn: Dynamics,
    ws: Workspace,
    *,
    which: str = "min",
    tol: float = 0.01,
    budget_s: float = 15.0,
    progress: ProgressFn | None = None,
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    engine: str = "auto",
    enclosure: StackEnclosure | None = None,
) -> Sandwich:
    """Sandwich of an extreme eigenvalue of H (:func:`h_eig_quantity` run to its end).

    Parameters are those of :func:`h_eig_quantity` and :func:`bound_c_H`.
    """
    q = h_eig_quantity(
        dyn, ws, which, tol=tol, enclosure=enclosure, executor=executor, engine=engine
    )
    return _alone(q, budget_s, max_boxes, progress)


def bound_H_eigs(
    dyn: Dynamics,
    ws: Workspace,
    *,
    tol: float = 0.01,
    budget_s: float = 30.0,
    progress: ProgressFn | None = None,
) -> tuple[Sandwich, Sandwich]:
    """Both :func:`bound_H_eig` sandwiches, half the budget each."""
    return (
        bound_H_eig(dyn, ws, which="min", tol=tol, budget_s=budget_s / 2, progress=progress),
        bound_H_eig(dyn, ws, which="max", tol=tol, budget_s=budget_s / 2, progress=progress),
    )
