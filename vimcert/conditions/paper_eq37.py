"""Paper Eq. (37): ``lambda_min((1-alpha)/2 K + D) >= 1/2 c_H vbar``.

``c_H`` is a certified upper bound of ``sup_q sum_i ||dH/dq_i||_2`` over the joint box
(:func:`vimcert.bounds.workspace.driver.workspace_bounds`), and ``vbar = max ||qdot||_2 = ||v_max||_2`` over
the velocity box. The left side is increasing in K, so the envelope's worst case is
``K_lo``. At one state the pointwise form is
``lambda_min(G) - 1/2 sum_i ||dH/dq_i(q)|| ||qdot||``, whose infimum over the region is at
least the certified margin.

Rounding: ``G`` is formed in floats, so the exact PD test is shifted up by a proven bound of
that rounding (:func:`vimcert.conditions.paper_eq34.eq34_constant_rounding`, the same
constant part), and the right side ``1/2 c_H ||v_max||`` (a float product and norm, at most
``n + 3`` rounded operations) is rounded up by a relative ``4 (n + 3) u``.
"""

from __future__ import annotations

import math
from typing import Any

import cvxpy as cp
import numpy as np

from vimcert.conditions.base import (
    Certificate,
    ConditionDefaults,
    DesignVariables,
    Gains,
    MissingValue,
    StateBatch,
)
from vimcert.conditions.linalg import exact_pd, lambda_min
from vimcert.conditions.paper_eq34 import PAPER_DAMPING_FINDING, eq34_constant_rounding

__all__ = ["C_H_MAX_BOXES", "C_H_MIN_GUARD_S", "PaperEq37", "certified_c_H"]


#: The work budget of the certified c_H (boxes of the branch and bound). A box count, not a
#: time, so the same robot and box give the same c_H, and the same (37) design, on any machine.
C_H_MAX_BOXES = 6000
#: The wall-clock guard of that computation is never below this: callers hand down small time
#: shares of their own budgets, and a guard that fires would make c_H depend on the machine's
#: speed. The box count bounds the work; the guard only stops a run that would never end.
C_H_MIN_GUARD_S = 120.0


def certified_c_H(dyn: Any, ws: Any, *, tol: float, budget_s: float) -> tuple[float, bool, Any]:
    """The certified upper bound of ``c_H`` over the workspace: ``(upper, certified, argmax)``.

    The branch and bound stops at :data:`C_H_MAX_BOXES` boxes; ``budget_s`` is only the outer
    wall-clock guard, raised to :data:`C_H_MIN_GUARD_S` (when it fires anyway the bound is still
    sound, but machine dependent).
    """
    from vimcert.bounds.workspace.quantity import bound_c_H

    guard = max(budget_s, C_H_MIN_GUARD_S)
    c_h = bound_c_H(dyn, ws, tol=tol, budget_s=guard, max_boxes=C_H_MAX_BOXES)
    return float(c_h.upper), bool(c_h.certified), getattr(c_h, "argmax", None)


