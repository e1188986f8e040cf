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

__all__ = ["SearchOutcome", "engine_lambda_min_holds"]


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
