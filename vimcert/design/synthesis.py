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

Phases: :func:`_prepare` (robot, condition preparation, samples, slack), the parameter
search (:mod:`vimcert.design.search`), :func:`run_cegis`, :func:`_compare_solvers`,
:func:`_summarise` (companion conditions, ISS region, notes, status).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from vimcert import __version__
from vimcert.conditions import (
    Certificate,
    Gains,
    IssGain,
    WeightedRegion,
    condition_class,
    iss_gain,
    region_radius,
)
from vimcert.conditions.blocks import iss_eps_floor
from vimcert.conditions.enclosure import certify_family
from vimcert.conditions.linalg import lambda_min
from vimcert.conditions.paper_eq12 import alpha_cap
from vimcert.design.budget import Budget
from vimcert.design.cegis import CegisOutcome, run_cegis
from vimcert.design.chain import ChainRecord
from vimcert.design.check import certified_check, check_allowance, prepared_condition
from vimcert.design.context import Context, H_eig_max, load_context
from vimcert.design.diagnose import diagnose_infeasible
from vimcert.design.sdp import DesignSDP
from vimcert.design.search import design_samples, parameter_grid, search
from vimcert.design.solve import solve_both
from vimcert.design.spec import DesignSpec
from vimcert.dynamics.positivity import mass_matrix_positivity
from vimcert.errors import CheckFailed, InfeasibleDesign, InputError
from vimcert.io import to_jsonable
from vimcert.progress import ProgressFn, report_progress

__all__ = ["DesignResult", "design_gains", "design_samples", "parameter_grid"]


#: What every certified region assumes (stated in the table, the JSON and the gains file).
ASSUMPTIONS = [
    "set point q_d = box centre (qdot_d = 0) inside the joint box; the state stays in the box "
    "(proven for the certified region)",
    "joint speeds |qdot_i| <= vmax_i (proven for the certified region)",
    "K(t) symmetric with K_lo <= K(t) <= K_hi and Kdot <= 2 mu K (the controller must keep it)",
    "disturbance d(t) a joint torque [N m] with ||d||_inf = sup_t |d(t)|_2 (Euclidean norm over "
    "the joints, not the largest joint) below the certified bound",
    "rigid-body model H(q) of the URDF, controller Eq. (6): H e'' + D e' + K(t) e = d",
]

ALPHA_NOTE = (
    "the paper's conditions favour alpha -> 0 (K enters with weight (1-alpha)/2), where V of Eq. (14) "
    "= 1/2 x2^T H x2 + alpha/2 x1^T K x1 loses definiteness in x1: a symptom of the broken proof "
    "(Eq. 18 is false); use --condition iss for a certificate that holds"
)


