"""Second-order Taylor models of symmetric matrices and their ``lambda_max`` bound over a box.

Setting: ``A(d) = C + sum_j d_j G_j + sum_{j,l} d_j d_l W_jl + R(d)`` for ``|d_j| <= r_j``,
with exactly symmetric float matrices ``C``, ``G_j``, ``W_jl = W_lj`` and ``||R(d)||_2 <=
phi``, where ``phi`` is third order in the box width. The bound of
:mod:`vimcert.bounds.taylor.linear` keeps only the linear terms exactly and pays the quadratic ones
in its remainder, so its overestimate at a maximiser is second order. Here the quadratic
terms of the top entry are kept too, so near a non-degenerate maximum (where the top entry's
quadratic form is negative definite) the bound's overestimate is of the order of the
coupling term ``beta^2 / gap`` and ``phi``.

What makes it rigorous
----------------------
With ``V`` from ``eigh(C)`` (top eigenvector last), every matrix is rotated by ball products
(:func:`~vimcert.bounds.taylor.linear.rotate`). As in :mod:`vimcert.bounds.taylor.linear`, for unit ``x``
``x^T M x <= a x_t^2 + 2 |x_t| ||b|| ||x_r|| + c ||x_r||^2`` gives ``lambda_max(M(d)) <=
a(d) + h(g_min, beta_max)`` (the one step both models share,
:func:`~vimcert.bounds.taylor.linear.top_entry_bound`), where now ``a(d) = a_0 + sum_j a_j d_j + sum_jl w_jl d_j d_l``
is quadratic, and ``beta_max``, ``c_max`` and the deviation of ``a`` include the
quadratic terms (``sum r_j r_l`` times their norms). The supremum of ``a(d) - a_0`` over
the box is bounded separably: by the weighted Gershgorin inequality
``|w_jl d_j d_l| <= |w_jl| (d_j^2 r_l / r_j + d_l^2 r_j / r_l) / 2``,
``d^T w d <= sum_j D_j d_j^2`` with ``D_j = w_jj + sum_{l != j} |w_jl| r_l / r_j``; then each
``sup_{|t| <= r} (alpha |t| + D t^2)`` is a closed form (for ``D < 0`` the vertex
``alpha^2 / (4 |D|)`` or the end ``alpha r - |D| r^2``).

Examples
--------
>>> import numpy as np
>>> C = np.diag([1.0, 3.0])[None]
>>> G = np.zeros((1, 1, 2, 2))
>>> W = np.array([[[[[0.0, 0.0], [0.0, -1.0]]]]])  # top entry 3 - d^2
>>> up = lmax_upper_quadratic(C, G, W, np.array([[0.1]]), np.zeros(1))
>>> bool(3.0 <= up[0] <= 3.0 + 1e-9)
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval.arith import rdown, rup
from vimcert.bounds.interval.linalg import (
    float_sym_eig_bounds,
    inflate,
    ostrowski_high,
    radius_norm,
)
from vimcert.bounds.taylor.linear import Rotated, rotate, row_sum_norm, top_entry_bound

__all__ = [
    "QuadParts",
    "SymQuadratisation",
    "box_quadratic_sup",
    "lmax_upper_quadratic",
    "parts_from_rotated",
    "quadratic_parts",
    "rotate_quadratic",
]

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class SymQuadratisation:
    """``A_i(c + d) = value_i + sum_j d_j jac_ij + 1/2 sum_jl d_j d_l hess_ijl + E_i``.

    Only the variables ``vars`` the matrices depend on appear in ``jac``, ``hess`` and
    ``half``; ``|E_i| <= rem_i`` entrywise for every ``|d_j| <= half_j``.

    Attributes
    ----------
    value
        ``(N, m, k, k)`` exactly symmetric float matrices at the box centres.
    jac
        ``(N, m, p, k, k)`` first derivatives at the centres.
    hess
        ``(N, m, p, p, k, k)`` second derivatives at the centres (symmetric in both pairs).
    rem
        ``(N, m, k, k)`` nonnegative: centre rounding and the third-order remainder.
    half
        ``(N, p)`` half-widths of the relevant variables.
    score
        ``(N, n)`` split scores (all variables).
    """

    value: Arr
    jac: Arr
    hess: Arr
    rem: Arr
    half: Arr
    score: Arr


def box_quadratic_sup(lin: Arr, lin_rad: Arr, w: Arr, w_rad: Arr, r: Arr) -> Arr:
    """Upper bound of ``sup_{|d_j| <= r_j} sum_j (lin_j d_j + lin_rad_j |d_j|) + d^T W d``.

    ``W`` is any symmetric matrix with ``|W - w| <= w_rad`` entrywise.

    Parameters
    ----------
    lin, lin_rad
        ``(N, p)`` linear coefficients and their nonnegative radii.
    w, w_rad
        ``(N, p, p)`` the quadratic form's midpoint (symmetric) and radius.
    r
        ``(N, p)`` nonnegative half-widths.

    Examples
    --------
    >>> import numpy as np
    >>> b = box_quadratic_sup(np.array([[1.0]]), np.zeros((1, 1)),
    ...                       -np.ones((1, 1, 1)), np.zeros((1, 1, 1)), np.array([[2.0]]))
    >>> float(b[0]) >= 0.25 and float(b[0]) < 0.25 + 1e-12  # max of t - t^2
    True
    """
    p = r.shape[1]
    alpha = rup(np.abs(lin) + lin_rad)
    mag = rup(np.abs(w) + w_rad)
    diag = rup(np.diagonal(w, axis1=-2, axis2=-1) + np.diagonal(w_rad, axis1=-2, axis2=-1))
    off = np.where(np.eye(p, dtype=bool), 0.0, mag)
    pos = r > 0
    safe_r = np.where(pos, r, 1.0)
    # sum_{l != j} |w_jl| r_l / r_j, every term rounded up
    ratio = rup(rup(off * r[:, None, :]) / rdown(safe_r[:, :, None]))
    d_coef = rup(diag + inflate(np.sum(ratio, axis=-1), p + 1))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        mu = -d_coef  # > 0 where concave
        end = rup(rup(alpha * r) - rdown(mu * r * r * (1.0 - 4.0 * 2.0**-53)))
        vertex = rup(rup(alpha * alpha) / rdown(4.0 * mu))
        convex = rup(rup(alpha * r) + rup(rup(d_coef * r) * r))
        concave = np.where(alpha >= rup(2.0 * mu * r), end, vertex)
    each = np.where(d_coef >= 0, convex, concave)
    each = np.where(pos, np.maximum(each, 0.0), 0.0)
    separable = inflate(np.sum(each, axis=-1), p + 1)
    return np.minimum(separable, _shifted_sup(lin, lin_rad, w, w_rad, r))


def _shifted_sup(lin: Arr, lin_rad: Arr, w: Arr, w_rad: Arr, r: Arr) -> Arr:
    """The same supremum, expanded about a float stationary point ``y`` clipped to the box.

    For ``f(d) = a.d + d^T W d``, exactly ``f(d) = f(y) + rho.(d - y) + (d - y)^T W (d - y)``
    with ``rho = a + 2 W y``, so ``f(d) <= f(y) + sum_j |rho_j| (r_j + |y_j|) +
    max(lambda_max(W), 0) sum_j (r_j + |y_j|)^2``. Tight when ``W`` is negative definite
    (the vertex inside the box): then the bound is ``f(y)`` plus rounding. The radii add
    ``sum_j lin_rad_j r_j + sum_jl w_rad_jl r_j r_l``.
    """
    p = r.shape[1]
    finite = np.all(np.isfinite(w), axis=(-2, -1)) & np.all(np.isfinite(lin), axis=-1)
    w0 = np.where(finite[:, None, None], w, 0.0)
    a0 = np.where(finite[:, None], lin, 0.0)
    ws = 0.5 * (w0 + np.swapaxes(w0, -1, -2))  # exactly symmetric
    ws_rad = rup(rup(0.5 * np.abs(w0 - np.swapaxes(w0, -1, -2))) + np.abs(ws) * 2.0**-52)
    scale = np.max(np.abs(ws), axis=(-2, -1), keepdims=True) + 1e-300
    reg = -2.0 * ws + (1e-9 * scale) * np.eye(p)
    try:
        y = np.linalg.solve(reg, a0[..., None])[..., 0]
    except np.linalg.LinAlgError:
        y = np.zeros_like(a0)
    y = np.clip(np.nan_to_num(y), -r, r)  # any y is valid; inside the box keeps it tight
    ay = np.abs(y)
    wy = np.einsum("njl,nl->nj", ws, y)
    wy_mag = np.einsum("njl,nl->nj", np.abs(ws), ay)
    f_y = np.sum(a0 * y, axis=1) + np.sum(y * wy, axis=1)
    f_err = inflate(np.sum(np.abs(a0) * ay, axis=1) + np.sum(ay * wy_mag, axis=1), 2 * p + 4)
    # ws differs from the exact symmetric part of w by at most ws_rad
    ws_dev = np.einsum("njl,nl->nj", ws_rad, ay)
    f_err = rup(
        f_err * (2.0 * (2 * p + 4) * 2.0**-53) + inflate(np.sum(ay * ws_dev, axis=1), p + 2)
    )
    rho = a0 + 2.0 * wy
    rho_mag = rup(
        rup(np.abs(rho) + inflate(np.abs(a0) + 2.0 * wy_mag, p + 3) * ((p + 3) * 2.0**-52))
        + inflate(2.0 * ws_dev, 2)
    )
    reach = rup(r + ay)
    (_, _), (_, lmax_hi) = float_sym_eig_bounds(ws)
    lam = rup(np.maximum(lmax_hi, 0.0) + radius_norm(ws_rad))
    rr = rup(r[:, :, None] * r[:, None, :])
    radii = np.sum(lin_rad * r, axis=1) + np.sum(w_rad * rr, axis=(1, 2))
    total = (
        rup(f_y + f_err)
        + inflate(np.sum(rho_mag * reach, axis=1), p + 1)
        + rup(lam * inflate(np.sum(reach * reach, axis=1), p + 1))
        + inflate(radii, p * p + p + 2)
    )
    return np.where(finite, inflate(np.maximum(total, 0.0), 6), np.inf)


@dataclass(frozen=True)
class QuadParts:
    """``lambda_max(V^T A(d) V) <= base + a(d) - a_0`` with the quadratic top entry ``a``.

    ``a(d) - a_0 = sum_j lin_j d_j + sum_jl quad_jl d_j d_l`` up to the radii
    ``lin_rad`` and ``quad_rad`` (times ``|d_j|`` and ``|d_j d_l|``); so sums over several
    matrices can take one supremum (:func:`box_quadratic_sup`). ``f`` is the
    orthogonality defect of ``V`` (Ostrowski), ``floor`` a lower bound of
    ``inf_box lambda_max(A)``.
    """

    base: Arr
    lin: Arr
    lin_rad: Arr
    quad: Arr
    quad_rad: Arr
    f: Arr
    floor: Arr


def quadratic_parts(c: Arr, g: Arr, w: Arr, r: Arr, phi: Arr) -> QuadParts:
    """The pieces of the ``lambda_max`` bound of ``C + sum d_j G_j + sum d_j d_l W_jl + R``.

    Parameters
    ----------
    c
        ``(N, k, k)`` exactly symmetric.
    g
        ``(N, p, k, k)`` exactly symmetric.
    w
        ``(N, p, p, k, k)`` exactly symmetric matrices with ``w[:, j, l] == w[:, l, j]``.
    r
        ``(N, p)`` half-widths.
    phi
        ``(N,)`` bounds of ``||R||_2``.

    Returns
    -------
    QuadParts
    """
    return parts_from_rotated(rotate_quadratic(c, g, w), r, phi)


def rotate_quadratic(c: Arr, g: Arr, w: Arr) -> Rotated:
    """:func:`~vimcert.bounds.taylor.linear.rotate` of ``C``, the ``G_j`` and the pairs ``j <= l``
    of ``W`` (stacked after the ``G_j``); :meth:`Rotated.negated` gives ``-A``'s."""
    ja, la = np.triu_indices(g.shape[1])  # w is symmetric in (j, l): rotate each pair once
    return rotate(c, np.concatenate([g, w[:, ja, la]], axis=1))


