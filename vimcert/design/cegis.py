"""Counterexample-guided design: solve on samples, certify over the workspace, repeat.

Each iteration solves the SDP on the current samples with a *design slack* added to the
required margin, then runs the condition's certified workspace check. When the check fails:

* at a state where the design's own margin (numpy) is below ``required + slack``, that state
  is a genuine counterexample of the samples: it is added and the SDP re-solved;
* otherwise the samples were right but the enclosure could not prove the margin (its
  over-estimation is larger than the slack): the slack is multiplied by 4.

The design is therefore only as conservative as the certified check needs: the final slack is
the smallest power-of-4 multiple of the initial one that the enclosure could certify.

``budget`` (a :class:`vimcert.design.budget.Budget`) bounds the whole loop in WORK: each
check is :func:`vimcert.design.check.certified_check` on ``check_boxes`` boxes (the same
check, on the same allowance, that ``vimcert verify`` runs on the saved gains), charged to
the budget; each re-solve counts one SDP solve. The first check may have fewer boxes when
less is left; a new check starts only when a whole allowance is left (and the solves and
the wall-clock guard allow it); otherwise the outcome says ``budget_spent`` and the last
(uncertified) check is returned as is. No decision depends on timing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.conditions import Certificate, StateBatch, active_joints, velocity_vertices
from vimcert.design.budget import Budget
from vimcert.design.check import certified_check
from vimcert.design.sdp import SDPSolution
from vimcert.progress import ProgressFn, report_progress

__all__ = ["CegisOutcome", "run_cegis"]


@dataclass(frozen=True)
class CegisOutcome:
    """The loop's end state.

    Attributes
    ----------
    solution
        The last SDP solution (gains None when infeasible).
    certificate
        The last workspace check, or None when the SDP was infeasible.
    iterations
        SDP solve + certify rounds.
    samples
        The final sample set.
    slack
        The final design slack.
    history
        Per iteration: objective, certified lower margin, action taken.
    sdp
        The final SDP (for the side-by-side solver run).
    budget_spent
        The budget ran out before the last check certified.
    """

    solution: SDPSolution
    certificate: Certificate | None
    iterations: int
    samples: StateBatch
    slack: float
    history: list[dict[str, Any]]
    sdp: Any
    budget_spent: bool = False


def _check(
    condition: Any, gains: Any, dyn: Any, ws: Any, tol: float, budget: Budget, boxes: int
) -> Certificate:
    """One certified workspace check on ``boxes`` (or what is left), charged to ``budget``."""
    return certified_check(
        condition,
        gains,
        dyn,
        ws,
        tol=tol,
        boxes=budget.allowance(boxes),
        budget_s=budget.share(),
        charge=budget.boxes,
    )


def _counterexamples(
    condition: Any,
    solution: SDPSolution,
    certificate: Certificate,
    dyn: Any,
    ws: Any,
    required: float,
    slack: float,
    iteration: int,
) -> tuple[StateBatch | None, float]:
    """States at the worst configuration that the design itself violates, and a slack factor.

    Returns ``(states or None, slack multiplier)``: None means the samples were right and
    only the enclosure could not prove the margin (the caller raises the slack by 4).
    """
    worst = certificate.worst_state
    if worst is None or not condition.needs_samples:
        return None, 4.0
    # the worst configuration at every velocity vertex of the box (up to 16)
    verts = velocity_vertices(ws.v_max, active_joints(dyn))
    if len(verts) > 16:
        keep = np.random.default_rng(iteration).choice(len(verts), size=15, replace=False)
        verts = np.vstack([np.asarray(worst["qd"], dtype=float), verts[keep]])
    q = np.repeat(np.asarray([worst["q"]], dtype=float), len(verts), axis=0)
    state = StateBatch.from_dynamics(dyn, q, verts, with_dH=True)
    margins = condition.margin(state, solution.gains)
    violation = required + 0.5 * slack - float(np.min(margins))
    if violation <= 0:
        return None, 4.0
    # a near miss: the slack is the cheaper fix too
    return state, (2.0 if violation < 4.0 * slack else 1.0)


def run_cegis(
    condition: Any,
    build: Callable[[StateBatch], Any],
    parameter: Any,
    samples: StateBatch,
    dyn: Any,
    ws: Any,
    *,
    required: float,
    tol: float,
    budget: Budget,
    max_iterations: int,
    slack0: float,
    check_boxes: int,
    progress: ProgressFn | None = None,
    sdp: Any = None,
    first: SDPSolution | None = None,
) -> CegisOutcome:
    """Run the loop at a fixed alpha/eps (see the module docstring).

    Parameters
    ----------
    condition
        The condition object.
    build
        Builds the SDP for a sample set.
    parameter
        The fixed alpha or eps (or ``(eps, kappa)``).
    samples
        Initial samples.
    dyn, ws
        Dynamics and workspace.
    required
        The margin the certificate must prove.
    tol, budget
        Enclosure tolerance and the loop's work budget.
    max_iterations
        Iteration cap.
    slack0
        Initial design slack (> 0, so exact strict checks can pass).
    check_boxes
        Work budget of each certified check [boxes].
    progress
        Progress callback.
    sdp
        An SDP already built on ``samples`` (saves a compilation).
    first
        Its solution at ``(parameter, slack0)``, when already solved (saves a solve).
    """
    slack = slack0
    history: list[dict[str, Any]] = []
    sdp = sdp if sdp is not None else build(samples)
    solution = first if first is not None else sdp.solve(parameter, slack)
    certificate: Certificate | None = None
    checked = solution
    iteration = 0
    for iteration in range(1, max_iterations + 1):
        report_progress(progress, iteration, max_iterations, f"design iteration {iteration}")
        if solution.gains is None:
            history.append({"iteration": iteration, "status": solution.stats.status})
            break
        if certificate is not None and not budget.affords(check_boxes):
            solution = checked  # the re-solve used up the budget: report the checked gains
            break
        # the first check runs on what is left, however little (one batch of boxes at least)
        certificate = _check(condition, solution.gains, dyn, ws, tol, budget, check_boxes)
        checked = solution
        entry: dict[str, Any] = {
            "iteration": iteration,
            "samples": len(samples),
            "slack": slack,
            "objective": solution.objective,
            "margin_lower": certificate.margin_lower,
            "certified": certificate.certified,
            "solver": solution.stats.solver,
        }
        history.append(entry)
        if certificate.certified or not budget.affords(check_boxes):
            break
        if iteration == max_iterations:
            break
        added, factor = _counterexamples(
            condition, solution, certificate, dyn, ws, required, slack, iteration
        )
        if added is not None:
            samples = samples.concat(added)
            entry["action"] = "added counterexample"
            sdp = build(samples)
        else:
            entry["action"] = "raised slack"
        slack *= factor
        solution = sdp.solve(parameter, slack)
    spent = (
        certificate is not None and not certificate.certified and not budget.affords(check_boxes)
    )
    return CegisOutcome(solution, certificate, iteration, samples, slack, history, sdp, spent)
