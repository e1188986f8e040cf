"""Explaining an infeasible design: which constraint binds, and a computed way out.

* With a damping cap ``--d-max`` (and for paper conditions a stiffness cap ``--k-max``):
  if dropping the caps makes the sampled SDP feasible, the caps bind. Every condition is
  monotone in D (and the paper conditions in K) in the Loewner order, so under the caps the
  best gains are the caps themselves; the largest speed bound they certify
  (:func:`vimcert.design.vmax.largest_vmax`, bisection on the certified check) is the largest
  certifiable vmax under the caps.
* Otherwise (``iss``) the margin binds: ``P >= c I`` needs ``H > c I`` everywhere. The
  largest margin for which the sampled SDP is feasible is found by bisection.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from vimcert.conditions import Gains, StateBatch
from vimcert.conditions.linalg import lambda_min
from vimcert.design.budget import Budget
from vimcert.design.sdp import DesignSDP
from vimcert.design.search import parameter_grid
from vimcert.design.spec import DesignSpec
from vimcert.design.vmax import largest_vmax
from vimcert.errors import InfeasibleDesign, InputError

__all__ = ["diagnose_infeasible", "max_gains"]


def _feasible(sdp: DesignSDP, parameters: list[float], slack: float = 0.0) -> bool:
    return any(sdp.solve(p, slack).gains is not None for p in parameters)


def _iss_eps_grid(spec: DesignSpec, n: int) -> list[float]:
    return parameter_grid(spec, n)[0]


def max_gains(
    condition: Any, spec: DesignSpec, n: int, samples: StateBatch, parameters: list[float]
) -> Gains:
    """The largest admissible gains under the caps, at the best alpha / eps on the samples."""
    K_lo = spec.k_lo(n)
    design_k = condition.designs_stiffness and spec.objective != "damping-only"
    K_hi = spec.k_hi(n)
    K0 = K_hi if design_k and K_hi is not None else K_lo
    if spec.d_max is None:
        raise InputError("max_gains: the spec has no damping cap (--damping-max) to design up to")
    D = spec.d_max * np.eye(n)
    if condition.parameter == "alpha":
        return Gains(K0=K0, D=D, alpha=min(parameters), mu=spec.mu)
    candidates = [
        Gains(K0=K0, D=D, eps=e, mu=spec.mu, margin=spec.margin, K_hi=spec.k_hi(n))
        for e in _iss_eps_grid(spec, n)
    ]
    return max(candidates, key=lambda g: float(np.min(condition.margin(samples, g))))


def diagnose_infeasible(
    spec: DesignSpec,
    ctx: Any,
    condition: Any,
    samples: StateBatch,
    parameters: list[float],
    *,
    budget: Budget | None = None,
) -> InfeasibleDesign:
    """The :class:`InfeasibleDesign` error for an infeasible request (see the module docstring).

    With a ``budget``, the vmax bisection gets what is left of it and the margin bisection
    stops when it is spent (its answer is then a feasible margin, not the largest).
    """
    budget = budget or Budget(spec.budget_s)
    n = ctx.ws.n
    paper = condition.parameter == "alpha"
    if spec.d_max is not None:
        relaxed = replace(spec, d_max=None, k_max=None if paper else spec.k_max)
        if _feasible(DesignSDP(condition, relaxed, n, samples), parameters):
            caps = f"the damping cap D <= {spec.d_max:g} I"
            if paper and spec.k_max is not None:
                caps += f" with the stiffness cap K0 <= {max(spec.k_max):g} I"
            gains = max_gains(condition, spec, n, samples, parameters)
            vr = largest_vmax(
                condition, gains, ctx.dyn, ctx.ws, tol=spec.tol, budget_s=budget.share()
            )
            return InfeasibleDesign(
                f"{caps} binds ({spec.condition} at vmax = {float(np.max(ctx.ws.v_max)):g} rad/s)",
                f"under these caps the largest certifiable speed bound is vmax = {vr.certified_vmax:.4g} rad/s "
                f"(bisection on the certified check); lower --vmax to it or raise --damping-max",
            )
    if not paper:
        h_min = float(np.min(lambda_min(samples.H)))
        # one compiled SDP: the margin is spec.margin + slack, so a negative slack lowers it
        sdp = DesignSDP(condition, replace(spec, d_max=None), n, samples)
        lo, hi = 0.0, spec.margin
        for _ in range(14):
            if budget.spent:
                break
            mid = 0.5 * (lo + hi)
            grid = _iss_eps_grid(replace(spec, margin=mid), n)[::2]
            if _feasible(sdp, grid, slack=mid - spec.margin):
                lo = mid
            else:
                hi = mid
        return InfeasibleDesign(
            f"the margin binds: P >= c I and Q >= c I cannot hold with c = {spec.margin:g} "
            f"(P >= c I needs H > c I; smallest sampled lambda_min(H) = {h_min:.4g})",
            f"use --margin <= {lo:.4g} (the largest margin feasible on the sampled states, by bisection)",
        )
    return InfeasibleDesign(
        f"{spec.condition} is infeasible on the sampled states under the given floors",
        "relax --k-min/--d-min or the caps",
    )
