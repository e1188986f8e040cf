"""``design_gains``: minimal certified gains for a condition, with the search and the report.

Paper conditions (``paper-eq37``, ``paper-eq34``): ``(1 - alpha) K`` is bilinear, so alpha
runs over a grid in ``(0, 1/(1 + 2 mu)]`` (the cap of Eq. 12), refined twice around the best
point, solving the SDP on the initial samples at each; the counterexample-guided loop then
certifies the best alpha. These conditions always favour ``alpha -> 0`` (K's weight
``(1 - alpha)/2`` grows), and there V of Eq. (14), ``1/2 x2^T H x2 + alpha/2 x1^T K x1``,
loses definiteness in ``x1``: a symptom of the broken proof, reported in the notes.

``iss``: for fixed eps the certificate is an LMI in D; eps runs over a log grid above its
lower limit ``mu + c / lambda_min(K_lo)`` (below it Q's top-left block cannot reach ``c I``),
refined around the best point, then the loop certifies the best eps.

``iss-weighted`` (scale invariant, designed to a requirement): :mod:`vimcert.design.weighted`.

The budget counts WORK (:class:`vimcert.design.budget.Budget`: ``spec.max_boxes`` boxes,
``spec.max_solves`` SDP solves); ``spec.budget_s`` is only a wall-clock guard. The same
inputs give the same certified numbers on any machine. A design whose budget ran out
before it certified has status ``"budget"`` and ``certified`` False.

Phases: :func:`vimcert.design.phases.prepare` (condition preparation, samples, slack), the
parameter search (:mod:`vimcert.design.search`), :func:`run_cegis`,
:func:`vimcert.design.phases.compare_solvers`, then the companion conditions, the ISS
region, the notes and :func:`vimcert.design.phases.design_status`. The result and its gains
document: :mod:`vimcert.design.result`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from vimcert.conditions import (
    Certificate,
    condition_class,
)
from vimcert.conditions.linalg import lambda_min
from vimcert.design.budget import Budget, BudgetSpent
from vimcert.design.cegis import CegisOutcome, run_cegis
from vimcert.design.check import certified_check, check_allowance, prepared_condition
from vimcert.design.context import Context, load_context
from vimcert.design.diagnose import diagnose_infeasible
from vimcert.design.iss_region import iss_region
from vimcert.design.phases import compare_solvers, design_status, prepare
from vimcert.design.result import ASSUMPTIONS, DesignResult, search_table
from vimcert.design.sdp import DesignSDP
from vimcert.design.search import design_samples, parameter_grid, search
from vimcert.design.spec import DesignSpec
from vimcert.design.weighted_design import design_weighted
from vimcert.errors import InfeasibleDesign
from vimcert.progress import ProgressFn, report_progress

# DesignResult and ASSUMPTIONS live in result.py, design_samples and parameter_grid in
# search.py: re-exported here, where callers found them before the split
__all__ = ["ASSUMPTIONS", "DesignResult", "design_gains", "design_samples", "parameter_grid"]


ALPHA_NOTE = (
    "the paper's conditions favour alpha -> 0 (K enters with weight (1-alpha)/2), where V of Eq. (14) "
    "= 1/2 x2^T H x2 + alpha/2 x1^T K x1 loses definiteness in x1: a symptom of the broken proof "
    "(Eq. 18 is false); use --condition iss for a certificate that holds"
)


def _damping_finding(condition: Any, gains: Any) -> list[str]:
    """The paper's conditions certify (almost) no damping: say so, with the number."""
    if condition.finding is None:
        return []
    d_max = float(np.max(np.linalg.eigvalsh(gains.D)))
    return [
        f"finding: certified damping lambda_max(D) = {d_max:.3g} N m s/rad; {condition.finding}"
    ]


def _work(budget: Budget, cert: Certificate) -> dict[str, Any]:
    """The work counted, with the final check's allowance (verify's request for its checks)."""
    return {**budget.summary(), "check_boxes": cert.detail.get("check_boxes")}


def _slack_ran_out(outcome: CegisOutcome) -> bool:
    """Whether the loop's last step raised the slack (not a counterexample) before infeasibility."""
    actions = [entry.get("action") for entry in outcome.history if "action" in entry]
    return outcome.certificate is not None and bool(actions) and actions[-1] == "raised slack"


