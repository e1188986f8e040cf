"""``verify_gains``: re-check saved (or hand-edited) gains over the workspace.

Nothing a gains file says about itself is trusted: every condition is re-certified from the
gains, the robot and the workspace, and for each one the largest uniform speed bound it
certifies is found by bisection on the certified check (:func:`vimcert.design.vmax.largest_vmax`).

Work decides every verdict: each condition's certified check is
:func:`vimcert.design.check.certified_check` (the check ``vimcert design`` ended with) on a
fixed number of boxes, and each bisection bounds its probes' boxes
(:func:`vimcert.design.vmax.largest_vmax`). The check's allowance and tolerance are
``check_boxes`` and ``tol`` when given; else what the file's design recorded
(``work.check_boxes``, ``design.tol``), taken as a request: they say how much work to do,
never what holds, so a file that lies about them only makes verify do more or less work
(a larger value is bounded by the clock guard, a smaller one reports "not certified" when
the boxes do not suffice); else the defaults of ``vimcert design``
(:func:`vimcert.design.check.default_check_boxes`, ``tol = 1e-3``). A saved design is
therefore re-checked on exactly the work its final check had, and gets its verdict and its
numbers again. ``budget_s`` is only the outer wall-clock guard of
the whole call: every step may use what is left of it, and a step it interrupted says so (a
note, ``guard_hit`` in the vmax range) and reports ``certified`` False, never a verdict it
could not prove.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.conditions import (
    CONDITION_NAMES,
    Certificate,
    Gains,
    condition_class,
)
from vimcert.conditions.blocks import iss_eps_floor
from vimcert.conditions.registry import missing_gains
from vimcert.design.budget import Budget
from vimcert.design.check import (
    CHECK_VERTEX_BOXES,
    DEFAULT_TOL,
    CheckRequest,
    certified_check,
    check_boxes,
    check_request,
    prepared_condition,
)
from vimcert.design.context import Context, gains_context
from vimcert.design.gainsfile import GainsFile, load_gains
from vimcert.design.iss_region import iss_region, iss_region_dict
from vimcert.design.requirement import Requirement
from vimcert.design.result import UNITS
from vimcert.design.vmax import (
    VMAX_PROBES,
    VmaxRange,
    largest_vmax,
    sampled_states,
    violated_at,
)
from vimcert.dynamics.positivity import mass_matrix_positivity
from vimcert.errors import GainsError
from vimcert.io import to_jsonable
from vimcert.progress import ProgressFn, report_progress

# CHECK_VERTEX_BOXES, check_boxes (and the request) live in check.py, re-exported here
__all__ = [
    "CHECK_VERTEX_BOXES",
    "DEFAULT_ISS_MARGIN",
    "DEFAULT_TOL",
    "CheckRequest",
    "ConditionCheck",
    "VerifyResult",
    "check_boxes",
    "check_request",
    "verify_gains",
]

#: Note added to a check the wall-clock guard interrupted.
GUARD_NOTE = (
    "the wall-clock guard (--budget) fired before this check finished: it is not decided "
    "and the numbers depend on the machine; raise --budget"
)

#: Margin c used for ``iss`` when the file gives none (the certificate needs c > 0).
DEFAULT_ISS_MARGIN = 1e-3


@dataclass(frozen=True)
class ConditionCheck:
    """One condition's verdict on the gains.

    Attributes
    ----------
    condition
        The condition.
    certificate
        The certified check at the file's workspace.
    vmax
        The largest uniform speed bound certified (bisection), or None when skipped.
    gains
        The gains checked (for ``iss``, with the eps and margin used).
    notes
        What was assumed (searched eps, default margin).
    region
        The certified region, gain and decay rate with units (conditions that state one),
        or None.
    misses
        What the region misses of the requirement the file states (``iss-weighted``; the
        requirement is a request: it can only fail a check, never pass one).
    premise
        Whether ``H(q) > 0`` is proved (every certificate's V contains ``qdot^T H qdot``):
        without it no check reads certified, whatever its margin.
    """

    condition: str
    certificate: Certificate
    vmax: VmaxRange | None
    gains: Gains
    notes: tuple[str, ...] = ()
    region: dict[str, Any] | None = None
    misses: tuple[str, ...] = ()
    premise: bool = True

    @property
    def certified(self) -> bool:
        """The certificate holds and so does its premise ``H(q) > 0``."""
        return self.certificate.certified and self.premise

    @property
    def degenerate(self) -> dict[str, Any] | None:
        """Why the certified decay is too slow to sell (:mod:`vimcert.design.degenerate`)."""
        from vimcert.design.degenerate import degenerate_reason

        if self.region is None or not self.certified:
            return None
        return degenerate_reason(float(self.region["decay_rate"]), self.gains.eps)

    @property
    def ok(self) -> bool:
        """Certified to hold, and the region rigorous and covering the file's requirement."""
        rigorous = self.region is None or self.region.get("certified", True) is not False
        return self.certified and rigorous and not self.misses

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        out: dict[str, Any] = {
            "condition": self.condition,
            "ok": self.ok,
            **self.certificate.to_dict(),
        }
        # the margin stays as computed; the verdict needs the premise too
        out["certified"] = self.certified
        if not self.premise:
            out["premise"] = "H(q) > 0 not proved"
        out["vmax_range"] = None if self.vmax is None else self.vmax.to_dict()
        if self.gains.eps is not None:
            out["eps"] = self.gains.eps
            out["margin"] = self.gains.margin
        out["notes"] = list(self.notes)
        if self.region is not None:
            out["region"] = self.region
        if self.misses:
            out["requirement_missed"] = list(self.misses)
        out["degenerate"] = self.degenerate
        return to_jsonable(out)


@dataclass(frozen=True)
class VerifyResult:
    """All conditions' verdicts on one gains file.

    Attributes
    ----------
    robot
        The robot's name.
    workspace
        The workspace checked.
    checks
        One :class:`ConditionCheck` per condition.
    source
        The gains file, when read from one.
    wall_s
        Wall time.
    selection
        The reduced chain checked (the file's ``selection``), or None for the whole robot.
    wrench
        The file's wrench bound re-proved (:func:`vimcert.design.wrench.wrench_torque_bound`
        on this robot and box) with ``covered``: whether a certified ``|d|`` bound of a
        check covers its joint-torque bound; None when the file states no wrench.
    mass_matrix
        The proof (or not) of ``H(q) > 0``, every certificate's premise.
    check
        The work of each certified check (boxes, tolerance) and who asked for it.
    """

    robot: str
    workspace: dict[str, Any]
    checks: list[ConditionCheck]
    source: str | None = None
    wall_s: float = 0.0
    selection: dict[str, Any] | None = None
    wrench: dict[str, Any] | None = None
    mass_matrix: dict[str, Any] | None = None
    check: CheckRequest | None = None

    @property
    def ok(self) -> bool:
        """Every condition certified, and ``H(q) > 0`` proved (every certificate's premise)."""
        proved = self.mass_matrix is None or self.mass_matrix["positive_definite"] == "proved"
        # a wrench the file states is a requirement: its re-proved torque must be covered
        covered = self.wrench is None or bool(self.wrench["covered"])
        return proved and covered and all(c.ok for c in self.checks)  # each carries the premise

    @property
    def failed(self) -> list[ConditionCheck]:
        """The conditions that were not certified."""
        return [c for c in self.checks if not c.ok]

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return to_jsonable(
            {
                "ok": self.ok,
                "robot": self.robot,
                "source": self.source,
                "workspace": self.workspace,
                "checks": [c.to_dict() for c in self.checks],
                "wall_s": self.wall_s,
                **({"selection": self.selection} if self.selection is not None else {}),
                **({"wrench": self.wrench} if self.wrench is not None else {}),
                **({"mass_matrix": self.mass_matrix} if self.mass_matrix is not None else {}),
                **({"check": self.check.to_dict()} if self.check is not None else {}),
                "units": UNITS,
            }
        )


def _verdict(condition: Any, gains: Gains, ctx: Context, cert: Certificate) -> str | None:
    """The check's verdict, reused by the bisection: certified, counterexample or budget."""
    if cert.certified:
        return "certified"
    if violated_at(condition, gains, ctx.dyn, cert.worst_state, condition.required_margin(gains)):
        return "counterexample"
    return "budget"


def _iss_gains(condition: Any, gains: Gains, ctx: Context) -> tuple[Gains, list[str]]:
    notes: list[str] = []
    if gains.margin <= 0:
        gains = replace(gains, margin=DEFAULT_ISS_MARGIN)
        notes.append(f"no margin in the file: c = {DEFAULT_ISS_MARGIN:g}")
    if gains.eps is None:
        lo = iss_eps_floor(gains.mu, gains.margin, float(np.linalg.eigvalsh(gains.k_lo)[0]))
        batch = sampled_states(ctx.dyn, ctx.ws, 16)
        grid = np.geomspace(lo * 1.02, lo * 1e3 + 1.0, 25)
        best = max(
            grid, key=lambda e: float(np.min(condition.margin(batch, replace(gains, eps=float(e)))))
        )
        gains = replace(gains, eps=float(best))
        notes.append(f"no eps in the file: eps = {best:.4g} maximises the sampled margin")
    return gains, notes


def verify_gains(
    source: GainsFile | str | os.PathLike[str],
    *,
    conditions: Sequence[str] | None = None,
    tol: float | None = None,
    budget_s: float = 60.0,
    bisect: bool = True,
    context: Context | None = None,
    progress: ProgressFn | None = None,
    vmax_probes: int = VMAX_PROBES,
    vmax_boxes: int | None = None,
    check_boxes: int | None = None,
) -> VerifyResult:
    """Certify saved gains over their workspace, with the vmax range of each condition.

    Parameters
    ----------
    source
        A gains file path or a loaded :class:`GainsFile`.
    conditions
        Conditions to check; default the file's with their companions (``paper-eq12`` for
        the paper conditions, as a design checks them), else every condition its constants
        allow.
    tol
        Enclosure tolerance; None: the file's design's (a request), else 1e-3.
    budget_s
        The wall-clock guard of the whole call (all conditions and bisections; see the
        module docstring: work, not this, decides the verdicts).
    bisect
        Whether to compute the vmax ranges.
    context
        A preloaded robot/dynamics/workspace.
    progress
        Progress callback.
    vmax_probes, vmax_boxes
        Work budget of each vmax bisection: certified probes, and boxes over all its probes
        (None: 2000 per probe).
    check_boxes
        Work budget of each condition's certified check [boxes]; None: the file's design's
        (a request), else :func:`vimcert.design.check.default_check_boxes`.

    Returns
    -------
    VerifyResult

    Raises
    ------
    GainsError
        A malformed file, or a condition the file lacks constants for (alpha).

    Examples
    --------
    >>> from pathlib import Path
    >>> path = Path(__file__).parents[2] / "examples" / "park-choi-2link.yaml"
    >>> verify_gains(path, conditions=["paper-eq34"], bisect=False).ok
    True
    """
    start = time.perf_counter()
    budget = Budget(budget_s)
    gf = source if isinstance(source, GainsFile) else load_gains(source)
    ctx = context or gains_context(gf)
    _check_fits_robot(gf, ctx)
    request = check_request(gf, ctx, boxes=check_boxes, tol=tol)
    names = _condition_names(gf, conditions)
    checks: list[ConditionCheck] = []
    for i, name in enumerate(names):
        report_progress(progress, i, len(names), f"verifying {name}")
        checks.append(
            _check_one(
                name,
                gf,
                ctx,
                request,
                budget,
                bisect=bisect,
                vmax_probes=vmax_probes,
                vmax_boxes=vmax_boxes,
            )
        )
    report_progress(progress, len(names), len(names), "verified")
    mass_matrix = mass_matrix_positivity(ctx.robot).to_dict()
    if mass_matrix["positive_definite"] != "proved":
        checks = [replace(c, premise=False) for c in checks]
    wrench = _wrench_check(gf, ctx, checks, tol=request.tol, budget_s=budget.share())
    return VerifyResult(
        robot=ctx.robot.name,
        workspace=ctx.ws.to_dict(),
        checks=checks,
        source=None if isinstance(source, GainsFile) else str(Path(source)),
        wall_s=time.perf_counter() - start,
        selection=None if gf.selection is None else gf.selection.to_dict(),
        wrench=wrench,
        mass_matrix=mass_matrix,
        check=request,
    )


def _check_fits_robot(gf: GainsFile, ctx: Context) -> None:
    """Reject gains of another size than the robot, or a set point outside its joint box."""
    if gf.gains.n != ctx.ws.n:
        raise GainsError(
            f"K0 is {gf.gains.n}x{gf.gains.n} but robot {ctx.robot.name} has {ctx.ws.n} joints"
        )
    if gf.q_d is not None and not np.all((ctx.ws.q_min <= gf.q_d) & (gf.q_d <= ctx.ws.q_max)):
        # the region is a ball about q_d inside the box: outside it there is none (the facet
        # formulas square the negative distance and would report a positive radius)
        raise GainsError(
            f"q_d: {np.asarray(gf.q_d).tolist()} is outside the joint box "
            f"[{ctx.ws.q_min.tolist()}, {ctx.ws.q_max.tolist()}]"
        )


def _condition_names(gf: GainsFile, asked: Sequence[str] | None) -> list[str]:
    """The caller's conditions; else the file's with their companions; else all that apply."""
    if asked:
        return list(asked)
    names = list(gf.conditions)
    for name in gf.conditions:  # a design's verdict includes its companions' (eq12)
        names += [c for c in condition_class(name).companions if c not in names]
    if names:
        return names
    return [
        c
        for c in CONDITION_NAMES
        if (condition_class(c).parameter == "alpha") == (gf.gains.alpha is not None)
        and not missing_gains(c, gf.gains)
    ]


def _check_one(
    name: str,
    gf: GainsFile,
    ctx: Context,
    request: CheckRequest,
    budget: Budget,
    *,
    bisect: bool,
    vmax_probes: int,
    vmax_boxes: int | None,
) -> ConditionCheck:
    """One condition: the certified check design ends with, then its vmax range and region."""
    gains = gf.gains
    missing = missing_gains(name, gains)
    if missing:
        raise GainsError(f"{name} needs {missing[0]}, which the gains file does not give")
    tol = request.tol
    condition = prepared_condition(name, ctx, tol=tol, budget_s=budget.share(), k_lo=gains.k_lo)
    notes: list[str] = []
    if condition.positive_margin:  # the plain margin c: default it, and eps
        gains, notes = _iss_gains(condition, gains, ctx)
    # The check's work is a box count (the same verdict on any machine); what is left of
    # the call's clock is handed down only as the guard.
    cert = certified_check(
        condition, gains, ctx.dyn, ctx.ws, tol=tol, boxes=request.boxes, budget_s=budget.share()
    )
    interrupted = budget.guard_hit
    if interrupted:
        cert = replace(cert, certified=False, holds=False)
        notes.append(GUARD_NOTE)
    vr = None
    if bisect and not condition.bisects_vmax:
        # (12) does not involve the state: it holds at every speed or at none
        top = float("inf") if cert.certified else 0.0
        vr = VmaxRange(name, top, top, "exact", 0, 0.0)
    elif bisect:
        vr = largest_vmax(
            condition,
            gains,
            ctx.dyn,
            ctx.ws,
            tol=tol,
            budget_s=budget.share(),
            max_probes=vmax_probes,
            max_boxes=vmax_boxes,
            known=None if interrupted else _verdict(condition, gains, ctx, cert),
        )
        if vr.guard_hit and GUARD_NOTE not in notes:
            notes.append(GUARD_NOTE)
    region = None
    misses: list[str] = []
    if cert.certified and getattr(condition, "region", None) is not None:
        found = condition.region(gains, ctx.ws, gf.q_d)
        region = found.to_dict()
        if gf.report.get("requirement") is not None:  # as design judged it
            misses = Requirement.from_document(gf.report["requirement"]).misses(found)
    elif cert.certified and condition.has_region:  # plain iss: design's region, same work
        gain, more = iss_region(
            condition,
            gains,
            ctx,
            tol=tol,
            boxes=request.boxes,
            budget_s=budget.share(),
            q_d=gf.q_d,
        )
        region = iss_region_dict(gain)
        notes += more
        if gf.report.get("requirement") is not None:  # as design judged it
            misses = Requirement.from_document(gf.report["requirement"]).misses(gain)
    elif gf.report.get("requirement") is not None and not condition.has_region:
        # a requirement is a request this condition cannot meet: it fails, never passes
        misses = [f"{name} states no ISS region to judge the file's requirement by"]
    return ConditionCheck(name, cert, vr, gains, tuple(notes), region, tuple(misses))


def _wrench_check(
    gf: GainsFile, ctx: Context, checks: list[ConditionCheck], *, tol: float, budget_s: float
) -> dict[str, Any] | None:
    """Re-prove the file's wrench bound (never trusted as read) and say if a region covers it."""
    from vimcert.design.wrench import restated_wrench

    bound = restated_wrench(gf.report.get("wrench"), ctx, tol=tol, budget_s=budget_s)
    if bound is None:
        return None
    covered = any(
        c.region is not None and c.ok and c.region["d_max"] >= bound.torque_max for c in checks
    )
    return {**bound.to_dict(), "covered": covered}
