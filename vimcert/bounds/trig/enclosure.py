"""Enclosures of H(q) and of the stack dH/dq_i(q) from their trigonometric polynomials.

A drop-in for :class:`~vimcert.bounds.sx.symmetric.SymStackEnclosure` (same methods and
attributes, so :mod:`vimcert.bounds.workspace.c_h_zeta` and :mod:`vimcert.bounds.lambda_min` use it
unchanged) built on :class:`~vimcert.bounds.trig.poly.TrigPoly` instead of interval replay
of the CRBA graph:

- ``H``'s upper triangle is fitted once (:func:`~vimcert.bounds.trig.poly.fit_trig_poly`,
  certified residual); ``dH/dq_i`` and every Jacobian needed are exact derivatives of that
  polynomial (residuals by Bernstein's inequality);
- over a box, the natural enclosure (exact monomial ranges) is intersected with the
  mean-value form ``P(c) + sum_j J_j(X) (X_j - c_j)``;
- the first-order Taylor form used on narrow boxes has the remainder
  ``rad P(c) + sum_j sup_X |J_j - J_j(c)| half_j``.

Periodicity: a revolute coordinate enters only through ``cos``/``sin``, so a box wider
than one period may be cut to one period (:meth:`TrigStackEnclosure.reduce_box`).

Examples
--------
>>> import casadi as ca, numpy as np
>>> q = ca.SX.sym("q", 2)
>>> H = ca.diag(ca.vertcat(2 + ca.cos(q[1]), 1.0))
>>> enc = TrigStackEnclosure.of_matrix(H, q)
>>> lo, hi, _ = enc.enclose(np.array([[0.0, 0.0]]), np.array([[1.0, 0.5]]))
>>> bool(lo[0, 0, 0, 0] <= 2 + np.cos(0.5) and hi[0, 0, 0, 0] >= 3.0), enc.relevant.tolist()
(True, [False, True])
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.linalg import sym_from_upper
from vimcert.bounds.sx.symmetric import SymLinearisation, SymStackEnclosure
from vimcert.bounds.taylor.quadratic import SymQuadratisation
from vimcert.bounds.trig import kernel as trig_kernel
from vimcert.bounds.trig import symmetry as trig_symmetry
from vimcert.bounds.trig.kernel import PolyKernel
from vimcert.bounds.trig.nested import NestedForm
from vimcert.bounds.trig.poly import TrigPoly, fit_trig_poly
from vimcert.bounds.trig.quadratise import QuadPolys, quadratise, upper_sum
from vimcert.bounds.trig.stacking import stack_polys
from vimcert.bounds.trig.symmetry import (
    Fold,
    find_symmetries,
    fold_box,
    fold_slack,
    no_fold,
)

__all__ = ["HybridStackEnclosure", "TrigStackEnclosure"]

Arr = NDArray[np.float64]
#: Half-width (rad, over the relevant variables) above which :meth:`TrigStackEnclosure.enclose`
#: also takes the nested form's enclosure; infinity: never.
NESTED_HALF = 0.0
_PERIOD_UP = float(iv.rup(np.array(2.0 * np.pi * (1.0 + 2.0**-50))))


class TrigStackEnclosure:
    """Symmetric ``k x k`` matrices ``A_1 .. A_m`` given by one trig polynomial each entry.

    Parameters
    ----------
    poly
        Outputs ordered matrix by matrix, each the upper triangle in
        ``numpy.triu_indices`` order.
    m, k
        Number of matrices and their size.
    compiled
        Enclose boxes with the compiled kernel (:mod:`vimcert.bounds.trig.kernel`): None
        when it is available (gcc), False never (NumPy), True always (error without gcc).
    source
        The polynomial of the upper triangle of ``H`` these matrices are ``+-H`` or the
        ``dH/dq_i`` of: its exact symmetries fold boxes (:meth:`fold_box`). None: no folds.

    Attributes
    ----------
    m, k, n
        Number of matrices, their size and the number of variables.
    relevant
        Variables the matrices depend on.
    compiled
        Whether :meth:`enclose` and :meth:`enclose_points` run in the compiled kernel
        (the same enclosures up to the order of the float sums; :attr:`kernel` names it).
    """

    #: Capability: offers second-order models (:meth:`quadratise`).
    quadratises = True

    def __init__(
        self,
        poly: TrigPoly,
        m: int,
        k: int,
        *,
        compiled: bool | None = None,
        source: TrigPoly | None = None,
    ) -> None:
        self.m, self.k, self.n = m, k, poly.n
        self.source = source
        self._t = k * (k + 1) // 2
        self.poly = poly
        used = np.any(poly.index > 0, axis=0) if poly.size else np.zeros(0, dtype=bool)
        self.relevant = np.zeros(self.n, dtype=bool)
        self.relevant[poly.dims[used]] = True
        self._vars = [int(j) for j in np.nonzero(self.relevant)[0]]
        self._all = stack_polys([poly] + [poly.derivative(j) for j in self._vars])
        self._e = poly.n_out
        self._hess = _hessian_sup(poly, self.n)
        nonzero = (np.any(poly.coef != 0.0, axis=0) | (poly.eps > 0)).reshape(m, self._t)
        #: The matrices that are not identically zero (what :meth:`quadratise` returns).
        self.live = [int(i) for i in np.nonzero(np.any(nonzero, axis=1))[0]]
        self._quad: QuadPolys | None = None
        self.compiled = trig_kernel.available() if compiled is None else bool(compiled)
        self._kernels: tuple[PolyKernel, PolyKernel] | None = None
        self._nest: NestedForm | None = None

    @property
    def kernel(self) -> str:
        """``"c"`` (compiled kernel) or ``"numpy"``: what computes the box enclosures."""
        return "c" if self.compiled else "numpy"

    def _compiled(self) -> tuple[PolyKernel, PolyKernel]:
        """The kernels of the stacked values and derivatives, and of the values alone."""
        if self._kernels is None:
            self._kernels = (trig_kernel.kernel_for(self._all), trig_kernel.kernel_for(self.poly))
        return self._kernels

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the kernels (ctypes objects); a worker loads its own."""
        return {**self.__dict__, "_kernels": None, "_nest": None}

    @staticmethod
    def fit_upper(H: ca.SX, q: ca.SX, max_monomials: int = 200_000) -> TrigPoly | None:
        """The trigonometric polynomial of the upper triangle of ``H`` (or None).

        None also when the grids of its groups of entries
        (:func:`~vimcert.bounds.trig.poly.fit_trig_poly`) would exceed ``max_monomials``
        points in all.
        """
        k = int(H.size1())
        iu = np.triu_indices(k)
        entries = [0.5 * (H[int(i), int(j)] + H[int(j), int(i)]) for i, j in zip(*iu)]
        fn = ca.Function("H_upper", [q], [ca.densify(ca.vertcat(*entries))])
        return fit_trig_poly(fn, max_monomials=max_monomials)

    @classmethod
    def of_matrix(
        cls,
        H: ca.SX,
        q: ca.SX,
        *,
        sign: float = 1.0,
        poly: TrigPoly | None = None,
        compiled: bool | None = None,
    ) -> TrigStackEnclosure | None:
        """Enclosure of ``sign * H(q)`` alone (``m = 1``), or None if not a trig polynomial."""
        p = poly if poly is not None else cls.fit_upper(H, q)
        if p is None:
            return None
        return cls(p.scaled(sign), 1, int(H.size1()), compiled=compiled, source=p)

    @classmethod
    def of_derivatives(
        cls, H: ca.SX, q: ca.SX, *, poly: TrigPoly | None = None, compiled: bool | None = None
    ) -> TrigStackEnclosure | None:
        """Enclosure of the stack ``dH/dq_0, ..., dH/dq_{n-1}``, or None."""
        p = poly if poly is not None else cls.fit_upper(H, q)
        if p is None:
            return None
        n = int(q.numel())
        stack = stack_polys([p.derivative(j) for j in range(n)])
        return cls(stack, n, int(H.size1()), compiled=compiled, source=p)

    @property
    def cost(self) -> int:
        """Operations per box of one enclosure, Jacobian included: the monomials' interval
        products (one per node of the prefix trie) plus the nonzero coefficients (the sums
        skip zeros)."""
        return int(self._all.trie.n_nodes + self._all.nnz)

    def reduce_box(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """Cut every trigonometric variable's range to at most one period (same maximum)."""
        lo = np.array(lo, dtype=np.float64)
        hi = np.array(hi, dtype=np.float64)
        for j in self.poly.dims:
            if hi[..., j].max() - lo[..., j].min() > _PERIOD_UP:
                hi[..., j] = np.minimum(hi[..., j], iv.rup(lo[..., j] + _PERIOD_UP))
        return lo, hi

    def fold_box(self, lo: Arr, hi: Arr) -> Fold:
        """Fold a box by the exact symmetries of :attr:`source` (:mod:`vimcert.bounds.trig.symmetry`).

        Sound for quantities invariant under ``H -> S H S`` and ``q -> g q`` (the extreme
        eigenvalues of ``+-H``, c_H, zeta): their bound over the folded box plus
        :attr:`~vimcert.bounds.trig.symmetry.Fold.slack` holds over the whole box.
        """
        if not trig_symmetry.FOLD_SYMMETRIES or self.source is None:
            return no_fold(lo, hi)
        syms = find_symmetries(self.source, self.k)
        return fold_box(lo, hi, syms, fold_slack(self.poly, self.m, self.k))

    def _shape(self, flat: Arr) -> Arr:
        return sym_from_upper(flat.reshape(-1, self.m, self._t), self.k)

    def points(self, x: Arr) -> Arr:
        """Float matrices at the rows of ``x``: ``(N, m, k, k)``."""
        return self._shape(self.poly.values(np.asarray(x, dtype=np.float64)))

    def enclose_points(self, x: Arr) -> tuple[Arr, Arr]:
        """Rigorous enclosures of the matrices at the rows of ``x``."""
        x = np.asarray(x, dtype=np.float64)
        if self.compiled:
            flo, fhi = self._compiled()[1].enclose(x, x)
        else:
            flo, fhi = self.poly.enclose(x, x)
        return self._shape(flo), self._shape(fhi)

    def _parts(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr, Arr, Arr, Arr, Arr]:
        """Centre; centre enclosures of values and Jacobians; box enclosures of both."""
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        c = np.clip(lo + 0.5 * (hi - lo), lo, hi)
        e = self._e
        enclose = self._compiled()[0].enclose if self.compiled else self._all.enclose
        al, ah = enclose(c, c)
        bl, bh = enclose(lo, hi)
        cjb = np.stack([al[:, e:], ah[:, e:]])
        return c, al[:, :e], ah[:, :e], cjb, bl[:, :e], bh[:, :e], np.stack([bl[:, e:], bh[:, e:]])

    def _jac(self, jb: Arr, n_box: int) -> tuple[Arr, Arr]:
        """Interval Jacobians ``(N, E, n)`` (zero for irrelevant variables)."""
        e = self._e
        jl = np.zeros((n_box, e, self.n))
        jh = np.zeros((n_box, e, self.n))
        for a, j in enumerate(self._vars):
            jl[:, :, j] = jb[0][:, a * e : (a + 1) * e]
            jh[:, :, j] = jb[1][:, a * e : (a + 1) * e]
        return jl, jh

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        """Interval matrices ``(N, m, k, k)`` over each box and split scores ``(N, n)``.

        On boxes wider than :data:`NESTED_HALF` the mean-value and natural enclosure is
        intersected with the nested form's (:mod:`vimcert.bounds.trig.nested`).
        """
        if self.compiled:
            flo, fhi, score = self._compiled()[0].stack_enclose(self._e, self._vars, lo, hi)
            flo, fhi = self._nested(lo, hi, flo, fhi)
            return self._shape(flo), self._shape(fhi), score
        c, cl, ch, _, nat_l, nat_h, jb = self._parts(lo, hi)
        jl, jh = self._jac(jb, c.shape[0])
        dl = iv.rdown(np.asarray(lo) - c)[:, None, :]
        dh = iv.rup(np.asarray(hi) - c)[:, None, :]
        pl, ph = iv.mul(jl, jh, dl, dh)
        sl, sh = iv.sum_last(pl, ph)
        mvl, mvh = iv.add(cl, ch, sl, sh)
        flo, fhi = self._nested(lo, hi, np.maximum(mvl, nat_l), np.minimum(mvh, nat_h))
        score = _score(jl, jh, np.asarray(hi) - np.asarray(lo))
        return self._shape(flo), self._shape(fhi), score

    def _nested(self, lo: Arr, hi: Arr, flo: Arr, fhi: Arr) -> tuple[Arr, Arr]:
        """``[flo, fhi]`` (``(N, E)``) intersected with the nested form's enclosure on the
        boxes wider than :data:`NESTED_HALF` (both enclose ``f``, so their intersection does)."""
        if not np.isfinite(NESTED_HALF):
            return flo, fhi
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        width = (hi - lo)[:, self.relevant]
        wide = (
            np.max(width, axis=1) if width.shape[1] else np.zeros(lo.shape[0])
        ) > 2.0 * NESTED_HALF
        if not np.any(wide):
            return flo, fhi
        if self._nest is None:
            self._nest = NestedForm.of(self.poly)
        nlo, nhi = self._nest.enclose(lo[wide], hi[wide])
        flo, fhi = np.array(flo, dtype=np.float64), np.array(fhi, dtype=np.float64)
        flo[wide] = np.maximum(flo[wide], nlo)
        fhi[wide] = np.minimum(fhi[wide], nhi)
        return flo, fhi

    def linearise(self, lo: Arr, hi: Arr) -> SymLinearisation:
        """First-order Taylor forms with rigorous entrywise remainders, per box."""
        c, cl, ch, cjb, _, _, jb = self._parts(lo, hi)
        n_box = c.shape[0]
        value = cl + 0.5 * (ch - cl)
        vrad = np.maximum(iv.rup(ch - value), iv.rup(value - cl))
        jl, jh = self._jac(jb, n_box)
        cjl, cjh = self._jac(cjb, n_box)
        jac = cjl + 0.5 * (cjh - cjl)
        half = np.maximum(iv.rup(np.asarray(hi) - c), iv.rup(c - np.asarray(lo)))
        dev = np.maximum(iv.rup(jh - jac), iv.rup(jac - jl))
        terms = np.concatenate([vrad[:, :, None], dev * half[:, None, :]], axis=2)
        rem_mv = upper_sum(terms)
        # Second order: vrad + sum_j jrad_j h_j + 1/2 sum_jl M_jl h_j h_l.
        jrad = np.maximum(iv.rup(cjh - jac), iv.rup(jac - cjl))
        hh = 0.5 * half[:, :, None] * half[:, None, :]  # (N, n, n)
        quad = np.einsum("ejl,njl->ne", self._hess, hh)
        terms2 = np.concatenate(
            [vrad[:, :, None], jrad * half[:, None, :], quad[:, :, None]], axis=2
        )
        rem = np.minimum(rem_mv, upper_sum(terms2, extra=2 * self.n * self.n + 4))
        score = _score(jl, jh, np.asarray(hi) - np.asarray(lo))
        t = self._t
        jac_m = jac.reshape(n_box, self.m, t, self.n).transpose(0, 3, 1, 2)  # (N, n, m, t)
        return SymLinearisation(
            value=self._shape(value),
            jac=sym_from_upper(jac_m, self.k).transpose(0, 2, 1, 3, 4),
            rem=self._shape(rem),
            half=half,
            score=score,
        )

    def quadratise(self, lo: Arr, hi: Arr, expand_max: float = float("inf")) -> SymQuadratisation:
        """Second-order Taylor models at the box centres with third-order remainders.

        Only the matrices in :attr:`live` are returned (the others are identically zero).

        Value, Jacobian and Hessian at the centre are enclosed as points (their radii go
        into the remainder); the third-order term bounds ``|d^3 f|`` over the box from
        the monomials (:class:`~vimcert.bounds.trig.third.ThirdRemainder`).

        Variables with a half-width above ``expand_max`` are not expanded: the model is
        Taylor's in the others at every value of these, so value, Jacobian and Hessian
        are enclosed over their whole range (the radii again join the remainder) and
        their ``half`` is reported as 0.
        """
        if not self.live or not self._vars:  # every matrix is identically zero
            n_box, k, p = np.shape(lo)[0], self.k, len(self._vars)
            return SymQuadratisation(
                value=np.zeros((n_box, 0, k, k)),
                jac=np.zeros((n_box, 0, p, k, k)),
                hess=np.zeros((n_box, 0, p, p, k, k)),
                rem=np.zeros((n_box, 0, k, k)),
                half=np.zeros((n_box, p)),
                score=np.zeros((n_box, self.n)),
            )
        if self._quad is None:  # built on first use: only :mod:`quantities` zeta needs it
            self._quad = QuadPolys(self.poly, self.live, self._t, self._vars)
        return quadratise(
            self._quad, lo, hi, expand_max, n=self.n, k=self.k, compiled=self.compiled
        )


def _hessian_sup(poly: TrigPoly, n: int) -> Arr:
    """``(E, n, n)``: ``sup_q |d^2 f / dq_j dq_l|`` per output, from the coefficients.

    Every basis function and its derivatives are bounded by ``j^r`` (frequency ``j``,
    order ``r``), so the sum of ``|a| j_j j_l`` bounds the Hessian of ``P``; Bernstein's
    inequality adds ``m_j m_l eps`` for the residual.
    """
    freq = np.zeros((poly.size, n))
    freq[:, poly.dims] = (poly.index + 1) // 2
    deg = np.zeros(n)
    deg[poly.dims] = poly.degree
    w = freq[:, :, None] * freq[:, None, :]  # (S, n, n), exact small integers
    out = np.einsum("se,sjl->ejl", np.abs(poly.coef), w)
    out = out + poly.eps[:, None, None] * (deg[:, None] * deg[None, :])[None]
    return iv.rup(out * (1.0 + 2.0 * (poly.size + 4) * 2.0**-53))


def _score(jl: Arr, jh: Arr, width: Arr) -> Arr:
    jmag = np.maximum(np.abs(jl), np.abs(jh))
    jmag = np.where(np.isfinite(jmag), jmag, np.finfo(np.float64).max)
    return np.sum(jmag, axis=1) * width


class HybridStackEnclosure:
    """Trig-polynomial boxes and points, graph affine arithmetic for narrow-box Taylor forms.

    Measured on the UR5's dH/dq stack: over boxes of width 1 to 3 rad the trig enclosure
    is 2 to 3 times narrower than interval replay of the CRBA graph, while on boxes below
    0.3 rad affine arithmetic on the graph gives Taylor remainders about half as large as
    the trig form's. Both are rigorous, so each is used where it is tighter.

    Parameters
    ----------
    trig
        The trig-polynomial enclosure (boxes, points, periodicity).
    graph
        The graph enclosure of the same matrices (:class:`SymStackEnclosure`).
    """

    #: Half-width below which :func:`~vimcert.bounds.workspace.model_order.by_width` linearises.
    wide = 0.3
    #: Capability: offers second-order models (:meth:`quadratise`, the trig polynomial's).
    quadratises = True
    #: Who linearises when the trig enclosure is compiled: ``"trig"``
    #: (:meth:`TrigStackEnclosure.linearise`, its enclosures in the kernel; tighter and faster
    #: on the UR5's c_H and zeta at equal boxes, ``docs/bounds-tuning.md``) or ``"graph"``.
    #: Without a compiler the graph's.
    linearise_compiled = "trig"

    def __init__(self, trig: TrigStackEnclosure, graph: SymStackEnclosure) -> None:
        self.trig, self.graph = trig, graph
        self.m, self.k, self.n = trig.m, trig.k, trig.n
        self.relevant = trig.relevant

    @property
    def kernel(self) -> str:
        """What computes the box enclosures (:attr:`TrigStackEnclosure.kernel`)."""
        return self.trig.kernel

    def reduce_box(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """:meth:`TrigStackEnclosure.reduce_box`."""
        return self.trig.reduce_box(lo, hi)

    def fold_box(self, lo: Arr, hi: Arr) -> Fold:
        """:meth:`TrigStackEnclosure.fold_box`."""
        return self.trig.fold_box(lo, hi)

    def points(self, x: Arr) -> Arr:
        """Float matrices at points."""
        return self.trig.points(x)

    def enclose_points(self, x: Arr) -> tuple[Arr, Arr]:
        """Rigorous point enclosures."""
        return self.trig.enclose_points(x)

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        """Interval matrices over boxes (trig)."""
        return self.trig.enclose(lo, hi)

    def linearise(self, lo: Arr, hi: Arr) -> SymLinearisation:
        """Taylor forms over narrow boxes: the trig form's where compiled (see
        :attr:`linearise_compiled`), else graph affine arithmetic."""
        if self.trig.compiled and self.linearise_compiled == "trig":
            return self.trig.linearise(lo, hi)
        return self.graph.linearise(lo, hi)

    def quadratise(self, lo: Arr, hi: Arr, expand_max: float = float("inf")) -> SymQuadratisation:
        """Second-order Taylor models (trig, :meth:`TrigStackEnclosure.quadratise`)."""
        return self.trig.quadratise(lo, hi, expand_max)