@dataclass(frozen=True)
class DesignResult:
    """A design: the gains, their certificate and how they were found.

    Attributes
    ----------
    robot
        The robot's name.
    workspace
        The workspace (joint box and speed bounds).
    spec
        The request.
    gains
        The designed gains.
    certificate
        The final certified workspace check.
    certified
        True only when that check is rigorous and holds.
    status
        ``"certified"`` or why not.
    iterations
        Counterexample-guided iterations.
    parameter
        The chosen alpha (paper) or eps (iss).
    table
        The search: ``{"alpha" or "eps", "objective", "status"}`` rows, sorted.
    solvers
        Final SDP with Clarabel and SCS, side by side.
    eq12
        The Eq. (12) certificate (paper conditions), or None.
    iss
        The ISS gain and region guarantees (``iss``), or None.
    objective
        The certified design's objective value.
    notes
        Messages for the user.
    history
        Per-iteration record of the loop.
    wall_s
        Total wall time.
    region
        ``iss-weighted``: the certified region, gain and decay rate, with units.
    tradeoff
        ``iss-weighted`` without a requirement: damping against certified ``|d|`` and gain.
    work
        The work counted (boxes, solves) and whether the clock guard fired.
    findings
        Computed facts about the condition worth stating (e.g. the paper's conditions
        certify an undamped arm).
    chain
        The reduced chain (``--lock``/``--joints``) the gains are for, or None for the
        whole robot; written to the gains file as ``selection``.
    wrench
        The wrench bound at a frame the requirement's ``|d|`` came from
        (:class:`vimcert.design.wrench.WrenchBound`), or None.
    """

    robot: str
    workspace: dict[str, Any]
    spec: DesignSpec
    gains: Gains
    certificate: Certificate
    certified: bool
    status: str
    iterations: int
    parameter: float
    table: list[dict[str, Any]]
    solvers: dict[str, Any]
    eq12: Certificate | None
    iss: IssGain | None
    objective: float
    notes: list[str] = field(default_factory=list)
    history: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    region: WeightedRegion | None = None
    tradeoff: list[dict[str, Any]] = field(default_factory=list)
    work: dict[str, Any] = field(default_factory=dict)
    findings: list[str] = field(default_factory=list)
    chain: ChainRecord | None = None
    wrench: Any = None
    mass_matrix: dict[str, Any] = field(default_factory=dict)

    def gains_document(
        self, *, robot_key: str = "robot", robot_value: str | None = None
    ) -> dict[str, Any]:
        """The gains file content (see :mod:`vimcert.design.gainsfile`)."""
        doc: dict[str, Any] = {robot_key: robot_value or self.robot}
        doc["workspace"] = {k: self.workspace[k] for k in ("q_min", "q_max", "v_max")}
        doc["workspace"]["vmax"] = doc["workspace"].pop("v_max")
        doc["condition"] = self.spec.condition
        doc.update(self.gains.to_dict())
        if self.chain is not None:
            doc["selection"] = self.chain.to_dict()
        margins = {self.spec.condition: self.certificate.to_dict()}
        if self.eq12 is not None:
            margins["paper-eq12"] = self.eq12.to_dict()
        key = f"{condition_class(self.spec.condition).parameter}_table"
        doc.update(
            {
                "status": self.status,
                "certified": self.certified,
                "iterations": self.iterations,
                "objective": self.objective,
                "structure": self.spec.structure,
                "design": {k: v for k, v in self.spec.to_dict().items() if k != "condition"},
                "margins": margins,
                "solvers": self.solvers,
                key: self.table,
                "notes": self.notes,
                "vimcert_version": __version__,
            }
        )
        if self.iss is not None:
            doc["iss"] = self.iss.to_dict()
        if self.region is not None:
            doc["region"] = self.region.to_dict()
            doc["assumptions"] = ASSUMPTIONS
        if self.tradeoff:
            doc["tradeoff"] = self.tradeoff
        if self.spec.requirement.given:
            doc["requirement"] = self.spec.requirement.to_dict()
        if self.wrench is not None:
            doc["wrench"] = self.wrench.to_dict()
        if self.findings:
            doc["findings"] = self.findings
        doc["work"] = self.work
        return to_jsonable(doc)

    @classmethod
    def from_outcome(
        cls,
        ctx: Context,
        spec: DesignSpec,
        outcome: CegisOutcome,
        *,
        status: str,
        parameter: float,
        table: list[dict[str, Any]],
        solvers: dict[str, Any],
        notes: list[str],
        eq12: Certificate | None = None,
        iss: IssGain | None = None,
        **extra: Any,
    ) -> DesignResult:
        """The result of a finished design loop: the one assembly every design path uses.

        ``outcome`` must hold gains and their certificate (the callers raise
        :class:`~vimcert.errors.InfeasibleDesign` before otherwise); ``extra`` sets the
        optional fields (``region``, ``tradeoff``, ``findings``, ``wall_s``, ``work``).
        """
        gains, cert = outcome.solution.gains, outcome.certificate
        if gains is None or cert is None:  # a caller's bug, not an input error
            raise CheckFailed("internal: a design result without certified gains")
        # every certificate's V needs H(q) > 0: without a proof of it nothing is certified
        positivity = mass_matrix_positivity(ctx.robot)
        if status == "certified" and not positivity.proved:
            status = "not certified: " + positivity.statement
        return cls(
            robot=ctx.robot.name,
            workspace=ctx.ws.to_dict(),
            spec=spec,
            gains=gains,
            certificate=cert,
            certified=status == "certified",
            status=status,
            iterations=outcome.iterations,
            parameter=parameter,
            table=table,
            solvers=solvers,
            eq12=eq12,
            iss=iss,
            objective=outcome.solution.objective,
            notes=notes,
            history=outcome.history,
            chain=_chain(ctx),
            mass_matrix=positivity.to_dict(),
            **extra,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form: the gains document plus the loop's history and wall time."""
        return {
            **self.gains_document(),
            "mass_matrix": self.mass_matrix,
            "history": to_jsonable(self.history),
            "wall_s": self.wall_s,
        }


def _precheck(spec: DesignSpec, n: int) -> None:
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


def _prepare(spec: DesignSpec, ctx: Context, budget: Budget) -> tuple[Any, Any, float]:
    """The prepared condition, the initial samples and the initial design slack."""
    n = ctx.ws.n
    if len(spec.k_min) not in (1, n) or (spec.k_max is not None and len(spec.k_max) not in (1, n)):
        raise InputError(f"k-min/k-max: give one value or {n} values")
    _precheck(spec, n)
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


def _compare_solvers(outcome: CegisOutcome, budget: Budget) -> dict[str, Any]:
    """The final SDP with Clarabel and SCS side by side (two solves, counted)."""
    solvers: dict[str, Any] = {
        "sdp_constraints": outcome.sdp.constraint_count,
        "samples": len(outcome.samples),
    }
    if budget.spent:  # two more SDP solves would overrun the budget
        solvers.update(clarabel=None, scs=None, objective_difference=None, skipped="budget")
        return solvers
    budget.charge_solve(2)
    clarabel, scs = solve_both(outcome.sdp.problem)
    solvers.update(
        clarabel=clarabel.to_dict(),
        scs=scs.to_dict(),
        objective_difference=None
        if clarabel.objective is None or scs.objective is None
        else scs.objective - clarabel.objective,
    )
    return solvers


def _damping_finding(condition: Any, gains: Any) -> list[str]:
    """The paper's conditions certify (almost) no damping: say so, with the number."""
    if condition.finding is None:
        return []
    d_max = float(np.max(np.linalg.eigvalsh(gains.D)))
    return [
        f"finding: certified damping lambda_max(D) = {d_max:.3g} N m s/rad; {condition.finding}"
    ]


def _status(cert: Certificate, eq12: Certificate | None, outcome: CegisOutcome) -> str:
    if cert.certified and (eq12 is None or eq12.certified):
        return "certified"
    if eq12 is not None and not eq12.holds:
        return "not certified: Eq. (12) fails"
    if outcome.budget_spent:
        return "budget"
    return f"not certified after {outcome.iterations} iterations (iteration cap)"


def _work(budget: Budget, cert: Certificate) -> dict[str, Any]:
    """The work counted, with the final check's allowance (verify's request for its checks)."""
    return {**budget.summary(), "check_boxes": cert.detail.get("check_boxes")}


def _chain(ctx: Context) -> ChainRecord | None:
    """The gains file's record of a reduced chain; None when no joint is locked."""
    return ChainRecord.from_robot(ctx.robot) if ctx.robot.locked else None


def _iss_region(
    spec: DesignSpec, ctx: Context, condition: Any, gains: Any, parameter: float, budget: Budget
) -> tuple[IssGain, list[str]]:
    """The plain ``iss`` certificate's gain and region (bounds drawn from the budget)."""
    notes: list[str] = []
    with budget.sub(0.5).work() as part:
        h_max, h_cert = H_eig_max(ctx, tol=spec.tol, budget_s=part.share(0.25))
        p2 = condition.p_upper(gains, h_max)
        # P >= c I is certified; a tighter certified lambda_min(P) only improves the gain
        p_member = condition.members(gains, ctx.dyn, ctx.ws)[:1]
        p1_res = certify_family(
            p_member, ctx.ws.q_min, ctx.ws.q_max, None, tol=spec.tol, budget_s=part.share(0.25)
        )
    p1 = max(spec.margin, p1_res.lower) if p1_res.certified else spec.margin
    q_d = 0.5 * (ctx.ws.q_min + ctx.ws.q_max)
    radius = region_radius(ctx.ws.q_min, ctx.ws.q_max, ctx.ws.v_max, q_d)
    if not h_cert:
        notes.append("lambda_max(H) bound not certified: the ISS gain is not rigorous")
    return iss_gain(p1, p2, spec.margin, parameter, radius, q_d), notes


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
        from vimcert.design.weighted_design import design_weighted

        res = design_weighted(spec, ctx, budget, progress)
        return replace(res, wall_s=time.perf_counter() - start, work=_work(budget, res.certificate))
    report_progress(progress, 0, 1, "preparing")
    condition, samples, slack0 = _prepare(spec, ctx, budget)
    grid, lo, hi = parameter_grid(spec, ctx.ws.n)
    build = lambda s: DesignSDP(condition, spec, ctx.ws.n, s, budget)  # noqa: E731
    sdp = build(samples)
    name = condition.parameter
    report_progress(progress, 0, 1, f"searching {name}")
    best, tried = search(sdp, grid, lo, hi, slack0, log=name == "eps", budget=budget)
    table = [
        {name: s.parameter, "objective": s.stats.objective, "status": s.stats.status} for s in tried
    ]
    if best.gains is None:
        if budget.spent and len(tried) < len(grid):
            raise CheckFailed(
                "the design budget ran out before the SDP search found feasible gains"
            )
        raise diagnose_infeasible(
            spec, ctx, condition, samples, [s.parameter for s in tried], budget=budget
        )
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
    if outcome.solution.gains is None or outcome.certificate is None:
        raise diagnose_infeasible(
            spec, ctx, condition, outcome.samples, [best.parameter], budget=budget
        )
    gains, cert = outcome.solution.gains, outcome.certificate
    solvers = _compare_solvers(outcome, budget)
    notes: list[str] = []
    eq12 = None
    iss = None
    for companion in condition.companions:  # the check verify makes of the companion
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
    if condition.parameter == "alpha":
        notes.append(ALPHA_NOTE)
        notes.append(
            f"V of Eq. (14) at the chosen alpha = {best.parameter:.4g}: its x1 weight alpha/2 K0 has smallest eigenvalue "
            f"{best.parameter / 2 * float(lambda_min(gains.K0)):.4g}"
        )
    elif condition.has_region and cert.certified:
        iss, more = _iss_region(spec, ctx, condition, gains, best.parameter, budget)
        notes += more
    status = _status(cert, eq12, outcome)
    if status == "budget":
        notes.append(
            f"the work budget ran out after {outcome.iterations} iterations before the "
            f"certificate was proved (certified lower margin {cert.margin_lower:.4g}, "
            f"required {cert.required:.4g}); raise --max-boxes (or --budget if the clock "
            "guard fired)"
        )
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
