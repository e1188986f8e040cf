"""The parameter search of the paper and ``iss`` designs: grid, refinement, samples.

alpha (paper conditions) or eps (``iss``) runs over a grid, refined twice around the best
point, each point one SDP solve on the initial samples. The search stops starting solves
once a share of the solve budget is used and a point is feasible (counted, never timed).
"""

from __future__ import annotations

import math

import numpy as np

from vimcert.conditions import StateBatch, active_joints, condition_class, velocity_vertices
from vimcert.conditions.blocks import iss_eps_floor
from vimcert.conditions.paper_eq12 import alpha_cap
from vimcert.design.budget import Budget
from vimcert.design.context import Context
from vimcert.design.sdp import DesignSDP, SDPSolution
from vimcert.design.spec import DesignSpec

__all__ = ["design_samples", "parameter_grid", "search"]


def parameter_grid(spec: DesignSpec, n: int, n_grid: int = 9) -> tuple[list[float], float, float]:
    """The initial grid of alpha or eps, and the open interval it lives in."""
    if condition_class(spec.condition).parameter == "eps":
        if spec.eps is not None:
            return [spec.eps], spec.eps, spec.eps
        lo = iss_eps_floor(spec.mu, spec.margin, float(np.linalg.eigvalsh(spec.k_lo(n))[0]))
        hi = lo * 1e3 + 1.0
        return list(np.geomspace(lo * 1.02, hi, n_grid)), lo, hi
    cap = alpha_cap(spec.mu)
    if spec.alpha is not None:
        return [spec.alpha], spec.alpha, spec.alpha
    top = min(cap, 0.999)
    return list(np.linspace(0.02, top, n_grid)), 0.0, top


def search(
    sdp: DesignSDP,
    grid: list[float],
    lo: float,
    hi: float,
    slack: float,
    log: bool,
    rounds: int = 2,
    budget: Budget | None = None,
    share: float = 0.25,
) -> tuple[SDPSolution, list[SDPSolution]]:
    def stop() -> bool:
        # enough search once a share of the budget is gone and some point is feasible;
        # without one, search on until the whole budget is spent (the caller then says so)
        # counted in solves, never timed: the same inputs search the same points
        if budget is None or not tried:
            return False
        if budget.spent:
            return True
        feasible = any(math.isfinite(s.objective) for s in tried.values())
        total = budget.solves_total
        return feasible and total is not None and budget.solves_used >= share * total

    tried: dict[float, SDPSolution] = {}
    for p in grid:
        if stop():
            break
        tried[p] = sdp.solve(p, slack)
    for _ in range(rounds if len(grid) > 1 else 0):
        if stop():
            break
        points = sorted(tried)
        best = min(points, key=lambda p: tried[p].objective)
        if not math.isfinite(tried[best].objective):
            break
        i = points.index(best)
        left = points[i - 1] if i > 0 else (lo if lo > 0 else best / 2)
        right = points[i + 1] if i + 1 < len(points) else best
        new: list[float] = []
        if right > left:
            spaced = (
                np.geomspace(left, right, 6) if log and left > 0 else np.linspace(left, right, 6)
            )
            new = [float(p) for p in spaced[1:-1]]
        for p in new:
            if p > lo and p not in tried and not stop():
                tried[p] = sdp.solve(p, slack)
    ordered = [tried[p] for p in sorted(tried)]
    best_value = min(s.objective for s in ordered)
    # ties (a flat objective, e.g. when a floor binds) go to the largest alpha / eps: it
    # keeps V of Eq. (14) furthest from indefinite, and eps as large as the optimum allows
    ties = [s for s in ordered if s.objective <= best_value + 1e-7 * (1.0 + abs(best_value))]
    return ties[-1], ordered


def design_samples(ctx: Context, count: int | None, seed: int) -> StateBatch:
    """Initial samples: box centre and corners-ish random configurations, at velocity vertices.

    All ``2**n`` vertices per configuration for ``n <= 3``; otherwise 8 random vertices per
    configuration (the counterexample loop adds the ones that matter).
    """
    n, ws = ctx.ws.n, ctx.ws
    rng = np.random.default_rng(seed)
    m = count if count is not None else (4 * n + 1 if n <= 3 else 3 * n + 1)
    q = np.vstack([0.5 * (ws.q_min + ws.q_max), rng.uniform(ws.q_min, ws.q_max, size=(m - 1, n))])
    verts = velocity_vertices(ws.v_max, active_joints(ctx.dyn))
    rows_q, rows_qd = [], []
    for qi in q:
        pick = verts if len(verts) <= 8 else verts[rng.choice(len(verts), size=8, replace=False)]
        rows_q.append(np.repeat(qi[None], len(pick), axis=0))
        rows_qd.append(pick)
    return StateBatch.from_dynamics(ctx.dyn, np.vstack(rows_q), np.vstack(rows_qd), with_dH=True)
