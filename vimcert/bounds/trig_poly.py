"""Trigonometric polynomials with a certified sup-norm residual, fitted to an SX graph.

When :func:`~vimcert.bounds.trig_degree.trig_degrees` proves that every output of an SX
function ``f(q)`` lies in the tensor span ``T = prod_k span{1, cos j q_k, sin j q_k :
j <= m_k}``, :func:`fit_trig_poly` finds float coefficients ``a`` of ``P(q) = sum_alpha
a_alpha phi_alpha(q)`` and a rigorous bound ``eps`` with ``|f(q) - P(q)| <= eps`` for
**every** real ``q`` (per output):

1. interpolate ``f`` on the tensor grid ``theta_kj = 2 pi j / (2 m_k + 1)`` (a real
   discrete Fourier transform per axis; coefficients below a relative ``1e-14`` of the
   largest are dropped, which the residual accounts for);
2. ``E = f - P`` lies in ``T`` too, so it equals its own interpolant:
   ``E(q) = sum_p E(q_p) prod_k l_{p_k}(q_k)`` with the Lagrange functions
   ``l_j(t) = D_m(t - theta_j) / (2 m + 1)``, ``|D_m| <= 2 m + 1``; hence
   ``sup |E| <= prod_k (2 m_k + 1) max_p |E(q_p)|``;
3. ``E(q_p)`` is enclosed by interval replay of the graph and interval evaluation of ``P``
   over tiny boxes around the float nodes that contain the exact nodes.

Derivatives are exact in the coefficients (``d/dt cos jt = -j sin jt``), and Bernstein's
inequality for trigonometric polynomials, ``sup |dE/dq_k| <= m_k sup |E|``, carries the
residual over to them.

Evaluation over boxes (:meth:`TrigPoly.enclose`): each basis function's range over a box
edge is exact up to outward rounding (interval ``cos``/``sin``), the range of a product of
functions of different variables is the product of their ranges, so each monomial's
range is enclosed to rounding; the sum over monomials loses only the correlation between
monomials. Float rounding of the sum is bounded by ``gamma_S sum |a|`` since every basis
function is at most 1 in magnitude.

Examples
--------
>>> import casadi as ca, numpy as np
>>> q = ca.SX.sym("q", 2)
>>> f = ca.Function("f", [q], [ca.vertcat(ca.cos(q[1]) ** 2, 3 * ca.sin(q[0]) * ca.cos(q[1]))])
>>> p = fit_trig_poly(f)
>>> bool(np.all(p.eps < 1e-10)), p.size  # 1, cos(2 q_1), sin(q_0) cos(q_1)
(True, 3)
>>> lo, hi = p.enclose(np.array([[0.1, 0.2]]), np.array([[0.3, 0.4]]))
>>> bool(lo[0, 0] <= np.cos(0.4) ** 2 and np.cos(0.2) ** 2 <= hi[0, 0])
True
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds import interval as iv
from vimcert.bounds.interval import gamma
from vimcert.bounds.sx_program import SXProgram
from vimcert.bounds.trig_degree import trig_degrees
from vimcert.errors import SolverError

__all__ = ["TrigPoly", "fit_trig_poly"]

Arr = NDArray[np.float64]
IntArr = NDArray[np.int64]
#: Relative size under which fitted coefficients are dropped (the residual covers them).
DROP = 1e-14


@dataclass(frozen=True)
class TrigPoly:
    """``P(q) = coef.T @ phi(q)`` plus a certified residual, for a vector of outputs.

    Attributes
    ----------
    n
        Number of variables of ``q``.
    dims
        The variables the polynomial depends on, shape ``(d,)``.
    degree
        Per such variable its degree ``m_k``.
    index
        ``(S, d)`` basis index per monomial and variable: 0 is 1, ``2j - 1`` is
        ``cos(j q)``, ``2j`` is ``sin(j q)``.
    coef
        ``(S, E)`` coefficients (``E`` outputs).
    eps
        ``(E,)`` rigorous bound of ``sup_q |f(q) - P(q)|`` per output.
    """

    n: int
    dims: IntArr
    degree: IntArr
    index: IntArr
    coef: Arr
    eps: Arr

    @property
    def size(self) -> int:
        """Number of monomials kept."""
        return int(self.index.shape[0])

    @property
    def n_out(self) -> int:
        """Number of outputs."""
        return int(self.coef.shape[1])

    def derivative(self, k: int) -> TrigPoly:
        """``dP/dq_k`` exactly, with the residual scaled by Bernstein's factor ``m_k``."""
        where = np.nonzero(self.dims == k)[0]
        if where.size == 0:
            return TrigPoly(
                self.n,
                self.dims,
                self.degree,
                self.index[:1],
                np.zeros((1, self.n_out)),
                np.zeros(self.n_out),
            )
        axis = int(where[0])
        b = self.index[:, axis]
        j = (b + 1) // 2
        keep = b > 0
        # d/dt cos(jt) = -j sin(jt) (index 2j), d/dt sin(jt) = j cos(jt) (index 2j - 1).
        new_b = np.where(b % 2 == 1, b + 1, b - 1)
        sign = np.where(b % 2 == 1, -1.0, 1.0) * j
        index = self.index[keep].copy()
        index[:, axis] = new_b[keep]
        coef = self.coef[keep] * sign[keep, None]  # exact: j is a small integer
        eps = iv.rup(self.eps * float(self.degree[axis]))
        return TrigPoly(self.n, self.dims, self.degree, index, coef, eps)._nonempty()

    def _nonempty(self) -> TrigPoly:
        """Itself, or the zero polynomial with one (constant) monomial when none is left.

        Differentiation maps distinct monomials to distinct ones, so no merging is needed.
        """
        if self.index.shape[0] == 0:
            return TrigPoly(
                self.n,
                self.dims,
                self.degree,
                np.zeros((1, self.dims.size), dtype=np.int64),
                np.zeros((1, self.n_out)),
                self.eps,
            )
        return self

    def scaled(self, factor: float) -> TrigPoly:
        """``factor * P`` for ``factor`` a power of two or -1 (exact)."""
        return TrigPoly(
            self.n,
            self.dims,
            self.degree,
            self.index,
            self.coef * factor,
            self.eps * abs(factor),
        )

    def _basis(self, lo: Arr, hi: Arr) -> tuple[list[Arr], list[Arr]]:
        """Interval ranges of the basis functions of each variable over the boxes."""
        blo: list[Arr] = []
        bhi: list[Arr] = []
        for axis, k in enumerate(self.dims):
            m = int(self.degree[axis])
            a, b = lo[:, k], hi[:, k]
            cols_lo = [np.ones_like(a)]
            cols_hi = [np.ones_like(a)]
            for j in range(1, m + 1):
                ja, jb = (a, b) if j == 1 else (iv.rdown(j * a), iv.rup(j * b))
                cl, ch = iv.cos(ja, jb)
                sl, sh = iv.sin(ja, jb)
                cols_lo += [cl, sl]
                cols_hi += [ch, sh]
            blo.append(np.stack(cols_lo, axis=1))
            bhi.append(np.stack(cols_hi, axis=1))
        return blo, bhi

    def monomials(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """Interval ranges ``(N, S)`` of every monomial over each box."""
        blo, bhi = self._basis(lo, hi)
        n_box = lo.shape[0]
        mlo = np.ones((n_box, self.size))
        mhi = np.ones((n_box, self.size))
        for axis in range(self.dims.size):
            col = self.index[:, axis]
            if not np.any(col):
                continue
            mlo, mhi = iv.mul(mlo, mhi, blo[axis][:, col], bhi[axis][:, col])
        return mlo, mhi

    def values(self, x: Arr) -> Arr:
        """Float values ``(N, E)`` at the rows of ``x``."""
        x = np.asarray(x, dtype=np.float64)
        mono = np.ones((x.shape[0], self.size))
        for axis, k in enumerate(self.dims):
            m = int(self.degree[axis])
            cols = [np.ones(x.shape[0])]
            for j in range(1, m + 1):
                cols += [np.cos(j * x[:, k]), np.sin(j * x[:, k])]
            basis = np.stack(cols, axis=1)
            col = self.index[:, axis]
            if np.any(col):
                mono = mono * basis[:, col]
        return mono @ self.coef

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """Rigorous enclosures ``(N, E)`` of ``f`` (not only ``P``) over each box."""
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        mlo, mhi = self.monomials(lo, hi)
        return self._sum(mlo, mhi)

    def _sum(self, mlo: Arr, mhi: Arr) -> tuple[Arr, Arr]:
        pos = np.maximum(self.coef, 0.0)
        neg = np.minimum(self.coef, 0.0)
        low = mlo @ pos + mhi @ neg
        high = mhi @ pos + mlo @ neg
        # |monomial| <= 1 (+ rounding), so each float sum is within gamma * sum|a| of exact.
        err = iv.rup(gamma(2 * self.size + 4, 1.01) * np.sum(np.abs(self.coef), axis=0) * 1.01)
        slack = iv.rup(err + self.eps)
        return iv.rdown(low - slack), iv.rup(high + slack)


#: Absolute error bound of one float basis value ``cos(j t)``/``sin(j t)`` at a float node
#: against the exact value at the exact node: libm (16 ulp of 1) plus ``j`` times the
#: node's own error (a few ulp of 2 pi); generous.
_BASIS_ERR = 1e-13


def _float_error(poly: TrigPoly) -> Arr:
    """Bound of ``|fl(P(node)) - P(exact node)|`` per output (float evaluation of values()).

    Each of the ``d`` factors of a monomial is within :data:`_BASIS_ERR` of the exact
    basis value (all at most 1 in magnitude), so a float monomial is within
    ``1.01 d eta + gamma_d`` of the exact one; the sum over ``S`` monomials adds
    ``gamma_S`` relative. Times ``sum |a|``.
    """
    d = max(int(poly.dims.size), 1)
    per = (
        1.01 * d * _BASIS_ERR
        + gamma(d + 1, 1.01)
        + gamma(poly.size + 1, 1.01) * (1.0 + _BASIS_ERR) ** d
    )
    return iv.rup(np.sum(np.abs(poly.coef), axis=0) * per * 1.01)


def _grid_nodes(m: int) -> Arr:
    return 2.0 * np.pi * np.arange(2 * m + 1) / (2 * m + 1)


def _transform(m: int) -> Arr:
    """Matrix mapping values at the ``2m + 1`` nodes to the coefficients (real DFT)."""
    t = _grid_nodes(m)
    cols = [np.ones_like(t)]
    for j in range(1, m + 1):
        cols += [np.cos(j * t), np.sin(j * t)]
    basis = np.stack(cols, axis=1)  # (nodes, basis)
    w = np.full(2 * m + 1, 2.0 / (2 * m + 1))
    w[0] = 1.0 / (2 * m + 1)
    return w[:, None] * basis.T


def fit_trig_poly(fn: ca.Function, *, max_monomials: int = 200_000) -> TrigPoly | None:
    """Fit ``f`` exactly in the trigonometric basis and certify the residual, or None.

    Parameters
    ----------
    fn
        SX function of one vector ``q`` with one output (read as a column).
    max_monomials
        Refuse (None) when the tensor grid would exceed this many points.

    Returns
    -------
    TrigPoly or None
        None when the graph is not provably a trigonometric polynomial.
    """
    prog = SXProgram(fn)
    if prog.n_out != int(fn.numel_out(0)):
        raise SolverError("casadi", "the output must be dense", "fitting a trig polynomial")
    deg = trig_degrees(prog)
    if deg is None:
        return None
    n = prog.n_in
    top = deg.max(axis=0) if deg.size else np.zeros(n, dtype=np.int64)
    dims = np.nonzero(top > 0)[0].astype(np.int64)
    degree = top[dims].astype(np.int64)
    shape = tuple(int(2 * m + 1) for m in degree)
    total = int(np.prod(shape)) if shape else 1
    if total > max_monomials:
        return None
    # Grid points (row-major over the tensor), values in floats.
    nodes = [_grid_nodes(int(m)) for m in degree]
    grid = np.zeros((total, n))
    for axis, pts in enumerate(itertools.product(*nodes) if shape else [()]):
        grid[axis, dims] = pts
    values = prog.floats(grid)  # (total, E)
    n_out = values.shape[1]
    tensor = values.reshape(*shape, n_out)
    for axis, m in enumerate(degree):
        tensor = np.moveaxis(np.tensordot(_transform(int(m)), tensor, axes=([1], [axis])), 0, axis)
    coef_full = tensor.reshape(total, n_out)
    scale = np.max(np.abs(coef_full)) if coef_full.size else 0.0
    keep = np.any(np.abs(coef_full) > DROP * scale, axis=1)
    if not np.any(keep):
        keep[0] = True
    index = np.array(list(np.ndindex(*shape)) if shape else [()], dtype=np.int64).reshape(
        total, dims.size
    )
    poly = TrigPoly(n, dims, degree, index[keep], coef_full[keep], np.zeros(n_out))
    # Residual at the exact nodes: f by interval replay over tiny boxes that contain them,
    # P in floats at the float nodes plus an a-priori bound of everything that differs.
    glo = grid.copy()
    ghi = grid.copy()
    for _ in range(4):
        glo, ghi = iv.rdown(glo), iv.rup(ghi)
    glo[:, dims] = np.where(grid[:, dims] == 0.0, 0.0, glo[:, dims])
    ghi[:, dims] = np.where(grid[:, dims] == 0.0, 0.0, ghi[:, dims])
    flo, fhi = prog.interval(glo, ghi)
    p_float = np.vstack([poly.values(grid[s : s + 2048]) for s in range(0, total, 2048)])
    delta = _float_error(poly)
    with np.errstate(invalid="ignore"):
        gap = np.maximum(iv.rup(fhi - p_float), iv.rup(p_float - flo)) + delta
    lebesgue = float(np.prod([2 * m + 1 for m in degree])) if shape else 1.0
    eps = iv.rup(np.max(gap, axis=0) * lebesgue * (1.0 + 1e-12))
    return TrigPoly(n, dims, degree, poly.index, poly.coef, eps)
