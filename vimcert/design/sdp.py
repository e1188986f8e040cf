"""The design SDP: gains as cvxpy variables, a condition's LMIs on samples, the objective.

``alpha`` (paper conditions), ``eps`` (``iss``) and the design slack are cvxpy Parameters, so
a grid or line search re-solves one compiled problem. The condition's LMIs are bilinear in
``(alpha, K)`` and ``(eps, D)``; with the scalar fixed they are linear, hence the search.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from vimcert.conditions import DesignVariables, Gains, StateBatch
from vimcert.design.solve import SolveStats, solve
from vimcert.design.spec import DesignSpec

__all__ = ["DesignSDP", "SDPSolution", "matrix_variable", "size_of"]

#: Internal positive floor so designed K and D are positive definite even with zero floors.
_FLOOR = 1e-6


@dataclass(frozen=True)
class SDPSolution:
    """One solve: the parameter value, the solver's statistics and the gains (when optimal)."""

    parameter: Any
    stats: SolveStats
    gains: Gains | None
    slack: float = 0.0

    @property
    def objective(self) -> float:
        """The optimal value, or inf when infeasible."""
        return self.stats.objective if self.stats.objective is not None else float("inf")


def matrix_variable(n: int, structure: str, name: str) -> tuple[cp.Expression, list[cp.Variable]]:
    """A diagonal or symmetric matrix variable, and the variables it is made of."""
    if structure == "full":
        v = cp.Variable((n, n), symmetric=True, name=name)
        return v, [v]
    d = cp.Variable(n, name=name)
    return cp.diag(d), [d]


def size_of(m: cp.Expression, structure: str) -> cp.Expression:
    """``lambda_max`` (full) or the largest diagonal entry (diagonal) of a gain."""
    return cp.lambda_max(m) if structure == "full" else cp.max(cp.diag(m))


class DesignSDP:
    """The SDP of one design request on one sample set.

    Parameters
    ----------
    condition
        The condition object (its ``constraints`` builds the LMIs).
    spec
        The request.
    n
        Number of joints.
    samples
        Sampled states (ignored by state-independent conditions).
    budget
        A :class:`vimcert.design.budget.Budget` charged one solve per :meth:`solve`.
    """

    def __init__(
        self,
        condition: Any,
        spec: DesignSpec,
        n: int,
        samples: StateBatch,
        budget: Any = None,
    ) -> None:
        self.condition = condition
        self.budget = budget
        self.spec = spec
        self.n = n
        eye = np.eye(n)
        self.scalar = cp.Parameter(name=condition.parameter, nonneg=True)
        self.slack = cp.Parameter(name="slack", value=0.0)
        design_k = condition.designs_stiffness and spec.objective != "damping-only"
        K_lo = spec.k_lo(n)
        self.K_hi_const = spec.k_hi(n)
        self.D, _d_vars = matrix_variable(n, spec.structure, "D")
        cons: list[cp.Constraint] = [self.D >> max(spec.d_min, _FLOOR) * eye]
        if spec.d_max is not None:
            cons.append(self.D << spec.d_max * eye)
        if design_k:
            self.K, _ = matrix_variable(n, spec.structure, "K0")
            cons.append(self.K >> K_lo)
            cons.append(self.K >> _FLOOR * eye)
            if self.K_hi_const is not None:
                cons.append(self.K << self.K_hi_const)
        else:
            self.K = cp.Constant(K_lo)
        self.design_k = design_k
        eps_design = condition.parameter == "eps"
        required = spec.margin if condition.margin_name is not None else 0.0
        variables = DesignVariables(
            K_lo=self.K,
            D=self.D,
            K_hi=None,
            alpha=None if eps_design else self.scalar,
            eps=self.scalar if eps_design else None,
            mu=spec.mu,
            margin=required + self.slack,  # type: ignore[arg-type]
        )
        cons += condition.constraints(samples, variables)
        w = spec.weight
        if spec.objective == "trace":
            obj = cp.trace(self.D) * w + (cp.trace(self.K) if design_k else 0)
        elif spec.objective == "lambda-max":
            obj = w * size_of(self.D, spec.structure) + (
                size_of(self.K, spec.structure) if design_k else 0
            )
        else:
            obj = cp.trace(self.D)
        self.problem = cp.Problem(cp.Minimize(obj), cons)
        self.constraint_count = len(cons)

    def gains(self, parameter: float) -> Gains:
        """The current solution as :class:`Gains` (after an optimal solve)."""
        sym = lambda m: 0.5 * (np.asarray(m, dtype=float) + np.asarray(m, dtype=float).T)  # noqa: E731
        D = sym(self.D.value)
        K = sym(self.K.value)
        iss = self.condition.parameter == "eps"
        return Gains(
            K0=K,
            D=D,
            alpha=None if iss else parameter,
            eps=parameter if iss else None,
            mu=self.spec.mu,
            margin=self.spec.margin if iss else 0.0,
            K_lo=None,
            K_hi=self.K_hi_const if iss and self.K_hi_const is not None else None,
        )

    def solve(
        self,
        parameter: float,
        slack: float = 0.0,
        *,
        options: dict[str, Any] | None = None,
        fallback: str | None = "SCS",
    ) -> SDPSolution:
        """Solve at a fixed alpha/eps and design slack."""
        self.bind(parameter, slack)
        if self.budget is not None:
            self.budget.charge_solve()
        stats = solve(
            self.problem,
            options=options,
            fallback=fallback,
            context=f"designing for {self.spec.condition} at {self.scalar.name}={parameter:.4g}",
        )
        return SDPSolution(
            parameter, stats, self.gains(parameter) if stats.ok else None, float(slack)
        )

    def bind(self, parameter: float, slack: float = 0.0) -> None:
        """Set the problem's alpha/eps and slack (a later solve of ``problem`` is that point's)."""
        self.scalar.value = float(parameter)
        self.slack.value = float(slack)
