"""Taylor pieces of trigonometric polynomials about a box centre, enclosed rigorously.

A :class:`~vimcert.bounds.trig.poly.TrigPoly` differentiates exactly in its coefficients
(``d/dt cos jt = -j sin jt``), so every Taylor coefficient at a box centre is again a
trig polynomial on a shared monomial set; these helpers give those derivative blocks, the
range of the Taylor monomials ``d^alpha / alpha!`` over a box, and a rounding-safe sum.
They serve the congruence bound (:mod:`vimcert.bounds.congruence.bound`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.arith import gamma
from vimcert.bounds.trig import kernel as trig_kernel
from vimcert.bounds.trig.poly import TrigPoly

__all__ = ["derivative_blocks", "dot_axis1", "monomial_range", "monomial_ranges", "sum_axis1"]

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
    (:func:`vimcert.bounds.trig.kernel.dot_axis1`: the same products, summed in sequence,
    which the same ``gamma`` bound covers).
    """
    n = a[0].shape[1]
    if compiled and n:
        return trig_kernel.dot_axis1(a, q, gamma(n + 2, 1.01))
    extra = (None,) * (a[0].ndim - 2)
    return sum_axis1(*iv.mul(a[0], a[1], q[0][(..., *extra)], q[1][(..., *extra)]))


def _power_range(p: int, dl: Arr, dh: Arr) -> tuple[Arr, Arr]:
    """Enclosure of ``d^p`` for ``d`` in ``[dl, dh]`` (``0`` inside), entrywise, ``p >= 1``."""
    if p % 2 == 0:  # d^p in [0, max(|dl|, |dh|)^p]
        top = np.maximum(np.abs(dl), np.abs(dh))
        ph = top
        for _ in range(p - 1):
            ph = iv.rup(ph * top)
        return np.zeros_like(top), iv.rup(ph)
    # An odd power of an interval containing 0 is monotone: the product bounds hold.
    pl, ph = dl, dh
    for _ in range(p - 1):
        pl, ph = iv.mul(pl, ph, dl, dh)
    return pl, ph


def _factors(alpha: tuple[int, ...]) -> tuple[list[tuple[int, int]], float]:
    """``alpha``'s ``(position, power)`` pairs in increasing position, and ``alpha!``."""
    pairs = [(a, alpha.count(a)) for a in sorted(set(alpha))]
    return pairs, float(math.prod(math.factorial(p) for _, p in pairs))


def monomial_range(
    alpha: tuple[int, ...], variables: list[int], dl: Arr, dh: Arr
) -> tuple[Arr, Arr]:
    """Enclosure ``(N,)`` of ``prod_v d_v^(a_v) / a!`` for ``d`` in ``[dl, dh]`` (``0`` inside).

    ``alpha`` holds positions in ``variables`` (the columns of ``dl``, ``dh``), repeated by
    power.

    Examples
    --------
    >>> import numpy as np
    >>> lo, hi = monomial_range((0, 0, 1), [0, 1], np.array([[-0.5, -0.1]]), np.array([[0.5, 0.2]]))
    >>> bool(lo[0] <= -0.0125 and 0.025 <= hi[0])  # d0^2 d1 / 2 over the box: [-0.0125, 0.025]
    True
    """
    lo, hi = monomial_ranges([alpha], variables, dl, dh)
    return lo[:, 0], hi[:, 0]


def monomial_ranges(
    alphas: list[tuple[int, ...]], variables: list[int], dl: Arr, dh: Arr
) -> tuple[Arr, Arr]:
    """:func:`monomial_range` of every multi-index at once, ``(N, len(alphas))``.

    The same operations on the same floats as one at a time (the powers of each variable
    once, then the products in increasing position and the division by ``alpha!``), batched
    over the multi-indices with the same number of distinct variables.
    """
    n_box = dl.shape[0]
    out_lo = np.empty((n_box, len(alphas)))
    out_hi = np.empty((n_box, len(alphas)))
    if not alphas:
        return out_lo, out_hi
    cols = np.asarray(variables, dtype=np.int64)
    dlv, dhv = dl[:, cols], dh[:, cols]
    parts = [_factors(alpha) for alpha in alphas]
    top = max((p for pairs, _ in parts for _, p in pairs), default=0)
    pw_lo = np.ones((top + 1, n_box, cols.size))
    pw_hi = np.ones((top + 1, n_box, cols.size))
    for p in range(1, top + 1):
        pw_lo[p], pw_hi[p] = _power_range(p, dlv, dhv)
    for r in sorted({len(pairs) for pairs, _ in parts}):
        sel = [b for b, (pairs, _) in enumerate(parts) if len(pairs) == r]
        lo = np.ones((n_box, len(sel)))
        hi = np.ones((n_box, len(sel)))
        for j in range(r):
            pos = np.array([parts[b][0][j][0] for b in sel], dtype=np.int64)
            pw = np.array([parts[b][0][j][1] for b in sel], dtype=np.int64)
            lo, hi = iv.mul(lo, hi, pw_lo[pw, :, pos].T, pw_hi[pw, :, pos].T)
        fact = np.broadcast_to(np.array([parts[b][1] for b in sel]), lo.shape)
        out_lo[:, sel], out_hi[:, sel] = iv.div(lo, hi, fact, fact)
    return out_lo, out_hi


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
