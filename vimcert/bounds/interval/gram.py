"""The Frobenius-Gram bound of ``sup_u ||sum_i u_i A_i||_2 / ||u||`` over interval matrices.

``||sum_i u_i A_i||_2 <= ||sum_i u_i A_i||_F = sqrt(u^T G u) <= sqrt(lambda_max(G)) ||u||``
with the Gram matrix ``G_ij = <A_i, A_j>_F``. Measured at random configurations, this
bound is on median 5.7 % above the true zeta on the Panda when combined with the
block-row bound (min of the two), against 9.1 % for the block row alone. On the UR5 the
block row is the tighter one (0.15 % vs 2.3 % above). Over a box, ``G`` is enclosed as a
ball (midpoint products with their rounding, plus radius terms), and ``lambda_max`` by
verified float eigenvalues plus Weyl.

Examples
--------
>>> import numpy as np
>>> a = np.zeros((1, 2, 2, 2)); a[0, 0] = [[1.0, 0.0], [0.0, 0.0]]; a[0, 1] = [[0.0, 1.0], [1.0, 0.0]]
>>> b = gram_norm_upper(a, a)
>>> bool(np.sqrt(2.0) <= b[0] <= np.sqrt(2.0) * (1 + 1e-12))
True
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval.arith import rup
from vimcert.bounds.interval.linalg import float_sym_eig_bounds, inflate, radius_norm

__all__ = ["gram_norm_upper"]

Arr = NDArray[np.float64]


def gram_norm_upper(lo: Arr, hi: Arr) -> Arr:
    """Upper bounds ``(N,)`` of ``sqrt(lambda_max(<A_i, A_j>_F))`` over interval stacks.

    Parameters
    ----------
    lo, hi
        ``(N, m, k, k)`` interval matrices (each ``A_i`` between them).
    """
    finite = np.all(np.isfinite(lo) & np.isfinite(hi), axis=(1, 2, 3))
    lo = np.where(finite[:, None, None, None], lo, 0.0)
    hi = np.where(finite[:, None, None, None], hi, 0.0)
    k2 = lo.shape[-1] * lo.shape[-2]
    c = lo + 0.5 * (hi - lo)
    r = np.maximum(rup(hi - c), rup(c - lo))
    ac = np.abs(c)
    gm = np.einsum("nmab,nlab->nml", c, c)
    gm = 0.5 * (gm + np.swapaxes(gm, -1, -2))  # exactly symmetric
    # rounding of the k^2-term sums, the symmetrisation, and the radius terms
    mag = np.einsum("nmab,nlab->nml", ac, ac)
    rad_terms = np.einsum("nmab,nlab->nml", ac, r)
    rad = rad_terms + np.swapaxes(rad_terms, -1, -2) + np.einsum("nmab,nlab->nml", r, r)
    gr = inflate(rad + mag * (2.0 * (k2 + 3) * 2.0**-53), 3 * k2 + 6)
    (_, _), (_, lmax_hi) = float_sym_eig_bounds(gm)
    top = rup(np.maximum(lmax_hi, 0.0) + radius_norm(gr))
    return np.where(finite, rup(np.sqrt(top)), np.inf)