def parts_from_rotated(rot: Rotated, r: Arr, phi: Arr) -> QuadParts:
    """:func:`quadratic_parts` from :func:`rotate_quadratic` (or its negation)."""
    n_box, p, k = rot.bm.shape[0], r.shape[1], rot.bm.shape[-1]
    ja, la = np.triu_indices(p)
    bm, br, f, finite = rot.bm, rot.br, rot.f, rot.finite
    gm, gr = rot.gm[:, :p], rot.gr[:, :p]
    wm = np.empty((n_box, p, p, k, k))
    wr = np.empty((n_box, p, p, k, k))
    for a, b in ((ja, la), (la, ja)):
        wm[:, a, b] = rot.gm[:, p:]
        wr[:, a, b] = rot.gr[:, p:]
    rr = r[:, :, None] * r[:, None, :]  # exact enough: only used through rup'd sums below
    rr = rup(rr)
    t = k - 1
    a0 = rup(bm[:, t, t] + br[:, t, t])
    a0_lo = rdown(bm[:, t, t] - br[:, t, t])
    lin, lin_rad = gm[:, :, t, t], gr[:, :, t, t]
    quad, quad_rad = wm[:, :, :, t, t], wr[:, :, :, t, t]
    n_terms = 2 * p + 2 * p * p + 4
    dev = inflate(
        np.sum(r * (np.abs(lin) + lin_rad), axis=1)
        + np.sum(rr * (np.abs(quad) + quad_rad), axis=(1, 2)),
        n_terms,
    )
    beta = c_spread = None
    if k > 1:
        b0 = np.abs(bm[:, :t, t]) + br[:, :t, t]
        bj = np.abs(gm[:, :, :t, t]) + gr[:, :, :t, t]
        bjl = np.abs(wm[:, :, :, :t, t]) + wr[:, :, :, :t, t]
        beta = inflate(
            np.sqrt(np.sum(b0 * b0, axis=-1))
            + np.sum(r * np.sqrt(np.sum(bj * bj, axis=-1)), axis=1)
            + np.sum(rr * np.sqrt(np.sum(bjl * bjl, axis=-1)), axis=(1, 2)),
            3 * k + n_terms,
        )
        cj = row_sum_norm(np.abs(gm[:, :, :t, :t]) + gr[:, :, :t, :t])
        cjl = row_sum_norm(np.abs(wm[:, :, :, :t, :t]) + wr[:, :, :, :t, :t])
        c_spread = inflate(np.sum(r * cj, axis=1) + np.sum(rr * cjl, axis=(1, 2)), n_terms)
    a_low = rdown(a0_lo - dev)
    base, floor, _, _ = top_entry_bound(bm, br, a0, a_low, beta, c_spread, f, phi, finite)
    return QuadParts(base, lin, lin_rad, quad, quad_rad, f, floor)


def lmax_upper_quadratic(c: Arr, g: Arr, w: Arr, r: Arr, phi: Arr) -> Arr:
    """Upper bound of ``sup_box lambda_max(C + sum d_j G_j + sum d_j d_l W_jl + R)``.

    Parameters are those of :func:`quadratic_parts`.

    Returns
    -------
    numpy.ndarray
        ``(N,)`` (inf where an input is not finite).
    """
    parts = quadratic_parts(c, g, w, r, phi)
    sup_q = box_quadratic_sup(parts.lin, parts.lin_rad, parts.quad, parts.quad_rad, r)
    top = rup(parts.base + sup_q)
    return np.where(np.isfinite(top), ostrowski_high(top, parts.f), np.inf)
