"""The transformed derivative blocks of the congruence bound and their natural enclosure.

:class:`~vimcert.bounds.congruence.bound.CongruenceBound` encloses ``G = X M X^T`` and its
derivatives over a box. Every derivative block ``b`` of a trig polynomial is
``sum_s w[b, s] C_s phi_{map[b, s]}`` (:func:`~vimcert.bounds.trig.taylor.derivative_blocks`),
so the congruence acts on the coefficients: ``D_s = upper(X C_s X^T) = T upper(C_s)``,
computed in floats. The rounding of that product and of the later sums over monomials
is covered a priori, because every basis function is at most 1 in magnitude: the
transform errs by at most ``gamma |T| (sum_s |C_s|)``, which the bound folds into the
residual ``err`` before the transform, and the sums by
``gamma_{2 S + 8} max|w| sum_s |D_s|`` (:attr:`TransformedBlocks.slack`). The fit residual ``|E| <= eps`` becomes
``|T| eps``.

Examples
--------
>>> import numpy as np
>>> one = np.ones((1, 1, 1, 1))  # one box, a 1 x 1 member, T = 1
>>> c0 = np.array([[[2.0]], [[0.5]]])  # 2 phi_0 + 0.5 phi_1
>>> tb = transform_blocks(one, one, c0, np.zeros((1, 1, 1)),
...                       (np.array([[0, 1]]), np.array([[1.0, 1.0]])))
>>> lo, hi = tb.natural(np.array([[1.0, -1.0]]), np.ones((1, 2)), np.array([0]), False)
>>> bool(lo[0, 0, 0] <= 1.5 and 2.5 <= hi[0, 0, 0] < 2.5 + 1e-12)
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.arith import gamma
from vimcert.bounds.interval.linalg import inflate
from vimcert.bounds.trig import kernel as trig_kernel

__all__ = ["TransformedBlocks", "transform_blocks"]

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class TransformedBlocks:
    """The transformed coefficients of every derivative block, per box.

    Attributes
    ----------
    coef
        ``(N, S, m t)``: ``D_s`` per box (members' upper triangles side by side).
    slack
        ``(N, B, m t)``: what every block's enclosure adds for the residual and the
        rounding of the transform and of the sums.
    map, w
        The blocks' monomials and exact integer weights ``(B, S)``.
    """

    coef: Arr
    slack: Arr
    map: NDArray[np.int64]
    w: Arr

    def natural(
        self, mlo: Arr, mhi: Arr, sel: NDArray[np.int64], compiled: bool
    ) -> tuple[Arr, Arr]:
        """Enclosures ``(N, len(sel), m t)`` of the blocks ``sel`` from monomial ranges.

        ``sum_s w[b, s] D_s [phi_{map[b, s]}]`` in midpoint-radius form; ``compiled`` runs
        it in :func:`vimcert.bounds.trig.kernel.natural` (the same products, the sums over
        monomials in another order, which the same ``gamma`` covers).
        """
        s0 = self.coef.shape[1]
        if compiled:
            return trig_kernel.natural(
                (mlo, mhi), (self.map, self.w), sel, self.coef, self.slack, s0 + 2
            )
        mc = mlo + 0.5 * (mhi - mlo)
        mr = np.maximum(iv.rup(mhi - mc), iv.rup(mc - mlo))
        wc = mc[:, self.map[sel]] * self.w[sel]  # (N, b, s)
        wr = mr[:, self.map[sel]] * np.abs(self.w[sel])
        mid = wc @ self.coef
        rad = inflate(wr @ np.abs(self.coef), s0 + 2)
        rad = iv.rup(rad + self.slack[:, sel])
        return iv.rdown(mid - rad), iv.rup(mid + rad)


def transform_blocks(
    tmat: Arr, tabs: Arr, c0: Arr, err: Arr, blocks: tuple[NDArray[np.int64], Arr]
) -> TransformedBlocks:
    """The :class:`TransformedBlocks` of coefficients ``c0`` ``(S, m, t)`` under ``T``.

    ``tmat``, ``tabs`` ``(N, m, t, t)`` come from
    :func:`~vimcert.bounds.congruence.precondition.congruence_map`, ``err`` ``(B, m, t)``
    is the blocks' residual before the transform (fit residual plus the transform's
    rounding), ``blocks`` the ``(map, w)`` of the derivative blocks.
    """
    n_box, m, t = tmat.shape[0], tmat.shape[1], tmat.shape[2]
    s0 = c0.shape[0]
    # D[n, s, j, e] = sum_f T[n, j, e, f] C[s, j, f].
    coef = np.stack([np.swapaxes(tmat[:, j] @ c0[:, j].T, 1, 2) for j in range(m)], axis=2).reshape(
        n_box, s0, m * t
    )
    res = np.stack([np.swapaxes(tabs[:, j] @ err[:, j].T, 1, 2) for j in range(m)], axis=2)
    res = inflate(res.reshape(n_box, -1, m * t), t + 4)
    # sum_s |w[b, s]| |D_s| <= max |w| sum_s |D_s| for every block: one row per box (the
    # rounding slack is ~1e-13 relative, so the coarser bound costs nothing measurable).
    sum_abs = float(np.max(np.abs(blocks[1]), initial=0.0)) * np.sum(np.abs(coef), axis=1)
    round_sum = iv.rup(gamma(2 * s0 + 8, 1.01) * sum_abs * 1.01)[:, None, :]
    return TransformedBlocks(coef, iv.rup(res + round_sum), blocks[0], blocks[1])
