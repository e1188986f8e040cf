"""Lower bounds of ``lambda_min`` over interval matrices by interval Cholesky and bisection.

``lambda_min(M) >= t`` for every symmetric ``M`` in ``[lo, hi]`` when the interval Cholesky
factorisation of ``[lo, hi] - t I`` succeeds (every pivot's lower end positive): then each
such ``M - t I`` has a real Cholesky factor inside the interval one, so it is positive
definite. Bisection on ``t`` between a known lower bound (Weyl's) and the midpoint's
smallest eigenvalue finds the largest ``t`` that passes.

Why it helps: a serial arm's H is graded, with a wrist rotor inertia four orders of
magnitude below the shoulder's. Weyl's bound subtracts the norm of the whole radius
matrix from every eigenvalue; elimination in joint order instead leaves the tiny wrist
pivot to be reduced only by its own (tiny) couplings through the Schur complement.

Examples
--------
>>> import numpy as np
>>> lo = np.array([[[2.0, 0.0], [0.0, 1e-4]]]); hi = lo + np.array([[[1.0, 1e-6], [1e-6, 0.0]]])
>>> lo[0, 0, 1] = lo[0, 1, 0] = -1e-6
>>> t = cholesky_lmin_lower(lo, hi, np.array([-1.0]), np.array([1e-4]))
>>> bool(0.99e-4 <= t[0] <= 1e-4)
True
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.trig import kernel as trig_kernel

__all__ = ["cholesky_lmin_lower", "interval_cholesky_ok"]

Arr = NDArray[np.float64]


def interval_cholesky_ok(lo: Arr, hi: Arr, compiled: bool | None = None) -> NDArray[np.bool_]:
    """Whether the interval Cholesky factorisation of each ``(k, k)`` matrix succeeds.

    Parameters
    ----------
    lo, hi
        ``(N, k, k)`` symmetric interval matrices (only the lower triangle is read).
    compiled
        Run in the compiled kernel (:func:`vimcert.bounds.trig.kernel.cholesky_ok`, the same
        decisions): None when it is available, False never, True always.

    Returns
    -------
    numpy.ndarray
        ``(N,)``: True proves every symmetric matrix in the box positive definite.
    """
    if trig_kernel.available() if compiled is None else compiled:
        return trig_kernel.cholesky_ok(lo, hi)
    n_box, k = lo.shape[0], lo.shape[-1]
    ll = np.zeros((n_box, k, k))
    lh = np.zeros((n_box, k, k))
    ok = np.all(np.isfinite(lo) & np.isfinite(hi), axis=(1, 2))
    with np.errstate(all="ignore"):
        for j in range(k):
            dl, dh = lo[:, j, j], hi[:, j, j]
            for p in range(j):
                sl, sh = iv.sq(ll[:, j, p], lh[:, j, p])
                dl, dh = iv.sub(dl, dh, sl, sh)
            ok &= dl > 0.0
            dl = np.where(ok, dl, 1.0)
            dh = np.where(ok, dh, 1.0)
            rl, rh = iv.sqrt(dl, dh)
            ll[:, j, j], lh[:, j, j] = rl, rh
            for i in range(j + 1, k):
                al, ah = lo[:, i, j], hi[:, i, j]
                for p in range(j):
                    pl, ph = iv.mul(ll[:, i, p], lh[:, i, p], ll[:, j, p], lh[:, j, p])
                    al, ah = iv.sub(al, ah, pl, ph)
                ll[:, i, j], lh[:, i, j] = iv.div(al, ah, rl, rh)
    return ok & np.all(np.isfinite(ll) & np.isfinite(lh), axis=(1, 2))


def cholesky_lmin_lower(lo: Arr, hi: Arr, start: Arr, top: Arr, steps: int = 20) -> Arr:
    """Largest ``t`` (to search accuracy) with interval Cholesky of ``[lo, hi] - t I`` passing.

    The search is on the distance ``d = top - t``: bisection of ``log d`` between
    ``top - start`` and ``1e-9 (|top| + |start|)`` for two thirds of the steps, then plain
    bisection inside the bracket found, so the bound is resolved relative to the gap to
    ``top`` however far below ``start`` lies.

    Parameters
    ----------
    lo, hi
        ``(N, k, k)`` symmetric interval matrices.
    start
        ``(N,)`` known lower bounds of ``lambda_min`` (returned where nothing better passes).
    top
        ``(N,)`` values above which no ``t`` can pass (e.g. the midpoint's ``lambda_min``).
    steps
        Number of factorisations tried per matrix.

    Returns
    -------
    numpy.ndarray
        ``(N,)`` certified lower bounds of ``lambda_min``, never below ``start``.
    """
    k = lo.shape[-1]
    eye = np.eye(k, dtype=bool)
    start = np.asarray(start, dtype=np.float64)
    top = np.asarray(top, dtype=np.float64)
    usable = np.isfinite(start) & np.isfinite(top) & (top > start)
    good = np.where(np.isfinite(start), start, -np.inf)
    s0 = np.where(usable, start, 0.0)
    t0 = np.where(usable, top, 1.0)
    d_big = t0 - s0
    d_small = np.maximum(1e-9 * (np.abs(t0) + np.abs(s0)), 1e-300)
    d_small = np.minimum(d_small, 0.5 * d_big)

    def passes(t: Arr) -> NDArray[np.bool_]:
        tl, th = iv.rdown(t), iv.rup(t)
        sl = np.where(eye, iv.rdown(lo - th[:, None, None]), lo)
        sh = np.where(eye, iv.rup(hi - tl[:, None, None]), hi)
        return interval_cholesky_ok(sl, sh) & usable

    # Bracket: d_big is known to be enough (t = start), d_small presumably not.
    a, b = np.log(d_small), np.log(d_big)  # pass at exp(b)
    n_log = max(1, (2 * steps) // 3)
    for _ in range(n_log):
        mid = a + 0.5 * (b - a)
        t = t0 - np.exp(mid)
        ok = passes(t)
        good = np.where(ok, np.maximum(good, t), good)
        b = np.where(ok, mid, b)
        a = np.where(ok, a, mid)
    lo_d, hi_d = np.exp(a), np.exp(b)
    for _ in range(steps - n_log):
        mid_d = lo_d + 0.5 * (hi_d - lo_d)
        t = t0 - mid_d
        ok = passes(t)
        good = np.where(ok, np.maximum(good, t), good)
        hi_d = np.where(ok, mid_d, hi_d)
        lo_d = np.where(ok, lo_d, mid_d)
    return good
