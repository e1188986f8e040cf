"""Exact evaluation of matrix expressions on explicit entries, and exact matrix predicates.

The same evaluator runs on polynomial entries (the identity check) and on ``Fraction``
entries (counterexamples, witnesses); the predicates check a value against what a
derivation declares (symmetric, PD by leading minors, PSD by symmetric elimination,
nonzero, scalar ranges) and :func:`satisfies` checks a whole instance.
"""

from __future__ import annotations

import functools
import operator
import random
from collections.abc import Callable
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.errors import DerivationError
from vimcert.proof.kernel.symbols import n

if TYPE_CHECKING:
    from vimcert.proof.kernel.declared import MatrixInfo, ScalarRange, TheoremView

__all__ = [
    "Mat",
    "agree_at_points",
    "declaration_holds",
    "dim_of",
    "evaluate",
    "fraction_inverse",
    "fraction_value",
    "in_range",
    "is_pd",
    "is_psd",
    "is_symmetric",
    "satisfies",
    "scalar_value",
    "split_term",
]

Mat = list[list[Any]]


def split_term(term: MatrixExpr) -> tuple[sp.Expr, list[MatrixExpr]]:
    """Split a product into its scalar coefficient and its matrix factors."""
    if isinstance(term, sp.MatMul):
        scalars = [a for a in term.args if not getattr(a, "is_Matrix", False)]
        mats = [a for a in term.args if getattr(a, "is_Matrix", False)]
        return sp.Mul(*scalars), mats
    return sp.Integer(1), [term]


def dim_of(size: sp.Expr, dim: int) -> int:
    """A symbolic size (``n``, ``2*n``) at ``n = dim``."""
    return int(sp.sympify(size).subs(n, dim))


def scalar_value(
    expr: sp.Expr, values: dict[sp.Symbol, Any], const: Callable[[sp.Rational], Any]
) -> Any:
    """Evaluate a scalar SymPy expression with ``values`` in any field-like type."""
    if expr.is_Rational:  # a Float (or oo, nan) is not exact: unsupported below
        return const(expr)
    if isinstance(expr, sp.Symbol):
        return values[expr]
    if isinstance(expr, sp.Add):
        return functools.reduce(operator.add, [scalar_value(a, values, const) for a in expr.args])
    if isinstance(expr, sp.Mul):
        return functools.reduce(operator.mul, [scalar_value(a, values, const) for a in expr.args])
    if isinstance(expr, sp.Pow) and expr.exp.is_Integer:
        base = scalar_value(expr.base, values, const)
        k = int(expr.exp)
        return base**k if k >= 0 else const(sp.Integer(1)) / base ** (-k)
    raise DerivationError("expression", f"unsupported scalar {expr}")


