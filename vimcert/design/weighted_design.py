"""``design_weighted``: the ``iss-weighted`` design to a requirement, or its trade-off table.

Phases: prepare (scale, certified ``sigma`` and ``h_max``), the closed-form initial-error
check, the ``(kappa, eps)`` search (:func:`vimcert.design.weighted.weighted_search`), the
counterexample-guided certification, the certified region. Infeasible: the binding
constraint and the best achievable region (exit 1 in the CLI). No requirement: a small
table of damping against certified disturbance bound and ISS gain, and the cheapest row.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from vimcert.conditions import weighted_region
from vimcert.conditions.iss_weighted import prep_caps
from vimcert.design.budget import Budget, BudgetSpent
from vimcert.design.cegis import run_cegis
from vimcert.design.check import check_allowance
from vimcert.design.context import Context
from vimcert.design.phases import compare_solvers, design_status, prepare
from vimcert.design.result import DesignResult, search_table
from vimcert.design.slack_binds import enclosure_binds, slack_ran_out
from vimcert.design.spec import DesignSpec
from vimcert.design.weighted import WeightedSDP, best_region, weighted_search, x0_precheck
from vimcert.errors import InfeasibleDesign
from vimcert.progress import ProgressFn, report_progress

__all__ = ["TRADEOFF_FRACTIONS", "TradeoffInfeasible", "design_weighted"]

#: Initial design slack of the scaled LMIs (dimensionless; below sigma (1 - c_P), the
#: structural margin of the P block).
SLACK0 = 0.06

#: The fallback starting slack, in units of the enclosure tolerance ``tol``.
SLACK_MIN = 3.0

#: Rows of the trade-off table when no requirement is given: fractions of the largest
#: disturbance bound the sampled SDP supports (found first, by bracketing and bisection),
#: so the table spans what this robot, envelope and region can carry, in N m.
TRADEOFF_FRACTIONS = (0.1, 0.3, 0.6, 0.9)

#: Bracketing steps (factors of 4 from 1 N m) and bisection steps of that largest bound.
BRACKET_STEPS = 10
BISECT_STEPS = 5


class TradeoffInfeasible(InfeasibleDesign):
    """No row of the trade-off table is feasible; carries the table for the output."""

    def __init__(self, binding: str, suggestion: str, tradeoff: list[dict[str, Any]]) -> None:
        super().__init__(binding, suggestion)
        self.tradeoff = tradeoff


def _infeasible(
    spec: DesignSpec, ctx: Context, condition: Any, sdp: WeightedSDP, budget: Budget
) -> InfeasibleDesign:
    """Which requirement binds, and the best region the sampled SDP supports."""
    req = spec.requirement
    if spec.d_max is not None:
        relaxed = replace(spec, d_max=None)
        sdp_relaxed = WeightedSDP(condition, relaxed, ctx, sdp_samples(sdp), budget)
        if weighted_search(sdp_relaxed, relaxed, budget)[0].gains is not None:
            return InfeasibleDesign(
                f"the damping cap D <= {spec.d_max:g} I binds",
                "raise --damping-max (the requirement is feasible without the cap)",
            )
    best_d, region, best_gains = best_region(spec, condition, ctx, sdp, budget)
    what = _requirement_words(req)
    best = "no disturbance bound is achievable on the sampled states"
    if region is not None and best_gains is not None:
        damping = ", ".join(f"{v:.4g}" for v in np.diag(best_gains.D))
        best = (
            f"best achievable (sampled SDP, before certification): |d| < {best_d:.4g} N m with "
            f"D = diag({damping}) N m s/rad, eps {best_gains.eps:.4g} 1/s, "
            f"|x(0)| <= {region.x0_max:.4g}, gamma {region.gamma:.4g}, decay "
            f"{region.decay_rate:.4g} 1/s; physical reason: {_reason(region, req.d_max, best_d)}"
        )
    return InfeasibleDesign(
        f"the disturbance requirement binds: {', '.join(what) or 'the requirement'} needs "
        f"kappa theta >= d^2 beta / (4 c_P r_W^2) with r_W^2 set by the {region.binding_facet if region else 'region'}, "
        "and no damping satisfies it on the sampled states",
        best + "; lower the requirement, raise --vmax (a larger region) or allow more damping",
    )


def _requirement_words(req: Any) -> list[str]:
    """The requirement's parts in words, with units."""
    what = []
    if req.d_max is not None:
        what.append(f"|d| <= {req.d_max:g} N m")
    if req.gamma_max is not None:
        what.append(f"gamma <= {req.gamma_max:g}")
    if req.decay_min is not None:
        what.append(f"decay >= {req.decay_min:g} 1/s")
    return what


