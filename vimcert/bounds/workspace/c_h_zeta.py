"""The workspace quantities of the paper, as (bound, value) pairs for branch and bound.

- ``c_H = sup_q sum_i ||dH/dq_i(q)||_2`` (Eq. 36/37);
- ``zeta = sup_q sup_u ||sum_i u_i dH/dq_i(q)||_2 / ||u||`` (= sup ||Hdot|| / ||qdot||).

Certified sides, chosen per box by :func:`by_width`:

- wide boxes (first order): centred interval enclosures of the ``dH/dq_i``, then
  :func:`~vimcert.bounds.interval.linalg.interval_sym_norm_upper` per matrix (c_H, summed with
  upward rounding) or :func:`~vimcert.bounds.interval.linalg.interval_block_row_norm_upper` of the
  block row ``[dH/dq_1 ... dH/dq_n]`` (zeta; ``||sum_i u_i A_i|| <= ||[A_1 ... A_n]||_2
  ||u||``);
- narrow boxes (second order): Taylor forms with rigorous remainders
  (:meth:`~vimcert.bounds.sx.symmetric.SymStackEnclosure.linearise`) and the second-order
  ``lambda_max`` bounds of :mod:`vimcert.bounds.taylor.linear`: for c_H on ``+-A_i`` with the
  linear terms of the dominant sides summed before their supremum is taken (so the bound
  is second order at a stationary point of the sum), for zeta on ``S = sum_i A_i^2``.

Sampled sides: the float value at a point. For zeta the inner supremum over ``u`` uses
``||S|| = max_x |x^T S x|`` for symmetric ``S``: alternate ``x`` = dominant eigenvector of
``sum_i u_i A_i`` and ``u`` = the normalised vector ``(x^T A_i x)_i``, which never
decreases ``|x^T S(u) x|``; the value reported is ``||S(u)||_2`` at the final ``u``, so it
is attained.

Examples
--------
>>> import numpy as np
>>> a = np.zeros((1, 2, 2, 2)); a[0, 1] = [[1.0, 0.0], [0.0, -2.0]]
>>> val, u = zeta_point(a)
>>> float(np.round(val[0], 12)), np.abs(u[0]).round(6).tolist()
(2.0, [0.0, 1.0])
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval.arith import rup
from vimcert.bounds.interval.gram import gram_norm_upper
from vimcert.bounds.interval.linalg import (
    inflate,
    interval_block_row_norm_upper,
    interval_sym_norm_upper,
    matmul_ball,
    ostrowski_high,
    radius_norm,
)
from vimcert.bounds.sx.stack import StackEnclosure
from vimcert.bounds.sx.symmetric import SymLinearisation
from vimcert.bounds.taylor.linear import LmaxParts, lmax_upper, parts_from, rotate, row_sum_norm
from vimcert.bounds.taylor.quadratic import (
    box_quadratic_sup,
    lmax_upper_quadratic,
    parts_from_rotated,
    rotate_quadratic,
)
from vimcert.bounds.workspace.model_order import (
    ORDER_TUNING,
    RESOLVED,
    by_width,
    quadratises,
)
from vimcert.errors import SolverError, WorkspaceError

__all__ = [
    "c_h_bound",
    "c_h_value",
    "signed_parts",
    "zeta_bound",
    "zeta_point",
    "zeta_value",
]

Arr = NDArray[np.float64]


def _sym_norms(mats: Arr) -> Arr:
    """Spectral norms of symmetric matrices ``(..., k, k)`` (NaN where not finite)."""
    ok = np.all(np.isfinite(mats), axis=(-2, -1))
    out = np.full(mats.shape[:-2], np.nan)
    if np.any(ok):
        out[ok] = np.max(np.abs(np.linalg.eigvalsh(mats[ok])), axis=-1)
    return out


def _flat(x: Arr, lead: int) -> Arr:
    """Merge the first ``lead`` axes."""
    return x.reshape(-1, *x.shape[lead:])


def signed_parts(lin: SymLinearisation) -> tuple[LmaxParts, LmaxParts, Arr]:
    """:func:`lmax_parts` of ``+A_i`` and ``-A_i`` for every box and matrix (one ``eigh``).

    Returns the two parts (flattened over ``(N, m)``) and the remainder norms ``(N, m)``.
    """
    n_box, m = lin.value.shape[0], lin.value.shape[1]
    c = _flat(lin.value, 2)
    g = _flat(lin.jac, 2)
    r = np.repeat(lin.half, m, axis=0)
    phi = radius_norm(_flat(lin.rem, 2))
    finite = np.all(np.isfinite(c), axis=(-2, -1))
    try:
        _, v = np.linalg.eigh(np.where(finite[:, None, None], c, 0.0))
    except np.linalg.LinAlgError as exc:
        raise SolverError("numpy", str(exc), "bounding eigenvalues") from exc
    rot = rotate(c, g, v)
    plus = parts_from(rot, r, phi)
    minus = parts_from(rot.negated(), r, phi)
    return plus, minus, phi.reshape(n_box, m)


def c_h_bound(enc: StackEnclosure, lo: Arr, hi: Arr, order: str = "first") -> tuple[Arr, Arr]:
    """Certified upper bounds of ``sum_i ||A_i(q)||_2`` over boxes, and split scores.

    ``order``: a resolved order (:data:`RESOLVED`; see :func:`~vimcert.bounds.workspace.model_order.resolve_order`).
    """
    return _by_order(enc, lo, hi, order, c_h_bound_first, c_h_bound_second, c_h_bound_quadratic)


def _by_order(
    enc: StackEnclosure,
    lo: Arr,
    hi: Arr,
    order: str,
    first: Callable[[StackEnclosure, Arr, Arr], tuple[Arr, Arr]],
    second: Callable[[StackEnclosure, Arr, Arr], tuple[Arr, Arr]],
    quadratic: Callable[..., tuple[Arr, Arr]],
) -> tuple[Arr, Arr]:
    """The per-box bound of ``order``: ``first`` on wide boxes and ``second`` (first-order
    Taylor forms) on narrow ones; with ``"second"`` :func:`_with_quadratic`."""

    def first_order(a: Arr, b: Arr) -> tuple[Arr, Arr]:
        return by_width(
            a,
            b,
            lambda x, y: first(enc, x, y),
            lambda x, y: second(enc, x, y),
            enc.relevant,
            getattr(enc, "wide", None),
        )

    if order not in RESOLVED:
        raise WorkspaceError(f"resolved order must be one of {', '.join(RESOLVED)}, not {order!r}")
    if order == "first" or not quadratises(enc):
        return first_order(lo, hi)
    return _with_quadratic(enc, lo, hi, first, quadratic)


def c_h_bound_first(enc: StackEnclosure, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """First-order bound: centred interval matrices, ``||A|| <= ||A_c|| + rho(R)`` each."""
    mlo, mhi, score = enc.enclose(lo, hi)
    norms = interval_sym_norm_upper(mlo, mhi)
    return inflate(np.sum(norms, axis=1), norms.shape[1] + 1), score


def c_h_bound_second(enc: StackEnclosure, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Second-order upper bounds of ``sum_i ||A_i(q)||_2`` over boxes, and split scores.

    Per matrix, ``||A_i|| = max(lambda_max(A_i), lambda_max(-A_i))``. Where one side is
    proven dominant over the box (its floor above the other side's bound), the linear
    terms of the dominant sides are summed before taking their supremum over the box, so
    the bound of the sum is second order at a stationary point of the sum; otherwise
    each matrix contributes its own bound.
    """
    lin = enc.linearise(lo, hi)
    n_box, m = lin.value.shape[0], lin.value.shape[1]
    plus, minus, _ = signed_parts(lin)
    r_rep = np.repeat(lin.half, m, axis=0)
    up_p = lmax_upper(plus, r_rep).reshape(n_box, m)
    up_m = lmax_upper(minus, r_rep).reshape(n_box, m)
    each = np.maximum(up_p, up_m)
    dom_p = plus.floor.reshape(n_box, m) >= up_m
    dom_m = ~dom_p & (minus.floor.reshape(n_box, m) >= up_p)
    dom = dom_p | dom_m
    n = lin.half.shape[1]

    def pick(a: Arr, b: Arr) -> Arr:
        shape = (n_box, m, *a.shape[1:])
        return np.where(
            dom_p.reshape(n_box, m, *([1] * (a.ndim - 1))), a.reshape(shape), b.reshape(shape)
        )

    base = np.where(dom, pick(plus.base, minus.base), 0.0)
    lin_c = np.where(dom[..., None], pick(plus.lin, minus.lin), 0.0)
    lin_r = np.where(dom[..., None], pick(plus.lin_rad, minus.lin_rad), 0.0)
    lin_sum = np.sum(lin_c, axis=1)
    lin_err = inflate(np.sum(np.abs(lin_c), axis=1), m + 1) * (2.0 * (m + 2) * 2.0**-53)
    slope = inflate(
        np.sum(lin.half * (np.abs(lin_sum) + rup(np.sum(lin_r, axis=1) + lin_err)), axis=1),
        2 * n + 2,
    )
    f = np.max(np.maximum(plus.f, minus.f).reshape(n_box, m), axis=1)
    joint = ostrowski_high(rup(inflate(np.sum(base, axis=1), m + 1) + slope), f)
    rest = inflate(np.sum(np.where(dom, 0.0, each), axis=1), m + 1)
    total = rup(joint + rest)
    separate = inflate(np.sum(each, axis=1), m + 1)
    return np.minimum(total, separate), lin.score


