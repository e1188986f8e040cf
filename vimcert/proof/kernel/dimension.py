"""The dimension count: how large an ``n`` an exact identity check needs to be conclusive.

Why a finite dimension suffices. Expanded, a scalar form is a sum of monomials
``c * nu_1^k_1 ... * w_1 ... w_m``: each word ``w = u^T M_1 ... M_k v`` is a sum over its
summation indices (one per product boundary of symbolic size ``a * n``) of products of
entries, and each norm symbol ``nu = |v|^2 = v^T v`` is one more index. After clearing the
norms from the denominators (multiplying by ``nu^E``, valid as ``v != 0``) every monomial
of entries involves at most ``N`` distinct index values, ``N`` the largest number of
summation indices of any monomial. Renaming the index values of a monomial injectively
into ``{1..N}`` maps the index assignments that produce it bijectively onto those that
produce the renamed monomial at dimension ``N`` (symmetric entries and identity matrices
are invariant under renaming), so a nonzero coefficient at any ``n >= N`` is a nonzero
coefficient at ``n = N``; for ``n < N`` the form is the one at ``N`` with the surplus
entries set to zero. Hence the form vanishes for every ``n`` iff it vanishes at ``n = N``.

Every construct that is not understood (an unknown matrix node, a norm under a root, a
size that is not ``a * n``) makes the bound unknown, and the caller then does not verify.

Examples
--------
>>> import sympy as sp
>>> n = sp.Symbol("n")
>>> x, A = sp.MatrixSymbol("x", n, 1), sp.MatrixSymbol("A", n, n)
>>> index_bound([(sp.Integer(1), x.T * A * A * x)], set())
3
>>> index_bound([(sp.Integer(1), (x.T * A * x) ** 2)], set())
4
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

__all__ = ["WORK", "TooLarge", "Unbounded", "index_bound"]

#: Combinations beyond this many index patterns are not enumerated (the bound is unknown).
_CAP = 4096

#: Most index products an exact check may expand (words after expansion times N^N): about
#: 5 s for x^T A^5 y at n = 6 (6^6); A^6 at n = 7 (7^7) and (A + B)^5 (32 * 6^6) take
#: minutes, so they are refused.
WORK = 100_000

_Pattern = tuple[int, tuple[int, ...]]  # (summation indices, exponent of each norm symbol)


class Unbounded(Exception):
    """The dimension bound cannot be established for this expression."""


class TooLarge(Exception):
    """The exact check at ``bound`` would expand more than :data:`WORK` index products."""

    def __init__(self, message: str, bound: int) -> None:
        super().__init__(message)
        self.bound = bound


def _times(a: frozenset[_Pattern], b: frozenset[_Pattern]) -> frozenset[_Pattern]:
    out = frozenset((x[0] + y[0], tuple(p + q for p, q in zip(x[1], y[1]))) for x in a for y in b)
    if len(out) > _CAP:
        raise Unbounded("too many index patterns")
    return out


def _boundary(size: sp.Expr) -> int:
    size = sp.sympify(size)
    if not size.free_symbols:
        return 0
    try:
        poly = sp.Poly(size)
    except sp.PolynomialError as exc:
        raise Unbounded(f"a product boundary of size {size}") from exc
    coeffs = poly.all_coeffs()
    if len(poly.gens) != 1 or poly.degree() != 1 or coeffs[1] != 0 or not coeffs[0].is_Integer:
        raise Unbounded(f"a product boundary of size {size} is not a multiple of n")
    return 1


def index_bound(parts: Sequence[tuple[sp.Expr, sp.Basic]], norms: set[sp.Symbol]) -> int:
    """An upper bound ``N`` on the summation indices of any monomial of ``sum(c * e)``.

    Long on purpose: one case per node type of the form, each with its index count, read
    together against the argument in the module docstring.

    Parameters
    ----------
    parts
        Weighted summands ``(c, e)`` of a scalar form.
    norms
        Norm symbols ``|v|^2``; each power counts one index (after clearing denominators).

    Raises
    ------
    Unbounded
        When some construct is not understood.
    TooLarge
        When the expansion at ``N`` would exceed :data:`WORK` index products.
    """
    order = sorted(norms, key=str)
    zero = tuple(0 for _ in order)
    one = frozenset({(0, zero)})

    def scal(c: sp.Basic) -> frozenset[_Pattern]:
        c = sp.sympify(c)
        if any(isinstance(s, sp.MatrixSymbol) for s in c.free_symbols) or c.atoms(sp.MatrixExpr):
            raise Unbounded(f"a scalar factor {c} depends on matrix entries")
        if not (c.free_symbols & norms):
            return one
        if c in norms:
            return frozenset({(0, tuple(int(s == c) for s in order))})
        if isinstance(c, sp.Mul):
            out = one
            for a in c.args:
                out = _times(out, scal(a))
            return out
        if isinstance(c, sp.Add):
            return frozenset().union(*(scal(a) for a in c.args))
        if isinstance(c, sp.Pow) and c.exp.is_Integer:
            k = int(c.exp)
            if c.base in norms:
                return frozenset({(0, tuple(k * int(s == c.base) for s in order))})
            if k > 0:
                out = one
                for _ in range(k):
                    out = _times(out, scal(c.base))
                return out
        raise Unbounded(f"the norm appears in {c} in a way that cannot be cleared")

    def go(e: sp.Basic) -> frozenset[_Pattern]:
        if isinstance(e, sp.MatrixSymbol | sp.Identity | sp.ZeroMatrix):
            return one
        if isinstance(e, sp.MatAdd):
            return frozenset().union(*(go(a) for a in e.args))
        if isinstance(e, sp.MatMul):
            out = one
            mats = []
            for a in e.args:
                if getattr(a, "is_Matrix", False):
                    mats.append(a)
                    out = _times(out, go(a))
                else:
                    out = _times(out, scal(a))
            links = sum(_boundary(a.shape[1]) for a in mats[:-1])
            return frozenset((b + links, k) for b, k in out)
        if isinstance(e, sp.Transpose | sp.Inverse):
            return go(e.arg)
        if isinstance(e, sp.MatPow):
            if not (e.exp.is_Integer):
                raise Unbounded(f"the power {e} has a non-integer exponent")
            k = abs(int(e.exp))
            if k == 0:
                return one
            base = go(e.base)
            out = base
            for _ in range(k - 1):
                out = _times(out, base)
            links = (k - 1) * _boundary(e.base.shape[1])
            return frozenset((b + links, x) for b, x in out)
        if isinstance(e, sp.BlockMatrix):
            return frozenset().union(*(go(b) for b in e.blocks))
        raise Unbounded(f"no dimension count for {type(e).__name__} {e}")

    patterns: frozenset[_Pattern] = frozenset()
    for c, e in parts:
        patterns |= _times(scal(c), go(e))
    if not patterns:
        return 1
    clear = [max(0, *(-k[i] for _, k in patterns)) for i in range(len(order))]
    counts = [b + sum(k[i] + clear[i] for i in range(len(order))) for b, k in patterns]
    bound = max(1, *counts)
    work = sum(_words(c) * _words(e) for c, e in parts) * bound**bound
    if work > WORK:
        raise TooLarge(
            f"an exact check at n = {bound} expands about {work} index products (at most {WORK})",
            bound,
        )
    return bound


def _words(e: sp.Basic) -> int:
    """How many products (words, scalar monomials) ``e`` has fully expanded, at most."""
    if isinstance(e, sp.Add | sp.MatAdd):
        return sum(_words(a) for a in e.args)
    if isinstance(e, sp.Mul | sp.MatMul):
        out = 1
        for a in e.args:
            out *= _words(a)
        return out
    if isinstance(e, sp.Pow | sp.MatPow) and e.exp.is_Integer:
        return _words(e.args[0]) ** min(abs(int(e.exp)), 64)
    if isinstance(e, sp.BlockMatrix):
        return sum(_words(b) for b in e.blocks)
    if isinstance(e, sp.Transpose | sp.Inverse):
        return _words(e.arg)
    return 1
