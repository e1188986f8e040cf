"""Certified ``lambda_min`` of symmetric-matrix trig polynomials over boxes, by congruence.

The problem this solves: a serial arm's ``H(q)`` is graded (the UR5's spectrum runs from
1.3e-4 to 3.6), so the interval hull of ``H`` over any box wider than a few hundredths of
a radian contains indefinite matrices and every method working on that hull (Weyl, interval
Cholesky) certifies a negative ``lambda_min``. The correlation that keeps the true ``H(q)``
positive definite lives in the coefficients of its trigonometric polynomial
(:mod:`vimcert.bounds.trig.poly`), so the coefficients are transformed, not the hull.

For each box with centre ``c`` and each member ``M_j`` of a stack of symmetric ``k x k``
matrix-valued trig polynomials:

1. ``A = M_j(c)`` in floats, and a float preconditioner ``X`` (``mode="eig"``: the rows are
   the eigenvectors of ``A`` in *descending* order of eigenvalue, scaled by
   ``(lambda_i - s)^-1/2`` with a shift ``s`` below ``lambda_min(A)``; ``mode="chol"``:
   the inverse of the float Cholesky factor of ``A - s I``). ``X`` needs no property at
   all for soundness: it is just some float matrix.
2. ``G(q) = X M_j(q) X^T = sum_s (X C_s X^T) phi_s(q) + X E(q) X^T``: the coefficients
   ``C_s`` are transformed (in floats, with the a-priori rounding bound
   ``gamma |X| (sum_s |C_s|) |X|^T``, valid because every basis function is at most 1 in
   magnitude), the fit residual ``|E| <= eps`` becomes ``|X| eps |X|^T`` entrywise. ``G`` is
   enclosed over the box like :class:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure`
   encloses ``H``: exact monomial ranges (natural form) intersected with the mean-value
   form ``G(c) + sum_v [dG/dq_v](box) (q_v - c_v)``, the derivatives being exact
   derivatives of the transformed polynomial (residual by Bernstein's inequality).
3. ``P = X X^T`` is enclosed by a ball product. The largest ``t`` for which the interval
   Cholesky factorisation of ``[G] - t [P]`` succeeds is found by bisection
   (:func:`~vimcert.bounds.interval.cholesky.cholesky_lmin_lower`). Success proves every symmetric
   matrix in that interval set positive definite, among them ``X (M_j(q) - t I) X^T`` for
   every ``q`` in the box. That matrix being positive definite forces ``X`` to be
   nonsingular (``y^T X (M - t I) X^T y > 0`` for ``y != 0`` needs ``X^T y != 0``) and then,
   by Sylvester's law of inertia, ``M_j(q) - t I`` positive definite: ``lambda_min(M_j(q))
   > t`` on the whole box.

Why it works: in these coordinates ``G(c) = diag(lambda_i / (lambda_i - s))`` and the
variation of ``G`` in the direction of the smallest eigenvector is divided by the smallest
eigenvalue while the large shoulder inertias' variation is divided by their own size; the
Cholesky factorisation eliminates the smallest direction last, so its couplings to the rest
enter only squared and divided by large pivots.

``lambda_max`` comes from the same primitive applied to ``-M`` (:meth:`CongruenceBound.negated`).

Examples
--------
>>> import casadi as ca, numpy as np
>>> q = ca.SX.sym("q", 2)
>>> c = ca.cos(q[0])
>>> M = ca.vertcat(ca.horzcat(3 + c, 1 + c), ca.horzcat(1 + c, 1 + c + 0.01))
>>> cb = CongruenceBound.of_matrices([M], q)
>>> lo, hi = np.array([[-0.5, 0.0]]), np.array([[0.5, 0.0]])
>>> low, _ = cb.lambda_min_lower(lo, hi)
>>> lam = [np.linalg.eigvalsh(np.array(ca.DM(ca.substitute(M, q, ca.DM([x, 0])))))[0]
...        for x in np.linspace(-0.5, 0.5, 101)]
>>> bool(0.0 < low[0, 0] <= min(lam)), bool(low[0, 0] > 0.98 * min(lam))
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.congruence.blocks import transform_blocks
from vimcert.bounds.congruence.layout import taylor_layout
from vimcert.bounds.congruence.precondition import (
    MODES,
    congruence_map,
    gram_enclosure,
    preconditioner,
)
from vimcert.bounds.congruence.shift import Transformed, largest_passing
from vimcert.bounds.congruence.vertices import Cross, vertex_sets
from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.arith import gamma
from vimcert.bounds.interval.linalg import sym_from_upper
from vimcert.bounds.trig import kernel as trig_kernel
from vimcert.bounds.trig.kernel import PolyKernel
from vimcert.bounds.trig.poly import TrigPoly, fit_trig_poly
from vimcert.bounds.trig.taylor import derivative_blocks, dot_axis1, monomial_ranges
from vimcert.errors import SolverError

__all__ = ["CongruenceBound", "split_score"]

Arr = NDArray[np.float64]

#: Taylor order 4 while its derivative blocks times H's monomials stay at most this, else 3
#: (order 4's blocks grow as ``C(n + 4, 4)``): on the largest of the 6-DoF arms (the Z1,
#: 48762) order 4 certified more boxes at the same cost per box. The figures, and how to
#: re-measure them, are in ``docs/bounds-tuning.md``.
ORDER_WORK = 60_000

#: Floats held at once by the per-box coefficient transform (a memory cap, not a result).
MEMORY = 4_000_000


class CongruenceBound:
    """Certified lower bounds of ``lambda_min(M_j(q))`` over boxes, per member ``j``.

    Parameters
    ----------
    poly
        The stacked upper triangles (``numpy.triu_indices(k)`` order), member by member:
        ``poly.n_out == m * k (k + 1) / 2``; its residual ``eps`` must hold for every ``q``
        (as :func:`~vimcert.bounds.trig.poly.fit_trig_poly` certifies).
    m, k
        Number of members and their size.
    mode
        One of :data:`MODES`.
    steps
        Bisection steps after the first rung of :data:`LADDER` that passes.
    order
        Order ``K`` of the Taylor form (None: 4, or 3 for large polynomials,
        :data:`ORDER_WORK`).
    vertices
        Also test the vertex sets of the Taylor form's multi-affine part.
    cross
        Put the Taylor form's centre terms of order 2 and 3 (products of distinct offsets,
        and powers of the variable whose square gets vertices) at the
        vertex sets' corners too (:class:`~vimcert.bounds.congruence.vertices.Cross`).
    compiled
        Monomial ranges, the natural enclosure of the transformed blocks and interval
        Cholesky from the compiled kernel (:mod:`vimcert.bounds.trig.kernel`; the same bits
        and decisions as NumPy's except the order of the sums over monomials): None when it
        is available, False never, True always.

    Attributes
    ----------
    m, k, n
        Members, their size and the number of variables.
    relevant
        Variables the members depend on.
    """

    def __init__(
        self,
        poly: TrigPoly,
        m: int,
        k: int,
        *,
        mode: str = "eig",
        steps: int = 4,
        order: int | None = None,
        vertices: bool = True,
        compiled: bool | None = None,
        cross: bool = True,
    ) -> None:
        t = k * (k + 1) // 2
        if poly.n_out != m * t:
            raise SolverError(
                "vimcert",
                f"the polynomial has {poly.n_out} outputs, not {m} x {t} upper-triangle entries",
                "building a congruence bound",
            )
        if mode not in MODES:
            raise SolverError("vimcert", f"mode must be one of {MODES}, not {mode!r}", "")
        if order is None:
            order = _auto_order(poly)
        if order < 1:
            raise SolverError("vimcert", f"the Taylor order must be >= 1, not {order}", "")
        self.poly, self.m, self.k, self.n, self.mode, self.steps = poly, m, k, poly.n, mode, steps
        self.order = order
        self.vertices = vertices
        self.cross = cross
        #: Whether the monomial ranges come from the compiled kernel.
        self.compiled = trig_kernel.available() if compiled is None else bool(compiled)
        self._kernel: PolyKernel | None = None
        self._neg: CongruenceBound | None = None
        self._t = t
        used = np.any(poly.index > 0, axis=0) if poly.size else np.zeros(0, dtype=bool)
        self.relevant = np.zeros(self.n, dtype=bool)
        self.relevant[poly.dims[used]] = True
        self._vars = [int(v) for v in np.nonzero(self.relevant)[0]]
        axes = [int(np.nonzero(poly.dims == v)[0][0]) for v in self._vars]
        lay = taylor_layout(axes, order, cross)
        self._alphas, self._first, self._cross = lay.alphas, lay.first, lay.cross
        self._box_blocks, self._centre_blocks = lay.box_blocks, lay.centre_blocks
        self._box_pos_arr, self._centre_pos_arr = lay.box_pos, lay.centre_pos
        self._high_box, self._high_centre = lay.high_box, lay.high_centre
        self._map, self._w, self._mono, eps = derivative_blocks(poly, lay.blocks)
        c0 = poly.coef.reshape(poly.size, m, t)
        self._c0 = c0
        # Residual before the transform, plus the transform's rounding (module docstring).
        abs_sum = np.einsum("bs,sjf->bjf", np.abs(self._w), np.abs(c0))
        self._err = iv.rup(
            eps.reshape(-1, m, t) + iv.rup(gamma(t + 4, 1.01) * abs_sum * (1.0 + 1e-12))
        )
        self._iu = np.triu_indices(k)
        deg = np.zeros(self.n, dtype=np.float64)
        deg[poly.dims] = poly.degree
        self._degree = deg[np.asarray(self._vars, dtype=np.int64)]

    @classmethod
    def of_matrices(
        cls, mats: Sequence[ca.SX], q: ca.SX, *, max_monomials: int = 200_000, **kw: object
    ) -> CongruenceBound:
        """Fit the symmetric parts of SX matrices in ``q`` and build the bound.

        Raises
        ------
        SolverError
            When a member is not provably a trigonometric polynomial in ``q`` (prismatic
            joints, other functions) or its fit's grids (all groups of outputs together) exceed ``max_monomials`` points.
        """
        k = int(mats[0].size1())
        iu = np.triu_indices(k)
        entries = [
            0.5 * (mat[int(i), int(j)] + mat[int(j), int(i)]) for mat in mats for i, j in zip(*iu)
        ]
        fn = ca.Function("members_upper", [q], [ca.densify(ca.vertcat(*entries))])
        poly = fit_trig_poly(fn, max_monomials=max_monomials)
        if poly is None:
            raise SolverError(
                "vimcert",
                "the members are not provably trigonometric polynomials of q "
                f"(or need more than {max_monomials} grid points)",
                "building a congruence bound",
            )
        return cls(poly, len(mats), k, **kw)  # type: ignore[arg-type]

    def negated(self) -> CongruenceBound:
        """The bound for ``-M_j`` (its ``lambda_min_lower`` is ``-`` an upper bound of ``lambda_max``)."""
        return CongruenceBound(
            self.poly.scaled(-1.0),
            self.m,
            self.k,
            mode=self.mode,
            steps=self.steps,
            order=self.order,
            vertices=self.vertices,
            compiled=self.compiled,
            cross=self.cross,
        )

    @property
    def kernel(self) -> str:
        """``"c"`` (compiled kernel) or ``"numpy"``."""
        return "c" if self.compiled else "numpy"

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the kernel (a ctypes object); a worker loads its own."""
        return {**self.__dict__, "_kernel": None}

    def _monomials(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """Ranges of the derivative blocks' monomials over boxes (compiled or NumPy)."""
        if not self.compiled:
            return self._mono.monomials(lo, hi)
        if self._kernel is None:
            self._kernel = trig_kernel.kernel_for(self._mono)
        return self._kernel.monomials(lo, hi)

    def points(self, x: Arr) -> Arr:
        """Float members ``(N, m, k, k)`` at the rows of ``x``."""
        vals = self.poly.values(np.asarray(x, dtype=np.float64))
        return sym_from_upper(vals.reshape(-1, self.m, self._t), self.k)

    def enclose_points(self, x: Arr) -> tuple[Arr, Arr]:
        """Rigorous enclosures ``(N, m, k, k)`` of the members at the rows of ``x``."""
        x = np.asarray(x, dtype=np.float64)
        flo, fhi = self.poly.enclose(x, x)
        shape = (-1, self.m, self._t)
        return sym_from_upper(flo.reshape(shape), self.k), sym_from_upper(
            fhi.reshape(shape), self.k
        )

    def enclose_transformed(self, lo: Arr, hi: Arr) -> Transformed:
        """Enclosures of ``G = X M_j X^T`` and ``P = X X^T`` over each box (:class:`Transformed`)."""
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        n_box = lo.shape[0]
        per = max(1, MEMORY // max(self.poly.size * (self.m * self._t + self._w.shape[0]), 1))
        parts = [
            self._enclose_chunk(lo[s : s + per], hi[s : s + per]) for s in range(0, n_box, per)
        ]
        if len(parts) == 1:
            return parts[0]
        fields = [np.concatenate([getattr(p, f) for p in parts]) for f in Transformed.FIELDS]
        return Transformed(*fields)

    def _enclose_chunk(self, lo: Arr, hi: Arr) -> Transformed:
        n_box, m, k, t = lo.shape[0], self.m, self.k, self._t
        c = np.clip(lo + 0.5 * (hi - lo), lo, hi)
        x, top = preconditioner(self.points(c), self.mode)
        tmat, tabs = congruence_map(x, self._iu)  # (N, m, t, t)
        tb = transform_blocks(tmat, tabs, self._c0, self._err, (self._map, self._w))

        def natural(mlo: Arr, mhi: Arr, sel: NDArray[np.int64]) -> tuple[Arr, Arr]:
            lo_, hi_ = tb.natural(mlo, mhi, sel, self.compiled)
            shape = (mlo.shape[0], sel.size, m, t)
            return lo_.reshape(shape), hi_.reshape(shape)

        # Over the box: the value, the first derivatives (mean-value form) and the order-K
        # derivatives (Taylor remainder); at the centre: every order below K.
        blo, bhi = natural(*self._monomials(lo, hi), self._box_blocks)
        clo, chi = natural(*self._monomials(c, c), self._centre_blocks)
        dl = iv.rdown(lo - c)
        dh = iv.rup(hi - c)
        # Mean-value form, and the Taylor form of order K split into its linear part and
        # the rest: sum_{2 <= |a| < K} d^a G(c) d^a / a! + sum_{|a| = K} [d^a G](box) d^a / a!.
        first = self._first  # block numbers of the first derivatives, in self._vars order
        jl, jh = blo[:, self._box_pos_arr[first]], bhi[:, self._box_pos_arr[first]]
        vars_ = np.asarray(self._vars, dtype=np.int64)
        dv = (dl[:, vars_], dh[:, vars_])
        ml, mh = dot_axis1((jl, jh), dv, self.compiled)
        glo, ghi = iv.add(clo[:, 0], chi[:, 0], ml, mh)
        jmag = np.maximum(np.abs(jl), np.abs(jh))
        score = np.zeros((n_box, self.n))
        score[:, vars_] = split_score(
            np.sum(np.where(np.isfinite(jmag), jmag, 1e300), axis=(2, 3)),
            (hi - lo)[:, vars_],
            self._degree,
            self.order,
        )
        if self.order == 1:
            llo = lhi = np.zeros((n_box, 0, m, t))
            nlo, nhi = ml, mh
            tlo, thi = glo, ghi
        else:
            llo, lhi = clo[:, self._centre_pos_arr[first]], chi[:, self._centre_pos_arr[first]]
            hb, cb = self._high_box, self._high_centre  # orders >= 2: box (order K) / centre
            al = np.concatenate(
                [blo[:, self._box_pos_arr[hb]], clo[:, self._centre_pos_arr[cb]]], 1
            )
            ah = np.concatenate(
                [bhi[:, self._box_pos_arr[hb]], chi[:, self._centre_pos_arr[cb]]], 1
            )
            qlo, qhi = monomial_ranges([self._alphas[b] for b in [*hb, *cb]], self._vars, dl, dh)
            nlo, nhi = dot_axis1((al, ah), (qlo, qhi), self.compiled)
            ll, lh = dot_axis1((llo, lhi), dv, self.compiled)
            xpos = self._centre_pos_arr[self._cross]
            xalphas = [self._alphas[b] for b in self._cross]
            xq = monomial_ranges(xalphas, self._vars, dl, dh)
            cross = Cross((clo[:, xpos], chi[:, xpos]), xalphas, xq)
            xl, xh = dot_axis1(cross.coef, xq, self.compiled)
            tlo, thi = iv.add(*iv.add(*iv.add(clo[:, 0], chi[:, 0], nlo, nhi), ll, lh), xl, xh)
        glo = np.maximum(np.maximum(glo, blo[:, 0]), tlo)
        ghi = np.minimum(np.minimum(ghi, bhi[:, 0]), thi)
        if self.vertices and self.order > 1:
            v_lo, v_hi = vertex_sets(
                (clo[:, 0], chi[:, 0]), (llo, lhi), (nlo, nhi), (dl, dh), self._vars, k, cross
            )
        else:
            v_lo = v_hi = np.zeros((n_box, 0, m, k, k))
        p_lo, p_hi = gram_enclosure(x)
        return Transformed(
            g_lo=sym_from_upper(glo, k),
            g_hi=sym_from_upper(ghi, k),
            v_lo=v_lo,
            v_hi=v_hi,
            p_lo=p_lo,
            p_hi=p_hi,
            x=x,
            top=top.reshape(n_box, m),
            score=score,
        )

    def lambda_min_lower(self, lo: Arr, hi: Arr, start: Arr | None = None) -> tuple[Arr, Arr]:
        """Certified lower bounds of ``lambda_min(M_j(q))`` over each box, per member.

        Parameters
        ----------
        lo, hi
            Boxes ``(N, n)``.
        start
            ``(N, m)`` bounds already known (returned where the congruence test proves
            nothing better); default ``-inf``.

        Returns
        -------
        tuple
            ``(lower, score)``: ``(N, m)`` certified bounds (``-inf`` where nothing is
            proven) and ``(N, n)`` split scores.
        """
        tr = self.enclose_transformed(lo, hi)
        n_box, m = tr.g_lo.shape[0], self.m
        known = np.full((n_box, m), -np.inf) if start is None else np.asarray(start, float)
        lower = largest_passing(tr, self.steps, self.compiled)
        return np.maximum(known, lower), tr.score

    def lambda_max_upper(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """Certified upper bounds ``(N, m)`` of ``lambda_max(M_j(q))`` over each box, and scores."""
        if self._neg is None:
            self._neg = self.negated()
        low, score = self._neg.lambda_min_lower(lo, hi)
        return -low, score


def _auto_order(poly: TrigPoly) -> int:
    """Taylor order 4, or 3 when order 4's blocks times monomials exceed :data:`ORDER_WORK`."""
    used = np.any(poly.index > 0, axis=0) if poly.size else np.zeros(0, dtype=bool)
    nv = int(np.count_nonzero(used))
    return 4 if math.comb(nv + 4, 4) * poly.size <= ORDER_WORK else 3


def split_score(jac: Arr, width: Arr, degree: Arr, order: int) -> Arr:
    """Split scores ``(N, v)``: the first-order width contribution times a higher-order factor.

    ``jac`` is the sum of ``|dG/dq_v|`` over the box (the transformed matrix's first
    derivatives), ``width`` the box's widths and ``degree`` the polynomial's degree ``m_v``
    per variable. ``jac * width`` alone is the mean-value form's share of the enclosure's
    width, right on narrow boxes; on a wide one the Taylor form's higher orders dominate
    and a variable of degree ``m`` at width ``w`` contributes up to about
    ``jac w sum_{j < K} (m w)^j / (j + 1)!`` (Bernstein's inequality bounds each derivative
    order by ``m`` times the one below). Without the factor, a coordinate H depends on only
    weakly (an arm's last joint, whose first derivatives are small) keeps its whole period
    while the congruence test fails until it is split: on the example-robot-data UR5's
    min eig H alone at 60000 boxes the certified side is 8.0 % below the sampled minimum
    with the first-order score and 3.0 % below it with this one. The score only chooses which
    coordinate a box is split along, never what a bound says.
    """
    x = degree[None, :] * width
    factor = np.ones_like(x)
    term = np.ones_like(x)
    for j in range(1, max(order, 1)):
        term = term * x / (j + 1)
        factor = factor + term
    return jac * width * factor
