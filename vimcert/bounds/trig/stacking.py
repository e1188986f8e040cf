"""Stacking trigonometric polynomials: one polynomial whose outputs are those of several.

The enclosures of a matrix and its derivatives evaluate one stacked polynomial per box
(:mod:`vimcert.bounds.trig.enclosure`, :mod:`vimcert.bounds.trig.quadratise`), so the
monomial ranges are computed once for all outputs.

Examples
--------
>>> import numpy as np
>>> from vimcert.bounds.trig.poly import TrigPoly
>>> p = TrigPoly(1, np.array([0]), np.array([1]), np.array([[0], [1]]),
...              np.array([[2.0], [1.0]]), np.array([0.0]))  # 2 + cos q
>>> s = stack_polys([p, p.derivative(0)])
>>> s.n_out, s.values(np.array([[0.0]])).tolist()
(2, [[3.0, 0.0]])
"""

from __future__ import annotations

import numpy as np

from vimcert.bounds.trig.poly import TrigPoly

__all__ = ["stack_polys"]


def stack_polys(polys: list[TrigPoly]) -> TrigPoly:
    """One polynomial whose outputs are those of ``polys`` in order (a union of monomials)."""
    first = polys[0]
    rows: dict[tuple[int, ...], int] = {}
    for p in polys:
        for r in map(tuple, p.index.tolist()):
            rows.setdefault(r, len(rows))
    index = np.array(list(rows), dtype=np.int64).reshape(len(rows), first.dims.size)
    coef = np.zeros((len(rows), sum(p.n_out for p in polys)))
    col = 0
    for p in polys:
        where = np.array([rows[tuple(r)] for r in p.index.tolist()], dtype=np.int64)
        np.add.at(coef[:, col : col + p.n_out], where, p.coef)
        col += p.n_out
    eps = np.concatenate([p.eps for p in polys])
    return TrigPoly(first.n, first.dims, first.degree, index, coef, eps)