def _check_binds(outcome: CegisOutcome, spec: DesignSpec, boxes: int) -> InfeasibleDesign:
    """The enclosure, not the condition, stopped the design: say so, with its numbers.

    The samples were right (no counterexample at the worst state), so the slack was raised
    until the sampled SDP became infeasible; a larger check or a finer tolerance proves
    the margin with less slack.
    """
    cert = outcome.certificate
    assert cert is not None  # _slack_ran_out
    return InfeasibleDesign(
        f"the certified check binds: on at most {cert.detail.get('check_boxes', boxes)} boxes "
        f"it proved a margin of {cert.margin_lower:.4g} where {cert.required:.4g} is required, "
        f"at no sampled counterexample, and the design slack raised to {outcome.slack:.3g} "
        "leaves the sampled SDP infeasible",
        f"raise --check-boxes (now {boxes}) or lower --tol (now {spec.tol:g})",
    )


def _search_parameter(
    spec: DesignSpec,
    ctx: Context,
    condition: Any,
    sdp: DesignSDP,
    samples: Any,
    slack0: float,
    budget: Budget,
    progress: ProgressFn | None,
) -> tuple[Any, list[dict[str, Any]]]:
    """Search the condition's scalar parameter on the samples: the best point and its table.

    Raises
    ------
    BudgetSpent
        The work ran out before any point was feasible.
    InfeasibleDesign
        No point is feasible (diagnosed: the binding constraint and the best alternative).
    """
    grid, lo, hi = parameter_grid(spec, ctx.ws.n)
    name = condition.parameter
    report_progress(progress, 0, 1, f"searching {name}")
    best, tried = search(sdp, grid, lo, hi, slack0, log=name == "eps", budget=budget)
    table = search_table(tried, best, name)
    if best.gains is None:
        if budget.spent:  # nothing was shown infeasible: the work ran out
            raise BudgetSpent(f"the {name} search (no feasible point yet)", budget)
        raise diagnose_infeasible(
            spec, ctx, condition, samples, [s.parameter for s in tried], budget=budget
        )
    return best, table


def _certify(
    spec: DesignSpec,
    ctx: Context,
    condition: Any,
    build: Callable[[Any], DesignSDP],
    sdp: DesignSDP,
    best: Any,
    samples: Any,
    slack0: float,
    budget: Budget,
    progress: ProgressFn | None,
) -> CegisOutcome:
    """The counterexample-guided certification from the searched point; raises if it fails.

    Raises
    ------
    InfeasibleDesign
        The certifying check binds (the slack ran out) or no gains survive the loop.
    BudgetSpent
        The work ran out before a certificate was proved.
    """
    required = spec.margin if condition.margin_name is not None else 0.0
    outcome = run_cegis(
        condition,
        build,
        best.parameter,
        samples,
        ctx.dyn,
        ctx.ws,
        required=required,
        tol=spec.tol,
        budget=budget,
        max_iterations=spec.max_iterations,
        slack0=slack0,
        check_boxes=check_allowance(spec.check_boxes, ctx),
        progress=progress,
        sdp=sdp,
        first=best,
    )
    if outcome.solution.gains is None and _slack_ran_out(outcome):
        raise _check_binds(outcome, spec, check_allowance(spec.check_boxes, ctx))
    if (outcome.solution.gains is None or outcome.certificate is None) and budget.spent:
        raise BudgetSpent("the counterexample-guided certification", budget)
    if outcome.solution.gains is None or outcome.certificate is None:
        raise diagnose_infeasible(
            spec, ctx, condition, outcome.samples, [best.parameter], budget=budget
        )
    return outcome


def _companion_check(
    condition: Any, gains: Any, spec: DesignSpec, ctx: Context, budget: Budget
) -> Certificate | None:
    """The certified check verify makes of the condition's companion (None: it has none)."""
    eq12 = None
    for companion in condition.companions:
        eq12 = certified_check(
            prepared_condition(companion, ctx, tol=spec.tol, budget_s=budget.share()),
            gains,
            ctx.dyn,
            ctx.ws,
            tol=spec.tol,
            boxes=budget.allowance(check_allowance(spec.check_boxes, ctx)),
            budget_s=budget.share(),
            charge=budget.boxes,
        )
    return eq12


