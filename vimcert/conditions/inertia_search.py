"""Certified ``lambda_min(M(q)) >= 0`` for an inertia matrix function, by the bounds engine.

The preparation of :mod:`vimcert.conditions.iss_weighted` proves three kinds of bound of
``H(q)`` over the joint box, each as ``lambda_min(M(q)) >= 0`` of one matrix function ``M``
that is ``H`` up to an exact power-of-two congruence and a constant shift
(``S H S - t I``, ``S (H - t e_i e_i^T) S``, ``t I - H``). The affine family path of
:func:`vimcert.conditions.enclosure.certify_family` bounds them on boxes a few tenths of a
radian wide only by many boxes; the workspace engine of ``vimcert bounds`` (H's certified
trigonometric polynomial, its congruence bound, the periodic reduction of the box and its
exact symmetry folds, :func:`vimcert.bounds.lambda_min.lambda_min_search`) proves the same
statements over a whole revolute box: on ur5_robot.urdf over +-pi, ``lambda_min(S_v H S_v)
>= 0.0265`` holds after 101591 boxes (121 s CPU), where the affine path reached -1.58 after
96000. ``M`` is a trig polynomial whenever ``H`` is (a constant shift and a power-of-two
scaling keep it one), so the engine fits it directly.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import casadi as ca
import numpy as np

from vimcert.conditions.affine_family import affine_form
from vimcert.conditions.enclosure import (
    FamilyMember,
    capped_allowance,
    certify_family,
    member_function,
)
from vimcert.conditions.rounding import exact

__all__ = [
    "InertiaBound",
    "InertiaProver",
    "SearchOutcome",
    "engine_lambda_min_holds",
    "inertia_expr",
    "inertia_member",
]


@dataclass(frozen=True)
class SearchOutcome:
    """One search: whether ``lambda_min(M) >= 0`` was proved, how far it got, and where.

    Attributes
    ----------
    holds
        Proved over the whole box.
    lower
        The certified lower bound of ``min_q lambda_min(M(q))`` reached (-inf when none).
    boxes
        Boxes bounded.
    worst_lo, worst_hi
        The box with the smallest certified bound at the end.
    """

    holds: bool
    lower: float
    boxes: int
    worst_lo: np.ndarray
    worst_hi: np.ndarray


def engine_lambda_min_holds(
    dyn: Any, expr: ca.SX, lo: np.ndarray, hi: np.ndarray, *, max_boxes: int, tol: float
) -> SearchOutcome:
    """Decide ``lambda_min(expr(q)) >= 0`` over ``[lo, hi]`` within ``max_boxes`` boxes.

    ``expr`` is an SX matrix in ``dyn.q`` (an inertia bound's matrix, module docstring);
    the engine is the one ``vimcert bounds`` uses for min eig H (``"auto"``).
    """
    from vimcert.bounds.lambda_min import lambda_min_result, lambda_min_search
    from vimcert.bounds.workspace.engines import H_enclosure

    shim = SimpleNamespace(H_expr=expr, q=dyn.q, n=dyn.n)
    enclosure = H_enclosure(shim, 1.0, "auto")  # type: ignore[arg-type]
    search = lambda_min_search(
        None,
        np.asarray(lo, dtype=float),
        np.asarray(hi, dtype=float),
        tol=tol,
        threshold=0.0,
        label="inertia bound",
        enclosure=enclosure,
    )
    # the work budget decides; the wall-clock guard is only an outer one
    res = lambda_min_result(search.run(1e9, max(int(max_boxes), 1)), 0.0)
    return SearchOutcome(
        holds=bool(res.certified and res.holds and res.lower >= 0.0),
        lower=float(res.lower),
        boxes=int(res.boxes),
        worst_lo=np.asarray(res.worst_lo, dtype=float),
        worst_hi=np.asarray(res.worst_hi, dtype=float),
    )


#: An inertia bound: (congruence scale, threshold t, joint or None, sign), as
#: :func:`inertia_member` takes them.
InertiaBound = tuple[np.ndarray, float, int | None, float]


def inertia_expr(dyn: Any, scale: np.ndarray, t: float, joint: int | None, sign: float) -> Any:
    """The SX matrix of :func:`inertia_member` (``lambda_min >= 0`` proves the bound)."""
    unit = np.eye(dyn.n) if joint is None else np.diag(np.eye(dyn.n)[joint])
    ss = np.outer(scale, scale)
    if sign < 0:
        return t * ca.DM(unit) - dyn.H_expr
    if joint is None:
        return ca.times(dyn.H_expr, ca.DM(ss)) - t * ca.DM(unit)
    return ca.times(dyn.H_expr - t * ca.DM(unit), ca.DM(ss))


def inertia_member(
    dyn: Any, scale: np.ndarray, t: float, joint: int | None, sign: float
) -> FamilyMember:
    """An inertia bound as a family member: ``lambda_min >= 0`` proves it over the box.

    ``sign = 1, joint = None``: ``S H S - t I`` (``lambda_min(S H S) >= t``);
    ``sign = 1, joint = i``: ``S (H - t e_i e_i^T) S`` (``H >= t e_i e_i^T`` by congruence,
    i.e. ``t <= 1 / (H^-1)_ii``, the effective inertia of joint ``i``);
    ``sign = -1``: ``t I - H`` (``lambda_max H <= t``). Each with its exact affine form.
    """
    n = dyn.n
    eye = np.eye(n)
    ss = np.outer(scale, scale)
    ss_x, t_x = exact(ss), exact(t)
    unit = eye if joint is None else np.diag(eye[joint])
    unit_x = exact(unit)

    def build(H: Any, _Hdot: Any) -> Any:
        if sign < 0:
            return t_x * unit_x - H
        if joint is None:
            return ss_x * H - t_x * unit_x
        return ss_x * (H - t_x * unit_x)

    expr = inertia_expr(dyn, scale, t, joint, sign)
    label = "S H S" if joint is None else f"S (H - t e_{joint + 1} e_{joint + 1}^T) S"
    if sign < 0:
        label = "-H"
    return FamilyMember(
        member_function("inertia", dyn.q, expr), np.zeros(n), label, affine=affine_form(build, n)
    )


class InertiaProver:
    """Proves inertia bounds over the joint box, one try at a time, and keeps how far each got.

    ``engine``: ``"graph"`` or ``"trig"`` (the affine family path of
    :func:`~vimcert.conditions.enclosure.certify_family` on that basis), or ``"workspace"``
    (:func:`engine_lambda_min_holds`, one search per bound). ``reports`` holds, per name,
    the last try's ``target``, certified ``lower`` bound, ``boxes`` and ``worst_box``.
    """

    def __init__(self, dyn: Any, ws: Any, *, tol: float, budget_s: float) -> None:
        self.dyn, self.ws, self.tol, self.budget_s = dyn, ws, tol, budget_s
        self.engine = "graph"
        self.reports: dict[str, dict[str, Any]] = {}

    def _report(self, name: str, target: float, lower: float, boxes: int, box: Any) -> None:
        self.reports[name] = {
            "target": target,
            "lower": lower,
            "boxes": boxes,
            "worst_box": None if box is None else [box[0].tolist(), box[1].tolist()],
        }

    def check(self, specs: list[InertiaBound], cap: int, name: str, target: float) -> bool:
        """Whether every bound of ``specs`` is proved, each within ``cap`` boxes."""
        dyn, ws = self.dyn, self.ws
        if self.engine == "workspace":
            with capped_allowance(cap * len(specs)) as counter:
                for spec in specs:
                    out = engine_lambda_min_holds(
                        dyn,
                        inertia_expr(dyn, *spec),
                        ws.q_min,
                        ws.q_max,
                        max_boxes=cap,
                        tol=self.tol,
                    )
                    counter.charge(out.boxes)
                    self._report(name, target, out.lower, out.boxes, (out.worst_lo, out.worst_hi))
                    if not out.holds:
                        return False
            return True
        res = self._family([inertia_member(dyn, *spec) for spec in specs], cap, self.engine)
        self._report(name, target, res.lower, res.boxes, res.worst_box)
        return bool(res.certified)

    def _family(self, members: list[FamilyMember], cap: int, engine: str) -> Any:
        """:func:`certify_family` of ``members`` over the joint box, within ``cap`` boxes."""
        ws = self.ws
        with capped_allowance(cap):
            return certify_family(
                members,
                ws.q_min,
                ws.q_max,
                0.0,
                tol=self.tol,
                budget_s=self.budget_s,
                dyn=self.dyn,
                engine=engine,
            )

    def check_members(self, members: list[FamilyMember], cap: int) -> bool:
        """Whether every member's ``lambda_min >= 0`` is proved on the graph path within ``cap``.

        The speed bounds' sharper inertia bounds (:mod:`.speed_inertia`) are tried once each,
        in the first round, on the affine family path; they are not reported (a bound not
        proved only leaves the region's bound in place).
        """
        return bool(self._family(members, cap, "graph").certified)
