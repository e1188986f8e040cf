"""Vertex sets of the congruence bound's Taylor form (the affine part at the box corners).

Over a box ``c + [dl, dh]`` the transformed matrix of
:class:`~vimcert.bounds.congruence.CongruenceBound` lies in
``G(c) + sum_v L_v d_v + [R]``: ``L_v`` the interval first derivatives at the centre,
``[R]`` the enclosed rest of the Taylor form. ``G(c) + sum_v L_v d_v`` is affine in ``d``,
so on the box it is a convex combination of its values at the ``2^p`` corners; adding
``[R]`` to each, every matrix of the Taylor form is a convex combination of members of
these *vertex sets*, and positive definiteness of every vertex set (interval Cholesky)
carries over, since the positive definite matrices form a convex cone. Only the ``p``
variables with the largest linear terms get corners (:data:`VERTEX_VARS`); the linear
terms of the others join ``[R]`` as intervals.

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

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds import interval as iv
from vimcert.bounds.linalg import sym_from_upper
from vimcert.bounds.trig_taylor import sum_axis1

__all__ = ["VERTEX_VARS", "vertex_sets"]

Arr = NDArray[np.float64]

#: At most this many variables get vertices (``2^p`` vertex sets per box).
VERTEX_VARS = 4

Pair = tuple[Arr, Arr]


def vertex_sets(
    g0: Pair, lin: Pair, rest: Pair, d: Pair, variables: list[int], k: int
) -> tuple[Arr, Arr]:
    """Interval matrices ``(N, V, m, k, k)`` at the vertices of the linear part.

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
    lv, hv = llo[rows, top], lhi[rows, top]  # (N, p, m, t)
    ends = np.stack([dl[rows, vars_[top]], dh[rows, vars_[top]]], axis=2)  # (N, p, 2)
    el, eh = iv.mul(lv[:, :, None], hv[:, :, None], ends[..., None, None], ends[..., None, None])
    corners = np.array(list(itertools.product((0, 1), repeat=p)), dtype=np.int64)  # (V, p)
    slot = np.arange(p)[None, :]
    cl = el[:, slot, corners]  # (N, V, p, m, t)
    ch = eh[:, slot, corners]
    sl, sh = sum_axis1(np.moveaxis(cl, 2, 1), np.moveaxis(ch, 2, 1))  # (N, V, m, t)
    vl, vh = iv.add(base_l[:, None], base_h[:, None], sl, sh)
    return sym_from_upper(vl, k), sym_from_upper(vh, k)
