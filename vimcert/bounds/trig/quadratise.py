"""Second-order Taylor models of a trig-polynomial matrix stack over boxes (the quadratisation).

:meth:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure.quadratise` delegates here:
:class:`QuadPolys` holds the polynomials it evaluates (values and first derivatives,
second derivatives per pair ``a <= b``, the third-order remainder) and :func:`quadratise`
builds the models ``A(c + d) = value + sum_j d_j jac_j + 1/2 sum_jl d_j d_l hess_jl + E``.

Value, Jacobian and Hessian at the centre ``c`` are enclosed as points (their radii go into
the remainder); a variable held as an interval (half-width above ``expand_max``) is
enclosed over its whole range instead. Two kernels compute these enclosures, with the
same guarantees: the compiled one (:meth:`~vimcert.bounds.trig.kernel.PolyKernel.enclose`
over the boxes ``[c, c]`` and the held ranges) and NumPy (float values plus the a-priori
error :func:`~vimcert.bounds.trig.poly._float_error`, interval evaluation for held rows);
the third-order remainder is :class:`~vimcert.bounds.trig.third.ThirdRemainder` in both
(its sums are BLAS products already). In NumPy, quadratise is about half of a
second-order zeta run on the UR5, most of it the interval evaluation of the held rows
(``docs/bounds-tuning.md``).

Examples
--------
>>> import casadi as ca, numpy as np
>>> from vimcert.bounds.trig.poly import fit_trig_poly
>>> q = ca.SX.sym("q", 1)
>>> p = fit_trig_poly(ca.Function("f", [q], [ca.vertcat(ca.cos(q), 0.0, 1.0)]))
>>> qp = QuadPolys(p, [0], 3, [0])
>>> qm = quadratise(qp, np.array([[-0.1]]), np.array([[0.1]]), n=1, k=2, compiled=False)
>>> bool(abs(qm.value[0, 0, 0, 0] - 1.0) < 1e-12 and abs(qm.hess[0, 0, 0, 0, 0, 0] + 1.0) < 1e-12)
True
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.linalg import sym_from_upper
from vimcert.bounds.taylor.quadratic import SymQuadratisation
from vimcert.bounds.trig import kernel as trig_kernel
from vimcert.bounds.trig.kernel import PolyKernel
from vimcert.bounds.trig.poly import TrigPoly, _float_error
from vimcert.bounds.trig.stacking import stack_polys
from vimcert.bounds.trig.third import ThirdRemainder

__all__ = ["QuadPolys", "quadratise", "upper_sum"]

Arr = NDArray[np.float64]


class QuadPolys:
    """The polynomials :func:`quadratise` evaluates (live matrices only).

    Parameters
    ----------
    poly
        The stack's polynomial (outputs matrix by matrix, ``t`` upper-triangle entries each).
    live
        The matrices that are not identically zero.
    t
        Upper-triangle entries per matrix.
    vars_
        The variables the models expand in.
    """

    def __init__(self, poly: TrigPoly, live: list[int], t: int, vars_: list[int]) -> None:
        cols = np.concatenate([np.arange(i * t, (i + 1) * t) for i in live]).astype(np.int64)
        sub = TrigPoly(
            poly.n, poly.dims, poly.degree, poly.index, poly.coef[:, cols], poly.eps[cols]
        )
        self.e = int(cols.size)
        self.t, self.m = t, len(live)
        self.vars = list(vars_)
        p = len(vars_)
        pairs = [(a, b) for a in range(p) for b in range(a, p)]
        self.pair_of = np.zeros((p, p), dtype=np.int64)
        for q, (a, b) in enumerate(pairs):
            self.pair_of[a, b] = self.pair_of[b, a] = q
        d1 = [sub.derivative(j) for j in vars_]
        self.first = stack_polys([sub, *d1])
        self.second = stack_polys([d1[a].derivative(vars_[b]) for a, b in pairs] or [sub])
        self.third = ThirdRemainder(sub, vars_)
        self._kernels: tuple[PolyKernel, PolyKernel] | None = None

    def kernels(self) -> tuple[PolyKernel, PolyKernel]:
        """Compiled kernels of :attr:`first` and :attr:`second` (built on first use)."""
        if self._kernels is None:
            self._kernels = (
                trig_kernel.kernel_for(self.first),
                trig_kernel.kernel_for(self.second),
            )
        return self._kernels

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the kernels (ctypes objects); a worker loads its own."""
        return {**self.__dict__, "_kernels": None}