def c_h_bound_quadratic(
    enc: StackEnclosure, lo: Arr, hi: Arr, expand_max: float = float("inf")
) -> tuple[Arr, Arr]:
    """:func:`c_h_bound_second` on second-order models (third-order remainders).

    Per matrix ``+-A_i = +-(C_i + L_i(d) + W_i(d)) + E_i`` with ``W_i = 1/2 sum d_j d_l
    H_ijl`` (:meth:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure.quadratise`) and
    :func:`~vimcert.bounds.taylor.quadratic.quadratic_parts`; where a side is proven dominant over
    the box, the quadratic top entries of the dominant sides are summed before one
    supremum over the box (:func:`~vimcert.bounds.taylor.quadratic.box_quadratic_sup`), the rest
    adds its own bounds. Variables wider than ``expand_max`` are held as intervals.
    """
    qm = enc.quadratise(lo, hi, expand_max)  # type: ignore[attr-defined]
    c, g, w, half = qm.value, qm.jac, 0.5 * qm.hess, qm.half  # 0.5: exact
    n_box, m = c.shape[0], c.shape[1]
    if m == 0:
        return np.zeros(n_box), qm.score
    r_rep = np.repeat(half, m, axis=0)
    phi = radius_norm(_flat(qm.rem, 2))
    rot = rotate_quadratic(_flat(c, 2), _flat(g, 2), _flat(w, 2))  # -A_i: reversed
    sides = [parts_from_rotated(x, r_rep, phi) for x in (rot, rot.negated())]
    ups = [
        np.where(
            np.isfinite(
                t := rup(s.base + box_quadratic_sup(s.lin, s.lin_rad, s.quad, s.quad_rad, r_rep))
            ),
            ostrowski_high(t, s.f),
            np.inf,
        ).reshape(n_box, m)
        for s in sides
    ]
    plus, minus = sides
    each = np.maximum(ups[0], ups[1])
    dom_p = plus.floor.reshape(n_box, m) >= ups[1]
    dom_m = ~dom_p & (minus.floor.reshape(n_box, m) >= ups[0])
    dom = dom_p | dom_m

    def pick(name: str) -> Arr:
        a_p, a_m = getattr(plus, name), getattr(minus, name)
        shape = (n_box, m, *a_p.shape[1:])
        sel = dom_p.reshape(n_box, m, *([1] * (a_p.ndim - 1)))
        keep = dom.reshape(n_box, m, *([1] * (a_p.ndim - 1)))
        return np.where(keep, np.where(sel, a_p.reshape(shape), a_m.reshape(shape)), 0.0)

    base, lin, lin_rad = pick("base"), pick("lin"), pick("lin_rad")
    quad, quad_rad = pick("quad"), pick("quad_rad")
    lin_sum = np.sum(lin, axis=1)
    quad_sum = np.sum(quad, axis=1)
    # float sums: their rounding joins the radii
    lin_rad_sum = inflate(
        np.sum(lin_rad, axis=1) + np.sum(np.abs(lin), axis=1) * (2.0 * (m + 2) * 2.0**-53), m + 2
    )
    quad_rad_sum = inflate(
        np.sum(quad_rad, axis=1) + np.sum(np.abs(quad), axis=1) * (2.0 * (m + 2) * 2.0**-53), m + 2
    )
    sup_q = box_quadratic_sup(lin_sum, lin_rad_sum, quad_sum, quad_rad_sum, half)
    f = np.max(np.maximum(plus.f, minus.f).reshape(n_box, m), axis=1)
    joint = ostrowski_high(rup(inflate(np.sum(base, axis=1), m + 1) + sup_q), f)
    rest = inflate(np.sum(np.where(dom, 0.0, each), axis=1), m + 1)
    total = rup(joint + rest)
    separate = inflate(np.sum(each, axis=1), m + 1)
    return np.minimum(total, separate), qm.score