def _reason(region: Any, d_req: float | None, best_d: float) -> str:
    """Why the load does not fit, in physical terms: the facet of the region that binds."""
    text = (
        f"the energy ball must stay inside the region, and the facet of the {region.binding_facet} "
        f"sets r_W^2 = {region.r_w2:.4g} J; the disturbance bound grows with r_W"
    )
    if d_req is not None and best_d > 0 and "speed" in region.binding_facet:
        # a speed facet: r_W grows linearly with that joint's vmax (until another facet binds)
        factor = d_req / best_d
        text += (
            f" (a speed facet: r_W^2 is that joint's kinetic energy at its vmax, so about "
            f"{factor:.3g}x that vmax would carry the load, unless another facet binds first)"
        )
    return text


def _prep_how_far(report: dict[str, Any] | None, key: str) -> str:
    """How far the preparation's last try of a bound got, and the box that bound it."""
    if not report:
        return ""
    target = report["target"]
    member = (
        f"lambda_min(S_v H S_v) - {target:.4g}"
        if key == "sigma"
        else f"lambda_min({target:.4g} I - H) (h_max {target:.4g} kg m^2)"
    )
    box = report.get("worst_box")
    where = ""
    if box:
        where = (
            "; binding box "
            + " x ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(box[0], box[1], strict=True))
            + " rad"
        )
    return (
        f"; its last try proved only {member} >= {report['lower']:.4g} (0 needed) after "
        f"{report['boxes']} boxes{where}"
    )


def _box_text(ctx: Context) -> str:
    """The joint box in one line [rad]."""
    return (
        " x ".join(
            f"[{lo:.4g}, {hi:.4g}]" for lo, hi in zip(ctx.ws.q_min, ctx.ws.q_max, strict=True)
        )
        + " rad"
    )


def sdp_samples(sdp: WeightedSDP) -> Any:
    """The samples an SDP was built on (kept for rebuilding a relaxed one)."""
    return sdp.samples


def _one(
    spec: DesignSpec,
    ctx: Context,
    condition: Any,
    samples: Any,
    slack0: float,
    budget: Budget,
    progress: ProgressFn | None,
) -> tuple[Any, list[Any], Any, Any]:
    build = lambda s: _sdp(condition, spec, ctx, s, budget)  # noqa: E731
    sdp = build(samples)
    report_progress(progress, 0, 1, "searching kappa, eps")
    best, tried = weighted_search(sdp, spec, budget, slack0)
    if best.gains is None and slack0 > SLACK_MIN * spec.tol:
        # a requirement at the edge of feasibility leaves no room for the starting slack:
        # search again with the smallest one (the loop raises it if the enclosure needs it)
        slack0 = SLACK_MIN * spec.tol
        best, more = weighted_search(sdp, spec, budget, slack0)
        tried = tried + more
    if best.gains is None and budget.spent:  # nothing was shown infeasible: the work ran out
        raise BudgetSpent("the kappa, eps search (no feasible point yet)", budget)
    if best.gains is None:
        raise _infeasible(spec, ctx, condition, sdp, budget)
    outcome = run_cegis(
        condition,
        build,
        best.parameter,
        samples,
        ctx.dyn,
        ctx.ws,
        required=0.0,
        tol=spec.tol,
        budget=budget,
        max_iterations=spec.max_iterations,
        slack0=slack0,
        check_boxes=check_allowance(spec.check_boxes, ctx),
        progress=progress,
        sdp=sdp,
        first=best,
    )
    if outcome.solution.gains is None and outcome.iterations > 1 and not budget.spent:
        # the loop raised the slack past what the chosen (eps, kappa) allows: choose them
        # again at that slack (on the loop's samples) and run the loop once more from there
        again, more = weighted_search(outcome.sdp, spec, budget, outcome.slack)
        tried = tried + more
        if again.gains is not None:
            best = again
            outcome = run_cegis(
                condition,
                build,
                again.parameter,
                outcome.samples,
                ctx.dyn,
                ctx.ws,
                required=0.0,
                tol=spec.tol,
                budget=budget,
                max_iterations=spec.max_iterations,
                slack0=outcome.slack,
                check_boxes=check_allowance(spec.check_boxes, ctx),
                progress=progress,
                sdp=outcome.sdp,
                first=again,
            )
    return best, tried, outcome, outcome.sdp


