"""The exact identity check: a scalar form expanded with symbolic entries at one dimension.

With ``N`` from :func:`~vimcert.proof.kernel.dimension.index_bound`, the form vanishes for
every ``n`` iff its expansion at ``n = N`` is the zero polynomial in
``QQ(scalars)[entries]`` (symmetric matrices get symmetric entries). A norm symbol
``|v|^2`` enters the coefficient field as a parameter and is then put back as ``v^T v``
(the expansion is cleared of it by :func:`sympy.cancel`, valid as ``v != 0``).

Examples
--------
>>> import sympy as sp
>>> x, A = sp.MatrixSymbol("x", 2, 1), sp.MatrixSymbol("A", 2, 2)
>>> zero_at([(sp.Integer(1), x.T * A * x), (sp.Integer(-1), x.T * A.T * x)], 2, set(), {})
True
>>> zero_at([(sp.Integer(1), x.T * A * x), (sp.Integer(-1), x.T * x)], 2, set(), {})
False
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr
from sympy.polys.domains import QQ
from sympy.polys.rings import ring

from vimcert.errors import DerivationError
from vimcert.proof.kernel.evaluate import Mat, dim_of, evaluate
from vimcert.proof.kernel.symbols import n

__all__ = ["zero_at"]


def zero_at(
    parts: Sequence[tuple[sp.Expr, MatrixExpr]],
    dim: int,
    symmetric: set[sp.MatrixSymbol],
    norms: Mapping[sp.Symbol, sp.MatrixSymbol],
    where: str = "expression",
) -> bool:
    """Whether ``sum(c * e)`` is the zero polynomial at ``n = dim`` (norms put back).

    Long on purpose: the explicit-entry expansion in one pass (substitute, expand, collect),
    which the soundness argument of the module reads as one procedure.

    Parameters
    ----------
    parts
        Weighted summands of a scalar form without inverses.
    dim
        The dimension (from the dimension count).
    symmetric
        Matrix symbols declared symmetric.
    norms
        Norm symbols ``|v|^2`` and their vectors ``v``.
    where
        Names the derivation in errors.
    """
    free: set[sp.Basic] = set().union(
        *(e.free_symbols | sp.sympify(c).free_symbols for c, e in parts)
    )
    mats = sorted((s for s in free if isinstance(s, sp.MatrixSymbol)), key=str)
    scalars = sorted(
        (
            s
            for s in free
            if isinstance(s, sp.Symbol) and not isinstance(s, sp.MatrixSymbol) and s != n
        ),
        key=str,
    )
    names: list[str] = []
    layout: dict[sp.MatrixSymbol, list[list[Any]]] = {}
    for m in mats:
        r, c = dim_of(m.shape[0], dim), dim_of(m.shape[1], dim)
        sym = m in symmetric
        grid: list[list[Any]] = []
        for i in range(r):
            row = []
            for j in range(c):
                a, b = (min(i, j), max(i, j)) if sym else (i, j)
                name = f"{m.name}[{a},{b}]"
                if name not in names:
                    names.append(name)
                row.append(name)
            grid.append(row)
        layout[m] = grid
    domain = QQ.frac_field(*scalars) if scalars else QQ
    # Symbols, not strings: ring() would parse "K[0,1]" as two names.
    R, *gens = ring([sp.Symbol(x) for x in names] or [sp.Symbol("_")], domain)
    by_name = dict(zip(names, gens))
    env: dict[sp.MatrixSymbol, Mat] = {
        m: [[by_name[x] for x in row] for row in g] for m, g in layout.items()
    }

    def scalar(c: sp.Expr) -> Any:
        if c.has(sp.Float):  # from_sympy rounds a float to a nearby simple rational
            raise DerivationError(where, f"inexact number in the scalar factor {c}")
        try:
            return R.ground_new(domain.from_sympy(c))
        except Exception as exc:  # SymPy raises CoercionFailed and friends
            raise DerivationError(where, f"unsupported scalar factor {c}: {exc}") from exc

    poly = R.zero
    for c, e in parts:
        value = evaluate(e, env, scalar, dim, R.zero, R.one)
        if len(value) != 1 or len(value[0]) != 1:
            raise DerivationError(where, f"expression {e} is not a scalar form")
        poly += scalar(sp.sympify(c)) * value[0][0]
    used = set(scalars) & set(norms)
    if not used:
        return bool(poly == R.zero)
    # |v|^2 entered the coefficient field as an independent symbol: put v^T v back.
    as_expr = sp.Add(
        *[
            domain.to_sympy(c) * sp.Mul(*[g**k for g, k in zip(R.symbols, m)])
            for m, c in poly.terms()
        ]
    )
    sym_of = {str(s): s for s in as_expr.free_symbols}
    subs = {}
    for nu in used:
        v = norms[nu]
        if v not in layout:
            raise DerivationError(where, f"{nu} appears without {v}")
        subs[nu] = sp.Add(*[sym_of.get(row[0], sp.Symbol(row[0])) ** 2 for row in layout[v]])
    return bool(sp.cancel(sp.together(as_expr.xreplace(subs))) == 0)
