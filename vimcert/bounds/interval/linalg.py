"""Rigorous floating-point linear algebra for small symmetric matrices, batched.

Every function takes stacks of matrices (leading axes run over boxes) and returns bounds
that hold for the exact real matrices, not just for what numpy computes.

What makes it rigorous
----------------------
- **Products** (:func:`matmul_ball`): in round-to-nearest, a dot product of length ``k``
  satisfies ``|fl(x.y) - x.y| <= gamma_k |x|.|y|`` (``gamma_k = k u / (1 - k u)``,
  ``u = 2^-53``) whatever the summation order or FMA use, plus ``k`` times the underflow
  unit. Radii are computed from nonnegative terms, each rounded; a result of ``m``
  roundings of nonnegative numbers is at least ``(1 - u)^m`` times the exact value, so
  multiplying by :func:`inflate` ``(1 + 2 m u)`` and rounding up once more bounds it.
- **Eigenvalues of a float symmetric matrix** (:func:`float_sym_eig_bounds`): with ``V``
  from ``numpy.linalg.eigh``, ``B = V^T A V`` is enclosed by two ball products; Gershgorin
  discs of the enclosure bound the eigenvalues of ``B``, and ``min_i B_ii`` / ``max_i B_ii``
  (Rayleigh quotients) bound ``lambda_min(B)`` from above / ``lambda_max(B)`` from below.
  ``V`` is not exactly orthogonal, so Ostrowski's theorem is applied:
  ``lambda_k(B) = theta_k lambda_k(A)`` with ``theta_k`` in
  ``[lambda_min(V^T V), lambda_max(V^T V)]`` which lies in ``[1 - f, 1 + f]``, ``f`` a
  rigorous bound of ``||V^T V - I||_2`` (row sums of its enclosure).
- **Interval symmetric matrices** (:func:`interval_sym_eig_bounds`): for every symmetric
  ``M`` with ``|M - M_c| <= R`` entrywise, Weyl gives
  ``|lambda_k(M) - lambda_k(M_c)| <= ||M - M_c||_2 <= ||R||_2 = rho(R)`` (the spectral norm
  is monotone on nonnegative matrices), and ``rho(R)`` is bounded above by the
  Collatz-Wielandt quotient ``max_i (R x)_i / x_i`` for any positive ``x``
  (:func:`nonneg_spectral_radius_upper`; ``x`` from a few power iterations, so the bound is
  tight).
- **Spectral norms**: ``sup ||M||_2 <= ||M_c||_2 + rho(R)`` with
  ``||M_c||_2 = max(lambda_max(M_c), -lambda_min(M_c))``; for a block row
  ``W = [A_1 ... A_n]`` of symmetric intervals, ``||W_c||_2^2 = lambda_max(sum_i A_ic^2)``
  (enclosed by a ball product) and ``||W_R||_2^2 = rho(W_R W_R^T)``.

Examples
--------
>>> import numpy as np
>>> A = np.array([[[2.0, 1.0], [1.0, 2.0]]])
>>> (lmin_lo, lmin_hi), (lmax_lo, lmax_hi) = float_sym_eig_bounds(A)
>>> bool(lmin_lo[0] <= 1.0 <= lmin_hi[0] and lmax_lo[0] <= 3.0 <= lmax_hi[0])
True
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval.arith import gamma, rdown, rup
from vimcert.errors import SolverError

__all__ = [
    "float_sym_eig_bounds",
    "inflate",
    "inflate_factor",
    "interval_block_row_norm_upper",
    "interval_sym_eig_bounds",
    "interval_sym_eig_enclosure",
    "interval_sym_norm_upper",
    "matmul_ball",
    "nonneg_spectral_radius_upper",
    "orthogonality_defect",
    "ostrowski_high",
    "ostrowski_low",
    "radius_norm",
    "sym_from_upper",
]

Arr = NDArray[np.float64]
_U = 2.0**-53
_ETA = 1e-300  # far above k times the underflow unit for any k used here


def inflate(x: Arr, roundings: int) -> Arr:
    """Upper bound of the exact value of a nonnegative result after ``roundings`` roundings."""
    return rup(x * inflate_factor(roundings) + _ETA)


def inflate_factor(roundings: int) -> float:
    """The factor of :func:`inflate` (before its ``+ 1e-300`` and rounding up)."""
    return 1.0 + 2.0 * (roundings + 2) * _U


def matmul_ball(am: Arr, ar: Arr | None, bm: Arr, br: Arr | None) -> tuple[Arr, Arr]:
    """Enclose the product of two ball matrices ``<am, ar> @ <bm, br>``.

    Parameters
    ----------
    am, bm
        Midpoints, stacks of shape ``(..., p, k)`` and ``(..., k, q)``.
    ar, br
        Nonnegative radii of the same shapes, or None for point matrices.

    Returns
    -------
    tuple
        ``(cm, cr)``: every product ``A B`` with ``|A - am| <= ar``, ``|B - bm| <= br``
        satisfies ``|A B - cm| <= cr`` entrywise.
    """
    k = am.shape[-1]
    cm = am @ bm
    abs_a = np.abs(am)
    abs_b = np.abs(bm)
    rad = gamma(k + 1) * (abs_a @ abs_b)  # rounding of cm (computed with k+1 roundings)
    roundings = k + 3
    if br is not None:
        rad = rad + abs_a @ br
        roundings += k + 1
    if ar is not None:
        rad = rad + ar @ (abs_b + (br if br is not None else 0.0))
        roundings += k + 2
    return cm, inflate(rad, roundings)


def nonneg_spectral_radius_upper(r: Arr, iterations: int = 4) -> Arr:
    """Rigorous upper bound of the spectral radius of nonnegative square matrices.

    Parameters
    ----------
    r
        Stack ``(..., k, k)`` of entrywise nonnegative matrices.
    iterations
        Power iterations used to choose the positive test vector.

    Returns
    -------
    numpy.ndarray
        Shape ``(...)``; ``max_i (r x)_i / x_i``, rounded up.
    """
    k = r.shape[-1]
    x = np.ones(r.shape[:-1])
    for _ in range(iterations):
        y = np.einsum("...ij,...j->...i", r, x)
        scale = np.max(y, axis=-1, keepdims=True)
        scale = np.where(scale > 0, scale, 1.0)
        x = y / scale
        # Keep x strictly positive so that the quotient bound applies.
        x = np.maximum(x, 1e-6)
    y = np.einsum("...ij,...j->...i", r, x)
    y_up = inflate(y, k + 1)
    return rup(np.max(y_up / x, axis=-1))


def sym_from_upper(vals: Arr, k: int) -> Arr:
    """Symmetric ``(..., k, k)`` matrices from their upper triangles in row-major order."""
    iu = np.triu_indices(k)
    out = np.empty((*vals.shape[:-1], k, k))
    out[..., iu[0], iu[1]] = vals
    out[..., iu[1], iu[0]] = vals
    return out


def orthogonality_defect(v: Arr) -> Arr:
    """Rigorous upper bound ``f`` of ``||V^T V - I||_2`` for stacks of square ``V``.

    Raises :class:`SolverError` when ``f >= 1/2`` (``V`` is not nearly orthogonal).
    """
    k = v.shape[-1]
    gm, gr = matmul_ball(np.swapaxes(v, -1, -2), None, v, None)
    f_mat = np.abs(gm - np.eye(k)) + gr  # gm - I is exact near 1 (Sterbenz)
    # ||F||_2 <= sqrt(||F||_1 ||F||_inf) <= the larger of the two
    sums = np.maximum(
        np.max(np.sum(f_mat, axis=-1), axis=-1), np.max(np.sum(f_mat, axis=-2), axis=-1)
    )
    f = inflate(sums, k + 1)
    if np.any(f >= 0.5):
        raise SolverError("numpy", "eigenvectors far from orthogonal", "bounding eigenvalues")
    return f


def ostrowski_low(x: Arr, f: Arr) -> Arr:
    """Lower bound of ``x / theta`` over ``theta`` in ``[1 - f, 1 + f]``."""
    return rdown(np.where(x >= 0, x / rup(1.0 + f), x / rdown(1.0 - f)))


def ostrowski_high(x: Arr, f: Arr) -> Arr:
    """Upper bound of ``x / theta`` over ``theta`` in ``[1 - f, 1 + f]``."""
    return rup(np.where(x >= 0, x / rdown(1.0 - f), x / rup(1.0 + f)))


def float_sym_eig_bounds(a: Arr) -> tuple[tuple[Arr, Arr], tuple[Arr, Arr]]:
    """Rigorous enclosures of the extreme eigenvalues of exactly symmetric float matrices.

    Parameters
    ----------
    a
        Stack ``(..., k, k)`` of symmetric matrices (``a == swapaxes(a)`` exactly).

    Returns
    -------
    tuple
        ``((lmin_lo, lmin_hi), (lmax_lo, lmax_hi))`` with
        ``lmin_lo <= lambda_min(a) <= lmin_hi`` and ``lmax_lo <= lambda_max(a) <= lmax_hi``.
        Non-finite input gives infinite bounds.
    """
    shape = a.shape[:-2]
    k = a.shape[-1]
    finite = np.all(np.isfinite(a), axis=(-2, -1))
    a_safe = np.where(finite[..., None, None], a, 0.0)
    try:
        _, v = np.linalg.eigh(a_safe)
    except np.linalg.LinAlgError as exc:
        raise SolverError("numpy", str(exc), "bounding eigenvalues") from exc
    vt = np.swapaxes(v, -1, -2)
    pm, pr = matmul_ball(a_safe, None, v, None)
    bm, br = matmul_ball(vt, None, pm, pr)
    diag = np.diagonal(bm, axis1=-2, axis2=-1)
    diag_r = np.diagonal(br, axis1=-2, axis2=-1)
    off = np.where(np.eye(k, dtype=bool), 0.0, np.abs(bm) + br)
    off_sum = inflate(np.sum(off, axis=-1), k + 1)
    radius = rup(off_sum + diag_r)
    lb = np.min(rdown(diag - radius), axis=-1)
    ub = np.max(rup(diag + radius), axis=-1)
    lmin_hi_b = np.min(rup(diag + diag_r), axis=-1)
    lmax_lo_b = np.max(rdown(diag - diag_r), axis=-1)
    f = orthogonality_defect(v)

    def low(x: Arr) -> Arr:
        return ostrowski_low(x, f)

    def high(x: Arr) -> Arr:
        return ostrowski_high(x, f)

    out = (low(lb), high(lmin_hi_b)), (low(lmax_lo_b), high(ub))
    if not np.all(finite):
        inf = np.full(shape, np.inf)
        out = (
            (np.where(finite, out[0][0], -inf), np.where(finite, out[0][1], inf)),
            (np.where(finite, out[1][0], -inf), np.where(finite, out[1][1], inf)),
        )
    return out


def _centre_radius(lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Exactly symmetric midpoint and a radius covering ``[lo, hi]`` (itself symmetrised)."""
    lo = np.maximum(lo, np.swapaxes(lo, -1, -2))
    hi = np.minimum(hi, np.swapaxes(hi, -1, -2))
    finite = np.isfinite(lo) & np.isfinite(hi)
    mid = np.where(finite, lo + 0.5 * (hi - lo), 0.0)
    rad = np.where(finite, np.maximum(rup(hi - mid), rup(mid - lo)), np.inf)
    return mid, rad


