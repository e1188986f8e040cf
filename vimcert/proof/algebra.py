"""Matrix-expression algebra the kernel needs: time derivatives, dynamics, inverses, evaluation.

Expressions are SymPy matrix expressions of the symbolic dimension ``n``. The kernel never
trusts SymPy's matrix-expression simplifier for a verdict: identities are decided by
:func:`evaluate` on explicit entries (see :mod:`vimcert.proof.kernel.exact`). SymPy's
simplifier is used only to *remove* inverses after a change of variables, and whatever it
returns is then checked by explicit evaluation like everything else.
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.errors import DerivationError
from vimcert.proof.kernel.evaluate import (
    agree_at_points,
    split_term,
)
from vimcert.proof.kernel.signs import sign_over
from vimcert.proof.kernel.symbols import FRESH

if TYPE_CHECKING:
    from vimcert.proof.kernel.declared import TheoremView

__all__ = [
    "Solved",
    "eliminate_inverses",
    "has_inverse",
    "inverse_weight",
    "inverted",
    "solve_dynamics",
    "symmetric_cancel",
    "time_derivative",
]


def _zero(expr: MatrixExpr) -> MatrixExpr:
    return sp.ZeroMatrix(*expr.shape)


def time_derivative(expr: MatrixExpr, theorem: TheoremView) -> MatrixExpr:
    """d/dt of ``expr`` by the product rule; scalars are constants, objects use ``theorem``."""

    def go(e: MatrixExpr) -> MatrixExpr:
        if isinstance(e, sp.MatrixSymbol):
            return theorem.derivative_of(e)
        if isinstance(e, sp.Identity | sp.ZeroMatrix):
            return _zero(e)
        if isinstance(e, sp.MatAdd):
            return sp.MatAdd(*[go(a) for a in e.args])
        if isinstance(e, sp.MatMul):
            coeff, mats = split_term(e)
            if coeff.free_symbols - set(theorem.derivation.scalars):
                raise DerivationError(
                    theorem.derivation.name,
                    f"cannot differentiate the scalar factor {coeff}; only constant scalars are supported",
                )
            parts: list[MatrixExpr] = []
            for i in range(len(mats)):
                parts.append(sp.MatMul(coeff, *mats[:i], go(mats[i]), *mats[i + 1 :]))
            return sp.MatAdd(*parts)
        if isinstance(e, sp.Transpose):
            return sp.Transpose(go(e.arg))
        if isinstance(e, sp.Inverse):
            return sp.MatMul(-1, e, go(e.arg), e)
        if isinstance(e, sp.MatPow) and e.exp.is_Integer and e.exp != 0:
            # X^k (k < 0: (X^-1)^|k|) differentiated as the product of its |k| factors
            base = e.base if e.exp > 0 else sp.Inverse(e.base)
            return go(sp.MatMul(*([base] * abs(int(e.exp))), evaluate=False))
        if isinstance(e, sp.BlockMatrix):
            return sp.BlockMatrix([[go(b) for b in row] for row in e.blocks.tolist()])
        raise DerivationError(
            theorem.derivation.name, f"cannot differentiate {type(e).__name__} {e}"
        )

    return go(expr).doit()


@dataclass(frozen=True)
class Solved:
    """A dynamics equation solved for one variable: ``var = value``."""

    var: sp.MatrixSymbol
    value: MatrixExpr
    subjects: frozenset[sp.MatrixSymbol]
    text: str


def _nonzero(c: sp.Expr, theorem: TheoremView) -> bool:
    """Whether the scalar ``c`` is nonzero for every value of the theorem's scalar ranges."""
    der = theorem.derivation
    ranges = {s: theorem.range(s) for s in der.scalars}
    norms = set(der.norms)
    return "pos" in (sign_over(c, ranges, norms), sign_over(-c, ranges, norms))


