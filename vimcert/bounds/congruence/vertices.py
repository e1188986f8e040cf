"""Vertex sets of the congruence bound's Taylor form (the affine part at the box corners).

Over a box ``c + [dl, dh]`` the transformed matrix of
:class:`~vimcert.bounds.congruence.bound.CongruenceBound` lies in
``G(c) + sum_v L_v d_v + [R]``: ``L_v`` the interval first derivatives at the centre,
``[R]`` the enclosed rest of the Taylor form. ``G(c) + sum_v L_v d_v`` is affine in ``d``,
so on the box it is a convex combination of its values at the ``2^p`` corners; adding
``[R]`` to each, every matrix of the Taylor form is a convex combination of members of
these *vertex sets*, and positive definiteness of every vertex set (interval Cholesky)
carries over, since the positive definite matrices form a convex cone. Only the ``p``
variables with the largest linear terms get corners (:data:`VERTEX_VARS`); the linear
terms of the others join ``[R]`` as intervals. The same holds for every multi-affine term
of the Taylor form (:class:`Cross`): products of distinct offsets, and powers up to 3 of
the variables whose squares get corners of their own (:data:`SQUARE_VARS`).

Examples
--------
>>> import numpy as np
>>> z = np.zeros((1, 1, 1, 1))
>>> g0 = np.ones((1, 1, 1))  # one box, one member, k = 1: G(c) = 1, L = 0.5, R = 0
>>> vl, vh = vertex_sets((g0, g0), (z + 0.5, z + 0.5), (z[:, 0], z[:, 0]),
...                      (np.array([[-1.0]]), np.array([[1.0]])), [0], 1)
>>> [round(float(v), 6) for v in vl[0, :, 0, 0, 0]]  # G at d = -1 and d = +1
[0.5, 1.5]
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.linalg import matmul_ball, sym_from_upper
from vimcert.bounds.trig.taylor import sum_axis1

__all__ = ["SQUARE_VARS", "VERTEX_VARS", "Cross", "square_ends", "vertex_sets"]

Arr = NDArray[np.float64]

#: At most this many variables get vertices (``2^p`` vertex sets per box).
VERTEX_VARS = 4

#: At most this many variables' squares ``s_v = d_v^2`` get vertices of their own (``s_v``
#: in ``[0, max d_v^2]``; twice the vertex sets each).
SQUARE_VARS = 1

Pair = tuple[Arr, Arr]


@dataclass(frozen=True)
class Cross:
    """Centre terms ``[C_b] d^alpha_b / alpha_b!`` of a Taylor form, for the vertex sets.

    A product of distinct offsets is affine in each of them, so on a box it is the
    multilinear interpolation of its corner values (weights ``prod lambda_i`` or
    ``1 - lambda_i``, non-negative, summing to 1) with the same weights as the linear
    part: it joins the corners, not the interval rest. So do powers up to 3 of a variable
    whose square ``s_v = d_v^2`` gets vertices of its own (``s_v`` in ``[0, max d_v^2]``;
    ``(d_v, d_v^2)`` lies in that box, ``d_v^3 = d_v s_v``): every such term is
    multi-affine in ``(d, s)``. The coefficients ``C_b`` are constants (derivatives at the
    centre), enclosed by intervals.

    Attributes
    ----------
    coef
        ``(N, B, m, t)`` enclosures of the coefficients ``C_b``.
    alphas
        Per term the positions (in the variables' list) of its factors, repeated by power.
    ranges
        ``(N, B)`` enclosures of ``d^alpha / alpha!`` over the box.
    """

    coef: Pair
    alphas: list[tuple[int, ...]]
    ranges: Pair


def vertex_sets(
    g0: Pair,
    lin: Pair,
    rest: Pair,
    d: Pair,
    variables: list[int],
    k: int,
    cross: Cross | None = None,
) -> tuple[Arr, Arr]:
    """Interval matrices ``(N, V, m, k, k)`` at the vertices of the multi-affine part.

    Parameters
    ----------
    g0
        ``(N, m, t)`` enclosure of the upper triangles of ``G(c)``.
    lin
        ``(N, nv, m, t)`` enclosures of the first derivatives at ``c``, per variable of
        ``variables``.
    rest
        ``(N, m, t)`` enclosure of the rest of the Taylor form.
    d
        ``(N, n)`` offsets of the box from its centre, ``dl <= 0 <= dh``.
    variables
        The variables the linear terms belong to (columns of ``d``).
    k
        Matrix size.
    cross
        Multi-affine Taylor terms (:class:`Cross`), not in ``rest``: at the corners where
        all their variables have vertices, else as intervals in the rest.

    Notes
    -----
    One function although over 80 lines with this documentation: the body (about 55
    lines) is one chain of index arrays (which variables get vertices, in which slot),
    each step reading the previous ones; the cross terms' own work is :func:`_cross_split`.
    """
    (g0l, g0h), (llo, lhi), (nlo, nhi), (dl, dh) = g0, lin, rest, d
    n_box, nv, m = dl.shape[0], len(variables), g0l.shape[1]
    if nv == 0:
        return np.zeros((n_box, 0, m, k, k)), np.zeros((n_box, 0, m, k, k))
    vars_ = np.asarray(variables, dtype=np.int64)
    half = np.maximum(np.abs(dl), np.abs(dh))[:, vars_]  # (N, nv)
    mag = np.sum(np.maximum(np.abs(llo), np.abs(lhi)), axis=(2, 3)) * half
    p = min(nv, VERTEX_VARS)
    order = np.argsort(-mag, axis=1, kind="stable")
    rows = np.arange(n_box)[:, None]
    # Linear terms of the variables without vertices: intervals, into the rest.
    sel = order[:, p:]
    pl, ph = iv.mul(
        llo[rows, sel], lhi[rows, sel], dl[rows, vars_[sel]][..., None, None],
        dh[rows, vars_[sel]][..., None, None],
    )  # fmt: skip
    rl, rh = sum_axis1(pl, ph) if sel.shape[1] else (np.zeros_like(nlo), np.zeros_like(nhi))
    base_l, base_h = iv.add(*iv.add(g0l, g0h, nlo, nhi), rl, rh)
    top = order[:, :p]
    ends = np.stack([dl[rows, vars_[top]], dh[rows, vars_[top]]], axis=2)  # (N, p, 2)
    corners = np.array(list(itertools.product((0, 1), repeat=p)), dtype=np.int64)  # (V, p)
    at_corners = None
    if cross is not None and cross.alphas:
        slot_of = np.full((n_box, nv), -1, dtype=np.int64)  # position -> vertex slot
        slot_of[rows, top] = np.arange(p)[None, :]
        # The squares d_v^2 with the largest terms get vertices of their own.
        squares = [b for b, al in enumerate(cross.alphas) if len(al) == 2 and al[0] == al[1]]
        r = min(len(squares), SQUARE_VARS)
        sq_of = np.full((n_box, nv), -1, dtype=np.int64)  # position -> square's slot
        s_ends = np.zeros((n_box, 0, 2))
        if r:
            sq_pos = np.array([cross.alphas[b][0] for b in squares], dtype=np.int64)
            cl_, ch_ = cross.coef
            smag = np.sum(
                np.maximum(np.abs(cl_[:, squares]), np.abs(ch_[:, squares])),
                axis=(2, 3),
            )
            pick = sq_pos[np.argsort(-smag * half[:, sq_pos] ** 2, axis=1, kind="stable")[:, :r]]
            sq_of[rows, pick] = np.arange(r)[None, :]
            s_ends = square_ends(half[rows, pick])
            corners = np.array(list(itertools.product((0, 1), repeat=p + r)), dtype=np.int64)
        xl, xh = _cross_split(cross, (slot_of, ends), (sq_of, s_ends), corners)
        base_l, base_h = iv.add(base_l, base_h, xl[0], xh[0])
        at_corners = (xl[1], xh[1])
    lv, hv = llo[rows, top], lhi[rows, top]  # (N, p, m, t)
    el, eh = iv.mul(lv[:, :, None], hv[:, :, None], ends[..., None, None], ends[..., None, None])
    slot = np.arange(p)[None, :]
    cl = el[:, slot, corners[:, :p]]  # (N, V, p, m, t)
    ch = eh[:, slot, corners[:, :p]]
    sl, sh = sum_axis1(np.moveaxis(cl, 2, 1), np.moveaxis(ch, 2, 1))  # (N, V, m, t)
    vl, vh = iv.add(base_l[:, None], base_h[:, None], sl, sh)
    if at_corners is not None:
        vl, vh = iv.add(vl, vh, *at_corners)
    return sym_from_upper(vl, k), sym_from_upper(vh, k)


def square_ends(half: Arr) -> Arr:
    """The ends ``(..., 2)`` of ``s = d^2`` for ``|d| <= half``: ``0`` and ``half^2`` rounded up."""
    return np.stack([np.zeros_like(half), iv.rup(half * half)], axis=-1)


def _ball(lo: Arr, hi: Arr) -> Pair:
    """Midpoint and radius of intervals, the radius rounded up so the ball holds them."""
    mid = lo + 0.5 * (hi - lo)
    return mid, np.maximum(iv.rup(hi - mid), iv.rup(mid - lo))


def _cross_split(
    cross: Cross,
    lin: tuple[NDArray[np.int64], Arr],
    square: tuple[NDArray[np.int64], Arr],
    corners: NDArray[np.int64],
) -> tuple[Pair, Pair]:
    """The cross terms as ``(rest, at corners)``: lower ends, then upper ends.

    ``lin`` is the offsets' vertex slot per position (-1: none) and their ends ``(N, p,
    2)``; ``square`` the same for the squares ``s_v = d_v^2`` (ends ``0`` and ``max d_v^2``),
    whose corner bits follow the offsets' in ``corners``. A term is at the corners when
    each of its factors is: ``d_v`` (a vertex of ``d_v``), ``d_v^2 = s_v`` (of ``s_v``) or
    ``d_v^3 = d_v s_v`` (of both); then it is multi-affine in the vertex coordinates.
    ``rest`` ``(N, m, t)`` sums the other terms (coefficient times range), ``at corners``
    ``(N, V, m, t)`` these at each corner.
    """
    (cl, ch), (ql, qh) = cross.coef, cross.ranges
    (slot_of, ends), (sq_of, s_ends) = lin, square
    n_box, n_term = cl.shape[0], cl.shape[1]
    rows = np.arange(n_box)
    p = ends.shape[1]
    n_vert = corners.shape[0]
    inside = np.ones((n_box, n_term), dtype=bool)
    # Corner values of each term's monomial: a product of box offsets (points), enclosed.
    vlo = np.ones((n_box, n_term, n_vert))
    vhi = np.ones((n_box, n_term, n_vert))
    for b, alpha in enumerate(cross.alphas):
        for a in sorted(set(alpha)):
            power = alpha.count(a)
            factors = []
            if power in (1, 3):
                s_ = slot_of[:, a]
                inside[:, b] &= s_ >= 0
                s_ = np.maximum(s_, 0)
                factors.append(np.take_along_axis(ends[rows, s_], corners[:, s_].T, axis=1))
            if power in (2, 3):
                s_ = sq_of[:, a]
                inside[:, b] &= s_ >= 0
                if s_ends.shape[1]:
                    s_ = np.maximum(s_, 0)
                    bits = corners[:, p + s_].T
                    factors.append(np.take_along_axis(s_ends[rows, s_], bits, axis=1))
            if power > 3:
                inside[:, b] = False
            for e in factors:
                vlo[:, b], vhi[:, b] = iv.mul(vlo[:, b], vhi[:, b], e, e)
        fact = np.full(
            (n_box, n_vert), float(math.prod(map(math.factorial, map(alpha.count, set(alpha)))))
        )
        vlo[:, b], vhi[:, b] = iv.div(vlo[:, b], vhi[:, b], fact, fact)  # d^alpha / alpha!
    mask = inside[..., None, None]
    rl, rh = iv.mul(cl, ch, ql[..., None, None], qh[..., None, None])
    zero = np.zeros_like(rl)
    rest = sum_axis1(np.where(mask, zero, rl), np.where(mask, zero, rh))
    # At the corners: sum_b [C_b] [v_b] as a ball product over b (one matrix product per box).
    shape = cl.shape
    am, ar = _ball(vlo, vhi)  # (N, B, V)
    am = np.where(inside[..., None], am, 0.0)
    ar = np.where(inside[..., None], ar, 0.0)
    bm, br = _ball(cl.reshape(n_box, n_term, -1), ch.reshape(n_box, n_term, -1))
    cm, cr = matmul_ball(np.swapaxes(am, 1, 2), np.swapaxes(ar, 1, 2), bm, br)
    at = (
        iv.rdown(cm - cr).reshape(n_box, n_vert, *shape[2:]),
        iv.rup(cm + cr).reshape(n_box, n_vert, *shape[2:]),
    )
    return (rest[0], at[0]), (rest[1], at[1])