def interval_sym_eig_enclosure(lo: Arr, hi: Arr) -> tuple[tuple[Arr, Arr], tuple[Arr, Arr]]:
    """Enclosures of ``lambda_min`` and ``lambda_max`` valid for every matrix of the set.

    Parameters
    ----------
    lo, hi
        Stacks ``(..., k, k)``; the set is the symmetric matrices between them.

    Returns
    -------
    tuple
        ``((lmin_lo, lmin_hi), (lmax_lo, lmax_hi))``: for every symmetric ``M`` with
        ``lo <= M <= hi``, ``lmin_lo <= lambda_min(M) <= lmin_hi`` and likewise for
        ``lambda_max``.
    """
    mid, rad = _centre_radius(lo, hi)
    (a, b), (c, d) = float_sym_eig_bounds(mid)
    rho = radius_norm(rad)
    return (rdown(a - rho), rup(b + rho)), (rdown(c - rho), rup(d + rho))


def interval_sym_eig_bounds(lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Lower bound of ``lambda_min`` and upper bound of ``lambda_max`` over interval matrices.

    Parameters
    ----------
    lo, hi
        Stacks ``(..., k, k)``; the set is the symmetric matrices between them.

    Returns
    -------
    tuple
        ``(lmin_lower, lmax_upper)``, shape ``(...)``.
    """
    (lmin_lo, _), (_, lmax_hi) = interval_sym_eig_enclosure(lo, hi)
    return lmin_lo, lmax_hi


def radius_norm(rad: Arr) -> Arr:
    """Upper bound of ``||R||_2`` for entrywise nonnegative radii (inf when not finite)."""
    finite = np.all(np.isfinite(rad), axis=(-2, -1))
    rho = nonneg_spectral_radius_upper(np.where(np.isfinite(rad), rad, 0.0))
    return np.where(finite, rho, np.inf)


def interval_sym_norm_upper(lo: Arr, hi: Arr) -> Arr:
    """Upper bound of ``||M||_2`` over the symmetric matrices between ``lo`` and ``hi``."""
    mid, rad = _centre_radius(lo, hi)
    (lmin_lo, _), (_, lmax_hi) = float_sym_eig_bounds(mid)
    return rup(np.maximum(lmax_hi, -lmin_lo) + radius_norm(rad))


def interval_block_row_norm_upper(lo: Arr, hi: Arr) -> Arr:
    """Upper bound of ``||[A_1 ... A_m]||_2`` over symmetric interval blocks.

    Parameters
    ----------
    lo, hi
        Stacks ``(..., m, k, k)``: block ``i`` is ``A_i``.

    Returns
    -------
    numpy.ndarray
        Shape ``(...)``. Bounds ``sup_u ||sum_i u_i A_i||_2 / ||u||`` too.
    """
    mid, rad = _centre_radius(lo, hi)
    m, k = mid.shape[-3], mid.shape[-1]
    # W = [A_1 ... A_m] is k x (m k); W W^T = sum_i A_i A_i^T.
    w = np.concatenate([mid[..., i, :, :] for i in range(m)], axis=-1)
    wr = np.concatenate([rad[..., i, :, :] for i in range(m)], axis=-1)
    finite = np.all(np.isfinite(wr), axis=(-2, -1))
    wr = np.where(np.isfinite(wr), wr, 0.0)
    sm, sr = matmul_ball(w, None, np.swapaxes(w, -1, -2), None)
    smax = interval_sym_eig_bounds(rdown(sm - sr), rup(sm + sr))[1]
    centre = rup(np.sqrt(np.maximum(smax, 0.0)))
    rr = inflate(wr @ np.swapaxes(wr, -1, -2), m * k + 1)
    spread = rup(np.sqrt(nonneg_spectral_radius_upper(rr)))
    return np.where(finite, rup(centre + spread), np.inf)
