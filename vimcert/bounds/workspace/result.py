"""What ``vimcert bounds`` reports: the four sandwiches, how each side was obtained, the work.

Examples
--------
>>> sorted(METHODS)
['H_eig_max', 'H_eig_min', 'c_H', 'zeta']
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.workspace.sandwich import Sandwich

__all__ = ["METHODS", "QUANTITIES", "WorkspaceBounds"]

Arr = NDArray[np.float64]

#: The quantities, in the scheduler's tie-breaking order.
QUANTITIES = ("H_eig_min", "H_eig_max", "c_H", "zeta")

_SAMPLED = "Halton samples + box centres + L-BFGS-B ascent"
_BNB = (
    "branch and bound with outward rounding: mean-value interval enclosures (of H's "
    "certified trigonometric polynomial where H is one) on wide boxes, Taylor forms "
    "(the polynomial's mean-value forms with the compiled kernel, else affine arithmetic) "
    "+ second-order eigenvalue bounds on narrow ones, over the box folded by the exact "
    "symmetries of H's polynomial (detail folds; the bound widened by the fit residual),"
)
_SECOND = (
    " (with detail order 'second': second-order models of H's trigonometric polynomial, "
    "third-order remainders, on narrow boxes)"
)
#: How each side of each quantity is obtained (the ``method`` of its sandwich).
METHODS = {
    "c_H": f"lower: {_SAMPLED}; upper: {_BNB} of dH/dq_i, rigorous spectral norms{_SECOND}",
    "zeta": (
        f"lower: {_SAMPLED}, inner sup over qdot by alternating eigen-ascent; upper: {_BNB} "
        "of dH/dq_i, ||Hdot||/||qdot|| <= min(||[dH/dq_1 ... dH/dq_n]||_2, "
        f"sqrt(lambda_max(Gram_F))){_SECOND}"
    ),
    "H_eig_min": (
        "lower: branch and bound with outward rounding; per box, where H is a certified "
        "trigonometric polynomial, the congruence bound (coefficients of X H X^T with X from "
        "the box centre's eigenvectors, Taylor form of order 4 with the vertices of its "
        "multi-affine part, interval Cholesky of X (H - tI) X^T, Sylvester's law of inertia; "
        "over the box folded by the exact symmetries of H's polynomial, detail folds), else "
        f"{_BNB} of H, Weyl + Ostrowski-verified eigenvalues or interval Cholesky of H - tI; "
        f"upper: {_SAMPLED}"
    ),
    "H_eig_max": (
        f"upper: {_BNB} of H, Weyl + Ostrowski-verified eigenvalues or interval Cholesky "
        f"of tI - H; lower: {_SAMPLED}"
    ),
}


@dataclass(frozen=True)
class WorkspaceBounds:
    """Certified sandwiches of the workspace quantities.

    Attributes
    ----------
    robot
        Robot name.
    dof
        Number of joints.
    q_min, q_max
        The joint box.
    c_H
        ``sup_q sum_i ||dH/dq_i||_2``.
    zeta
        ``sup ||Hdot(q, qdot)||_2 / ||qdot||_2``.
    H_eig_min
        ``min_q lambda_min(H(q))`` (certified side: ``lower``).
    H_eig_max
        ``max_q lambda_max(H(q))`` (certified side: ``upper``).
    tol
        Relative gap asked for.
    time_s
        Wall time.
    boxes
        Boxes bounded over all four quantities.
    stopped
        Why the run ended: ``"converged"`` (every quantity), ``"boxes"`` (the box budget
        was spent) or ``"time"`` (the wall-clock guard fired).
    """

    robot: str
    dof: int
    q_min: Arr
    q_max: Arr
    c_H: Sandwich
    zeta: Sandwich
    H_eig_min: Sandwich
    H_eig_max: Sandwich
    tol: float
    time_s: float
    boxes: int = 0
    stopped: str = "converged"

    @property
    def sandwiches(self) -> dict[str, Sandwich]:
        """The four sandwiches by name."""
        return {
            "c_H": self.c_H,
            "zeta": self.zeta,
            "H_eig_min": self.H_eig_min,
            "H_eig_max": self.H_eig_max,
        }

    @property
    def guard_hit(self) -> bool:
        """Whether the wall-clock guard ended the run (then the numbers depend on the machine)."""
        return self.stopped == "time" or any(
            s.detail.get("stopped") == "time" for s in self.sandwiches.values()
        )

    @property
    def all_certified(self) -> bool:
        """Every bound rigorous over the whole box and within ``tol``."""
        return all(s.certified and s.converged for s in self.sandwiches.values())

    def to_dict(self) -> dict[str, Any]:
        """The ``vimcert bounds --json`` document."""
        return {
            "robot": self.robot,
            "dof": self.dof,
            "workspace": {"q_min": self.q_min.tolist(), "q_max": self.q_max.tolist()},
            "tol": self.tol,
            "certified": self.all_certified,
            "c_H": self.c_H.to_dict(),
            "zeta": self.zeta.to_dict(),
            "H_eig": {"min": self.H_eig_min.to_dict(), "max": self.H_eig_max.to_dict()},
            "boxes": self.boxes,
            "stopped": self.stopped,
            "guard_hit": self.guard_hit,
            "time_s": self.time_s,
        }