def quadratise(
    qp: QuadPolys,
    lo: Arr,
    hi: Arr,
    expand_max: float = float("inf"),
    *,
    n: int,
    k: int,
    compiled: bool,
) -> SymQuadratisation:
    """Second-order Taylor models at the box centres with third-order remainders.

    ``n`` is the number of variables, ``k`` the matrix size; ``compiled`` selects the
    kernel (both give rigorous models, equal up to the order of float sums). See
    :meth:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure.quadratise`.
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    relevant = np.zeros(n, dtype=bool)
    relevant[qp.vars] = True
    n_box, e, p, t, m = lo.shape[0], qp.e, len(qp.vars), qp.t, qp.m
    c = np.clip(lo + 0.5 * (hi - lo), lo, hi)
    half_all = np.maximum(iv.rup(hi - c), iv.rup(c - lo))
    held = (half_all > expand_max) & relevant[None, :]
    half = np.where(held, 0.0, half_all)[:, qp.vars]
    if compiled:  # one kernel call per polynomial: points [c, c], held variables' ranges
        first_k, second_k = qp.kernels()
        lo_c, hi_c = np.where(held, lo, c), np.where(held, hi, c)
        mid, rad = _ball(*first_k.enclose(lo_c, hi_c))
        smid, srad = _ball(*second_k.enclose(lo_c, hi_c))
    else:
        mid, rad, smid, srad = _numpy_balls(qp, lo, hi, c, held)
    third = qp.third.bound(lo, hi, half)
    share = qp.third.last_share
    # (N, E, p, p) from the (N, pairs * E) stack: pair (a, b) and (b, a) share a column
    hess = smid.reshape(n_box, -1, e)[:, qp.pair_of].transpose(0, 3, 1, 2)
    hrad = srad.reshape(-1, srad.shape[1] // e, e)[:, qp.pair_of].transpose(0, 3, 1, 2)
    jac = mid[:, e:].reshape(n_box, p, e).transpose(0, 2, 1)  # (N, E, p)
    jrad = rad[:, e:].reshape(-1, p, e).transpose(0, 2, 1)
    hh = iv.rup(half[:, :, None] * half[:, None, :])
    quad_rad = (
        np.einsum("nejl,njl->ne", hrad, hh)
        if hrad.shape[0] == n_box
        else (np.einsum("ejl,njl->ne", hrad[0], hh))
    )
    terms = np.stack(
        [
            np.broadcast_to(rad[:, :e], (n_box, e)),
            np.einsum("nej,nj->ne", np.broadcast_to(jrad, jac.shape), half),
            0.5 * quad_rad,
            third,
        ],
        axis=2,
    )
    rem = upper_sum(terms, extra=2 * p * p * p + 8)
    mag = np.abs(jac) + np.einsum("nejl,nl->nej", np.abs(hess), half)
    score = np.zeros((n_box, n))
    # first and second order per unit width, and the third-order remainder's share, so
    # that a variable wide enough for its h^3 term to matter gets split
    score[:, qp.vars] = np.sum(mag, axis=1) * (2.0 * half) + share
    jac_s = sym_from_upper(jac.reshape(n_box, m, t, p).transpose(0, 1, 3, 2), k)
    hess_s = sym_from_upper(hess.reshape(n_box, m, t, p, p).transpose(0, 1, 3, 4, 2), k)
    return SymQuadratisation(
        value=sym_from_upper(mid[:, :e].reshape(n_box, m, t), k),
        jac=jac_s,
        hess=hess_s,
        rem=sym_from_upper(rem.reshape(n_box, m, t), k),
        half=half,
        score=score,
    )


def _ball(lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Midpoints and radii of intervals (the radius rounded up to cover both ends)."""
    mid = lo + 0.5 * (hi - lo)
    return mid, np.maximum(iv.rup(hi - mid), iv.rup(mid - lo))


def _numpy_balls(
    qp: QuadPolys, lo: Arr, hi: Arr, c: Arr, held: NDArray[np.bool_]
) -> tuple[Arr, Arr, Arr, Arr]:
    """First and second derivative balls at the centres (held variables over their range)."""
    mid, rad = _point_ball(qp.first, c)
    smid, srad = _point_ball(qp.second, c)
    rows = np.nonzero(np.any(held, axis=1))[0]
    if rows.size:
        lo_c = np.where(held, lo, c)[rows]
        hi_c = np.where(held, hi, c)[rows]
        rad = np.array(np.broadcast_to(rad, mid.shape))
        srad = np.array(np.broadcast_to(srad, smid.shape))
        for poly, mid_, rad_ in ((qp.first, mid, rad), (qp.second, smid, srad)):
            mid_[rows], rad_[rows] = _ball(*poly.enclose(lo_c, hi_c))
    return mid, rad, smid, srad


#: Float evaluation (:meth:`TrigPoly.values`) is used for point enclosures while every
#: ``j q`` stays below this, so that ``cos``/``sin`` of the rounded product are within the
#: a-priori basis error of the fit's residual check; beyond, interval evaluation.
_FLOAT_ARG_MAX = 64.0


_POINT_ERR: dict[int, tuple[TrigPoly, Arr]] = {}


def _point_ball(poly: TrigPoly, x: Arr) -> tuple[Arr, Arr]:
    """Midpoints and radii ``(N, E)`` enclosing ``f`` (not only ``P``) at the rows of ``x``."""
    top = float(np.max(poly.degree)) if poly.degree.size else 0.0
    if x.size and float(np.max(np.abs(x))) * top <= _FLOAT_ARG_MAX:
        err = _POINT_ERR.get(id(poly))
        if err is None or err[0] is not poly:
            err = (poly, iv.rup(_float_error(poly) + poly.eps))
            _POINT_ERR[id(poly)] = err
        return poly.values(x), np.broadcast_to(err[1], (x.shape[0], poly.n_out))
    return _ball(*poly.enclose(x, x))


def upper_sum(terms: Arr, extra: int = 0) -> Arr:
    """Upper bound of the exact sum of nonnegative terms over the last axis."""
    k = terms.shape[-1] + extra
    return iv.rup(np.sum(terms, axis=-1) * (1.0 + 2.0 * (k + 2) * 2.0**-53))