class PaperEq37(ConditionDefaults):
    """Paper Eq. (37) with a given ``c_H`` (certified upper bound, or None to compute it).

    Parameters
    ----------
    c_H
        Upper bound of ``sup_q sum_i ||dH/dq_i||``; None: computed in :meth:`certify`.
    c_H_certified
        Whether ``c_H`` is a rigorous bound.
    v_max
        Speed bounds used by :meth:`constraints` (the design's workspace).
    c_H_argmax
        Where the sampled side of ``c_H`` peaks (reported as the worst configuration).

    Examples
    --------
    >>> import numpy as np
    >>> from vimcert.conditions.base import Gains
    >>> PaperEq37(c_H=1.0).required(np.array([3.0, 4.0]))
    2.5
    """

    name = "paper-eq37"
    summary = "lambda_min((1-alpha)/2 K + D) >= 1/2 c_H vbar (certified c_H)"
    needs_samples = False
    parameter = "alpha"
    designs_stiffness = True
    designable = True
    needs_gains: tuple[str, ...] = ("alpha",)
    companions: tuple[str, ...] = ("paper-eq12",)
    finding = PAPER_DAMPING_FINDING

    @classmethod
    def prepare(
        cls, ctx: Any, *, k_lo: np.ndarray | None = None, tol: float, budget_s: float
    ) -> PaperEq37:
        """Certify ``c_H`` over the workspace once (the preparation step)."""
        c_h, certified, argmax = certified_c_H(ctx.dyn, ctx.ws, tol=tol, budget_s=budget_s)
        return cls(c_H=c_h, c_H_certified=certified, v_max=ctx.ws.v_max, c_H_argmax=argmax)

    def __init__(
        self,
        c_H: float | None = None,
        c_H_certified: bool = True,
        v_max: np.ndarray | None = None,
        c_H_argmax: np.ndarray | None = None,
    ) -> None:
        self.c_H = c_H
        self.c_H_certified = c_H_certified
        self.v_max = v_max
        self.c_H_argmax = c_H_argmax

    def required(self, v_max: np.ndarray) -> float:
        """The right side ``1/2 c_H ||v_max||_2``."""
        if self.c_H is None:
            raise MissingValue(self.name, "self.c_H")
        return 0.5 * self.c_H * float(np.linalg.norm(np.asarray(v_max, dtype=float)))

    def constraints(
        self, samples: StateBatch, variables: DesignVariables, *, v_max: np.ndarray | None = None
    ) -> list[cp.Constraint]:
        """``(1-alpha)/2 K_lo + D >= (1/2 c_H vbar + margin) I`` (state independent)."""
        v_max = self.v_max if v_max is None else v_max
        if variables.alpha is None or v_max is None:
            missing = "variables.alpha" if variables.alpha is None else "v_max"
            raise MissingValue(self.name, missing)
        n = np.asarray(v_max).size
        g = (1.0 - variables.alpha) / 2.0 * variables.K_lo + variables.D
        rhs = self.required(v_max) + variables.margin
        return [0.5 * (g + g.T) - rhs * np.eye(n) >> 0]

    def margin(self, state: StateBatch, gains: Gains) -> np.ndarray:
        """Pointwise (37): ``lambda_min(G) - 1/2 sum_i ||dH/dq_i(q)|| ||qdot||`` per state."""
        if gains.alpha is None or state.dH is None:
            missing = "gains.alpha" if gains.alpha is None else "state.dH"
            raise MissingValue(self.name, missing)
        g = (1.0 - gains.alpha) / 2.0 * gains.k_lo + gains.D
        norms = np.linalg.norm(state.dH, ord=2, axis=(-2, -1)).sum(axis=1)
        return lambda_min(g) - 0.5 * norms * np.linalg.norm(state.qd, axis=1)

    def certify(
        self, gains: Gains, dyn: Any, ws: Any, *, tol: float = 1e-3, budget_s: float = 60.0
    ) -> Certificate:
        """Exact check of ``lambda_min(G) > 1/2 c_H vbar`` with the certified ``c_H``."""
        if gains.alpha is None:
            raise MissingValue(self.name, "gains.alpha")
        argmax = None
        if self.c_H is None:
            self.c_H, self.c_H_certified, argmax = certified_c_H(
                dyn, ws, tol=tol, budget_s=budget_s
            )
        g = (1.0 - gains.alpha) / 2.0 * gains.k_lo + gains.D
        rhs = self.required(ws.v_max)
        n = int(np.asarray(ws.v_max).size)
        # rounded up: the float rhs and the float G's rounding (module docstring)
        shift = rhs * (1.0 + 4.0 * (n + 3) * 2.0**-53) + eq34_constant_rounding(gains)
        holds = exact_pd(g, math.nextafter(shift, math.inf))
        worst = None
        if argmax is not None:
            worst = {
                "q": np.asarray(argmax, dtype=float).tolist(),
                "qd": np.asarray(ws.v_max, dtype=float).tolist(),
            }
        lam = float(lambda_min(g))
        return Certificate(
            condition=self.name,
            holds=holds,
            certified=holds and self.c_H_certified,
            margin_lower=lam - rhs,
            required=0.0,
            worst_state=worst,
            worst_margin=lam - rhs,
            method="closed-form",
            detail={
                "c_H": self.c_H,
                "c_H_certified": self.c_H_certified,
                "vbar": float(np.linalg.norm(ws.v_max)),
            },
        )
