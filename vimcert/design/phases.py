"""The phases both design paths share (plain conditions and ``iss-weighted``).

:func:`precheck` refuses a request the closed-form conditions already rule out,
:func:`prepare` gives the prepared condition (the same preparation verify makes), the
initial samples and the initial design slack, :func:`compare_solvers` re-solves the final
SDP with Clarabel and SCS side by side, and :func:`design_status` words the outcome.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vimcert.conditions import Certificate, condition_class
from vimcert.conditions.blocks import iss_eps_floor
from vimcert.conditions.paper_eq12 import alpha_cap
from vimcert.design.budget import Budget
from vimcert.design.cegis import CegisOutcome
from vimcert.design.check import prepared_condition
from vimcert.design.context import Context
from vimcert.design.search import design_samples
from vimcert.design.solve import solve_both
from vimcert.design.spec import DesignSpec
from vimcert.errors import InfeasibleDesign, InputError

__all__ = ["compare_solvers", "design_status", "precheck", "prepare"]


def precheck(spec: DesignSpec, n: int) -> None:
    """Refuse what Eq. (12) or Q's stiffness block rule out in closed form (before any SDP).

    Raises
    ------
    InfeasibleDesign
        ``alpha > 1/(1 + 2 mu)``, or a fixed ``eps`` at or below ``mu + c / lambda_min(K_lo)``.
    """
    parameter = condition_class(spec.condition).parameter
    if parameter == "alpha" and spec.alpha is not None and spec.alpha > alpha_cap(spec.mu):
        raise InfeasibleDesign(
            f"Eq. (12) binds: alpha = {spec.alpha:g} exceeds 1/(1 + 2 mu) = {alpha_cap(spec.mu):.6g} for the stiffness rate mu = {spec.mu:g}",
            f"use alpha <= {alpha_cap(spec.mu):.6g}, or a stiffness rate --kdot-max <= {(1 - spec.alpha) / (2 * spec.alpha):.6g}",
        )
    if parameter == "eps":
        k_min = float(np.linalg.eigvalsh(spec.k_lo(n))[0])
        eps_lo = iss_eps_floor(spec.mu, spec.margin, k_min)
        if spec.eps is not None and spec.eps <= eps_lo:
            raise InfeasibleDesign(
                f"Q's stiffness block binds: (eps - mu) lambda_min(K_lo) = {(spec.eps - spec.mu) * k_min:.6g} is not above the margin c = {spec.margin:g}",
                f"use eps > mu + c / lambda_min(K_lo) = {eps_lo:.6g} (or omit --eps for the line search)",
            )


def prepare(spec: DesignSpec, ctx: Context, budget: Budget) -> tuple[Any, Any, float]:
    """The prepared condition, the initial samples and the initial design slack."""
    n = ctx.ws.n
    if len(spec.k_min) not in (1, n) or (spec.k_max is not None and len(spec.k_max) not in (1, n)):
        raise InputError(f"k-min/k-max: give one value or {n} values")
    precheck(spec, n)
    # the preparation verify repeats (its own fixed caps; the boxes counted here)
    condition = prepared_condition(
        spec.condition,
        ctx,
        tol=spec.tol,
        budget_s=budget.share(0.25),
        k_lo=spec.k_lo(n),
        charge=budget.boxes,
    )
    samples = design_samples(ctx, spec.samples, spec.seed)
    required = spec.margin if condition.margin_name is not None else 0.0
    # the enclosure proves margins to a relative precision ~tol of the matrices' scale
    # (1/2 Hdot), so the design keeps that much slack from the start
    scale = float(np.max(np.linalg.norm(samples.Hdot, ord=2, axis=(-2, -1)))) / 2.0 + required
    slack0 = max(spec.tol * scale, 1e-6 * (1.0 + required))
    if condition.margin_name is not None:
        # P >= (c + slack) I needs lambda_min(H) > c + slack: keep the slack below c
        slack0 = min(slack0, 0.5 * spec.margin)
    return condition, samples, slack0


def compare_solvers(outcome: CegisOutcome, budget: Budget) -> dict[str, Any]:
    """The final SDP with Clarabel and SCS side by side (two solves, counted)."""
    solvers: dict[str, Any] = {
        "sdp_constraints": outcome.sdp.constraint_count,
        "samples": len(outcome.samples),
    }
    if budget.spent:  # two more SDP solves would overrun the budget
        solvers.update(clarabel=None, scs=None, objective_difference=None, skipped="budget")
        return solvers
    budget.charge_solve(2)
    # the problem's Parameters hold the last point solved (a search may have tried others
    # after the chosen one): set them to the design's own point first
    outcome.sdp.bind(outcome.solution.parameter, outcome.solution.slack)
    clarabel, scs = solve_both(outcome.sdp.problem)
    solvers.update(
        clarabel=clarabel.to_dict(),
        scs=scs.to_dict(),
        objective_difference=None
        if clarabel.objective is None or scs.objective is None
        else scs.objective - clarabel.objective,
    )
    return solvers


def design_status(cert: Certificate, eq12: Certificate | None, outcome: CegisOutcome) -> str:
    """``"certified"``, or why not: Eq. (12) fails, ``"budget"``, or the iteration cap."""
    if cert.certified and (eq12 is None or eq12.certified):
        return "certified"
    if eq12 is not None and not eq12.holds:
        return "not certified: Eq. (12) fails"
    if outcome.budget_spent:
        return "budget"
    return f"not certified after {outcome.iterations} iterations (iteration cap)"