def c_h_value(enc: StackEnclosure, x: Arr) -> Arr:
    """``sum_i ||A_i(q)||_2`` at the rows of ``x``."""
    return np.sum(_sym_norms(enc.points(x)), axis=-1)


def zeta_bound(enc: StackEnclosure, lo: Arr, hi: Arr, order: str = "first") -> tuple[Arr, Arr]:
    """Certified upper bounds of ``sup_u ||sum_i u_i A_i(q)|| / ||u||`` over boxes.

    ``order``: as for :func:`c_h_bound`.
    """
    return _by_order(enc, lo, hi, order, zeta_bound_first, zeta_bound_second, zeta_bound_quadratic)


def _with_quadratic(
    enc: StackEnclosure,
    lo: Arr,
    hi: Arr,
    first: Callable[[StackEnclosure, Arr, Arr], tuple[Arr, Arr]],
    quadratic: Callable[..., tuple[Arr, Arr]],
) -> tuple[Arr, Arr]:
    """``quadratic`` below ``quad_only``, ``first`` above ``quad_first``, else the smaller of the two.

    The widths are those of :data:`~vimcert.bounds.workspace.model_order.ORDER_TUNING`.
    """

    def both(a: Arr, b: Arr) -> tuple[Arr, Arr]:
        f_val, f_score = first(enc, a, b)
        q_val, q_score = quadratic(enc, a, b, ORDER_TUNING.quad_hold)
        # split by the scores of the bound that is used; the variables the model holds as
        # intervals keep the first-order scores
        held = (b - a) > 2.0 * ORDER_TUNING.quad_hold
        q_score = np.where(held, f_score, q_score)
        return np.minimum(f_val, q_val), np.where((q_val < f_val)[:, None], q_score, f_score)

    def wide(a: Arr, b: Arr) -> tuple[Arr, Arr]:
        # above quad_first the model holds nearly every variable: first order alone
        return by_width(
            a, b, lambda x, y: first(enc, x, y), both, enc.relevant, ORDER_TUNING.quad_first
        )

    wide_fn = wide if ORDER_TUNING.quad_both else (lambda a, b: first(enc, a, b))
    return by_width(
        lo, hi, wide_fn, lambda a, b: quadratic(enc, a, b), enc.relevant, ORDER_TUNING.quad_only
    )


