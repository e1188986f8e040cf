"""Simulation cross-checks of certified gains: worst-case falsification inside the assumptions.

``vimcert verify GAINS --simulate`` runs :func:`falsify_gains`: stiffness schedules inside
the certificate's envelope and rate (constant, parametric resonance, extreme switching),
disturbances within its bound, initial states on the boundary of its region, and the
measured ``|x(t)|`` against the certified ISS bound per scenario; plus a parametric-resonance
search that, for the paper's conditions, finds the divergence Theorem 2 rules out.
"""

from __future__ import annotations

from vimcert.crosscheck.claim import IssBound, StiffnessAssumption, iss_bound, stiffness_assumption
from vimcert.crosscheck.divergence import DivergenceSearch
from vimcert.crosscheck.falsify import (
    BOUND_TOLERANCE,
    FalsificationResult,
    FalsifyBudget,
    falsify_gains,
)

__all__ = [
    "BOUND_TOLERANCE",
    "DivergenceSearch",
    "FalsificationResult",
    "FalsifyBudget",
    "IssBound",
    "StiffnessAssumption",
    "falsify_gains",
    "iss_bound",
    "stiffness_assumption",
]
