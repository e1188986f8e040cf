"""Paper Eq. (34) in matrix form: ``(1-alpha)/2 K + D - 1/2 Hdot(q, qdot) >= 0``.

This is the matrix inequality behind the paper's norm conditions (13)/(35)/(37), so it is
the least conservative of them. The matrix is increasing in K (Loewner order), so the worst
stiffness of the envelope is ``K_lo``; it is affine in ``qdot``, so the velocity box's
vertices are the worst velocities at every ``q``.

The constant part ``(1-alpha)/2 K_lo + D`` is folded in floats before the enclosure; its
rounding is bounded exactly (:func:`eq34_constant_rounding`) and deducted from the certified
margin (:mod:`vimcert.conditions.enclosure`).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import cvxpy as cp
import numpy as np

from vimcert.conditions.base import (
    Certificate,
    ConditionDefaults,
    DesignVariables,
    Gains,
    MissingValue,
    StateBatch,
    active_joints,
    velocity_vertices,
)
from vimcert.conditions.blocks import paper_eq34_matrix
from vimcert.conditions.enclosure import FamilyMember, FamilyResult, certify_family, member_function
from vimcert.conditions.linalg import lambda_min
from vimcert.conditions.rounding import constant_error_bound, exact

__all__ = [
    "PAPER_DAMPING_FINDING",
    "PaperEq34",
    "eq34_constant_rounding",
    "family_certificate",
    "hdot_at",
]

#: The computed caveat of the paper's conditions (34) and (37), printed with each design.
PAPER_DAMPING_FINDING = (
    "the paper's conditions do not require damping: D ~ 1e-6 satisfies them whenever K "
    "is large enough, so they certify an (almost) undamped arm; Theorem 2 is false "
    "(vimcert refute), so this is no stability guarantee (use iss-weighted)"
)


def hdot_at(dyn: Any, qd: np.ndarray) -> ca.SX:
    """``Hdot(q, qd)`` as an SX expression in ``dyn.q`` at a fixed numeric velocity."""
    return ca.substitute(dyn.Hdot_expr, dyn.qd, ca.DM(np.asarray(qd, dtype=float)))


def eq34_constant_rounding(gains: Gains) -> float:
    """Proven bound of ``||M_float - M||_2`` for the constant part ``(1-alpha)/2 K_lo + D``.

    The float side is folded by CasADi as :meth:`PaperEq34.certify` folds it; the exact side
    evaluates the same formula on rationals.
    """
    if gains.alpha is None:
        raise MissingValue("eq34_constant_rounding", "gains.alpha")
    alpha = gains.alpha
    n = gains.n

    def evaluate(ex: bool) -> Any:
        if ex:
            zero = exact(np.zeros((n, n)))
            return paper_eq34_matrix(exact(gains.k_lo), exact(gains.D), zero, exact(alpha))
        m = paper_eq34_matrix(ca.DM(gains.k_lo), ca.DM(gains.D), ca.DM.zeros(n, n), alpha)
        return np.array(m, dtype=float)

    return constant_error_bound(evaluate)


def family_certificate(
    name: str, result: FamilyResult, required: float, **detail: Any
) -> Certificate:
    """Turn a :class:`FamilyResult` into the condition's :class:`Certificate`."""
    worst = None
    if result.worst_q is not None and result.worst_qd is not None:
        worst = {"q": result.worst_q.tolist(), "qd": result.worst_qd.tolist()}
    return Certificate(
        condition=name,
        holds=result.holds,
        certified=result.certified,
        margin_lower=result.lower,
        required=required,
        worst_state=worst,
        worst_margin=result.worst_value,
        method="enclosure",
        detail={"members_checked": result.checked, "elapsed_s": result.elapsed_s, **detail},
    )


class PaperEq34(ConditionDefaults):
    """Paper Eq. (34) as an LMI on sampled states and a certified workspace check.

    Examples
    --------
    >>> import numpy as np
    >>> from vimcert.conditions.base import Gains, StateBatch
    >>> g = Gains(K0=np.eye(1), D=np.eye(1), alpha=0.5)
    >>> s = StateBatch(q=np.zeros((1, 1)), qd=np.ones((1, 1)), H=np.eye(1)[None], Hdot=np.eye(1)[None])
    >>> float(PaperEq34().margin(s, g)[0])
    0.75
    """

    name = "paper-eq34"
    summary = "(1-alpha)/2 K + D - 1/2 Hdot(q, qdot) >= 0 (matrix form)"
    parameter = "alpha"
    designs_stiffness = True
    designable = True
    needs_gains: tuple[str, ...] = ("alpha",)
    companions: tuple[str, ...] = ("paper-eq12",)
    finding = PAPER_DAMPING_FINDING

    def constraints(self, samples: StateBatch, variables: DesignVariables) -> list[cp.Constraint]:
        """``(1-alpha)/2 K_lo + D - 1/2 Hdot_i >= margin I`` at every sampled state."""
        if variables.alpha is None:
            raise MissingValue(self.name, "variables.alpha")
        n = samples.q.shape[1]
        out = []
        for hdot in samples.Hdot:
            m = paper_eq34_matrix(variables.K_lo, variables.D, hdot, variables.alpha)
            out.append(0.5 * (m + m.T) - variables.margin * np.eye(n) >> 0)
        return out

    def margin(self, state: StateBatch, gains: Gains) -> np.ndarray:
        """``lambda_min`` of the Eq. (34) matrix at each state (>= 0: holds)."""
        if gains.alpha is None:
            raise MissingValue(self.name, "gains.alpha")
        return np.atleast_1d(
            lambda_min(paper_eq34_matrix(gains.k_lo, gains.D, state.Hdot, gains.alpha))
        )

    def certify(
        self, gains: Gains, dyn: Any, ws: Any, *, tol: float = 1e-3, budget_s: float = 60.0
    ) -> Certificate:
        """Certify Eq. (34) over the joint box and the velocity box's vertices."""
        if gains.alpha is None:
            raise MissingValue(self.name, "gains.alpha")
        rounding = eq34_constant_rounding(gains)
        members = [
            FamilyMember(
                fn=member_function(
                    f"eq34_{j}",
                    dyn.q,
                    paper_eq34_matrix(
                        ca.DM(gains.k_lo), ca.DM(gains.D), hdot_at(dyn, v), gains.alpha
                    ),
                ),
                qd=v,
                label=f"qd={v.tolist()}",
                rounding=rounding,
            )
            for j, v in enumerate(velocity_vertices(ws.v_max, active_joints(dyn)))
        ]
        result = certify_family(members, ws.q_min, ws.q_max, 0.0, tol=tol, budget_s=budget_s)
        return family_certificate(self.name, result, 0.0)