def zeta_bound_first(enc: StackEnclosure, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """First-order bound: the smaller of ``||[A_1 ... A_m]||_2`` and the Frobenius-Gram
    bound (:mod:`vimcert.bounds.interval.gram`) of centred interval matrices."""
    mlo, mhi, score = enc.enclose(lo, hi)
    return np.minimum(interval_block_row_norm_upper(mlo, mhi), gram_norm_upper(mlo, mhi)), score


def _sym_ball(mid: Arr, rad: Arr) -> tuple[Arr, Arr]:
    """Mirror the upper triangle (exactly symmetric midpoint), widening the radius to cover."""
    k = mid.shape[-1]
    upper = np.triu(np.ones((k, k), dtype=bool))
    sym = np.where(upper, mid, np.swapaxes(mid, -1, -2))
    return sym, rup(rad + rup(np.abs(mid - sym)))


def zeta_bound_second(enc: StackEnclosure, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Second-order bound of ``||[A_1 ... A_m]||_2 = sqrt(lambda_max(S))``, ``S = sum_i A_i^2``.

    With ``A_i = C_i + L_i(d) + E_i`` (:meth:`SymStackEnclosure.linearise`),
    ``S = sum_i C_i^2 + sum_j d_j sum_i (C_i G_ij + G_ij C_i) + R`` where
    ``R = sum_i (C_i E_i + E_i C_i + (L_i + E_i)^2)``, so
    ``||R|| <= sum_i 2 ||C_i|| e_i + (l_i + e_i)^2`` with ``e_i >= ||E_i||`` and
    ``l_i >= sup ||L_i||``; the float products are ball-enclosed and their radii join ``R``.
    Then :func:`~vimcert.bounds.taylor.linear.lmax_parts` bounds ``lambda_max(S)`` over the box.
    """
    lin = enc.linearise(lo, hi)
    c, g, half = lin.value, lin.jac, lin.half  # (N,m,k,k), (N,m,n,k,k), (N,n)
    n_box, m = c.shape[0], c.shape[1]
    n = half.shape[1]
    e = radius_norm(_flat(lin.rem, 2)).reshape(n_box, m)
    g_norm = row_sum_norm(np.abs(g))  # (N, m, n)
    ell = inflate(np.sum(half[:, None, :] * g_norm, axis=2), 2 * n + 2)
    c_norm = row_sum_norm(np.abs(c))  # (N, m)
    w = np.concatenate([c[:, i] for i in range(m)], axis=-1)  # (N, k, m k)
    sm, sr = matmul_ball(w, None, np.swapaxes(w, -1, -2), None)
    s_c, s_r = _sym_ball(sm, sr)
    pm, pr = matmul_ball(c[:, :, None], None, g, None)  # C_i G_ij: (N, m, n, k, k)
    both = pm + np.swapaxes(pm, -1, -2)  # exactly symmetric
    both_r = rup(pr + np.swapaxes(pr, -1, -2)) + inflate(np.abs(both), 1) * 2.0**-52
    deriv = np.sum(both, axis=1)  # (N, n, k, k), still exactly symmetric
    deriv_r = inflate(np.sum(both_r, axis=1), m + 1) + inflate(
        np.sum(np.abs(both), axis=1), m + 1
    ) * (m * 2.0**-52)
    rem = (
        radius_norm(s_r)
        + np.sum(half * radius_norm(deriv_r), axis=1)
        + np.sum(2.0 * c_norm * e + (ell + e) ** 2, axis=1)
    )
    phi = inflate(rem, 4 * m + 2 * n + 8)
    parts = parts_from(rotate(s_c, deriv), half, phi)
    s_max = lmax_upper(parts, half)
    return rup(np.sqrt(np.maximum(s_max, 0.0))), lin.score


def zeta_bound_quadratic(
    enc: StackEnclosure, lo: Arr, hi: Arr, expand_max: float = float("inf")
) -> tuple[Arr, Arr]:
    """Third-order-remainder bound of ``||[A_1 ... A_m]||_2 = sqrt(lambda_max(S))``.

    With the second-order models ``A_i = C_i + L_i(d) + W_i(d) + E_i``
    (:meth:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure.quadratise`;
    ``W_i(d) = 1/2 sum_jl d_j d_l H_ijl``), ``S = sum_i A_i^2`` is
    ``S_0 + sum_j d_j S_j + sum_jl d_j d_l S_jl + R`` with ``S_0 = sum_i C_i^2``,
    ``S_j = sum_i (C_i G_ij + G_ij C_i)``, ``S_jl = 1/2 sum_i (Z + Z^T)``,
    ``Z = C_i H_ijl + G_ij G_il``, and ``R = sum_i (C_i E_i + E_i C_i + L_i (W_i + E_i) +
    (W_i + E_i) L_i + (W_i + E_i)^2)``, so ``||R|| <= sum_i 2 c_i e_i + 2 l_i (w_i + e_i) +
    (w_i + e_i)^2`` (each letter an upper bound of the norm of its matrix over the box):
    third order. :func:`~vimcert.bounds.taylor.quadratic.lmax_upper_quadratic` bounds
    ``lambda_max(S)``. Variables wider than ``expand_max`` are held as intervals.
    """
    qm = enc.quadratise(lo, hi, expand_max)  # type: ignore[attr-defined]
    c, g, hs, half = qm.value, qm.jac, qm.hess, qm.half
    n_box, m, p = c.shape[0], c.shape[1], half.shape[1]
    if m == 0:  # no matrix that is not identically zero
        return np.zeros(n_box), qm.score
    e = radius_norm(_flat(qm.rem, 2)).reshape(n_box, m)
    ell = inflate(np.sum(half[:, None, :] * row_sum_norm(np.abs(g)), axis=2), 2 * p + 2)
    hh = rup(half[:, :, None] * half[:, None, :])
    w = inflate(0.5 * np.sum(hh[:, None] * row_sum_norm(np.abs(hs)), axis=(2, 3)), 2 * p * p + 2)
    c_norm = row_sum_norm(np.abs(c))
    flat = np.concatenate([c[:, i] for i in range(m)], axis=-1)
    sm, sr = matmul_ball(flat, None, np.swapaxes(flat, -1, -2), None)
    s_c, s_r = _sym_ball(sm, sr)
    pm, pr = matmul_ball(c[:, :, None], None, g, None)  # C_i G_ij
    s1, s1r = _sym_sum(pm, pr)
    ja, la = np.triu_indices(p)  # S_jl = S_lj: only j <= l is computed
    zm, zr = matmul_ball(c[:, :, None], None, hs[:, :, ja, la], None)
    gm_, gr_ = matmul_ball(g[:, :, ja], None, g[:, :, la], None)
    z = zm + gm_
    zr = rup(rup(zr + gr_) + inflate(np.abs(z), 1) * 2.0**-52)
    pair, pair_r = _sym_sum(z, zr)
    s2 = np.empty((n_box, p, p, *pair.shape[2:]))
    s2r = np.empty_like(s2)
    for a, b in ((ja, la), (la, ja)):
        s2[:, a, b] = 0.5 * pair  # exact
        s2r[:, a, b] = 0.5 * pair_r
    rem = (
        radius_norm(s_r)
        + np.sum(half * radius_norm(s1r), axis=1)
        + np.sum(hh * radius_norm(s2r), axis=(1, 2))
        + np.sum(2.0 * c_norm * e + 2.0 * ell * (w + e) + (w + e) ** 2, axis=1)
    )
    phi = inflate(rem, 6 * m + 2 * p * p + 12)
    s_max = lmax_upper_quadratic(s_c, s1, s2, half, phi)
    return rup(np.sqrt(np.maximum(s_max, 0.0))), qm.score


def _sym_sum(pm: Arr, pr: Arr) -> tuple[Arr, Arr]:
    """``sum_i (P_i + P_i^T)`` over axis 1 of ball matrices, exactly symmetric, with radii."""
    m = pm.shape[1]
    both = pm + np.swapaxes(pm, -1, -2)
    both_r = rup(pr + np.swapaxes(pr, -1, -2)) + inflate(np.abs(both), 1) * 2.0**-52
    out = np.sum(both, axis=1)
    out_r = inflate(np.sum(both_r, axis=1), m + 1) + inflate(
        np.sum(np.abs(both), axis=1), m + 1
    ) * (m * 2.0**-52)
    return out, out_r


def zeta_point(mats: Arr, iterations: int = 8) -> tuple[Arr, Arr]:
    """Attained ``||sum_i u_i A_i||_2`` and the unit ``u``, for stacks ``(N, m, k, k)``.

    Two starts (the basis vector of the largest ``||A_i||`` and ``u`` proportional to the
    norms) are each improved by the alternating ascent; the better is returned.
    """
    n_pts, m = mats.shape[0], mats.shape[1]
    ok = np.all(np.isfinite(mats), axis=(1, 2, 3))
    a = np.where(ok[:, None, None, None], mats, 0.0)
    norms = np.nan_to_num(_sym_norms(a))
    scale = np.max(norms, axis=1, keepdims=True)
    starts = [np.eye(m)[np.argmax(norms, axis=1)], norms / np.where(scale > 0, scale, 1.0) + 1e-3]
    best_val = np.full(n_pts, -np.inf)
    best_u = np.zeros((n_pts, m))
    for u in starts:
        u = u / np.linalg.norm(u, axis=1, keepdims=True)
        for _ in range(iterations):
            s = np.einsum("pm,pmij->pij", u, a)
            w, v = np.linalg.eigh(s)
            top = np.argmax(np.abs(w), axis=1)
            x = v[np.arange(n_pts), :, top]
            g = np.einsum("pi,pmij,pj->pm", x, a, x)
            gn = np.linalg.norm(g, axis=1, keepdims=True)
            u = np.where(gn > 0, g / np.where(gn > 0, gn, 1.0), u)
        val = _sym_norms(np.einsum("pm,pmij->pij", u, a))
        better = val > best_val
        best_val = np.where(better, val, best_val)
        best_u = np.where(better[:, None], u, best_u)
    best_val = np.where(ok, best_val, np.nan)
    return best_val, best_u


def zeta_value(enc: StackEnclosure, x: Arr) -> Arr:
    """Attained ``||Hdot(q, u)||_2`` for the ascent's unit ``u`` at the rows of ``x``."""
    return zeta_point(enc.points(x))[0]
