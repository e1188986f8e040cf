"""The last step of the congruence bound: the largest shift proven by interval Cholesky.

Given enclosures of ``G = X M X^T`` and ``P = X X^T`` over a box (a
:class:`Transformed`), ``t`` is proven a lower bound of ``lambda_min(M)`` on the box when
interval Cholesky factors ``[G] - t [P]``, since that matrix is ``X (M - t I) X^T`` and
Sylvester's law of inertia carries positive definiteness back to ``M - t I``
(:mod:`vimcert.bounds.congruence.bound` has the whole argument).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.cholesky import interval_cholesky_ok
from vimcert.bounds.interval.linalg import interval_sym_eig_bounds

__all__ = ["LADDER", "Transformed", "largest_passing"]

Arr = NDArray[np.float64]

#: Distances below the centre's ``lambda_min`` tried first, relative to it
#: (:func:`largest_passing`).
LADDER = (0.004, 0.016, 0.064, 0.25, 1.0, 4.0)


@dataclass(frozen=True)
class Transformed:
    """What :meth:`CongruenceBound.enclose_transformed` proves per box and member.

    Attributes
    ----------
    g_lo, g_hi
        ``(N, m, k, k)``: ``X M_j(q) X^T`` lies between them for every ``q`` in the box.
    v_lo, v_hi
        ``(N, V, m, k, k)``: vertex sets; ``X M_j(q) X^T`` is a convex combination of
        members of them (``V = 0`` when unused).
    p_lo, p_hi
        ``(N, m, k, k)``: enclosure of ``X X^T``.
    x
        ``(N, m, k, k)``: the float preconditioners.
    top
        ``(N, m)``: float ``lambda_min`` at the centre (the search's upper end).
    score
        ``(N, n)``: split scores.
    """

    FIELDS: ClassVar[tuple[str, ...]] = (
        "g_lo",
        "g_hi",
        "v_lo",
        "v_hi",
        "p_lo",
        "p_hi",
        "x",
        "top",
        "score",
    )
    g_lo: Arr
    g_hi: Arr
    v_lo: Arr
    v_hi: Arr
    p_lo: Arr
    p_hi: Arr
    x: Arr
    top: Arr
    score: Arr


def largest_passing(tr: Transformed, steps: int, compiled: bool | None = None) -> Arr:
    """Largest ``t`` (to search accuracy) proven by interval Cholesky, ``(N, m)``; else -inf.

    ``t`` passes when the factorisation of ``[G] - t [P]`` succeeds, or that of
    ``[V_i] - t [P]`` for every vertex set ``i``. The search is on ``d = top - t``: the
    rungs of :data:`LADDER` (times ``|top|``, then a last wide one) from the closest down
    until one passes, then ``steps`` bisections between it and the rung above. A box whose
    bound is tight needs one or two factorisations; where every rung fails the result is
    ``-inf`` (the caller's fallback then bounds the box). ``compiled`` selects the
    factorisation's kernel (:func:`~vimcert.bounds.interval.cholesky.interval_cholesky_ok`).
    """
    n_box, m, k = tr.g_lo.shape[0], tr.g_lo.shape[1], tr.g_lo.shape[-1]
    n_vert = tr.v_lo.shape[1]
    top = np.where(np.isfinite(tr.top), tr.top, np.nan).reshape(-1)
    lmin_g, lmax_g = interval_sym_eig_bounds(tr.g_lo, tr.g_hi)
    lmin_p, _ = interval_sym_eig_bounds(tr.p_lo, tr.p_hi)
    with np.errstate(all="ignore"):
        span = np.maximum(np.abs(lmin_g), np.abs(lmax_g)) / np.maximum(lmin_p, 1e-300)
    span = np.where(np.isfinite(span), span, 1e300).reshape(-1)
    usable = np.isfinite(top)
    t0 = np.where(usable, top, 0.0)
    scale = np.maximum(np.abs(t0), 1e-9 * span + 1e-300)
    flat = (n_box * m, k, k)
    g_lo, g_hi = tr.g_lo.reshape(flat), tr.g_hi.reshape(flat)
    p_lo, p_hi = tr.p_lo.reshape(flat), tr.p_hi.reshape(flat)
    v_lo = np.swapaxes(tr.v_lo, 1, 2).reshape(n_box * m, n_vert, k, k)
    v_hi = np.swapaxes(tr.v_hi, 1, 2).reshape(n_box * m, n_vert, k, k)

    def passes(t: Arr, rows: NDArray[np.int64]) -> NDArray[np.bool_]:
        tt = t[:, None, None]
        wl, wh = iv.mul(tt, tt, p_lo[rows], p_hi[rows])  # t is an exact float
        sl, sh = iv.sub(g_lo[rows], g_hi[rows], wl, wh)
        ok = interval_cholesky_ok(sl, sh, compiled)
        todo = np.nonzero(~ok)[0]  # vertex sets only where the hull fails
        if n_vert and todo.size:
            r = rows[todo]
            vl, vh = iv.sub(v_lo[r], v_hi[r], wl[todo, None], wh[todo, None])
            vok = interval_cholesky_ok(vl.reshape(-1, k, k), vh.reshape(-1, k, k), compiled)
            ok[todo] = np.all(vok.reshape(-1, n_vert), axis=1)
        return ok

    good = np.full(n_box * m, -np.inf)
    d_fail = np.zeros(n_box * m)  # closest rung known to fail (0: none tried)
    d_pass = np.full(n_box * m, np.nan)
    rows = np.nonzero(usable)[0]
    rungs = [f * scale for f in LADDER] + [2.0 * (np.abs(t0) + span) + scale]
    for d in rungs:
        if rows.size == 0:
            break
        t = t0[rows] - d[rows]
        ok = passes(t, rows)
        hit = rows[ok]
        good[hit], d_pass[hit] = t[ok], d[hit]
        miss = rows[~ok]
        d_fail[miss] = d[miss]
        rows = miss
    rows = np.nonzero(np.isfinite(d_pass))[0]
    for _ in range(steps):
        if rows.size == 0:
            break
        mid = d_fail[rows] + 0.5 * (d_pass[rows] - d_fail[rows])
        t = t0[rows] - mid
        ok = passes(t, rows)
        good[rows[ok]] = np.maximum(good[rows[ok]], t[ok])
        d_pass[rows[ok]] = mid[ok]
        d_fail[rows[~ok]] = mid[~ok]
    return good.reshape(n_box, m)