def _sdp(condition: Any, spec: DesignSpec, ctx: Context, samples: Any, budget: Budget) -> Any:
    sdp = WeightedSDP(condition, spec, ctx, samples, budget)
    sdp.samples = samples  # type: ignore[attr-defined]
    return sdp


def _feasible(spec: DesignSpec, d: float, sdp: WeightedSDP, budget: Budget) -> bool:
    """Whether the sampled SDP (smallest slack) supports ``|d| < d`` [N m]."""
    trial = replace(spec, requirement=replace(spec.requirement, d_max=d))
    sdp.spec = trial
    try:
        return weighted_search(sdp, trial, budget, SLACK_MIN * spec.tol)[0].gains is not None
    finally:
        sdp.spec = spec


def _largest_d(
    spec: DesignSpec, ctx: Context, condition: Any, samples: Any, budget: Budget
) -> float:
    """The largest ``|d|`` [N m] the sampled SDP supports (0 when none): bracket, then bisect."""
    sdp = _sdp(condition, spec, ctx, samples, budget)
    lo, hi, d = 0.0, math.inf, 1.0
    for _ in range(BRACKET_STEPS):
        if budget.spent:
            break
        if _feasible(spec, d, sdp, budget):
            lo, d = d, 4.0 * d
            if hi < math.inf:
                break
        else:
            hi, d = d, d / 4.0
            if lo > 0.0:
                break
        if lo > 0.0 and hi < math.inf:
            break
    if lo == 0.0:
        return 0.0
    for _ in range(BISECT_STEPS if hi < math.inf else 0):
        if budget.spent:
            break
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if _feasible(spec, mid, sdp, budget) else (lo, mid)
    return lo


def _tradeoff(
    spec: DesignSpec, ctx: Context, condition: Any, samples: Any, slack0: float, budget: Budget
) -> tuple[DesignSpec, list[dict[str, Any]], tuple[Any, list[Any], Any, Any]]:
    """Rows of damping against certified ``|d|``; the design kept is the cheapest certified row.

    Returns the kept row's spec (its ``|d|`` as the requirement), the rows, and its
    ``_one`` outcome. Raises :class:`TradeoffInfeasible` (with the rows) when no row is
    feasible, :class:`BudgetSpent` when the work ran out before any row.
    """
    top = _largest_d(spec, ctx, condition, samples, budget.sub(0.25))
    if top <= 0.0:
        if budget.spent:
            raise BudgetSpent("the trade-off table's largest |d| search", budget)
        raise TradeoffInfeasible(
            "no disturbance bound is feasible on the sampled states, even at |d| = "
            f"{4.0 ** -(BRACKET_STEPS - 1):.2g} N m: the stiffness envelope, damping floor "
            "and region leave no certifiable design",
            "raise --k-min or --vmax, or widen --damping-max",
            [],
        )
    rows: list[dict[str, Any]] = []
    kept: tuple[DesignSpec, tuple[Any, list[Any], Any, Any]] | None = None
    kept_certified = False
    for fraction in TRADEOFF_FRACTIONS:
        d = float(f"{fraction * top:.3g}")
        row_spec = replace(spec, requirement=replace(spec.requirement, d_max=d))
        sub = budget.sub(1.0 / len(TRADEOFF_FRACTIONS))
        try:
            found = _one(row_spec, ctx, condition, samples, slack0, sub, None)
        except InfeasibleDesign:
            rows.append({"d_req": d, "feasible": False})
            continue
        except BudgetSpent:
            rows.append({"d_req": d, "feasible": False, "budget": True})
            continue
        out = found[2]
        g, cert = out.solution.gains, out.certificate
        if g is None:  # no solution (e.g. too few samples for the SDP) without raising
            rows.append({"d_req": d, "feasible": False})
            continue
        reg = weighted_region(g, condition, ctx.ws) if cert and cert.certified else None
        certified = bool(cert and cert.certified and reg is not None and reg.d_max >= d)
        if kept is None or (certified and not kept_certified):  # the cheapest certified row
            kept, kept_certified = (row_spec, found), certified
        rows.append(
            {
                "d_req": d,
                "feasible": True,
                "certified": certified,
                "D_diag": [float(v) for v in np.diag(g.D)],
                "trace_D": float(np.trace(g.D)),
                "d_max": None if reg is None else reg.d_max,
                "gamma": None if reg is None else reg.gamma,
                "decay_rate": None if reg is None else reg.decay_rate,
                "x0_max": None if reg is None else reg.x0_max,
                "units": {"d": "N m", "D": "N m s/rad", "decay_rate": "1/s"},
            }
        )
    if kept is None:
        if budget.spent:
            raise BudgetSpent("the trade-off table's rows", budget)
        raise TradeoffInfeasible(
            f"no row of the trade-off table certifies (|d| = {rows[0]['d_req']:g} to "
            f"{rows[-1]['d_req']:g} N m, fractions of the {top:.4g} N m the sampled SDP supports)",
            "raise --k-min or --vmax, or widen --damping-max",
            rows,
        )
    return kept[0], rows, kept[1]


