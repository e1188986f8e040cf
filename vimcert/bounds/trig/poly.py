"""Trigonometric polynomials with a certified sup-norm residual, fitted to an SX graph.

When :func:`~vimcert.bounds.trig.degree.trig_degrees` proves that an output of an SX
function ``f(q)`` lies in the tensor span ``T = prod_k span{1, cos j q_k, sin j q_k :
j <= m_k}`` (its own degrees ``m_k``), :func:`fit_trig_poly` finds float coefficients ``a``
of ``P(q) = sum_alpha a_alpha phi_alpha(q)`` and a rigorous bound ``eps`` with
``|f(q) - P(q)| <= eps`` for **every** real ``q`` (per output):

1. group the outputs by their degrees and interpolate each group on the tensor grid of
   its own variables, ``theta_kj = 2 pi j / (2 m_k + 1)`` (a real discrete Fourier
   transform per axis; :mod:`vimcert.bounds.trig.grid`). An entry ``H_ij`` of a serial
   chain depends only on the joints after ``min(i, j)``, so the Panda's 28 entries need
   47188 points in 28 small grids where one grid over their union had 15625 points for
   every entry; coefficients below a relative ``1e-14`` of the largest are stored as exact
   zeros (the residual accounts for them), so ``coef`` holds 3357 nonzeros, not 64260;
2. ``E = f - P`` lies in the group's span too, so it equals its own interpolant:
   ``E(q) = sum_p E(q_p) prod_k l_{p_k}(q_k)`` with the Lagrange functions
   ``l_j(t) = D_m(t - theta_j) / (2 m + 1)``, ``|D_m| <= 2 m + 1``; hence
   ``sup |E| <= prod_k (2 m_k + 1) max_p |E(q_p)|``, per output with its group's degrees;
3. ``E(q_p)`` is enclosed by interval replay of the graph over tiny boxes around the float
   nodes that contain the exact nodes, and ``P`` at the nodes by the inverse transform
   with an a-priori bound of its rounding.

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

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.arith import gamma
from vimcert.bounds.sx.program import SXProgram, as_sx_function
from vimcert.bounds.trig.degree import trig_degrees
from vimcert.bounds.trig.grid import (
    BASIS_ERR,
    OutputSlice,
    grid_points,
    grid_size,
    group_degrees,
    merge_groups,
    replay_on_grid,
    residual,
    tensor_coefficients,
    unravel,
)
from vimcert.bounds.trig.trie import Trie, prefix_trie
from vimcert.errors import SolverError

__all__ = ["TrigPoly", "fit_trig_poly"]

Arr = NDArray[np.float64]
IntArr = NDArray[np.int64]
#: Relative size under which fitted coefficients are dropped (the residual covers them).
DROP = 1e-14
#: Fraction of nonzero coefficients up to which the NumPy path multiplies sparsely.
SPARSE = 0.25
#: Points per chunk of :meth:`TrigPoly.values` (its ``(S, chunk)`` temporaries stay small).
CHUNK = 512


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

    @property
    def nnz(self) -> int:
        """Number of nonzero coefficients (over all monomials and outputs)."""
        return int(np.count_nonzero(self.coef))

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the caches (sparse coefficients, trie; rebuilt on first use)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("_split", "_trie")}

    def _dot(self, mono: Arr, part: int, transposed: bool = False) -> Arr:
        """``mono @ C`` for ``C`` the coefficients (``part`` 0), their positive (1) or
        negative (2) part; sparse while at most :data:`SPARSE` of the entries are nonzero.
        ``C.T @ mono`` when ``transposed`` (``mono`` is then ``(S, N)``).

        Only the order of the float sums differs from the dense product, and every
        a-priori bound of these sums (``gamma_k sum |a|``) holds in any order.
        """
        split = self.__dict__.get("_split")
        if split is None:
            parts = (self.coef, np.maximum(self.coef, 0.0), np.minimum(self.coef, 0.0))
            if self.nnz <= SPARSE * self.coef.size:
                from scipy import sparse  # deferred: only the sparse polynomials need it

                split = tuple(sparse.csc_array(a) for a in parts)
            else:
                split = parts
            object.__setattr__(self, "_split", split)  # a cache, not a field
        if transposed:
            return np.asarray(split[part].T @ mono, dtype=np.float64)
        return np.asarray(mono @ split[part], dtype=np.float64)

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

    @property
    def trie(self) -> Trie:
        """The prefix trie of the monomials (:mod:`vimcert.bounds.trig.trie`), built once."""
        trie = self.__dict__.get("_trie")
        if trie is None:
            trie = prefix_trie(self.index)
            object.__setattr__(self, "_trie", trie)  # a cache, not a field
        return trie

    def monomials(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """Interval ranges ``(N, S)`` of every monomial over each box.

        Per monomial, 1 times its factors in axis order; the products of a common prefix
        are computed once (:attr:`trie`).
        """
        blo, bhi = self._basis(lo, hi)
        t = self.trie
        n_box = lo.shape[0]
        if t.n_nodes == 0:
            return np.ones((n_box, self.size)), np.ones((n_box, self.size))
        nlo = np.empty((n_box, t.n_nodes))
        nhi = np.empty((n_box, t.n_nodes))
        for a, b in zip(t.levels[:-1], t.levels[1:], strict=True):
            axis, col = int(t.axis[a]), t.basis[a:b]
            if a == 0:
                plo = phi = np.ones((n_box, b - a))
            else:
                plo, phi = nlo[:, t.parent[a:b]], nhi[:, t.parent[a:b]]
            nlo[:, a:b], nhi[:, a:b] = iv.mul(plo, phi, blo[axis][:, col], bhi[axis][:, col])
        return nlo[:, t.mono_node], nhi[:, t.mono_node]

    def values(self, x: Arr) -> Arr:
        """Float values ``(N, E)`` at the rows of ``x``.

        In chunks of :data:`CHUNK` points, monomials along the rows (the gathers copy
        contiguous rows and the temporaries stay small).
        """
        x = np.asarray(x, dtype=np.float64)
        return np.vstack(
            [self._values_t(x[s : s + CHUNK]).T for s in range(0, x.shape[0], CHUNK)]
            or [np.zeros((0, self.n_out))]
        )

    def _values_t(self, x: Arr) -> Arr:
        """``(E, N)`` float values at the rows of ``x`` (products shared as in :attr:`trie`)."""
        t = self.trie
        if t.n_nodes == 0:
            return self._dot(np.ones((self.size, x.shape[0])), 0, transposed=True)
        rows: dict[int, Arr] = {}
        for axis, k in enumerate(self.dims):
            cols = [np.ones(x.shape[0])]
            for j in range(1, int(self.degree[axis]) + 1):
                cols += [np.cos(j * x[:, k]), np.sin(j * x[:, k])]
            rows[axis] = np.stack(cols)
        nodes = np.empty((t.n_nodes, x.shape[0]))
        for a, b in zip(t.levels[:-1], t.levels[1:], strict=True):
            factor = rows[int(t.axis[a])][t.basis[a:b]]
            nodes[a:b] = factor if a == 0 else nodes[t.parent[a:b]] * factor  # 1 * f is f
        return self._dot(nodes[t.mono_node], 0, transposed=True)

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """Rigorous enclosures ``(N, E)`` of ``f`` (not only ``P``) over each box."""
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        mlo, mhi = self.monomials(lo, hi)
        return self._sum(mlo, mhi)

    def _sum(self, mlo: Arr, mhi: Arr) -> tuple[Arr, Arr]:
        low = self._dot(mlo, 1) + self._dot(mhi, 2)
        high = self._dot(mhi, 1) + self._dot(mlo, 2)
        # |monomial| <= 1 (+ rounding), so each float sum is within gamma * sum|a| of exact.
        err = iv.rup(gamma(2 * self.size + 4, 1.01) * np.sum(np.abs(self.coef), axis=0) * 1.01)
        slack = iv.rup(err + self.eps)
        return iv.rdown(low - slack), iv.rup(high + slack)


def _float_error(poly: TrigPoly) -> Arr:
    """Bound of ``|fl(P(node)) - P(exact node)|`` per output (float evaluation of values()).

    Each of the ``d`` factors of a monomial is within :data:`BASIS_ERR` of the exact
    basis value (all at most 1 in magnitude), so a float monomial is within
    ``1.01 d eta + gamma_d`` of the exact one; the sum over ``S`` monomials adds
    ``gamma_S`` relative. Times ``sum |a|``.
    """
    d = max(int(poly.dims.size), 1)
    per = (
        1.01 * d * BASIS_ERR
        + gamma(d + 1, 1.01)
        + gamma(poly.size + 1, 1.01) * (1.0 + BASIS_ERR) ** d
    )
    return iv.rup(np.sum(np.abs(poly.coef), axis=0) * per * 1.01)


def fit_trig_poly(
    fn: ca.Function, *, max_monomials: int = 200_000, drop: float = DROP
) -> TrigPoly | None:
    """Fit ``f`` exactly in the trigonometric basis and certify the residual, or None.

    Outputs of equal degrees are fitted together on the grid of their own variables
    (:mod:`vimcert.bounds.trig.grid`); each output's residual has its own Lebesgue factor.
    Coefficients below a relative ``drop`` of the largest are stored as exact zeros (the
    residual covers them), so :attr:`TrigPoly.coef` is sparse where ``f`` is.

    Parameters
    ----------
    fn
        SX function of one vector ``q`` with one output (read as a column).
    max_monomials
        Refuse (None) when the grids of all groups together would exceed this many points.
    drop
        Coefficients at most ``drop`` times the largest one are set to zero (the residual
        covers them, however large ``drop`` is).

    Returns
    -------
    TrigPoly or None
        None when the graph is not provably a trigonometric polynomial.
    """
    fn = as_sx_function(fn)
    prog = SXProgram(fn)
    if prog.n_out != int(fn.numel_out(0)):
        raise SolverError("casadi", "the output must be dense", "fitting a trig polynomial")
    deg = trig_degrees(prog)
    if deg is None:
        return None
    n = prog.n_in
    groups = group_degrees(deg)
    if sum(grid_size(row) for row, _ in groups) > max_monomials:
        return None
    fits = []
    for row, outputs in groups:
        sub = prog if len(groups) == 1 else OutputSlice(prog, outputs)
        dims = np.nonzero(row > 0)[0].astype(np.int64)
        vals, flo, fhi = replay_on_grid(sub, grid_points(n, dims, row[dims]))
        fits.append((outputs, dims, row[dims], tensor_coefficients(vals, row[dims]), flo, fhi))
    scale = max(float(np.max(np.abs(f[3]))) for f in fits)
    top = deg.max(axis=0) if deg.size else np.zeros(n, dtype=np.int64)
    dims = np.nonzero(top > 0)[0].astype(np.int64)
    blocks = []
    eps = np.zeros(prog.n_out)
    for outputs, gdims, gdeg, coef, flo, fhi in fits:
        coef = np.where(np.abs(coef) > drop * scale, coef, 0.0)
        eps[outputs] = residual(coef, gdeg, flo, fhi)
        rows = np.nonzero(np.any(coef != 0.0, axis=1))[0]
        index = np.zeros((rows.size, dims.size), dtype=np.int64)
        index[:, np.searchsorted(dims, gdims)] = unravel(rows, 2 * gdeg + 1)
        blocks.append((index, outputs, coef[rows]))
    index, coef = merge_groups(blocks, top[dims], prog.n_out)
    return TrigPoly(n, dims, top[dims].astype(np.int64), index, coef, eps)
