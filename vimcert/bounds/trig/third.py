"""The third-order Taylor remainder of a trigonometric polynomial over boxes, from its monomials.

For ``P = sum_s a_s prod_k phi_{s k}(q_k)`` (:class:`~vimcert.bounds.trig.poly.TrigPoly`),
a third derivative ``d^3 P / dq_j dq_l dq_r`` multiplies each monomial by the product of
its frequencies in ``j, l, r`` and, in every variable differentiated an odd number of
times, swaps ``cos`` and ``sin``. So over a box

``sup |d^3 P / dq_j dq_l dq_r| <= sum_s |a_s| F_{s,jlr} prod_k sup_box |psi_{s k}|``,

with ``psi`` the basis function or its swap (exact ranges, :func:`~vimcert.bounds.interval.arith.cos`
and ``sin``). Bernstein's inequality adds ``m_j m_l m_r eps`` for the fit's residual. The
remainder of the second-order Taylor model at the centre ``c`` is then
``|f(c + d) - T_2(d)| <= 1/6 sum_{j,l,r} sup |d^3 f| |d_j| |d_l| |d_r|``, where the sum runs
over ordered triples (an unordered one counted by its number of permutations). Near a
point this is the local third derivative, not the global one (``sum_s |a_s| F_s``), which
is several times smaller on the arms measured.

Examples
--------
>>> import casadi as ca, numpy as np
>>> from vimcert.bounds.trig.poly import fit_trig_poly
>>> q = ca.SX.sym("q", 1)
>>> p = fit_trig_poly(ca.Function("f", [q], [ca.sin(q)]))
>>> rem = ThirdRemainder(p, [0])
>>> b = rem.bound(np.array([[-0.1]]), np.array([[0.1]]), np.array([[0.1]]))  # |cos| <= 1
>>> bool(0.1**3 / 6 <= b[0, 0] <= 0.1**3 / 6 * (1 + 1e-9))
True
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.linalg import inflate
from vimcert.bounds.trig.poly import TrigPoly

__all__ = ["ThirdRemainder"]

Arr = NDArray[np.float64]


class ThirdRemainder:
    """Bounds of the third-order remainder of every output of ``poly`` over boxes.

    Parameters
    ----------
    poly
        The polynomial (all its outputs).
    vars_
        The variables the Taylor model expands in (the others have zero width or do not
        occur).
    """

    def __init__(self, poly: TrigPoly, vars_: list[int]) -> None:
        self.poly = poly
        self.vars = list(vars_)
        freq = np.zeros((poly.size, poly.n))
        freq[:, poly.dims] = (poly.index + 1) // 2
        deg = np.zeros(poly.n)
        deg[poly.dims] = poly.degree
        self._abs = np.abs(poly.coef)
        triples = list(itertools.combinations_with_replacement(range(len(self.vars)), 3))
        self._triples = []
        for tri in triples:
            counts = np.zeros(poly.n, dtype=np.int64)
            for a in tri:
                counts[self.vars[a]] += 1
            weight = np.prod(freq ** counts[None, :], axis=1)  # exact small integers
            odd = tuple(int(k) for k in np.nonzero(counts % 2)[0])
            perms = len(set(itertools.permutations(tri)))
            eps = float(np.prod(deg**counts))
            self._triples.append((tri, weight, odd, perms, eps))
        # swapped basis index: cos(j) (2j - 1) <-> sin(j) (2j); the constant stays (its
        # derivative is zero, and then so is the frequency weight)
        self._mult = np.zeros((len(self._triples), len(self.vars)))
        for q, (tri, *_rest) in enumerate(self._triples):
            for a in tri:
                self._mult[q, a] += 1.0
        #: :meth:`bound`'s per-variable shares of its last call (split heuristic).
        self.last_share = np.zeros((0, len(self.vars)))
        b = poly.index
        self._swap = np.where(b == 0, 0, np.where(b % 2 == 1, b + 1, b - 1))

    def bound(self, lo: Arr, hi: Arr, half: Arr) -> Arr:
        """``(N, E)`` bounds of ``|f(c + d) - T_2(d)|`` for ``|d_j| <= half_j`` (``j`` in vars).

        Parameters
        ----------
        lo, hi
            ``(N, n)`` the boxes (the ranges of the basis functions are taken over them).
        half
            ``(N, p)`` half-widths of the variables in ``vars``, in their order.
        """
        poly = self.poly
        n_box = lo.shape[0]
        mags = []
        for axis, k in enumerate(poly.dims):
            m = int(poly.degree[axis])
            a, b = lo[:, k], hi[:, k]
            cols = [np.ones_like(a)]
            for j in range(1, m + 1):
                ja, jb = (a, b) if j == 1 else (iv.rdown(j * a), iv.rup(j * b))
                cl, ch = iv.cos(ja, jb)
                sl, sh = iv.sin(ja, jb)
                cols += [np.maximum(np.abs(cl), np.abs(ch)), np.maximum(np.abs(sl), np.abs(sh))]
            mags.append(np.minimum(np.stack(cols, axis=1), 1.0))
        cache: dict[tuple[int, ...], Arr] = {}
        n_tri = len(self._triples)
        stack = np.empty((n_box, n_tri, poly.size))
        coef = np.empty((n_box, n_tri))
        for q, (tri, weight, odd, perms, _) in enumerate(self._triples):
            mono = cache.get(odd)
            if mono is None:
                mono = np.ones((n_box, poly.size))
                for axis in range(poly.dims.size):
                    col = (
                        self._swap[:, axis] if int(poly.dims[axis]) in odd else poly.index[:, axis]
                    )
                    if np.any(col):
                        mono = mono * mags[axis][:, col]
                cache[odd] = mono
            # 1/6 sum over ordered triples = perms/6 per unordered one
            hprod = (perms / 6.0) * half[:, tri[0]] * half[:, tri[1]] * half[:, tri[2]]
            stack[:, q] = mono * weight[None, :]
            coef[:, q] = hprod
        # sum_q coef_q (stack_q @ |a|) = (sum_q coef_q stack_q) @ |a|: all terms nonnegative
        total = np.einsum("nq,nqs->ns", coef, stack) @ self._abs
        eps_w = np.array([t[4] for t in self._triples])
        total = total + (coef @ eps_w)[:, None] * poly.eps[None, :]
        d = max(int(poly.dims.size), 1)
        self.last_share = self._share(coef, stack)
        return inflate(total, d + poly.size + 3 * len(self._triples) + 12)

    def _share(self, coef: Arr, stack: Arr) -> Arr:
        """``(N, p)``: each variable's part of the remainder summed over the outputs (a
        split heuristic, not a bound): a triple's term counted once per occurrence."""
        per = coef * (stack @ np.sum(self._abs, axis=1))  # (N, T)
        return per @ self._mult