def design_weighted(
    spec: DesignSpec, ctx: Context, budget: Budget, progress: ProgressFn | None = None
) -> DesignResult:
    """Design to ``spec.requirement`` with ``iss-weighted`` (module docstring)."""
    report_progress(progress, 0, 1, "preparing (certified sigma, h_max)")
    condition, samples, _slack = prepare(spec, ctx, budget)
    if (condition.sigma is None or condition.h_max is None) and budget.spent:
        raise BudgetSpent("the certified bounds of H(q) (sigma, h_max)", budget)
    if condition.sigma is None or condition.h_max is None:
        which = (
            "the lower bound sigma of lambda_min(S_v H(q) S_v) (H(q) > 0)"
            if condition.sigma is None
            else "the upper bound h_max of lambda_max H(q)"
        )
        key = "sigma" if condition.sigma is None else "h_max"
        raise InfeasibleDesign(
            f"the certified inertia bounds bind: {which} was not proved over the joint box "
            f"{_box_text(ctx)} (the preparation's tries bound at most "
            f"{', '.join(str(c) for c in prep_caps())} boxes in its rounds, fixed caps)"
            + _prep_how_far(condition.prep_report.get(key), key),
            "shrink the joint box (the enclosure of H(q) over the whole box is too loose to "
            "prove it)",
        )
    x0_precheck(spec, condition, ctx)
    # dimensionless: the scaled matrices are of order one; the second-order enclosure of the
    # family proves a margin of a few per cent of that on boxes a few tenths of a radian
    # wide (measured on the UR5), so the loop starts there instead of raising a slack of
    # 3 tol four times over, each raise a failed check of CHECK_BOXES boxes
    slack0 = SLACK0
    tradeoff: list[dict[str, Any]] = []
    if not spec.requirement.given:
        spec, tradeoff, (best, tried, outcome, _sdp_final) = _tradeoff(
            spec, ctx, condition, samples, slack0, budget
        )
    else:
        best, tried, outcome, _sdp_final = _one(
            spec, ctx, condition, samples, slack0, budget, progress
        )
    if (outcome.solution.gains is None or outcome.certificate is None) and budget.spent:
        raise BudgetSpent("the counterexample-guided certification", budget)
    if slack_ran_out(outcome):
        # the samples met the requirement at a smaller slack: the certified check binds
        words = ", ".join(_requirement_words(spec.requirement)) or "the requirement"
        raise enclosure_binds(outcome, words, check_allowance(spec.check_boxes, ctx))
    if outcome.solution.gains is None or outcome.certificate is None:
        raise _infeasible(spec, ctx, condition, _sdp_final, budget)
    gains, cert = outcome.solution.gains, outcome.certificate
    solvers = compare_solvers(outcome, budget)
    status = design_status(cert, None, outcome)
    region = None
    notes: list[str] = []
    if cert.certified:
        region = weighted_region(gains, condition, ctx.ws)
        misses = spec.requirement.misses(region)  # verify checks the file's likewise
        if misses:
            status = "not certified: requirement missed (" + "; ".join(misses) + ")"
        if not region.certified:
            status = "not certified: sigma/h_max bounds not rigorous"
        notes.append(
            f"region set by the {region.binding_facet}: r_W^2 = {region.r_w2:.4g} J "
            "(the sublevel set {V <= rho} must fit inside the joint box and the speed box)"
        )
    elif status == "budget":
        flag, used = budget.exhausted()
        notes.append(
            f"the work budget ran out before the certificate was proved ({used}); raise {flag}"
        )
    table = search_table(tried, best, "eps")
    return DesignResult.from_outcome(
        ctx,
        spec,
        outcome,
        status=status,
        parameter=float(best.parameter[0]),
        table=table,
        solvers=solvers,
        notes=notes,
        region=region,
        tradeoff=tradeoff,
    )