def solve_dynamics(theorem: TheoremView) -> list[Solved]:
    """Solve each dynamics equation for a variable appearing linearly in exactly one term,
    with a coefficient that is nonzero over the theorem's scalar ranges.

    Long on purpose: one decision (which variable each dynamics equation solves, or why
    none) that a reviewer of the trusted base reads in one piece.

    A variable with a scalar coefficient (``d`` in ``H x2' = -(D x2 + K x1 - d)``) is
    preferred, since no inverse is needed; otherwise ``M v`` with ``M`` declared positive
    definite gives ``v = M^{-1}(...)``. The equation's *subjects* are the derivative symbols
    on its left side (``x2'`` above), or for an algebraic equation (``u = -K x``) its
    variable: it is used only when one of them appears.

    The order of the equations does not matter: each solved value is rewritten until it
    mentions no other solved variable. A variable determined by two equations, or a cycle,
    is a :class:`DerivationError`.
    """
    der = theorem.derivation
    derivs = {i.derivative for i in der.objects.values() if i.derivative is not None}
    out: list[Solved] = []
    for lhs, rhs in theorem.dynamics_eqs:
        residual = (lhs - rhs).expand().doit()
        terms = list(residual.args) if isinstance(residual, sp.MatAdd) else [residual]
        derivs_here = frozenset(s for s in lhs.free_symbols if s in derivs)
        best: tuple[int, sp.MatrixSymbol, MatrixExpr] | None = None
        for t in terms:
            coeff, mats = split_term(t)
            others = [u for u in terms if u is not t]
            rest = functools.reduce(operator.add, others) if others else _zero(t)
            var = mats[-1]
            if not isinstance(var, sp.MatrixSymbol) or coeff.free_symbols - set(der.scalars):
                continue
            if any(var in u.free_symbols for u in others) or not _nonzero(coeff, theorem):
                continue  # s v = ... with s = 0 admissible leaves v free there: not solved
            if len(mats) == 1:
                # a bare variable (vector or matrix) needs no inverse; a subject is preferred
                cand = (0 if var in derivs_here else 1, var, (-1 / coeff) * rest)
            elif (
                len(mats) == 2
                and var.shape[1] == 1
                and isinstance(mats[0], sp.MatrixSymbol)
                and der.objects[mats[0]].definite == "pd"
            ):
                cand = (
                    2 if var in derivs_here else 3,
                    var,
                    (-1 / coeff) * sp.Inverse(mats[0]) * rest,
                )
            else:
                continue
            if best is None or cand[0] < best[0]:
                best = cand
        if best is None:
            raise DerivationError(
                der.name,
                f"theorem {theorem.id}: cannot solve the dynamics {lhs} = {rhs} for a variable "
                "(linear, in one term, with a coefficient nonzero over the scalar ranges)",
            )
        _, var, value = best
        if any(o.var == var for o in out):
            raise DerivationError(
                der.name,
                f"theorem {theorem.id}: two dynamics equations determine {var}; give one",
            )
        subjects = derivs_here or frozenset({var})
        out.append(Solved(var, value.doit(), subjects, f"{var} = {value}"))
    # substitute solved variables into each other's values (declaration order is free)
    for _ in range(len(out) + 1):
        mapping = {o.var: o.value for o in out}
        new = [
            Solved(o.var, o.value.xreplace(mapping).doit(), o.subjects, o.text)
            if o.value.free_symbols & set(mapping)
            else o
            for o in out
        ]
        if new == out:
            break
        out = new
    for o in out:
        if o.value.free_symbols & {x.var for x in out}:
            raise DerivationError(
                der.name, f"theorem {theorem.id}: the dynamics determine {o.var} circularly"
            )
    return out


def symmetric_cancel(expr: MatrixExpr, symmetric: set[sp.MatrixSymbol]) -> MatrixExpr:
    """Let SymPy cancel ``X X^{-1}`` after replacing ``M^T`` by ``M`` for symmetric ``M``."""
    mapping = {sp.Transpose(m): m for m in symmetric}
    for _ in range(6):
        new = expr.doit().xreplace(mapping)
        if new == expr:
            break
        expr = new
    return expr


