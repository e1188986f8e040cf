r"""Families affine in ``(H, Hdot)``: the basis enclosed once per box, every member composed.

Every state-dependent certificate matrix here is affine in the inertia and its rate,
``M_j(q) = C + L_H(H(q)) + L_D(Hdot(q, v_j))`` with ``Hdot(q, v) = sum_i v_i dH/dq_i(q)``
at a velocity vertex ``v_j``. So instead of enclosing each member's CasADi graph (which
replays the CRBA graph once per member and loses every correlation between entries), one
first-order Taylor form of the *basis* ``B(q) = (H, dH/dq_1, ..., dH/dq_n)`` per box

``B(c + d) = b_0 + sum_k d_k b_k + E``, ``|E| <= e`` entrywise

(:func:`basis_enclosure`: affine arithmetic on the CRBA graph, or the certified
trigonometric polynomial of ``H`` where ``H`` is one) gives every member's Taylor form by
the linear map: ``M_j(c + d) = (C + A_j b_0) + sum_k d_k A_j b_k + A_j E``. The second-order
``lambda_max`` bound of :mod:`vimcert.bounds.taylor.linear` applied to ``-M_j`` then bounds
``lambda_min`` over the box; it keeps the linear term exact, so near a minimum the bound
is second order in the box width (the interval hull of the matrix is only first order).

Exactness: the coefficients ``C``, ``L_H``, ``L_D`` are computed in rationals from the
condition's own formula (its ``FRACTION`` backend, on unit matrices), rounded to floats,
and the rounding is bounded entrywise, as is every float operation of the composition
(``gamma_k`` bounds), so the Taylor form's remainder covers the *exact* matrices of the
gains: no separate constant-rounding allowance is needed on this path.

Examples
--------
>>> import numpy as np
>>> from fractions import Fraction
>>> form = affine_form(lambda H, Hd: np.array([[H[0, 0] - Hd[0, 0] / 2]], dtype=object), 1)
>>> form.lin_h.tolist(), form.lin_d.tolist(), form.const.tolist()
([[1.0]], [[-0.5]], [0.0])
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval.arith import gamma, rdown, rup
from vimcert.bounds.interval.linalg import (
    float_sym_eig_bounds,
    inflate,
    ostrowski_low,
    radius_norm,
    sym_from_upper,
)
from vimcert.bounds.taylor.linear import row_sum_norm
from vimcert.errors import SolverError

__all__ = ["AffineFamily", "AffineForm", "affine_form", "basis_enclosure"]

Arr = NDArray[np.float64]
_U = 2.0**-53
_TINY = 1e-300  # covers the underflow of any product formed here


def _upper_exact(mat: Any) -> list[Fraction]:
    """Upper triangle (row-major) of the symmetric part of an exact square matrix."""
    m = np.asarray(mat, dtype=object)
    k = m.shape[0]
    iu = np.triu_indices(k)
    return [Fraction(m[i, j] + m[j, i]) / 2 for i, j in zip(*iu)]


def _round(values: Sequence[Fraction]) -> tuple[Arr, Arr]:
    """Nearest floats of exact rationals and a proven bound of each rounding error."""
    flt = np.array([float(v) for v in values], dtype=np.float64)
    err = np.array(
        [float(abs(v - Fraction(f))) for v, f in zip(values, flt.tolist())], dtype=np.float64
    )
    # float() of the (tiny) exact error rounds to nearest: one ulp up makes it a bound
    return flt, np.nextafter(err, np.inf) + _TINY


def _defect(v: Arr) -> Arr:
    """Rigorous ``f >= ||V^T V - I||_2`` per matrix: the float product's error is bounded
    uniformly (``|fl(V^T V) - V^T V| <= gamma_k k max|V|^2`` entrywise), no ball product."""
    k = v.shape[-1]
    vmax = np.max(np.abs(v), axis=(-2, -1))
    g = np.swapaxes(v, -1, -2) @ v - np.eye(k)
    unif = gamma(k + 2) * k * vmax * vmax
    sums = np.max(np.sum(np.abs(g), axis=-1), axis=-1) + k * unif
    return inflate(sums, k + 2)


def _lean_rotate(v: Arr, a: Arr) -> tuple[Arr, Arr]:
    """``fl(V^T A V)`` and a uniform entrywise bound of its rounding error per matrix.

    ``|fl(V^T fl(A V)) - V^T A V| <= (2 gamma_k + gamma_k^2) |V|^T |A| |V|`` and every entry
    of ``|V|^T |A| |V|`` is at most ``(k max|V|)^2 max|A|``: a scalar per matrix, instead of
    the two extra products of a ball enclosure (the bound is ~1e-12 relative for k = 12).
    ``a`` is ``(P, k, k)`` or ``(P, r, k, k)`` (then ``v`` is broadcast over ``r``).
    """
    k = v.shape[-1]
    vv = v if a.ndim == 3 else v[:, None]
    out = np.swapaxes(vv, -1, -2) @ (a @ vv)
    vmax = np.max(np.abs(v), axis=(-2, -1))
    if a.ndim == 4:
        vmax = vmax[:, None]
    amax = np.max(np.abs(a), axis=(-2, -1))
    g = gamma(k + 2)
    rad = inflate((2.0 * g + g * g) * (k * vmax) ** 2 * amax, 8)
    return out, rad


@dataclass(frozen=True)
class AffineForm:
    """``M(H, Hdot) = C + L_H(H) + L_D(Hdot)`` on upper triangles, floats and error bounds.

    Attributes
    ----------
    const, const_err
        ``(T,)``: ``C``'s upper triangle (``T = k (k + 1) / 2``) and its rounding bound.
    lin_h, lin_h_err
        ``(T, t)``: coefficients of ``H``'s upper triangle (``t = n (n + 1) / 2``).
    lin_d, lin_d_err
        ``(T, t)``: coefficients of ``Hdot``'s upper triangle.
    k, n
        Size of ``M`` and of ``H``.
    """

    const: Arr
    const_err: Arr
    lin_h: Arr
    lin_h_err: Arr
    lin_d: Arr
    lin_d_err: Arr
    k: int
    n: int


def affine_form(builder: Callable[[Any, Any], Any], n: int) -> AffineForm:
    """The exact affine form of ``builder(H, Hdot)`` (rational arithmetic), rounded.

    Parameters
    ----------
    builder
        Maps exact symmetric ``n x n`` object arrays of Fractions ``(H, Hdot)`` to the exact
        matrix; it must be affine in both (every certificate formula here is).
    n
        Size of ``H``.
    """
    zero = np.full((n, n), Fraction(0), dtype=object)
    c = _upper_exact(builder(zero, zero))
    k = int(math.isqrt(8 * len(c) + 1) - 1) // 2
    lin_h: list[list[Fraction]] = []
    lin_d: list[list[Fraction]] = []
    for a, b in zip(*np.triu_indices(n)):
        unit = zero.copy()
        unit[a, b] = unit[b, a] = Fraction(1)
        lin_h.append([x - y for x, y in zip(_upper_exact(builder(unit, zero)), c)])
        lin_d.append([x - y for x, y in zip(_upper_exact(builder(zero, unit)), c)])
    const, const_err = _round(c)
    t = len(lin_h)
    lh, lh_err = _round([v for col in zip(*lin_h) for v in col])
    ld, ld_err = _round([v for col in zip(*lin_d) for v in col])
    shape = (len(c), t)
    return AffineForm(
        const,
        const_err,
        lh.reshape(shape),
        lh_err.reshape(shape),
        ld.reshape(shape),
        ld_err.reshape(shape),
        k,
        n,
    )


def _upper(mats: Arr) -> Arr:
    """``(..., m, n, n)`` -> ``(..., m * t)`` upper triangles, matrix by matrix."""
    n = mats.shape[-1]
    iu = np.triu_indices(n)
    up = mats[..., iu[0], iu[1]]
    return up.reshape(*up.shape[:-2], -1)


class AffineFamily:
    """The members ``(form, v_j)`` over one basis enclosure (module docstring).

    Parameters
    ----------
    members
        ``(form, v)`` per member: its affine form and the velocity of its ``Hdot``.
    basis
        One enclosure of the stack ``H, dH/dq_1, .., dH/dq_n`` (``n + 1`` matrices, one
        centre per box: :func:`basis_enclosure`), with ``linearise`` and ``points``.
    """

    def __init__(self, members: Sequence[tuple[AffineForm, Arr]], basis: Any) -> None:
        first = members[0][0]
        self.k, self.n = first.k, first.n
        n = self.n
        self.basis = basis
        self.relevant = np.asarray(basis.relevant, bool)
        self._rel = np.nonzero(self.relevant)[0]
        a, a_err, c, c_err = [], [], [], []
        for form, v in members:
            v = np.asarray(v, dtype=np.float64).reshape(n)
            blocks = [form.lin_h] + [vi * form.lin_d for vi in v]
            # |v_i L_D^exact - fl(v_i L_D)| <= |v_i| err(L_D) + u |fl(v_i L_D)| (+ underflow)
            errs = [form.lin_h_err] + [
                abs(vi) * form.lin_d_err + 2.0 * _U * np.abs(vi * form.lin_d) + _TINY for vi in v
            ]
            a.append(np.concatenate(blocks, axis=1))
            a_err.append(np.concatenate(errs, axis=1))
            c.append(form.const)
            c_err.append(form.const_err)
        self.a = np.stack(a)  # (M, T, B)
        self.a_abs = np.abs(self.a)
        b = self.a.shape[2]
        self._g = gamma(b + 2)
        self.a_err = (
            inflate(np.stack(a_err), 3) + self._g * self.a_abs
        )  # coefficient + sum rounding
        self.c = np.stack(c)  # (M, T)
        self.c_err = inflate(np.stack(c_err) + self._g * np.abs(self.c), 2)
        self.m = len(members)
        # the same coefficients on full k x k matrices (upper triangle mirrored), flattened
        # for BLAS products: (M k k, B) and (M k k,)
        k = self.k
        iu = np.triu_indices(k)
        pos = np.zeros((k, k), dtype=np.int64)
        pos[iu] = np.arange(iu[0].size)
        pos[iu[1], iu[0]] = np.arange(iu[0].size)
        full = pos.reshape(-1)
        self._a_full = self.a[:, full, :].reshape(-1, b)
        self._a_abs_full = self.a_abs[:, full, :].reshape(-1, b)
        self._a_err_full = self.a_err[:, full, :].reshape(-1, b)
        self._c_full = self.c[:, full].reshape(-1)
        self._c_err_full = self.c_err[:, full].reshape(-1)
        self.vertex = False

    def _basis(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr, Arr]:
        """Taylor form of the basis: values ``(N, B)``, jacobians ``(N, r, B)``, remainders, half-widths."""
        lin = self.basis.linearise(lo, hi)
        rel = self._rel
        jac = _upper(np.swapaxes(lin.jac[:, :, rel], 1, 2))  # (N, r, B)
        return _upper(lin.value), jac, _upper(lin.rem), lin.half[:, rel]

    def lambda_min_lower(self, lo: Arr, hi: Arr, target: float | None = None) -> tuple[Arr, Arr]:
        """Certified ``lambda_min`` lower bounds ``(N, M)`` per box and member, split scores ``(N, n)``.

        Every member first gets the first-order (Weyl) bound ``lambda_min(M_c) - sum_k h_k
        ||G_k|| - ||R||``; only members whose first-order bound is below both ``target``
        and the box's smallest centre eigenvalue (so they could be the box's minimum) get
        the second-order bound, which costs a rotation into their eigenbasis.
        """
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        val, jac, rem, half = self._basis(lo, hi)
        n_box, r, m, k = val.shape[0], half.shape[1], self.m, self.k
        shape = (n_box * m, k, k)
        cm = (self._c_full[None] + val @ self._a_full.T).reshape(shape)
        gm = (jac.reshape(n_box * r, -1) @ self._a_full.T).reshape(n_box, r, m, k, k)
        gm = np.ascontiguousarray(gm.transpose(0, 2, 1, 3, 4)).reshape(n_box * m, r, k, k)
        # |B(c + d)| <= |b_0| + sum_k h_k |b_k| + e: what the coefficient errors multiply
        mag = np.abs(val) + np.einsum("nk,nkb->nb", half, np.abs(jac)) + rem
        mrem = self._c_err_full[None] + mag @ self._a_err_full.T + rem @ self._a_abs_full.T
        # the products above are float sums of nonnegative terms: inflate covers them
        rs = inflate(mrem, 2 * self.a.shape[2] + 4).reshape(shape)
        phi = radius_norm(rs)
        rr = np.repeat(half, m, axis=0)
        finite = np.all(np.isfinite(cm), axis=(-2, -1)) & np.all(np.isfinite(gm), axis=(-3, -2, -1))
        cm = np.where(finite[:, None, None], cm, 0.0)
        gm = np.where(finite[:, None, None, None], gm, 0.0)
        try:
            w, vec = np.linalg.eigh(cm)
        except np.linalg.LinAlgError as exc:
            raise SolverError("numpy", str(exc), "bounding eigenvalues") from exc
        f = _defect(vec)
        finite &= f < 0.5  # Ostrowski needs V nearly orthogonal (LAPACK's always is)
        f = np.where(finite, f, 0.0)
        bm, brad = _lean_rotate(vec, cm)
        off = np.where(np.eye(k, dtype=bool), 0.0, np.abs(bm))
        gersh = inflate(np.sum(off, axis=-1) + k * brad[:, None], k + 2)
        lmin_lo = ostrowski_low(
            np.min(rdown(np.diagonal(bm, axis1=-2, axis2=-1) - gersh), axis=-1), f
        )
        lmin_hi = w[:, 0]  # a float estimate: only used to pick the member refined first
        gnorm = row_sum_norm(np.abs(gm))  # (N M, r)
        slope = inflate(np.sum(rr * gnorm, axis=1), 2 * r + 2)
        lower = rdown(rdown(lmin_lo - slope) - phi)  # first order (Weyl)
        lower = np.where(finite, lower, -np.inf)
        # second order, first for each box's member with the smallest centre eigenvalue,
        # then for every member whose first-order bound could still be the box's minimum
        # first the member with the smallest centre eigenvalue of each box: its bound is
        # what every other member's first-order bound is compared with
        first = np.zeros(n_box * m, dtype=bool)
        first[np.arange(n_box) * m + np.argmin(lmin_hi.reshape(n_box, m), axis=1)] = True
        ctx = (cm, gm, rr, phi, rs, vec, bm, brad, f)
        self._refine(lower, first & finite, ctx, target)
        cut = np.repeat(lower[first], m)
        if target is not None:
            cut = np.minimum(cut, target)
        self._refine(lower, (lower < cut) & ~first & finite, ctx, target)
        lower = lower.reshape(n_box, m)
        worst = np.argmin(lower, axis=1)
        spread = gnorm.reshape(n_box, m, r)[np.arange(n_box), worst]
        score = np.zeros((n_box, self.n))
        score[:, self._rel] = spread * (hi - lo)[:, self._rel]
        return lower, score

    def _refine(
        self, lower: Arr, sel: NDArray[np.bool_], ctx: tuple[Arr, ...], target: float | None
    ) -> None:
        """Raise ``lower[sel]`` in place: the block second-order bound, then (when
        ``vertex``) the vertex bound for the members still below ``target``."""
        cm, gm, rr, phi, rs, vec, bm, brad, f = ctx
        idx = np.nonzero(sel)[0]
        if idx.size == 0:
            return
        second = self._rotated_lower(
            gm[idx], rr[idx], rs[idx], vec[idx], bm[idx], brad[idx], f[idx]
        )
        lower[idx] = np.maximum(lower[idx], second)
        if not self.vertex:
            return
        if target is not None:
            idx = idx[lower[idx] < target]
        if idx.size:
            lower[idx] = np.maximum(
                lower[idx], self._vertex_lower(cm[idx], gm[idx], rr[idx], phi[idx])
            )

    @staticmethod
    def _rotated_lower(g: Arr, half: Arr, rem: Arr, v: Arr, bm: Arr, brad: Arr, f: Arr) -> Arr:
        """Second-order block bound of ``lambda_min(C + sum_k d_k G_k + E)``, ``|E| <= rem``.

        In the float eigenbasis ``V`` of ``C`` (ball products, :func:`vimcert.bounds.taylor.linear.rotate`,
        the remainder rotated entrywise: ``|V^T E V| <= |V|^T rem |V|``), split
        ``X = V^T M V`` at the largest gap of ``C``'s spectrum into the cluster block ``A``
        (the ``p`` smallest eigenvalues), the coupling ``B`` and the rest ``C'``. With
        ``a <= lambda_min(A)``, ``c >= ...`` ``c <= lambda_min(C')`` (Gershgorin plus row
        sums of the linear terms) and ``beta >= ||B||_2``, every ``t`` with
        ``(a - t)(c - t) >= beta^2``, ``t <= a < c``, has ``X - t I >= 0`` (Schur
        complement), so ``lambda_min(X) >= a - h(c - a, beta)``,
        ``h(g, beta) = beta^2 / (g/2 + sqrt(g^2/4 + beta^2))``: second order, since
        ``B`` vanishes at the centre up to rounding. A cluster of equal smallest
        eigenvalues (common at an SDP optimum) then costs nothing, where a one-eigenvalue
        split would be first order. Ostrowski maps the bound back from ``X`` to ``M``.
        """
        k = bm.shape[-1]
        gm, grad = _lean_rotate(v, g)
        av = np.abs(v)
        rem_f = np.where(np.isfinite(rem), rem, np.inf)
        spread = inflate(np.swapaxes(av, -1, -2) @ rem_f @ av, 2 * k + 2)
        br = rup(spread + brad[:, None, None])
        # cluster size p: the largest gap of the centre spectrum (p in 1 .. k-1)
        w = np.diagonal(bm, axis1=-2, axis2=-1)
        p = 1 + np.argmax(np.diff(w, axis=-1), axis=-1)  # (P,)
        idx = np.arange(k)
        in_a = idx[None, :] < p[:, None]  # (P, k)
        same = in_a[:, :, None] == in_a[:, None, :]
        off = ~np.eye(k, dtype=bool)[None]
        # magnitudes of the linear terms, summed over the box: sum_k h_k (|G_k| + rad)
        lin = inflate(
            np.einsum("pk,pkij->pij", half, np.abs(gm) + grad[:, :, None, None]),
            2 * half.shape[1] + 2,
        )
        mag0 = np.abs(bm) + br
        diag = np.diagonal(bm, axis1=-2, axis2=-1)
        diag_r = np.diagonal(br, axis1=-2, axis2=-1)
        # Gershgorin within each block (centre off-diagonals plus every linear term)
        within = np.where(same & off, mag0, 0.0) + np.where(same, lin, 0.0)
        radius = inflate(np.sum(within, axis=-1) + diag_r, k + 2)
        low = rdown(diag - radius)  # (P, k)
        a = np.min(np.where(in_a, low, np.inf), axis=-1)
        cc = np.min(np.where(in_a, np.inf, low), axis=-1)
        cross = np.where(in_a[:, :, None] & ~in_a[:, None, :], mag0 + lin, 0.0)
        rows = inflate(np.max(np.sum(cross, axis=-1), axis=-1), k + 2)
        cols = inflate(np.max(np.sum(cross, axis=-2), axis=-1), k + 2)
        beta = rup(np.sqrt(rup(rows * cols)))  # ||B||_2 <= sqrt(||B||_1 ||B||_inf)
        gap = rdown(cc - a)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            root = np.sqrt(0.25 * gap * gap + beta * beta)
            h_pos = beta * beta / (0.5 * gap + root)
        h = np.where(gap > 0, h_pos, np.abs(gap) + beta)
        h = rup(h * (1.0 + 1e-12) + np.finfo(np.float64).tiny)
        t = rdown(a - h)
        t = np.where(np.isfinite(t), t, -np.inf)
        return np.where(np.isfinite(t), ostrowski_low(t, f), -np.inf)

    @staticmethod
    def _vertex_lower(c: Arr, g: Arr, half: Arr, phi: Arr) -> Arr:
        """``min_box lambda_min(C + sum_k d_k G_k) - phi``: the minimum of a concave function
        of ``d`` is at a vertex of the box, so the linear part is bounded exactly; the
        float formation of each vertex matrix is bounded entrywise."""
        r = half.shape[1]
        signs = np.array(list(itertools.product((-1.0, 1.0), repeat=r)))  # (V, r)
        delta = signs[None] * half[:, None, :]  # (p, V, r), exact (sign flips)
        mats = c[:, None] + np.einsum("pvk,pkij->pvij", delta, g)
        err = inflate(
            (np.abs(c) + np.einsum("pk,pkij->pij", half, np.abs(g))) * gamma(r + 2), r + 4
        )
        (lmin_lo, _), _ = float_sym_eig_bounds(mats)
        return rdown(rdown(np.min(lmin_lo, axis=1) - radius_norm(err)) - phi)

    def points(self, x: Arr) -> Arr:
        """Float member matrices ``(N, M, k, k)`` at the rows of ``x`` (sampled side)."""
        x = np.asarray(x, dtype=np.float64)
        b = _upper(self.basis.points(x))
        value = self.c[None] + np.einsum("mtb,nb->nmt", self.a, b)
        return sym_from_upper(value, self.k)


def basis_enclosure(dyn: Any, engine: str = "graph") -> Any:
    """One enclosure of the stack ``H, dH/dq_1, ..., dH/dq_n`` of ``dyn`` (one centre per box).

    ``engine``: ``"graph"`` (affine arithmetic on the CRBA graph) or ``"trig"`` (H's
    certified trigonometric polynomial and its exact derivatives; falls back to the graph
    when H is not one).
    """
    from vimcert.bounds.sx.symmetric import SymStackEnclosure

    if engine == "trig":
        from vimcert.bounds.trig.enclosure import TrigStackEnclosure
        from vimcert.bounds.trig.stacking import stack_polys
        from vimcert.bounds.workspace.engines import trig_fit

        poly = trig_fit(dyn, "auto")
        if poly is not None:
            polys = [poly] + [poly.derivative(j) for j in range(dyn.n)]
            return TrigStackEnclosure(stack_polys(polys), dyn.n + 1, dyn.n)
    return SymStackEnclosure([dyn.H_expr, *dyn.dH_expr], dyn.q)
