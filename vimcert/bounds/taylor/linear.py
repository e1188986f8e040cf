"""Second-order upper bounds of ``lambda_max`` of a linearised symmetric matrix over a box.

Setting: ``A(d) = C + sum_j d_j G_j + R(d)`` for ``|d_j| <= r_j``, with ``C`` and ``G_j``
exactly symmetric float matrices and ``||R(d)||_2 <= phi`` (from
:meth:`vimcert.bounds.sx.symmetric.SymStackEnclosure.linearise`). Weyl's bound
``lambda_max(C) + sum_j r_j ||G_j|| + phi`` is only first order in the box width; this
module is second order, so branch and bound needs a bounded number of boxes per level near
a non-degenerate maximum.

What makes it rigorous
----------------------
With ``V`` from ``eigh(C)`` (top eigenvector last), ``M(d) = V^T (C + sum_j d_j G_j) V`` is
enclosed by ball products (:func:`~vimcert.bounds.interval.linalg.matmul_ball`). Split ``M`` into the
top entry ``a(d)``, the column ``b(d)`` below it and the rest block ``M_rr(d)``. For a unit
``x = (x_t, x_r)``: ``x^T M x <= a x_t^2 + 2 |x_t| ||b|| ||x_r|| + c ||x_r||^2`` with
``c >= lambda_max(M_rr)``, so ``lambda_max(M) <= lambda_max([[a, beta], [beta, c]])
= a + h(a - c, beta)`` with ``h(g, beta) = -g/2 + sqrt(g^2/4 + beta^2)``, which increases
with ``beta`` and decreases with ``g``. Hence over the box

``lambda_max(M(d)) <= a(d) + h(g_min, beta_max)``,

``a(d) <= a_0 + sum_j d_j a_j`` is linear (kept exact so sums over several matrices can
share it), ``beta_max <= ||b_0|| + sum_j r_j ||b_j||`` and ``c_max`` by Gershgorin and row
sums. Then ``lambda_max(V^T A V) <= ... + ||V||^2 phi`` and Ostrowski
(``lambda(V^T A V) = theta lambda(A)``, ``theta`` in ``[1 - f, 1 + f]``) returns to ``A``.
``h`` is ``beta^2 / (g/2 + sqrt(g^2/4 + beta^2))`` for ``g > 0`` (second order) and at most
``|g| + beta`` otherwise; all its operations act on nonnegative numbers and the result is
inflated by a relative 1e-12, far above their rounding.

Examples
--------
>>> import numpy as np
>>> C = np.diag([1.0, 3.0])[None]; G = np.array([[[[0.0, 1.0], [1.0, 0.0]]]])
>>> parts = lmax_parts(C, G, np.array([[0.1]]), np.zeros(1))
>>> exact = 2.0 + np.sqrt(1.0 + 0.01)        # lambda_max of [[1, .1], [.1, 3]]
>>> bool(exact <= lmax_upper(parts, np.array([[0.1]]))[0] <= exact + 1e-2)
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval.arith import rdown, rup
from vimcert.bounds.interval.linalg import (
    inflate,
    matmul_ball,
    orthogonality_defect,
    ostrowski_high,
    ostrowski_low,
)
from vimcert.errors import SolverError

__all__ = [
    "LmaxParts",
    "Rotated",
    "lmax_parts",
    "lmax_upper",
    "parts_from",
    "rotate",
    "row_sum_norm",
    "top_entry_bound",
]

Arr = NDArray[np.float64]
_REL = 1e-12


@dataclass(frozen=True)
class LmaxParts:
    """``lambda_max(V^T A(d) V) <= base + sum_j d_j lin_j + sum_j |d_j| lin_rad_j``.

    Attributes
    ----------
    base
        ``(...)``: top entry, curvature term ``h`` and remainder.
    lin, lin_rad
        ``(..., n)``: the linear coefficients of the top entry and their radii.
    f
        ``(...)``: orthogonality defect of ``V`` (for the Ostrowski step).
    weyl
        ``(...)``: first-order (Weyl) upper bound of ``sup_box lambda_max(A)``, already
        mapped back to ``A``; better than the second-order bound on wide boxes.
    floor
        ``(...)``: lower bound of ``inf_box lambda_max(A)`` (from the top entry).
    """

    base: Arr
    lin: Arr
    lin_rad: Arr
    f: Arr
    weyl: Arr
    floor: Arr


def row_sum_norm(mag: Arr) -> Arr:
    """Upper bound of the spectral norm of symmetric matrices with entry magnitudes ``mag``."""
    k = mag.shape[-1]
    return inflate(np.max(np.sum(mag, axis=-1), axis=-1), k + 1)


@dataclass(frozen=True)
class Rotated:
    """Ball enclosures of ``B = V^T C V`` and ``V^T G_j V`` and the defect of ``V``."""

    bm: Arr
    br: Arr
    gm: Arr
    gr: Arr
    f: Arr
    finite: NDArray[np.bool_]

    def negated(self) -> Rotated:
        """The rotation of ``(-C, -G)`` by ``V`` with reversed columns (no new products)."""
        rev = (Ellipsis, slice(None, None, -1), slice(None, None, -1))
        return Rotated(
            bm=-self.bm[rev],
            br=self.br[rev],
            gm=-self.gm[rev],
            gr=self.gr[rev],
            f=self.f,
            finite=self.finite,
        )


def rotate(c: Arr, g: Arr, v: Arr | None = None) -> Rotated:
    """Rotate ``C`` and ``G_j`` into the (float) eigenbasis of ``C``, rigorously enclosed.

    Parameters
    ----------
    c
        ``(N, k, k)`` exactly symmetric float matrices.
    g
        ``(N, n, k, k)`` exactly symmetric float matrices.
    v
        Eigenvectors of ``c`` in ascending eigenvalue order, when already known (any
        nearly orthogonal matrix is valid; a poor one only loosens the bound).
    """
    k = c.shape[-1]
    finite = np.all(np.isfinite(c), axis=(-2, -1)) & np.all(np.isfinite(g), axis=(-3, -2, -1))
    c = np.where(finite[:, None, None], c, 0.0)
    g = np.where(finite[:, None, None, None], g, 0.0)
    if v is None:
        try:
            _, v = np.linalg.eigh(c)
        except np.linalg.LinAlgError as exc:
            raise SolverError("numpy", str(exc), "bounding eigenvalues") from exc
    v = np.where(finite[:, None, None], v, np.eye(k))
    vt = np.swapaxes(v, -1, -2)
    bm, br = matmul_ball(vt, None, *matmul_ball(c, None, v, None))
    gm, gr = matmul_ball(vt[:, None], None, *matmul_ball(g, None, v[:, None], None))
    return Rotated(bm=bm, br=br, gm=gm, gr=gr, f=orthogonality_defect(v), finite=finite)


def lmax_parts(c: Arr, g: Arr, r: Arr, phi: Arr, v: Arr | None = None) -> LmaxParts:
    """Second-order pieces of a ``lambda_max`` bound of ``C + sum_j d_j G_j + R``.

    Parameters
    ----------
    c, g, v
        As for :func:`rotate`.
    r
        ``(N, n)`` half-widths, ``|d_j| <= r_j``.
    phi
        ``(N,)`` bounds of ``||R||_2``.

    Returns
    -------
    LmaxParts
    """
    return parts_from(rotate(c, g, v), r, phi)


def top_entry_bound(
    bm: Arr,
    br: Arr,
    a0: Arr,
    a_low: Arr,
    beta: Arr | None,
    c_spread: Arr | None,
    f: Arr,
    phi: Arr,
    finite: NDArray[np.bool_],
) -> tuple[Arr, Arr, Arr, Arr]:
    """The rigorous eigenvalue step of every model: ``lambda_max <= a(d) + h(g_min, beta_max)``.

    With ``M = V^T A V`` split into its top entry ``a``, the column ``b`` below it and the
    rest block (module docstring), this takes bounds over the box of each piece and returns
    the constant part of the bound, ``a_0 + h + ||V||^2 phi``, to which the caller adds the
    top entry's variation (linear in :mod:`vimcert.bounds.taylor.linear`, quadratic in
    :mod:`vimcert.bounds.taylor.quadratic`) before the Ostrowski step.

    Parameters
    ----------
    bm, br
        ``(N, k, k)`` ball enclosure of ``V^T C V`` (top eigenvector last).
    a0
        ``(N,)`` upper bound of the top entry at the centre.
    a_low
        ``(N,)`` lower bound of the top entry over the box.
    beta
        ``(N,)`` upper bound of ``||b(d)||`` over the box (None when ``k == 1``).
    c_spread
        ``(N,)`` upper bound of how far ``lambda_max`` of the rest block moves over the
        box from its centre (None when ``k == 1``).
    f
        ``(N,)`` orthogonality defect of ``V``.
    phi
        ``(N,)`` bounds of ``||R||_2``.
    finite
        ``(N,)`` which problems had finite inputs (the others get infinite bounds).

    Returns
    -------
    tuple
        ``(base, floor, psi, c0)``: the constant part of the bound (inf where not
        finite), a lower bound of ``inf_box lambda_max(A)`` (already mapped back to ``A``),
        the remainder's share ``psi >= ||V||^2 phi`` and the Gershgorin bound ``c0`` of
        ``lambda_max`` of the rest block at the centre (-inf when ``k == 1``).
    """
    k = bm.shape[-1]
    t = k - 1
    if beta is not None and c_spread is not None and k > 1:
        rest_mag = np.where(np.eye(t, dtype=bool), 0.0, np.abs(bm[:, :t, :t]) + br[:, :t, :t])
        diag = np.diagonal(bm[:, :t, :t], axis1=-2, axis2=-1)
        diag_r = np.diagonal(br[:, :t, :t], axis1=-2, axis2=-1)
        gersh = rup(inflate(np.sum(rest_mag, axis=-1), t + 1) + diag_r)
        c0 = np.max(rup(diag + gersh), axis=-1)
        c_max = rup(c0 + c_spread)
        gap = rdown(a_low - c_max)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            root = np.sqrt(0.25 * gap * gap + beta * beta)
            h_pos = beta * beta / (0.5 * gap + root)
        h = np.where(gap > 0, h_pos, np.abs(gap) + beta)
        h = np.where(beta > 0, h, np.where(gap > 0, 0.0, np.abs(gap)))
        h = rup(h * (1.0 + _REL) + np.finfo(np.float64).tiny)
    else:
        h = np.zeros(bm.shape[0])
        c0 = np.full(bm.shape[0], -np.inf)
    psi = rup(rup(1.0 + f) * phi)
    base = np.where(finite, rup(rup(a0 + h) + psi), np.inf)
    floor = np.where(finite, ostrowski_low(rdown(a_low - psi), f), -np.inf)
    return base, floor, psi, c0


def parts_from(rot: Rotated, r: Arr, phi: Arr) -> LmaxParts:
    """:func:`lmax_parts` from an already rotated problem (see :meth:`Rotated.negated`)."""
    bm, br, gm, gr, f, finite = rot.bm, rot.br, rot.gm, rot.gr, rot.f, rot.finite
    k = bm.shape[-1]
    t = k - 1
    a0 = rup(bm[:, t, t] + br[:, t, t])
    a0_lo = rdown(bm[:, t, t] - br[:, t, t])
    lin = gm[:, :, t, t]
    lin_rad = gr[:, :, t, t]
    dev = inflate(np.sum(r * (np.abs(lin) + lin_rad), axis=1), 2 * r.shape[1] + 2)
    a_low = rdown(a0_lo - dev)
    beta = c_spread = None
    if k > 1:
        b0 = np.abs(bm[:, :t, t]) + br[:, :t, t]
        bj = np.abs(gm[:, :, :t, t]) + gr[:, :, :t, t]
        beta = inflate(
            np.sqrt(np.sum(b0 * b0, axis=-1)) + np.sum(r * np.sqrt(np.sum(bj * bj, axis=-1)), 1),
            3 * k + 2 * r.shape[1] + 4,
        )
        cj = row_sum_norm(np.abs(gm[:, :, :t, :t]) + gr[:, :, :t, :t])
        c_spread = inflate(np.sum(r * cj, axis=1), 2 * r.shape[1] + 2)
    base, floor, psi, c0 = top_entry_bound(bm, br, a0, a_low, beta, c_spread, f, phi, finite)
    if k > 1:
        top_disc = rup(a0 + inflate(np.sum(b0, axis=-1), k + 1))
        centre_max = np.maximum(top_disc, c0)
    else:
        centre_max = a0
    spread = row_sum_norm(np.abs(gm) + gr)  # (N, n) norms of V^T G_j V
    weyl_v = rup(rup(centre_max + inflate(np.sum(r * spread, axis=1), 2 * r.shape[1] + 2)) + psi)
    weyl = np.where(finite, ostrowski_high(weyl_v, f), np.inf)
    return LmaxParts(base=base, lin=lin, lin_rad=lin_rad, f=f, weyl=weyl, floor=floor)


def lmax_upper(parts: LmaxParts, r: Arr) -> Arr:
    """Upper bound of ``sup_box lambda_max(A)`` from :func:`lmax_parts` (``(N,)``)."""
    n = r.shape[1]
    slope = inflate(np.sum(r * (np.abs(parts.lin) + parts.lin_rad), axis=1), 2 * n + 2)
    return np.minimum(ostrowski_high(rup(parts.base + slope), parts.f), parts.weyl)
