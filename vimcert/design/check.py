"""The certified check of a condition on given gains: one function, one work budget.

``vimcert design`` ends with this check on the gains it found, and ``vimcert verify`` runs the
same function on the gains it reads, so a saved design verifies with the same verdict and the
same numbers (certified margin, worst state) on any machine:

* :func:`prepared_condition` prepares the condition (eq37's ``c_H``, iss-weighted's
  ``sigma`` and ``h_max``) under the condition's own fixed box caps, whatever is left of a
  design's budget (the work is still counted there);
* :func:`certified_check` runs the condition's workspace check on exactly ``boxes`` boxes
  (charged to a design's budget when one is given, never limited by what is left of it
  beyond ``boxes`` itself); the certificate's ``detail`` records ``check_boxes`` (the
  allowance) and ``boxes_used``.

The allowance of a check is a number of boxes, never seconds: :func:`default_check_boxes`
(:data:`CHECK_VERTEX_BOXES` shared by the velocity-box vertices the check encloses, so a
6-DoF arm's 16-64 vertices do not multiply the work per check), or the user's
``--check-boxes``. The wall-clock ``budget_s`` is only an outer guard: a check it
interrupted is not decided and its numbers depend on the machine.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from vimcert.conditions import Certificate, Gains, active_joints, velocity_vertices
from vimcert.conditions.enclosure import BoxCounter, box_allowance
from vimcert.design.context import Context, condition_for

__all__ = [
    "CHECK_VERTEX_BOXES",
    "PREP_BOXES",
    "certified_check",
    "check_allowance",
    "check_boxes",
    "default_check_boxes",
    "prepared_condition",
]

#: Work budget of one certified check, in boxes times velocity vertices: 32000 boxes for
#: the planar 2-link arm (2 vertices: only q2 moves H), 4000 for the UR5 (16), 1000 for a
#: 6-DoF arm whose H depends on every joint (64). Each box encloses one matrix per vertex,
#: so the work per check stays about constant.
CHECK_VERTEX_BOXES = 64_000

#: Allowance of a condition's preparation: large on purpose, so that the condition's own
#: fixed caps (iss-weighted: 6000 boxes per tried bound) decide, not what is left of a budget.
PREP_BOXES = 10**9


def check_boxes(vertices: int) -> int:
    """Default box allowance of one certified check over ``vertices`` velocity vertices.

    Examples
    --------
    >>> check_boxes(2), check_boxes(4), check_boxes(64)
    (32000, 16000, 1000)
    """
    return max(CHECK_VERTEX_BOXES // max(int(vertices), 1), 1)


def default_check_boxes(ctx: Context) -> int:
    """The default allowance of a check on ``ctx``: :func:`check_boxes` of its vertices.

    Examples
    --------
    >>> from vimcert.design.context import load_context
    >>> default_check_boxes(load_context("planar2"))  # H depends on q2 only: 2 vertices
    32000
    """
    return check_boxes(len(velocity_vertices(ctx.ws.v_max, active_joints(ctx.dyn))))


def check_allowance(requested: int | None, ctx: Context) -> int:
    """The allowance of each check: ``requested`` (``--check-boxes``), else the default.

    Examples
    --------
    >>> from vimcert.design.context import load_context
    >>> ctx = load_context("planar2")
    >>> check_allowance(None, ctx), check_allowance(500, ctx)
    (32000, 500)
    """
    return default_check_boxes(ctx) if requested is None else max(int(requested), 1)


def prepared_condition(
    name: str,
    ctx: Context,
    *,
    tol: float,
    budget_s: float,
    k_lo: Any = None,
    charge: BoxCounter | None = None,
) -> Any:
    """The condition ``name`` prepared for ``ctx``, its work charged to ``charge``.

    Design and verify both prepare through here: the preparation runs under an allowance of
    :data:`PREP_BOXES` (not what is left of ``charge``), so it gives the same condition
    after any history of work.
    """
    with box_allowance(BoxCounter(PREP_BOXES, parent=charge)):
        return condition_for(name, ctx, tol=tol, budget_s=budget_s, k_lo=k_lo)


def certified_check(
    condition: Any,
    gains: Gains,
    dyn: Any,
    ws: Any,
    *,
    tol: float,
    boxes: int,
    budget_s: float,
    charge: BoxCounter | None = None,
) -> Certificate:
    """The condition's certified workspace check on exactly ``boxes`` boxes.

    Parameters
    ----------
    condition
        A prepared condition (:func:`prepared_condition`).
    gains
        The gains checked.
    dyn, ws
        Dynamics and workspace.
    tol
        Relative tolerance of the enclosures.
    boxes
        The check's work budget [boxes] (at least 1).
    budget_s
        Wall-clock guard [s] (only a guard: work decides).
    charge
        A budget the boxes used are charged to as well (a design's), or None.

    Returns
    -------
    Certificate
        With ``detail["check_boxes"]`` (the allowance) and ``detail["boxes_used"]``.

    Examples
    --------
    >>> import numpy as np
    >>> from vimcert.design.context import load_context
    >>> ctx = load_context("planar2")
    >>> cond = prepared_condition("paper-eq34", ctx, tol=1e-3, budget_s=10.0)
    >>> g = Gains(K0=np.diag([180.0, 120.0]), D=5 * np.eye(2), alpha=0.5)
    >>> cert = certified_check(cond, g, ctx.dyn, ctx.ws, tol=1e-3, boxes=500, budget_s=10.0)
    >>> cert.certified, cert.detail["check_boxes"], cert.detail["boxes_used"] <= 500
    (True, 500, True)
    """
    allowance = max(int(boxes), 1)
    counter = BoxCounter(allowance, parent=charge)
    with box_allowance(counter):
        cert = condition.certify(gains, dyn, ws, tol=tol, budget_s=budget_s)
    return replace(
        cert, detail={**cert.detail, "check_boxes": allowance, "boxes_used": counter.used}
    )