def eliminate_inverses(
    expr: MatrixExpr,
    theorem: TheoremView,
    is_pd: Callable[[MatrixExpr], bool],
    fixed: set[sp.Basic],
    changes: list[tuple[str, MatrixExpr, str]] | None = None,
) -> tuple[MatrixExpr, list[str]]:
    """Remove every ``X^{-1}`` by a change of variables ``v = X w`` (bijective as ``X > 0``).

    ``v`` is a free vector of ``expr`` not in ``fixed`` (symbols constrained elsewhere) and
    not in ``X``. SymPy cancels ``X X^{-1}``; each cancelled form is re-checked against the
    substituted one at exact rational points of n = 1, 2, 3 (exact inverses), and refused
    when they differ. Returns the new expression and notes (``changes`` receives each
    ``(v, X, w)``); inverses that cannot be removed stay (the caller reports that).
    """
    der = theorem.derivation
    sym = {s for s, i in der.objects.items() if i.symmetric}
    notes: list[str] = []
    expr = symmetric_cancel(expr, sym)
    for _ in range(6):
        invs = sorted(inverted(expr), key=str)
        if not invs:
            break
        X = invs[0]
        if not is_pd(X):
            notes.append(f"cannot show {X} invertible")
            break
        vecs = sorted(
            (
                s
                for s in expr.free_symbols
                if isinstance(s, sp.MatrixSymbol)
                and s.shape[1] == 1
                and s not in fixed
                and s not in X.free_symbols
            ),
            key=str,
        )
        for v in vecs:
            # "_" starts no declarable name, so the fresh vector cannot capture a user's
            w = sp.MatrixSymbol(f"{FRESH}w_{v.name}", *v.shape)
            substituted = expr.xreplace({v: X * w})
            new = symmetric_cancel(substituted, sym)
            if inverse_weight(new, X) < inverse_weight(expr, X) and agree_at_points(
                substituted, new, sym
            ):
                expr = new
                if changes is not None:
                    changes.append((v.name, X, w.name))
                notes.append(
                    f"{X}^-1 removed by the substitution {v} = ({X}) {w.name} (bijective since {X} > 0)"
                )
                break
        else:
            # K^2 (K^-1 Kdot K^-2) K^2 cancels only once the product is distributed
            expanded = symmetric_cancel(expr.expand(), sym)
            if inverse_weight(expanded, X) < inverse_weight(expr, X) and agree_at_points(
                expr, expanded, sym
            ):
                expr = expanded
                notes.append(f"products expanded so that ({X})^-1 cancels")
                continue
            notes.append(f"no change of variables removes ({X})^-1")
            break
    return expr, notes


def inverted(expr: sp.Basic) -> set[MatrixExpr]:
    """The matrices ``X`` whose inverse appears in ``expr`` (``X^{-1}`` or ``X^{-k}``)."""
    out = {i.arg for i in expr.atoms(sp.Inverse)}
    out |= {p.base for p in expr.atoms(sp.MatPow) if p.exp.is_negative is not False}
    return out


def inverse_weight(expr: sp.Basic, X: MatrixExpr) -> int:
    """How many factors ``X^{-1}`` occur in ``expr`` (``X^{-k}`` counts ``k``)."""
    if isinstance(expr, sp.Inverse) and expr.arg == X:
        return 1
    if isinstance(expr, sp.MatPow) and expr.base == X and expr.exp.is_negative:
        return int(-expr.exp) if expr.exp.is_Integer else 1
    return sum(inverse_weight(a, X) for a in expr.args)


def has_inverse(expr: sp.Basic) -> bool:
    """Whether ``expr`` contains a matrix inverse (``X^{-1}`` or a negative power)."""
    return bool(inverted(expr))