def _region_and_notes(
    condition: Any,
    gains: Any,
    cert: Certificate,
    parameter: Any,
    spec: DesignSpec,
    ctx: Context,
    budget: Budget,
) -> tuple[Any, list[str]]:
    """The region a certified design restates (None without one) and the notes on it."""
    notes: list[str] = []
    iss = None
    if condition.parameter == "alpha":
        notes.append(ALPHA_NOTE)
        notes.append(
            f"V of Eq. (14) at the chosen alpha = {parameter:.4g}: its x1 weight alpha/2 K0 has smallest eigenvalue "
            f"{parameter / 2 * float(lambda_min(gains.K0)):.4g}"
        )
    elif condition.has_region and cert.certified:
        iss, more = iss_region(  # the region verify restates, on the same work
            condition,
            gains,
            ctx,
            tol=spec.tol,
            boxes=check_allowance(spec.check_boxes, ctx),
            budget_s=budget.share(0.5),
            charge=budget.boxes,
        )
        notes += more
    return iss, notes


def _design_status(
    spec: DesignSpec,
    cert: Certificate,
    eq12: Certificate | None,
    outcome: CegisOutcome,
    iss: Any,
    budget: Budget,
    notes: list[str],
) -> str:
    """The design's status, judged as verify judges the file; a spent budget adds a note."""
    status = design_status(cert, eq12, outcome)
    if status == "certified" and iss is not None:
        misses = spec.requirement.misses(iss)  # verify judges the file's likewise
        if misses:
            status = "not certified: requirement missed (" + "; ".join(misses) + ")"
    if status == "budget":
        flag, used = budget.exhausted()
        notes.append(
            f"the work budget ran out after {outcome.iterations} iterations before the "
            f"certificate was proved ({used}; certified lower margin "
            f"{cert.margin_lower:.4g}, required {cert.required:.4g}); raise {flag}"
        )
    return status


def design_gains(
    spec: DesignSpec,
    *,
    robot: Any = None,
    urdf: str | None = None,
    q_min: Any = None,
    q_max: Any = None,
    vmax: Any = None,
    context: Context | None = None,
    progress: ProgressFn | None = None,
) -> DesignResult:
    """Design minimal gains that satisfy a condition over the workspace, and certify them.

    Parameters
    ----------
    spec
        The request (condition, structure, objective, floors, caps, requirement, budgets).
    robot, urdf
        The robot (a built-in name or model, or a URDF path).
    q_min, q_max, vmax
        Workspace overrides.
    context
        A preloaded robot/dynamics/workspace (overrides the above).
    progress
        Progress callback.

    Returns
    -------
    DesignResult

    Raises
    ------
    InfeasibleDesign
        No gains meet the condition (or the requirement) under the floors and caps; the
        message names the binding constraint and the best achievable alternative.
    SolverError
        Clarabel and SCS both failed.

    Examples
    --------
    >>> from vimcert.design import DesignSpec, design_gains
    >>> res = design_gains(DesignSpec("paper-eq34", alpha=0.5, k_min=(10.0,), budget_s=20), robot="planar2")
    >>> res.certified
    True
    """
    start = time.perf_counter()
    budget = Budget(spec.budget_s, boxes=spec.max_boxes, solves=spec.max_solves)
    ctx = context or load_context(robot, urdf, q_min=q_min, q_max=q_max, vmax=vmax)
    if condition_class(spec.condition).requirement_driven:
        res = design_weighted(spec, ctx, budget, progress)
        return replace(res, wall_s=time.perf_counter() - start, work=_work(budget, res.certificate))
    report_progress(progress, 0, 1, "preparing")
    condition, samples, slack0 = prepare(spec, ctx, budget)
    build = lambda s: DesignSDP(condition, spec, ctx.ws.n, s, budget)  # noqa: E731
    sdp = build(samples)
    best, table = _search_parameter(spec, ctx, condition, sdp, samples, slack0, budget, progress)
    outcome = _certify(spec, ctx, condition, build, sdp, best, samples, slack0, budget, progress)
    assert outcome.solution.gains is not None and outcome.certificate is not None
    gains, cert = outcome.solution.gains, outcome.certificate
    solvers = compare_solvers(outcome, budget)
    eq12 = _companion_check(condition, gains, spec, ctx, budget)
    iss, notes = _region_and_notes(condition, gains, cert, best.parameter, spec, ctx, budget)
    status = _design_status(spec, cert, eq12, outcome, iss, budget, notes)
    return DesignResult.from_outcome(
        ctx,
        spec,
        outcome,
        status=status,
        parameter=best.parameter,
        table=table,
        solvers=solvers,
        notes=notes,
        eq12=eq12,
        iss=iss,
        wall_s=time.perf_counter() - start,
        work=_work(budget, cert),
        findings=_damping_finding(condition, gains),
    )
