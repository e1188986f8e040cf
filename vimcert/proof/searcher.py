"""The counterexample search as the kernel's decision procedure asks for it.

The kernel never trusts what this returns: every candidate is re-checked exactly against
every declaration, assumption and dynamics equation before it becomes a refutation.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.proof.conflicts import Conflict, find_conflicts
from vimcert.proof.results import Counterexample, Witness
from vimcert.proof.scope import Scope
from vimcert.proof.search import Sampler, find_counterexample

__all__ = ["Searcher"]


class Searcher:
    """The search the kernel's decision asks for candidates (it re-checks each one).

    Parameters
    ----------
    scope
        The theorem's scope.
    """

    def __init__(self, scope: Scope) -> None:
        self.scope = scope
        self._conflicts: list[Conflict] | None = None

    def counterexample(
        self,
        lhs: MatrixExpr,
        rhs: MatrixExpr,
        violates: Callable[[Fraction], bool],
        seed: str,
        descent: int,
        dims: tuple[int, ...],
    ) -> tuple[tuple[dict[sp.Basic, Any], int, Counterexample] | None, str]:
        """A candidate ``(instance, n, printed form)`` violating the claim, and what was tried."""
        # a false identity fails at almost every random instance: fewer draws suffice
        found = find_counterexample(
            self.scope,
            lhs,
            rhs,
            violates,
            seed,
            samples=40 if descent else 12,
            descent=descent,
            dims=dims,
        )
        if found.counterexample is None or found.instance is None:
            return None, found.tried
        return (found.instance, found.dim, found.counterexample), found.tried

    def conflicts(
        self,
    ) -> list[tuple[sp.MatrixSymbol, frozenset[Any], dict[Any, Any], int, Witness]]:
        """Dynamics/declaration conflicts with their witnesses (searched once)."""
        if self._conflicts is None:
            der, th = self.scope.derivation, self.scope.theorem
            self._conflicts = find_conflicts(self.scope, f"{der.name}/{th.id}")
        return [(c.var, c.subjects, c.instance, c.dim, c.witness) for c in self._conflicts]

    def instances(self, seed: str, dims: Sequence[int]) -> list[tuple[int, dict[Any, Any]]]:
        """Random exact instances (assumptions not imposed; dynamics solved)."""
        sampler = Sampler(self.scope, seed)
        out = []
        for dim in dims:
            inst = sampler.instance(dim, tries=3, check=False)
            if inst is not None:
                out.append((dim, inst))
        return out