def evaluate(
    expr: MatrixExpr,
    env: dict[sp.MatrixSymbol, Mat],
    scalar: Callable[[sp.Expr], Any],
    dim: int,
    zero: Any,
    one: Any,
    inverse: Callable[[Mat], Mat] | None = None,
) -> Mat:
    """Evaluate a matrix expression on explicit entries (lists of rows) at ``n = dim``."""

    def mul(a: Mat, b: Mat) -> Mat:
        if len(a[0]) != len(b):  # an unchecked MatMul(..., evaluate=False)
            raise DerivationError("expression", f"shapes do not conform in {expr}")
        cols = list(zip(*b))
        return [
            [
                functools.reduce(operator.add, [x * y for x, y in zip(row, col)], zero)
                for col in cols
            ]
            for row in a
        ]

    def add(a: Mat, b: Mat) -> Mat:
        if len(a) != len(b) or len(a[0]) != len(b[0]):
            raise DerivationError("expression", f"shapes differ in a sum in {expr}")
        return [[x + y for x, y in zip(ra, rb)] for ra, rb in zip(a, b)]

    def go(e: sp.Basic) -> Mat:
        if isinstance(e, sp.MatrixSymbol):
            return env[e]
        if isinstance(e, sp.Identity):
            k = dim_of(e.shape[0], dim)
            return [[one if i == j else zero for j in range(k)] for i in range(k)]
        if isinstance(e, sp.ZeroMatrix):
            return [[zero] * dim_of(e.shape[1], dim) for _ in range(dim_of(e.shape[0], dim))]
        if isinstance(e, sp.MatAdd):
            return functools.reduce(add, [go(a) for a in e.args])
        if isinstance(e, sp.MatMul):
            coeff, mats = split_term(e)
            out = functools.reduce(mul, [go(m) for m in mats])
            if coeff != 1:
                c = scalar(coeff)
                out = [[c * x for x in row] for row in out]
            return out
        if isinstance(e, sp.Transpose):
            return [list(r) for r in zip(*go(e.arg))]
        if isinstance(e, sp.Inverse) or (isinstance(e, sp.MatPow) and e.exp == -1):
            if inverse is None:
                raise DerivationError("expression", f"inverse {e} cannot be evaluated symbolically")
            return inverse(go(e.args[0]))
        if isinstance(e, sp.MatPow) and e.exp.is_Integer and e.exp > 0:
            base = go(e.base)
            return functools.reduce(mul, [base] * int(e.exp))
        if isinstance(e, sp.MatPow) and e.exp.is_Integer and e.exp < 0:
            if inverse is None:
                raise DerivationError("expression", f"inverse {e} cannot be evaluated symbolically")
            base = inverse(go(e.base))
            return functools.reduce(mul, [base] * int(-e.exp))
        if isinstance(e, sp.BlockMatrix):
            rows: Mat = []
            for brow in e.blocks.tolist():
                parts = [go(b) for b in brow]
                for i in range(len(parts[0])):
                    rows.append([x for p in parts for x in p[i]])
            return rows
        raise DerivationError(
            "expression", f"unsupported matrix expression {type(e).__name__}: {e}"
        )

    return go(expr)


