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
  allowance) and ``boxes_used``;
* :func:`check_request` decides verify's allowance and tolerance: the caller's, else what
  the gains file says the design's final check had (``work.check_boxes``, ``design.tol``:
  a request for work, validated like the flags, never evidence), else the defaults.

The allowance of a check is a number of boxes, never seconds: :func:`default_check_boxes`
(:data:`CHECK_VERTEX_BOXES` shared by the velocity-box vertices the check encloses, so a
6-DoF arm's 16-64 vertices do not multiply the work per check), or the user's
``--check-boxes``. The wall-clock ``budget_s`` is only an outer guard: a check it
interrupted is not decided and its numbers depend on the machine.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from vimcert.conditions import Certificate, Gains, active_joints, velocity_vertices
from vimcert.conditions.enclosure import BoxCounter, box_allowance
from vimcert.design.context import Context, condition_for
from vimcert.design.gainsfile import GainsFile
from vimcert.errors import GainsError
from vimcert.inputs.numeric import BOXES, TOLERANCE, check_number
from vimcert.io import to_jsonable

__all__ = [
    "CHECK_VERTEX_BOXES",
    "DEFAULT_TOL",
    "PREP_BOXES",
    "CheckRequest",
    "certified_check",
    "check_allowance",
    "check_boxes",
    "check_request",
    "default_check_boxes",
    "prepared_condition",
]

#: Work budget of one certified check, in boxes times velocity vertices: 32000 boxes for
#: the planar 2-link arm (2 vertices: only q2 moves H), 2000 for the UR5 (32: q1 does not),
#: 1000 for a 6-DoF arm whose H depends on every joint (64). Each box encloses one matrix
#: per vertex, so the work per check stays about constant.
CHECK_VERTEX_BOXES = 64_000

#: Allowance of a condition's preparation: large on purpose, so that the condition's own
#: fixed caps (iss-weighted: 6000 boxes per tried bound, then four times more per round for
#: the most lenient try, :func:`vimcert.conditions.iss_weighted.prep_caps`) decide, not what
#: is left of a budget.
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


#: Enclosure tolerance when neither the caller nor the file's design gives one (design's).
DEFAULT_TOL = 1e-3


@dataclass(frozen=True)
class CheckRequest:
    """The work of each certified check: boxes and tolerance, and who asked for them.

    Attributes
    ----------
    boxes
        Box allowance of each condition's certified check.
    tol
        Relative tolerance of the enclosures.
    boxes_from, tol_from
        ``"caller"`` (``--check-boxes``, ``--tol``), ``"file"`` (the design's record, a
        request) or ``"default"``.
    """

    boxes: int
    tol: float
    boxes_from: str
    tol_from: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return to_jsonable(self.__dict__)


def check_request(
    gf: GainsFile, ctx: Context, *, boxes: int | None = None, tol: float | None = None
) -> CheckRequest:
    """The work of verify's checks: the caller's, else the file's design's, else the default.

    The file's values (``work.check_boxes``, ``design.tol``) are validated like the flags
    and used only as a request for work: nothing else in the file is read here.

    Raises
    ------
    GainsError
        A recorded value that is not a number in the flag's range.

    Examples
    --------
    >>> from vimcert.design import gains_from_dict
    >>> from vimcert.design.context import load_context
    >>> gf = gains_from_dict({"robot": "planar2", "K0": [[1, 0], [0, 1]], "D": [[1, 0], [0, 1]],
    ...                       "work": {"check_boxes": 500}, "design": {"tol": 1e-4}})
    >>> r = check_request(gf, load_context("planar2"))
    >>> r.boxes, r.tol, r.boxes_from
    (500, 0.0001, 'file')
    >>> check_request(gf, load_context("planar2"), boxes=20).boxes
    20
    """
    work, design = gf.report.get("work"), gf.report.get("design")
    asked_boxes = work.get("check_boxes") if isinstance(work, dict) else None
    asked_tol = design.get("tol") if isinstance(design, dict) else None
    if boxes is not None:
        n, n_from = int(boxes), "caller"
    elif asked_boxes is not None:
        n = int(check_number(asked_boxes, "work.check_boxes", BOXES, error=GainsError))
        n_from = "file"
    else:
        n, n_from = default_check_boxes(ctx), "default"
    if tol is not None:
        t, t_from = float(tol), "caller"
    elif asked_tol is not None:
        t = float(check_number(asked_tol, "design.tol", TOLERANCE, error=GainsError))
        t_from = "file"
    else:
        t, t_from = DEFAULT_TOL, "default"
    return CheckRequest(n, t, n_from, t_from)
