"""Paper Eq. (12): ``Kdot <= (1-alpha)/alpha K`` for a user-given stiffness rate bound.

Parametrisation: the controller promises the *relative* rate bound ``Kdot <= 2 mu K``
(Loewner order) with ``mu >= 0`` (``--kdot-max mu``; the same ``mu`` as the ``iss``
certificate). Then (12) holds for every admissible ``Kdot`` iff ``2 mu K <= (1-alpha)/alpha K``,
and because ``K > 0`` this is iff ``2 mu <= (1-alpha)/alpha``, i.e. ``alpha <= 1/(1 + 2 mu)``.
(Sufficiency: ``Kdot <= 2 mu K <= (1-alpha)/alpha K``. Necessity: ``Kdot = 2 mu K`` is
admissible.) The condition involves neither the state nor D, so it is decided exactly in
rational arithmetic and caps alpha in the design.
"""

from __future__ import annotations

from fractions import Fraction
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

__all__ = ["PaperEq12", "alpha_cap"]


def alpha_cap(mu: float) -> float:
    """The largest alpha that (12) allows for the rate bound ``mu``: ``1/(1 + 2 mu)``."""
    return 1.0 / (1.0 + 2.0 * mu)


class PaperEq12(ConditionDefaults):
    """Paper Eq. (12) under ``Kdot <= 2 mu K``.

    Examples
    --------
    >>> import numpy as np
    >>> from vimcert.conditions.base import Gains
    >>> c = PaperEq12().certify(Gains(K0=np.eye(2), D=np.eye(2), alpha=0.75, mu=1 / 6), None, None)
    >>> c.holds, c.certified
    (True, True)
    """

    name = "paper-eq12"
    summary = "Kdot <= (1-alpha)/alpha K under Kdot <= 2 mu K"
    needs_samples = False
    parameter = "alpha"
    needs_gains: tuple[str, ...] = ("alpha",)
    bisects_vmax = False  # does not involve the state: it holds at every speed or at none

    def constraints(self, samples: StateBatch, variables: DesignVariables) -> list[cp.Constraint]:
        """None: for fixed ``alpha`` and ``mu`` the condition does not involve K or D."""
        return []

    def margin(self, state: StateBatch, gains: Gains) -> np.ndarray:
        """``(1-alpha)/alpha - 2 mu`` (the same at every state; >= 0: holds)."""
        if gains.alpha is None:
            raise MissingValue(self.name, "gains.alpha")
        value = (1.0 - gains.alpha) / gains.alpha - 2.0 * gains.mu
        return np.full(len(state), value)

    def certify(
        self, gains: Gains, dyn: Any, ws: Any, *, tol: float = 0.0, budget_s: float = 0.0
    ) -> Certificate:
        """Decide ``1 - alpha >= 2 mu alpha`` exactly (the floats as rationals)."""
        if gains.alpha is None:
            raise MissingValue(self.name, "gains.alpha")
        a, mu = Fraction(gains.alpha), Fraction(gains.mu)
        holds = 1 - a >= 2 * mu * a
        value = float((1 - a) / a - 2 * mu)
        return Certificate(
            condition=self.name,
            holds=bool(holds),
            certified=bool(holds),
            margin_lower=value,
            required=0.0,
            method="exact",
            detail={"alpha_cap": alpha_cap(gains.mu), "mu": gains.mu},
        )