def fraction_inverse(a: Mat) -> Mat:
    """Exact inverse of a square matrix of Fractions (Gauss-Jordan); raises on singular."""
    k = len(a)
    m = [
        [Fraction(x) for x in row] + [Fraction(int(i == j)) for j in range(k)]
        for i, row in enumerate(a)
    ]
    for c in range(k):
        p = next((r for r in range(c, k) if m[r][c] != 0), None)
        if p is None:
            raise ZeroDivisionError("singular matrix")
        m[c], m[p] = m[p], m[c]
        piv = m[c][c]
        m[c] = [x / piv for x in m[c]]
        for r in range(k):
            if r != c and m[r][c] != 0:
                f = m[r][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [row[k:] for row in m]


def _det(m: Mat) -> Fraction:
    a = [list(map(Fraction, r)) for r in m]
    k, det = len(a), Fraction(1)
    for c in range(k):
        p = next((r for r in range(c, k) if a[r][c] != 0), None)
        if p is None:
            return Fraction(0)
        if p != c:
            a[c], a[p] = a[p], a[c]
            det = -det
        det *= a[c][c]
        for r in range(c + 1, k):
            f = a[r][c] / a[c][c]
            a[r] = [x - f * y for x, y in zip(a[r], a[c])]
    return det


def is_symmetric(m: Mat) -> bool:
    """Exact: ``m = m^T``."""
    return all(m[i][j] == m[j][i] for i in range(len(m)) for j in range(i))


def is_pd(m: Mat) -> bool:
    """Exact: symmetric with positive leading principal minors."""
    if not is_symmetric(m):
        return False
    return all(_det([row[:k] for row in m[:k]]) > 0 for k in range(1, len(m) + 1))


def is_psd(m: Mat) -> bool:
    """Exact: symmetric, and symmetric Gaussian elimination meets no negative pivot.

    With a positive pivot ``s_ii``, ``S >= 0`` iff its Schur complement is; when every
    diagonal entry is zero, ``S >= 0`` iff ``S = 0``.
    """
    if not is_symmetric(m):
        return False
    s = [list(map(Fraction, r)) for r in m]
    while s:
        diag = [s[i][i] for i in range(len(s))]
        if any(x < 0 for x in diag):
            return False
        i = next((k for k, x in enumerate(diag) if x > 0), None)
        if i is None:
            return all(x == 0 for row in s for x in row)
        p = s[i][i]
        rest = [k for k in range(len(s)) if k != i]
        s = [[s[a][b] - s[a][i] * s[i][b] / p for b in rest] for a in rest]
    return True


def in_range(x: Fraction, rng: ScalarRange) -> bool:
    """Whether ``x`` satisfies the bounds ``rng``."""
    if rng.lo is not None and (x < rng.lo or (x == rng.lo and not rng.lo_closed)):
        return False
    return not (rng.hi is not None and (x > rng.hi or (x == rng.hi and not rng.hi_closed)))


def declaration_holds(info: MatrixInfo, m: Mat) -> bool:
    """Whether a value satisfies what is declared about its object (exact)."""
    if info.kind == "vector":
        return not info.nonzero or any(r[0] != 0 for r in m)
    if info.definite == "pd":
        return is_pd(m)
    if info.definite == "psd":
        return is_psd(m)
    return not info.symmetric or is_symmetric(m)


def fraction_value(expr: MatrixExpr, values: dict[sp.Basic, Any], dim: int) -> Mat:
    """Exact value of a matrix expression at rational ``values`` (``ZeroDivisionError`` when
    an inverse is singular)."""

    def scalar(c: sp.Expr) -> Fraction:
        return Fraction(scalar_value(c, values, lambda r: Fraction(int(r.p), int(r.q))))

    return evaluate(expr, values, scalar, dim, Fraction(0), Fraction(1), fraction_inverse)


def agree_at_points(
    a: MatrixExpr, b: MatrixExpr, symmetric: set[sp.MatrixSymbol], points: int = 1
) -> bool:
    """Exact re-check of a rewrite ``a -> b``: equal at pseudo-random rational points of
    n = 1, 2, 3 (symmetric matrices symmetric; points where an inverse is singular are
    skipped, and at least one point per dimension must be usable)."""
    rng = random.Random(20202)  # fixed: deterministic, and printing a, b is slow
    syms = sorted(a.free_symbols | b.free_symbols, key=str)
    for dim in (1, 2, 3):
        used = 0
        for _ in range(points + 4):
            env: dict[sp.Basic, Any] = {}
            for s in syms:
                if isinstance(s, sp.MatrixSymbol):
                    r, c = dim_of(s.shape[0], dim), dim_of(s.shape[1], dim)
                    m = [[Fraction(rng.randint(-9, 9), 4) for _ in range(c)] for _ in range(r)]
                    if s in symmetric:
                        m = [[m[min(i, j)][max(i, j)] for j in range(c)] for i in range(r)]
                    env[s] = m
                elif s != n:
                    env[s] = Fraction(rng.randint(1, 9), 3)
            try:
                if fraction_value(a, env, dim) != fraction_value(b, env, dim):
                    return False
            except ZeroDivisionError:
                continue
            used += 1
            if used >= points:
                break
        if used == 0:
            return False
    return True


def satisfies(
    theorem: TheoremView,
    values: dict[sp.Basic, Any],
    dim: int,
    skip: sp.MatrixSymbol | None = None,
) -> bool:
    """Exact: every scalar range, object declaration, norm, assumption and dynamics equation
    of ``theorem`` holds at ``values`` (except the declaration of ``skip``).

    Every symbol any of them mentions must have a value (else False).
    """
    der = theorem.derivation
    try:
        for sc in der.scalars:
            if sc in values and (
                type(values[sc]) is not Fraction or not in_range(values[sc], theorem.range(sc))
            ):
                return False
        for sym, info in der.objects.items():
            if sym not in values:
                continue
            m, shape = values[sym], (dim_of(sym.shape[0], dim), dim_of(sym.shape[1], dim))
            if len(m) != shape[0] or any(len(row) != shape[1] for row in m):
                return False  # a value of the wrong size is no instance
            if not all(type(v) is Fraction for row in m for v in row):
                return False  # exact rationals only (a float would compare inexactly)
            if sym != skip and not declaration_holds(info, m):
                return False
        for nu, v in der.norms.items():
            if nu in values and (
                v not in values
                or values[nu] != sum((x[0] * x[0] for x in values[v]), Fraction(0))
                or values[nu] == 0
            ):
                return False
        for a in theorem.assumptions:
            m = fraction_value(a.expr, values, dim)
            if not (is_pd(m) if a.strict else is_psd(m)):
                return False
        for lhs, rhs in theorem.dynamics_eqs:
            if fraction_value(lhs, values, dim) != fraction_value(rhs, values, dim):
                return False
    except (KeyError, ZeroDivisionError):
        return False
    return True
