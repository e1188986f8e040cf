"""Taylor pieces of trigonometric polynomials about a box centre, enclosed rigorously.

A :class:`~vimcert.bounds.trig_poly.TrigPoly` differentiates exactly in its coefficients
(``d/dt cos jt = -j sin jt``), so every Taylor coefficient at a box centre is again a
trig polynomial on a shared monomial set; these helpers give those derivative blocks, the
range of the Taylor monomials ``d^alpha / alpha!`` over a box, and a rounding-safe sum.
They serve the congruence bound (:mod:`vimcert.bounds.congruence`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds import interval as iv
from vimcert.bounds import trig_kernel
from vimcert.bounds.interval import gamma
from vimcert.bounds.trig_poly import TrigPoly

__all__ = ["derivative_blocks", "dot_axis1", "monomial_range", "sum_axis1"]

Arr = NDArray[np.float64]


def sum_axis1(lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Rigorous enclosure of the exact sum over axis 1 of interval arrays.

    Float summation of ``A`` numbers errs by at most ``gamma_A sum |x|`` in any order.
    """
    n = lo.shape[1]
    if n == 0:
        return np.zeros(lo.shape[:1] + lo.shape[2:]), np.zeros(hi.shape[:1] + hi.shape[2:])
    g = gamma(n + 2, 1.01)
    slo, shi = np.sum(lo, axis=1), np.sum(hi, axis=1)
    elo = iv.rup(g * np.sum(np.abs(lo), axis=1) * 1.01)
    ehi = iv.rup(g * np.sum(np.abs(hi), axis=1) * 1.01)
    return iv.rdown(slo - elo), iv.rup(shi + ehi)


def dot_axis1(a: tuple[Arr, Arr], q: tuple[Arr, Arr], compiled: bool = False) -> tuple[Arr, Arr]:
    """Rigorous enclosure ``(N, ...)`` of ``sum_b [a]_(n, b, ...) [q]_(n, b)``.

    :func:`sum_axis1` of the interval products; ``compiled`` runs it in the compiled kernel
    (:func:`vimcert.bounds.trig_kernel.dot_axis1`: the same products, summed in sequence,
    which the same ``gamma`` bound covers).
    """
    n = a[0].shape[1]
    if compiled and n:
        return trig_kernel.dot_axis1(a, q, gamma(n + 2, 1.01))
    extra = (None,) * (a[0].ndim - 2)
    return sum_axis1(*iv.mul(a[0], a[1], q[0][(..., *extra)], q[1][(..., *extra)]))


def monomial_range(
    alpha: tuple[int, ...], variables: list[int], dl: Arr, dh: Arr
) -> tuple[Arr, Arr]:
    """Enclosure ``(N,)`` of ``prod_v d_v^(a_v) / a!`` for ``d`` in ``[dl, dh]`` (``0`` inside)."""
    lo = np.ones(dl.shape[0])
    hi = np.ones(dl.shape[0])
    fact = 1.0
    for a in sorted(set(alpha)):
        p = alpha.count(a)
        fact *= float(math.factorial(p))
        v = variables[a]
        if p % 2 == 0:  # d^p in [0, max(|dl|, |dh|)^p]
            top = np.maximum(np.abs(dl[:, v]), np.abs(dh[:, v]))
            pl, ph = np.zeros_like(top), top
            for _ in range(p - 1):
                ph = iv.rup(ph * top)
            pl, ph = np.zeros_like(top), iv.rup(ph)
        else:  # monotone
            pl, ph = dl[:, v], dh[:, v]
            for _ in range(p - 1):
                pl, ph = iv.mul(pl, ph, dl[:, v], dh[:, v])
            # an odd power of an interval containing 0 is monotone: the product bounds hold
        lo, hi = iv.mul(lo, hi, pl, ph)
    return iv.div(lo, hi, np.full_like(lo, fact), np.full_like(hi, fact))


def derivative_blocks(
    poly: TrigPoly, blocks: list[tuple[int, ...]]
) -> tuple[NDArray[np.int64], Arr, TrigPoly, Arr]:
    """Derivatives of ``poly`` along each block's axes, as weights on a common monomial set.

    Returns ``(map, w, mono, eps)``: the derivative for block ``b`` is
    ``sum_s w[b, s] coef[s] phi_{map[b, s]}`` (``d/dt cos jt = -j sin jt``,
    ``d/dt sin jt = j cos jt``; ``w`` is a small exact integer, 0 where the monomial is
    constant along an axis), ``mono`` a polynomial whose ``index`` is the monomial set
    (its coefficients are unused) and ``eps`` ``(b, E)`` the residuals by Bernstein's
    inequality (``eps`` times the degrees of the axes).
    """
    rows: list[NDArray[np.int64]] = []
    weights: list[Arr] = []
    eps: list[Arr] = []
    for axes in blocks:
        idx = poly.index.copy()
        w = np.ones(poly.size)
        e = poly.eps.copy()
        for axis in axes:
            b = idx[:, axis]
            j = (b + 1) // 2
            odd = b % 2 == 1
            w = w * np.where(b == 0, 0.0, np.where(odd, -j, j))
            idx[:, axis] = np.where(b == 0, 0, np.where(odd, b + 1, b - 1))
            e = iv.rup(e * float(poly.degree[axis]))
        rows.append(idx)
        weights.append(w)
        eps.append(e)
    allrows = np.vstack(rows)
    uniq, inv = np.unique(allrows, axis=0, return_inverse=True)
    mono = TrigPoly(
        poly.n,
        poly.dims,
        poly.degree,
        uniq.astype(np.int64),
        np.zeros((uniq.shape[0], 1)),
        np.zeros(1),
    )
    return (
        inv.reshape(len(blocks), poly.size).astype(np.int64),
        np.stack(weights),
        mono,
        np.stack(eps),
    )
