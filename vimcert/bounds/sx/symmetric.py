"""Enclosures of stacks of symmetric matrix expressions ``A_1(q), ..., A_m(q)`` over boxes.

Only the symmetric part ``(A + A^T) / 2`` of each matrix is used (it is what quadratic
forms and eigenvalues of a symmetric matrix see), and only its upper triangle is enclosed,
so the interval matrices produced are exactly symmetric.

Examples
--------
>>> import casadi as ca, numpy as np
>>> q = ca.SX.sym("q", 1)
>>> enc = SymStackEnclosure([ca.diag(ca.vertcat(ca.cos(q), 1.0))], q)
>>> lo, hi, _ = enc.enclose(np.array([[0.0]]), np.array([[0.1]]))
>>> lo.shape
(1, 1, 2, 2)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval.linalg import sym_from_upper
from vimcert.bounds.sx.centred import CentredEnclosure
from vimcert.errors import SolverError

__all__ = ["SymLinearisation", "SymStackEnclosure"]

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class SymLinearisation:
    """``A_i(c + d) = value_i + sum_j d_j jac_ij + E_i``, ``|E_i| <= rem_i`` entrywise.

    Attributes
    ----------
    value
        ``(N, m, k, k)`` symmetric float matrices.
    jac
        ``(N, m, n, k, k)`` symmetric float matrices.
    rem
        ``(N, m, k, k)`` nonnegative, symmetric.
    half
        ``(N, n)`` half-widths.
    score
        ``(N, n)`` split scores.
    """

    value: Arr
    jac: Arr
    rem: Arr
    half: Arr
    score: Arr


class SymStackEnclosure:
    """Centred enclosures of the symmetric parts of ``m`` square ``k x k`` SX matrices.

    Parameters
    ----------
    mats
        The matrices, SX expressions in ``q`` of equal square shape.
    q
        The SX symbol vector.

    Attributes
    ----------
    m, k, n
        Number of matrices, their size, and the number of variables.
    """

    #: Capability: no second-order models (only :meth:`linearise`).
    quadratises = False

    def __init__(self, mats: Sequence[ca.SX], q: ca.SX) -> None:
        if not mats:
            raise SolverError("casadi", "no matrices given", "building an enclosure")
        k = int(mats[0].size1())
        if any(int(a.size1()) != k or int(a.size2()) != k for a in mats):
            raise SolverError("casadi", "matrices must be square and of one size", "enclosing")
        self.m, self.k, self.n = len(mats), k, int(q.numel())
        iu = np.triu_indices(k)
        entries = [
            0.5 * (a[int(i), int(j)] + a[int(j), int(i)]) if i != j else a[int(i), int(i)]
            for a in mats
            for i, j in zip(*iu)
        ]
        self._enc = CentredEnclosure(ca.vertcat(*entries), q)
        stacked = ca.vertcat(*entries)
        #: Variables the matrices depend on structurally (the others never need splitting).
        self.relevant = np.array(
            [bool(ca.depends_on(stacked, q[j])) for j in range(self.n)], dtype=bool
        )
        self._t = len(iu[0])

    def _shape(self, flat: Arr) -> Arr:
        return sym_from_upper(flat.reshape(-1, self.m, self._t), self.k)

    def points(self, x: Arr) -> Arr:
        """Float matrices at the rows of ``x``: shape ``(N, m, k, k)``."""
        return self._shape(self._enc.points(x))

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        """Interval matrices over each box: ``(lo, hi)`` of shape ``(N, m, k, k)``, scores ``(N, n)``."""
        flo, fhi, score = self._enc.enclose(lo, hi)
        return self._shape(flo), self._shape(fhi), score

    def linearise(self, lo: Arr, hi: Arr) -> SymLinearisation:
        """Symmetric first-order Taylor forms with entrywise remainders, per box."""
        lin = self._enc.linearise(lo, hi)
        n = lin.half.shape[1]
        jac = lin.jac.transpose(0, 2, 1).reshape(-1, n, self.m, self._t)
        return SymLinearisation(
            value=self._shape(lin.value),
            jac=sym_from_upper(jac, self.k).transpose(0, 2, 1, 3, 4),
            rem=self._shape(lin.rem),
            half=lin.half,
            score=lin.score,
        )

    def enclose_points(self, x: Arr) -> tuple[Arr, Arr]:
        """Rigorous enclosures of the matrices at the rows of ``x`` (rounding errors only)."""
        flo, fhi, _ = self._enc.enclose(x, x)
        return self._shape(flo), self._shape(fhi)
