"""A theorem's scope: its declarations, solved dynamics and the reductions before a check.

The reductions (substituting the solved dynamics, removing inverses by a change of
variables) are rewrites, not decisions; the exact check of what they produce is the
kernel's (:mod:`vimcert.proof.kernel`). The solved dynamics are re-verified exactly when
the scope is built, by substituting them back into every equation.

Exact identity checking of scalar matrix forms, valid for every dimension ``n``:

Why a finite dimension suffices. After the dynamics are substituted and inverses removed,
a scalar form is a sum of terms ``c * w_1 * ... * w_m``, each word ``w = u^T M_1 ... M_k v``
a sum over ``k + 1`` indices of products of entries. Every monomial in the entries of a
term therefore involves at most ``N`` distinct index values, ``N`` the number of summation
indices of that term (:func:`~vimcert.proof.algebra.index_slots`; a norm ``|v|^2`` counts
one). Renaming the index values of a monomial injectively into ``{1..N}`` maps the index
assignments that produce it bijectively onto those producing the renamed monomial at
dimension ``N`` (symmetric entries and identity matrices are invariant under renaming), so
a nonzero coefficient at any ``n`` is a nonzero coefficient at ``n = N``. Hence the form
vanishes for every ``n`` iff its expansion with symbolic entries at ``n = N`` is the zero
polynomial, which is computed exactly in ``QQ(scalars)[entries]``.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.errors import DerivationError
from vimcert.proof.algebra import Solved, eliminate_inverses, has_inverse, solve_dynamics
from vimcert.proof.declarations import Theorem
from vimcert.proof.kernel.dimension import TooLarge, Unbounded, index_bound
from vimcert.proof.kernel.evaluate import dim_of, evaluate, fraction_inverse, scalar_value
from vimcert.proof.kernel.exact import zero_at
from vimcert.proof.kernel.symbols import FRESH, n

__all__ = ["IdentityOutcome", "Part", "Scope"]

#: A weighted summand ``c * e`` of a scalar form.
Part = tuple[sp.Expr, MatrixExpr]


@dataclass(frozen=True)
class IdentityOutcome:
    """Whether a form vanishes identically (None: undecided), and how that was found."""

    zero: bool | None
    dim: int
    notes: tuple[str, ...]
    record: dict[str, Any] = field(default_factory=dict, compare=False)

    def evidence(self) -> str:
        """One-line account of the check."""
        how = (
            f"symbolic entries at n = {self.dim} (enough for all n: each term has <= "
            f"{self.dim} summation indices)"
            if self.dim
            else "no exact check"
        )
        extra = "; ".join(self.notes)
        return how + (f"; {extra}" if extra else "")


class Scope:
    """Everything the kernel knows inside one theorem: declarations, dynamics, assumptions.

    Parameters
    ----------
    theorem
        The theorem whose steps are checked.
    """

    def __init__(self, theorem: Theorem) -> None:
        self.theorem = theorem
        self.derivation = theorem.derivation
        self.solved: list[Solved] = solve_dynamics(theorem) if theorem.dynamics_eqs else []
        objs = self.derivation.objects
        self.symmetric = {s for s, i in objs.items() if i.symmetric}
        self.norms = set(self.derivation.norms)
        # An identity is checked for all values of its variables, so any one vector can be
        # re-parametrised bijectively; only vectors tied to a norm symbol must stay put.
        self.fixed: set[sp.Basic] = set(self.derivation.norms.values())
        self._reduced: dict[
            tuple[Part, ...], tuple[tuple[Part, ...], tuple[str, ...], dict[str, Any]]
        ] = {}
        self._check_solved()
        self._check_contradictions()

    def _check_contradictions(self) -> None:
        """Reject ``X > 0`` together with ``-X >= 0`` (declared or assumed), exactly."""
        facts: list[tuple[MatrixExpr, bool, str]] = [
            (a.expr, a.strict, a.label or a.text()) for a in self.theorem.assumptions
        ]
        facts += [
            (s, i.definite == "pd", f"{s} {'>' if i.definite == 'pd' else '>='} 0 declared")
            for s, i in self.derivation.objects.items()
            if i.definite
        ]
        for (a, sa, ta), (b, sb, tb) in itertools.combinations(facts, 2):
            if not (sa or sb) or a.shape != b.shape or self._nonzero_somewhere(a + b):
                continue
            if self.matrix_zero(a + b):
                raise DerivationError(
                    self.derivation.name,
                    f"theorem {self.theorem.id}: contradictory assumptions {ta} and {tb} "
                    "(their sum is zero, so one is > 0 and the other <= 0)",
                )

    def _check_solved(self) -> None:
        """Re-verify each solved dynamics equation exactly by substituting it back."""
        for s in self.solved:
            for lhs, rhs in self.theorem.dynamics_eqs:
                if s.var not in (lhs - rhs).free_symbols:
                    continue
                mapping = {o.var: o.value for o in self.solved}
                residual = (lhs - rhs).xreplace(mapping).doit()
                if residual.free_symbols & set(mapping) or not self.matrix_zero(residual):
                    raise DerivationError(
                        self.derivation.name,
                        f"theorem {self.theorem.id}: the dynamics {lhs} = {rhs} solved as "
                        f"{s.var} = {s.value} do not check when substituted back",
                    )

    def _nonzero_somewhere(self, R: MatrixExpr) -> bool:
        """A cheap exact pre-test: ``R`` is nonzero at one pseudo-random rational point."""
        rng = random.Random(20201)  # fixed: deterministic, and printing R is slow
        env: dict[Any, Any] = {}
        for s in R.free_symbols:
            if isinstance(s, sp.MatrixSymbol):
                r, c = dim_of(s.shape[0], 2), dim_of(s.shape[1], 2)
                env[s] = [[Fraction(rng.randint(-9, 9), 7) for _ in range(c)] for _ in range(r)]
            elif s != n:
                env[s] = Fraction(rng.randint(1, 9), 5)
        try:
            value = evaluate(
                R,
                env,
                lambda c: scalar_value(c, env, lambda q: Fraction(int(q.p), int(q.q))),
                2,
                Fraction(0),
                Fraction(1),
                fraction_inverse,
            )
        except (ZeroDivisionError, KeyError, DerivationError):
            return False
        return any(x != 0 for row in value for x in row)

    def matrix_zero(self, R: MatrixExpr) -> bool:
        """Exact: ``R`` is the zero matrix (probed as ``u^T R v``, fresh ``u``, ``v``)."""
        u = sp.MatrixSymbol(f"{FRESH}u", R.shape[0], 1)
        v = sp.MatrixSymbol(f"{FRESH}v", R.shape[1], 1)
        return self.vanishes([(sp.Integer(1), sp.MatMul(u.T, R, v))]).zero is True

    # -- reduction ---------------------------------------------------------------------
    def reduce(self, parts: Sequence[Part]) -> tuple[list[Part], list[str]]:
        """Substitute the solved dynamics (when a variable they define appears), then
        remove inverses by a change of variables.

        The form is ``sum(c * e for c, e in parts)``; keeping the parts apart avoids SymPy's
        slow canonicalisation of large sums (nothing is decided from it anyway).
        """
        out, notes, _ = self.reduce_recorded(parts)
        return out, notes

    def reduce_recorded(
        self, parts: Sequence[Part]
    ) -> tuple[list[Part], list[str], dict[str, Any]]:
        """:meth:`reduce`, with the rewrites as data (substitutions, changes of variables)."""
        key = tuple(parts)
        if key not in self._reduced:
            notes: list[str] = []
            present: set[sp.Basic] = set().union(*(e.free_symbols for _, e in parts))
            out = list(parts)
            subs: list[dict[str, str]] = []
            for s in self.solved:
                if present & s.subjects:
                    out = [(c, e.xreplace({s.var: s.value})) for c, e in out]
                    notes.append(f"dynamics used as {s.text}")
                    subs.append({"var": s.var.name, "value": s.value})
            changes: list[tuple[str, MatrixExpr, str]] = []
            removed = any(has_inverse(e) for _, e in out)
            if removed:
                combined = sp.MatAdd(*[sp.MatMul(c, e) for c, e in out])
                expr, inv_notes = eliminate_inverses(
                    combined, self.theorem, self.is_pd, self.fixed, changes
                )
                out = [(sp.Integer(1), expr)]
                notes.extend(inv_notes)
            rec = {
                "inverses_removed": removed,
                "substitutions": subs,
                "changes_of_variables": [{"v": v, "X": X, "w": w} for v, X, w in changes],
            }
            self._reduced[key] = (tuple(out), tuple(notes), rec)
        out_c, notes_c, rec_c = self._reduced[key]
        return list(out_c), list(notes_c), rec_c

    def is_pd(self, X: MatrixExpr) -> bool:
        """Whether ``X`` is positive definite by declaration, by an assumption, or as a sum
        or positive multiple of such (:func:`~vimcert.proof.kernel.certificate.psd_of`)."""
        if isinstance(X, sp.MatrixSymbol):
            info = self.derivation.objects.get(X)
            if info is not None and info.definite == "pd":
                return True
        if isinstance(X, sp.Identity):
            return True
        if any(a.strict and self.matrix_equal(X, a.expr) for a in self.theorem.assumptions):
            return True
        if isinstance(X, sp.MatAdd | sp.MatMul):
            # a sum of PSD terms with one PD (K + D), or a positive multiple of a PD matrix:
            # the kernel's own PSD rules, so (K + D)^-1 can be removed like A^-1
            from vimcert.proof.kernel.certificate import psd_of

            ok, strict, _ = psd_of(X, self)
            return ok and strict
        return False

    def matrix_equal(self, A: MatrixExpr, B: MatrixExpr) -> bool:
        """Exact equality of two matrix expressions, as the bilinear form ``u^T (A - B) v``."""
        if A.shape != B.shape:
            return False
        if A == B:
            return True
        u = sp.MatrixSymbol(f"{FRESH}u", A.shape[0], 1)
        v = sp.MatrixSymbol(f"{FRESH}v", A.shape[1], 1)
        out = self.vanishes(
            [(sp.Integer(1), sp.MatMul(u.T, A, v)), (sp.Integer(-1), sp.MatMul(u.T, B, v))]
        )
        return out.zero is True

    # -- the decision ------------------------------------------------------------------
    def is_zero(self, expr: MatrixExpr) -> IdentityOutcome:
        """Decide whether the scalar form ``expr`` vanishes for every ``n`` and every value."""
        return self.vanishes([(sp.Integer(1), expr)])

    def difference(self, lhs: MatrixExpr, rhs: MatrixExpr) -> IdentityOutcome:
        """Decide whether ``lhs - rhs`` vanishes identically."""
        return self.vanishes([(sp.Integer(1), lhs), (sp.Integer(-1), rhs)])

    def bound(self, parts: Sequence[Part]) -> int | None:
        """The dimension an exact check of ``sum(c * e)`` would need (None: unknown)."""
        reduced, _ = self.reduce(parts)
        if any(has_inverse(e) for _, e in reduced):
            return None
        try:
            return index_bound(reduced, self.norms)
        except Unbounded:
            return None
        except TooLarge as exc:  # the search may still refute it; vanishes() refuses it
            return exc.bound

    def vanishes(self, parts: Sequence[Part]) -> IdentityOutcome:
        """Decide whether ``sum(c * e)`` vanishes for every ``n`` and every value."""
        reduced, notes, rec = self.reduce_recorded(parts)
        record: dict[str, Any] = {
            # SymPy objects, printed only when the record is serialised (printing is slow)
            "form": [[c, e] for c, e in parts],
            **rec,
        }
        if rec["inverses_removed"]:
            # the inverse-free form the count and the check ran on (after X X^-1 = I)
            record["reduced"] = [[c, e] for c, e in reduced]
        if any(has_inverse(e) for _, e in reduced):
            return IdentityOutcome(
                None,
                0,
                (*notes, "an inverse remains, so no exact identity check was possible"),
                record,
            )
        try:
            dim = index_bound(reduced, self.norms)
        except Unbounded as exc:
            return IdentityOutcome(
                None, 0, (*notes, f"no sound dimension bound ({exc}), so not checked"), record
            )
        except TooLarge as exc:  # refused, not undecided: a derivation must not hang
            raise DerivationError(self.derivation.name, f"step too large: {exc}") from exc
        free = set().union(*(e.free_symbols | sp.sympify(c).free_symbols for c, e in reduced))
        used_norms = {}
        for nu in sorted(free & self.norms, key=str):
            v = self.derivation.norms[nu]
            used_norms[str(nu)] = v.name
            notes.append(
                f"{nu} put back as {v}^T {v} after clearing it from denominators (valid for {v} != 0)"
            )
        record.update(
            dimension=dim,
            why=f"every monomial has at most {dim} summation indices of size n (a power X^k "
            "counts X k times, each |v|^2 one, after clearing norm denominators)",
            norms=used_norms,
        )
        zero = zero_at(reduced, dim, self.symmetric, self.derivation.norms, self.derivation.name)
        record["zero"] = zero
        return IdentityOutcome(zero, dim, tuple(notes), record)
