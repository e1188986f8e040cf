"""The float preconditioner ``X`` of the congruence bound and what is proven about it.

:class:`~vimcert.bounds.congruence.bound.CongruenceBound` transforms ``M(q)`` into
``G(q) = X M(q) X^T`` with a float ``X`` built at the box centre. ``X`` needs no property
for soundness (:mod:`vimcert.bounds.congruence.bound` has the argument): it only has to make the
interval Cholesky test of ``[G] - t [P]`` succeed for ``t`` close to ``lambda_min``. This
module builds ``X`` (:func:`preconditioner`), the linear map of the transform on upper
triangles (:func:`congruence_map`) and the rigorous enclosure of ``P = X X^T``
(:func:`gram_enclosure`).

Examples
--------
>>> import numpy as np
>>> a = np.array([[[4.0, 1.0], [1.0, 1.0]]])
>>> x, top = preconditioner(a, "eig")
>>> g = x[0] @ a[0] @ x[0].T  # diag(lambda_i / (lambda_i - s)), s = lambda_min / 2
>>> bool(abs(g[0, 1]) < 1e-12 and abs(g[1, 1] - 2.0) < 1e-9), round(float(top[0]), 4)
(True, 0.6972)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.linalg import matmul_ball

__all__ = ["MODES", "SHIFT", "congruence_map", "gram_enclosure", "preconditioner"]

Arr = NDArray[np.float64]

#: Preconditioners: ``"eig"`` (eigenvectors of the centre value, descending) or ``"chol"``
#: (inverse Cholesky factor of the shifted centre value, joint order).
MODES = ("eig", "chol")

#: Relative shift below the centre's ``lambda_min`` used to build ``X`` (the interval
#: Cholesky test is nearly invariant to it; it only keeps ``A - s I`` well conditioned).
SHIFT = 0.5


def _eigen_form(w: Arr, v: Arr, s: Arr) -> Arr:
    """Rows: eigenvectors in descending order of eigenvalue, scaled by ``(w - s)^-1/2``."""
    d = 1.0 / np.sqrt(w - s[..., None])
    return (d[..., :, None] * np.swapaxes(v, -1, -2))[..., ::-1, :]


def preconditioner(a: Arr, mode: str) -> tuple[Arr, Arr]:
    """``X`` per matrix of ``a`` ``(..., k, k)`` and the float ``lambda_min(a)``.

    ``mode`` is one of :data:`MODES`; a non-finite matrix gets ``X = I`` scaled and a NaN
    ``lambda_min`` (the search then proves nothing on it), a float Cholesky failure the
    eigen form.
    """
    k = a.shape[-1]
    finite = np.all(np.isfinite(a), axis=(-2, -1))
    a = np.where(finite[..., None, None], a, np.eye(k))
    w, v = np.linalg.eigh(a)
    top = np.where(finite, w[..., 0], np.nan)
    scale = np.max(np.abs(w), axis=-1)
    s = w[..., 0] - SHIFT * np.maximum(np.abs(w[..., 0]), 1e-9 * scale + 1e-300)
    if mode == "eig":
        x = _eigen_form(w, v, s)
    else:
        shifted = a - s[..., None, None] * np.eye(k)
        try:
            x = np.linalg.inv(np.linalg.cholesky(shifted))
        except np.linalg.LinAlgError:  # a float failure: fall back to the eigen form
            x = _eigen_form(w, v, s)
    return np.where(np.isfinite(x), x, 0.0), top


def congruence_map(x: Arr, iu: tuple[NDArray[np.int64], NDArray[np.int64]]) -> tuple[Arr, Arr]:
    """``T`` and ``|T|``-like ``(..., t, t)`` with ``upper(X S X^T) = T upper(S)``.

    ``iu`` is ``numpy.triu_indices(k)``; the off-diagonal entries of ``S`` count twice
    (``S`` symmetric). ``|T|`` sums the absolute values of the two products, so
    ``|T| |upper(S)|`` bounds the transform of any ``|S|``-bounded error.
    """
    a, b = iu[0][:, None], iu[1][:, None]
    i, j = iu[0][None, :], iu[1][None, :]
    off = (iu[0] < iu[1])[None, :]
    xa_i, xb_j = x[..., a, i], x[..., b, j]
    xa_j, xb_i = x[..., a, j], x[..., b, i]
    tmat = xa_i * xb_j + np.where(off, xa_j * xb_i, 0.0)
    tabs = np.abs(xa_i * xb_j) + np.where(off, np.abs(xa_j * xb_i), 0.0)
    return tmat, tabs


def gram_enclosure(x: Arr) -> tuple[Arr, Arr]:
    """Rigorous enclosure ``(lo, hi)`` of ``X X^T`` (a ball product, exactly symmetric)."""
    xt = np.swapaxes(x, -1, -2)
    pm, pr = matmul_ball(x, None, xt, None)
    pm = 0.5 * (pm + np.swapaxes(pm, -1, -2))  # exactly symmetric; the radius covers both
    pr = np.maximum(pr, np.swapaxes(pr, -1, -2))
    pr = iv.rup(pr + iv.rup(np.abs(pm - (x @ xt))))
    return iv.rdown(pm - pr), iv.rup(pm + pr)
