"""Design to a requirement with the scale-invariant certificate (``iss-weighted``).

The requirement (:class:`vimcert.design.requirement.Requirement`) is turned into the
certificate's numbers *before* the SDP (:mod:`vimcert.conditions.iss_weighted`, steps 3-5):

* the region's energy radius ``r_W^2`` depends only on K_lo, the box, vmax and the certified
  ``sigma`` (the preparation step), not on D;
* ``P <= beta W`` is imposed as an SDP constraint with ``beta = f max(1 + eps,
  lambda_max(K_lo^-1 K_hi) + eps b)`` (``f`` searched in 1.02-1.25), known in advance;
* ``|d| < d_req`` then needs ``kappa theta >= d_req^2 beta / (4 c_P r_W^2)``, a floor on
  the SDP variable ``theta``; ``gamma <= gamma_max`` another; ``decay >= lambda`` a floor on
  ``kappa``; ``|x(0)| <= x0_req`` the cap ``K_hi + eps D <= p_cap I``.

For fixed ``(eps, kappa)`` everything is linear in ``(D, theta)``: the search runs over a
``kappa`` grid (at ``eps = 2 (mu + kappa)``) and then an ``eps`` grid at the best ``kappa``,
minimising the damping objective; the counterexample-guided loop
(:func:`vimcert.design.cegis.run_cegis`) certifies the best point. Every step is counted in
the :class:`vimcert.design.budget.Budget` (SDP solves, boxes), never timed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from vimcert.conditions import Gains, StateBatch, WeightedIss, WeightedRegion, weighted_region
from vimcert.conditions.weighted_region import C_P, facet_radius, required_theta
from vimcert.design.budget import Budget
from vimcert.design.sdp import SDPSolution, matrix_variable, size_of
from vimcert.design.solve import solve
from vimcert.design.spec import DesignSpec
from vimcert.errors import InfeasibleDesign

__all__ = ["Targets", "WeightedSDP", "targets_for", "weighted_search"]

_FLOOR = 1e-6


@dataclass(frozen=True)
class Targets:
    """The requirement translated for one ``(eps, kappa)``: beta cap, theta floor, p cap."""

    beta: float
    theta: float
    p_cap: float | None
    r_w2: float
    facet: str


#: Clarabel iterations per design solve: a well-posed point converges in 20-40; at the
#: kappa grid's ill-conditioned ends Clarabel's default of 200 costs many times a middle
#: point's work for a point the search then discards (a capped one comes back inaccurate or
#: fails over to SCS).
MAX_ITER = 60

#: Headroom of the imposed ``P <= beta W`` over its floor (searched around this value).
BETA_FACTOR = 1.1


def targets_for(
    eps: float,
    kappa: float,
    spec: DesignSpec,
    cond: WeightedIss,
    ctx: Any,
    n: int,
    beta_factor: float = BETA_FACTOR,
) -> Targets:
    """:class:`Targets` of the module docstring for one ``(eps, kappa)``.

    ``beta`` is ``beta_factor`` times its floor ``max(1 + eps, lambda_max(K_lo^-1 K_hi) +
    eps b)``: a small factor keeps the theta floor low but caps ``eps D`` tightly.
    """
    assert cond.sigma is not None and cond.h_max is not None and cond.scale_v is not None
    req = spec.requirement
    k_lo, k_hi = spec.k_lo(n), spec.k_hi(n)
    k_hi = k_lo if k_hi is None else k_hi
    ws = ctx.ws
    q_d = 0.5 * (ws.q_min + ws.q_max)
    r_w2, facet = facet_radius(
        k_lo, cond.scale_v, cond.sigma, ws.q_min, ws.q_max, ws.v_max, q_d, cond.t_eff
    )
    k_min = float(np.linalg.eigvalsh(k_lo)[0])
    ratio = float(np.max(np.linalg.eigvals(np.linalg.solve(k_lo, k_hi)).real))
    beta = beta_factor * max(1.0 + eps, ratio + eps * cond.h_max / k_min)
    theta = 0.0
    if req.d_max is not None:
        theta = max(theta, required_theta(req.d_max, kappa, beta, r_w2))
    if req.gamma_max is not None:
        w = min(k_min, cond.sigma * float(np.min(cond.scale_v**-2)))
        theta = max(theta, beta / (4.0 * kappa * C_P * w * req.gamma_max**2) * (1 + 1e-9))
    p_cap = None
    if req.x0_max is not None:
        p_cap = C_P * r_w2 / req.x0_max**2 / (1 + 1e-9) - 0.5 * (
            1.0 + math.sqrt(1.0 + 4.0 * eps**2)
        ) * cond.h_max * (1 + 1e-9)
    return Targets(beta, theta, p_cap, r_w2, facet)


class WeightedSDP:
    """The design SDP of ``iss-weighted``: minimise the damping objective in ``(D, theta)``.

    ``solve((eps, kappa), slack)`` sets the Parameters from :func:`targets_for` and solves
    one compiled problem (the same interface as :class:`vimcert.design.sdp.DesignSDP`).
    """

    def __init__(
        self,
        condition: WeightedIss,
        spec: DesignSpec,
        ctx: Any,
        samples: StateBatch,
        budget: Budget | None = None,
    ) -> None:
        from vimcert.conditions import DesignVariables

        n = ctx.ws.n
        self.samples = samples
        self.condition, self.spec, self.ctx, self.n, self.budget = condition, spec, ctx, n, budget
        eye = np.eye(n)
        self.eps = cp.Parameter(name="eps", nonneg=True)
        self.eps_sq = cp.Parameter(name="eps_sq", nonneg=True)
        self.kappa = cp.Parameter(name="kappa", nonneg=True)
        self.beta = cp.Parameter(name="beta", nonneg=True)
        self.theta_req = cp.Parameter(name="theta_req", nonneg=True)
        self.slack = cp.Parameter(name="slack", value=0.0)
        self.p_cap = cp.Parameter(name="p_cap") if spec.requirement.x0_max is not None else None
        self.D, _ = matrix_variable(n, spec.structure, "D")
        self.theta = cp.Variable(name="theta", nonneg=True)
        K_lo = cp.Constant(spec.k_lo(n))
        k_hi = spec.k_hi(n)
        self.K_hi_const = k_hi
        cons: list[cp.Constraint] = [self.D >> max(spec.d_min, _FLOOR) * eye]
        if spec.d_max is not None:
            cons.append(self.D << spec.d_max * eye)
        cons.append(self.theta >= self.theta_req)
        variables = DesignVariables(
            K_lo=K_lo,
            D=self.D,
            K_hi=None if k_hi is None else cp.Constant(k_hi),
            eps=self.eps,
            mu=spec.mu,
            margin=self.slack,
            rate=self.kappa,
            beta=self.beta,
            p_cap=self.p_cap,
            theta=self.theta,
            eps_sq=self.eps_sq,
        )
        cons += condition.constraints(samples, variables)
        if spec.objective == "lambda-max":
            obj = size_of(self.D, spec.structure)
        else:
            obj = cp.trace(self.D)
        self.problem = cp.Problem(cp.Minimize(obj), cons)
        self.constraint_count = len(cons)

    def solve(self, parameter: Any, slack: float = 0.0, **_: Any) -> SDPSolution:
        """Solve at ``parameter = (eps, kappa[, beta_factor])`` and design slack."""
        eps, kappa, factor, t = self.bind(parameter, slack)
        if self.budget is not None:
            self.budget.charge_solve()
        stats = solve(
            self.problem,
            options={"max_iter": MAX_ITER},
            context=f"designing for iss-weighted at eps={eps:.4g}, kappa={kappa:.4g}",
        )
        gains = None
        if stats.ok:
            D = np.asarray(self.D.value, dtype=float)
            D = 0.5 * (D + D.T)
            # theta: the floor the requirement asked for (exact, solver independent), or
            # what the solver found when nothing was asked
            theta = t.theta if t.theta > 0 else max(float(self.theta.value or 0.0), 0.0)
            gains = Gains(
                K0=self.spec.k_lo(self.n),
                D=D,
                eps=eps,
                mu=self.spec.mu,
                margin=kappa,
                K_hi=self.K_hi_const,
                theta=theta,
            )
        return SDPSolution((eps, kappa, factor), stats, gains, float(slack))

    def bind(self, parameter: Any, slack: float = 0.0) -> tuple[float, float, float, Targets]:
        """Set the Parameters of one point (a later solve of ``problem`` is that point's).

        Returns ``(eps, kappa, beta_factor, targets)``.
        """
        eps, kappa = float(parameter[0]), float(parameter[1])
        factor = float(parameter[2]) if len(parameter) > 2 else BETA_FACTOR
        t = targets_for(eps, kappa, self.spec, self.condition, self.ctx, self.n, factor)
        self.eps.value, self.eps_sq.value, self.kappa.value = eps, eps * eps, kappa
        self.beta.value, self.theta_req.value = t.beta, t.theta
        self.slack.value = float(slack)
        if self.p_cap is not None:
            assert t.p_cap is not None
            self.p_cap.value = t.p_cap
        return eps, kappa, factor, t


def _grid(spec: DesignSpec) -> list[float]:
    lo = 0.02 if spec.requirement.decay_min is None else spec.requirement.decay_min
    return [float(k) for k in np.geomspace(lo, max(50.0, 4 * lo), 9)]


def _worse(tried: list[SDPSolution], best: float | None) -> bool:
    """Whether the last point tried ends a unimodal scan: infeasible or worse than ``best``
    (an infeasible point only once a feasible one is known)."""
    if not tried or best is None:
        return False
    last = tried[-1]
    return last.gains is None or last.objective > best


def weighted_search(
    sdp: WeightedSDP, spec: DesignSpec, budget: Budget, slack: float = 0.0
) -> tuple[SDPSolution, list[SDPSolution]]:
    """The kappa grid at ``eps = 2 (mu + kappa)``, then eps around the best kappa.

    Every point is solved with the design ``slack`` the certification loop starts from,
    so the point chosen is one that leaves the enclosure that much room.
    """
    tried: list[SDPSolution] = []

    def attempt(eps: float, kappa: float, factor: float = BETA_FACTOR) -> None:
        if budget.spent:
            return
        tried.append(sdp.solve((eps, kappa, factor), slack))

    if spec.eps is not None:
        for kappa in _grid(spec):
            if kappa + spec.mu < spec.eps:
                attempt(spec.eps, kappa)
    else:
        # the objective is unimodal in kappa in every design measured: scan from the middle
        # of the grid upwards, then downwards, each way until a point is worse than the best
        # so far (an infeasible one included); this spares the ill-conditioned solves at the
        # grid's ends, each many times the work of a solve in the middle
        grid = _grid(spec)
        mid = len(grid) // 2
        for side in (grid[mid:], grid[:mid][::-1]):
            for kappa in side:
                best_so_far = min((s.objective for s in tried if s.gains is not None), default=None)
                attempt(2.0 * (spec.mu + kappa), kappa)
                if _worse(tried, best_so_far):
                    break
        feasible = [s for s in tried if s.gains is not None]
        if feasible:
            best = min(feasible, key=lambda s: s.objective)
            kappa = best.parameter[1]
            for f in (1.2, 1.5, 3.0, 5.0):
                best_so_far = min(s.objective for s in tried if s.gains is not None)
                attempt(f * (spec.mu + kappa), kappa)
                if _worse(tried, best_so_far):
                    break
    feasible = [s for s in tried if s.gains is not None]
    if feasible:
        best = min(feasible, key=lambda s: s.objective)
        for factor in (1.02, 1.05, 1.25):
            best_so_far = min(s.objective for s in tried if s.gains is not None)
            attempt(best.parameter[0], best.parameter[1], factor)
            if _worse(tried, best_so_far):
                break
    feasible = [s for s in tried if s.gains is not None]
    if not feasible:
        return tried[0] if tried else SDPSolution((0.0, 0.0), None, None), tried  # type: ignore[arg-type]
    value = min(s.objective for s in feasible)
    ties = [s for s in feasible if s.objective <= value + 1e-7 * (1.0 + abs(value))]
    return ties[0], tried


def x0_precheck(spec: DesignSpec, cond: WeightedIss, ctx: Any) -> None:
    """Raise when the initial-error requirement cannot hold for any damping (closed form)."""
    req, n = spec.requirement, ctx.ws.n
    if req.x0_max is None:
        return
    t = targets_for(1e-9, 1e-9, spec, cond, ctx, n)
    k_hi = spec.k_hi(n)
    top = float(np.linalg.eigvalsh(spec.k_lo(n) if k_hi is None else k_hi)[-1])
    if t.p_cap is None or t.p_cap > top:
        return
    assert cond.h_max is not None
    p2 = top + cond.h_max
    best = math.sqrt(C_P * t.r_w2 / p2)
    need = req.x0_max**2 * p2 / C_P
    advice = (
        f"lower K_hi or raise the facet: {t.facet} sets r_W^2 = {t.r_w2:.4g} J, {need:.4g} J needed"
    )
    if "speed" in t.facet:
        advice += f" (raise --vmax by a factor {math.sqrt(need / t.r_w2):.3g})"
    raise InfeasibleDesign(
        f"the initial-error requirement binds: |x(0)| <= {req.x0_max:g} needs 1/2 p2 |x0|^2 <= "
        f"rho = 1/2 c_P r_W^2, but even D -> 0 gives p2 = {p2:.4g} N m/rad; "
        f"best certifiable |x(0)| <= {best:.4g}",
        advice,
    )


def best_region(
    spec: DesignSpec, cond: WeightedIss, ctx: Any, sdp: WeightedSDP, budget: Budget
) -> tuple[float, WeightedRegion | None, Gains | None]:
    """The largest disturbance bound the sampled SDP supports (bisection), region and gains."""
    from dataclasses import replace

    lo, hi = 0.0, float(spec.requirement.d_max or 1.0)
    best: SDPSolution | None = None
    for _ in range(12):
        if budget.spent:
            break
        mid = 0.5 * (lo + hi)
        trial = replace(spec, requirement=replace(spec.requirement, d_max=mid))
        sdp.spec = trial
        sol, _tried = weighted_search(sdp, trial, budget)
        if sol.gains is not None:
            lo, best = mid, sol
        else:
            hi = mid
    sdp.spec = spec
    if best is None or best.gains is None:
        return 0.0, None, None
    return lo, weighted_region(best.gains, cond, ctx.ws), best.gains
