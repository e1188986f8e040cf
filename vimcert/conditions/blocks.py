"""One formula, three backends: the condition matrices for numpy, cvxpy and CasADi.

Each condition writes its matrices once, in terms of ``+``, ``-``, scalar products and a
block-matrix constructor. :class:`Backend` supplies the constructor, so the LMI builder
(cvxpy), the workspace certificate (CasADi SX) and the margin (numpy) cannot drift apart.
Tests re-derive the matrices independently; this module is the single source inside vimcert.

The formulas use only ``+``, ``-``, ``*`` and division by integers, so they also evaluate
exactly on rationals (object arrays of :class:`fractions.Fraction`, backend
:data:`FRACTION`): :mod:`vimcert.conditions.rounding` compares that with the float
evaluation to bound the rounding of the constant parts that the certificate must absorb.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import cvxpy as cp
import numpy as np

__all__ = [
    "CASADI",
    "CVXPY",
    "FRACTION",
    "NUMPY",
    "Backend",
    "iss_eps_floor",
    "iss_eps_limit",
    "iss_matrices",
    "iss_q_matrix",
    "paper_eq12_matrix",
    "paper_eq13_lower_matrix",
    "paper_eq13_margin",
    "paper_eq34_matrix",
    "weighted_iss_matrices",
]


@dataclass(frozen=True)
class Backend:
    """How to assemble a block matrix from blocks in one array library."""

    name: str
    bmat: Callable[[Sequence[Sequence[Any]]], Any]
    #: Elementwise product of a block with a constant matrix (a diagonal congruence).
    times: Callable[[Any, Any], Any] = np.multiply


def _np_bmat(rows: Sequence[Sequence[Any]]) -> np.ndarray:
    # Blocks may be a stack (N, n, n) next to a constant (n, n): broadcast to a common shape.
    arrays = [np.asarray(b, dtype=float) for row in rows for b in row]
    lead = np.broadcast_shapes(*(a.shape[:-2] for a in arrays))
    return np.block(
        [
            [np.broadcast_to(np.asarray(b, dtype=float), (*lead, *np.shape(b)[-2:])) for b in row]
            for row in rows
        ]
    )


NUMPY = Backend("numpy", _np_bmat)
FRACTION = Backend(
    "fraction", lambda rows: np.block([[np.asarray(b, dtype=object) for b in r] for r in rows])
)
CVXPY = Backend("cvxpy", lambda rows: cp.bmat([list(r) for r in rows]), cp.multiply)
CASADI = Backend(
    "casadi", lambda rows: ca.blockcat([list(r) for r in rows]), lambda a, b: ca.times(a, ca.DM(b))
)


def paper_eq34_matrix(K: Any, D: Any, Hdot: Any, alpha: float) -> Any:
    """The matrix of paper Eq. (34): ``(1-alpha)/2 K + D - 1/2 Hdot`` (must be >= 0)."""
    return (1 - alpha) / 2 * K + D - Hdot / 2


def iss_matrices(
    K_top: Any, K_lo: Any, D: Any, H: Any, Hdot: Any, eps: float, backend: Backend
) -> tuple[Any, Any]:
    """``P`` and ``Q`` of the corrected certificate (docs/certificate.md), in one backend.

    Parameters
    ----------
    K_top
        The stiffness term of Q's top-left block, already reduced to its worst case over
        the envelope: ``(eps - mu) K_lo`` or ``(eps - mu) K_hi``
        (see :mod:`vimcert.conditions.iss`).
    K_lo
        Lower end of the stiffness envelope (P is increasing in K).
    D, H, Hdot
        Damping, inertia and its time derivative at one state.
    eps
        The cross-term weight.
    backend
        Which array library assembles the blocks.

    Returns
    -------
    tuple
        ``(P, Q)`` with ``P = [[K + eps D, eps H], [eps H, H]]`` and
        ``Q = [[eps K - Kdot/2, -eps/2 Hdot], [-eps/2 Hdot, D - eps H - Hdot/2]]``.
    """
    P = backend.bmat([[K_lo + eps * D, eps * H], [eps * H, H]])
    Q = backend.bmat([[K_top, -(eps / 2) * Hdot], [-(eps / 2) * Hdot, D - eps * H - Hdot / 2]])
    return P, Q


def paper_eq12_matrix(K: Any, Kdot: Any, alpha: float) -> Any:
    """The matrix of paper Eq. (12): ``Kdot - (1-alpha)/alpha K`` (must be <= 0).
    >>> paper_eq12_matrix(np.eye(1), np.zeros((1, 1)), 0.75)
    array([[-0.33333333]])
    """
    return Kdot - (1 - alpha) / alpha * K


def paper_eq13_lower_matrix(K: Any, D: Any, alpha: float) -> Any:
    """The matrix bounded below in paper Eq. (13): ``(1-alpha)/2 K + D``.

    (13) asks ``lambda_min`` of it to be at least ``||1/2 Hdot||_2``.
    """
    return (1 - alpha) / 2 * K + D


def paper_eq13_margin(K: Any, D: Any, Hdot: Any, alpha: float) -> Any:
    """Paper Eq. (13)'s margin at each sample: ``lambda_min((1-alpha)/2 K + D) - ||1/2 Hdot||_2``.

    ``K``, ``D``, ``Hdot`` are numpy stacks ``(..., n, n)``; (13) holds where it is >= 0.

    Examples
    --------
    >>> import numpy as np
    >>> I = np.eye(2)[None]
    >>> paper_eq13_margin(4 * I, I, 2 * I, 0.5).tolist()
    [1.0]
    """
    lower = np.linalg.eigvalsh(paper_eq13_lower_matrix(K, D, alpha))[..., 0]
    return lower - np.linalg.norm(0.5 * Hdot, ord=2, axis=(-2, -1))


def iss_q_matrix(K: Any, Kdot: Any, D: Any, H: Any, Hdot: Any, eps: float, backend: Backend) -> Any:
    """``Q`` of the corrected certificate at the actual ``(K, Kdot)`` (not the envelope's worst).

    It is :func:`iss_matrices`'s ``Q`` with top-left block ``eps K - 1/2 Kdot``; the
    simulation log evaluates it on every sample.

    Examples
    --------
    >>> import numpy as np
    >>> I = np.eye(1)
    >>> Q = iss_q_matrix(I, 0 * I, 2 * I, I, 0 * I, 0.5, NUMPY)
    >>> float(Q[0, 0]), float(Q[1, 1])
    (0.5, 1.5)
    """
    _, Q = iss_matrices(eps * K - Kdot / 2, K, D, H, Hdot, eps, backend)
    return Q


def iss_eps_floor(mu: float, margin: float, lambda_min_K_lo: float) -> float:
    """The smallest eps for which Q's top block ``eps K - 1/2 Kdot`` can reach ``c I``.

    With ``Kdot <= 2 mu K`` and ``K >= K_lo``, ``eps K - 1/2 Kdot >= (eps - mu) K_lo``, which
    is ``>= c I`` only when ``eps > mu + c / lambda_min(K_lo)``.

    Examples
    --------
    >>> iss_eps_floor(0.5, 1.0, 4.0)
    0.75
    """
    return mu + margin / lambda_min_K_lo


def iss_eps_limit(
    lambda_min_D: float, half_hdot_bound: float, lambda_max_H: float
) -> tuple[float, float]:
    """What ``D - eps H - 1/2 Hdot > 0`` (Q's bottom block) allows: damping margin and largest eps.

    Over the region ``lambda_min(D - eps H - 1/2 Hdot) >= lambda_min(D) - eps lambda_max(H)
    - sup ||1/2 Hdot||``, so it is positive when ``eps < (lambda_min(D) - sup ||1/2 Hdot||) /
    lambda_max(H)``; and Q's top block ``eps K - 1/2 Kdot > 0`` then bounds the stiffness
    rate ``Kdot <= 2 mu K`` by ``mu < eps``.

    Returns
    -------
    tuple[float, float]
        ``(lambda_min(D) - sup ||1/2 Hdot||, that margin / lambda_max(H))``.

    Examples
    --------
    >>> iss_eps_limit(1.0, 0.5, 2.0)
    (0.5, 0.25)
    """
    margin = lambda_min_D - half_hdot_bound
    return margin, margin / lambda_max_H


def weighted_iss_matrices(
    K_top: Any,
    K_lo: Any,
    D: Any,
    H: Any,
    Hdot: Any,
    eps: Any,
    c_p: Any,
    kappa: Any,
    theta: Any,
    scale_e: np.ndarray,
    scale_v: np.ndarray,
    backend: Backend,
    eps_sq: Any = None,
) -> tuple[Any, Any]:
    """``S (P - c_P W) S`` and ``S (Q_w - kappa W - theta G^T G) S``, in one backend.

    ``W = diag(K_lo, H)``, ``G = [eps I, I]`` (so ``G x = e' + eps e``) and
    ``S = diag(scale_e, scale_v)``, a constant diagonal scaling by powers of two (exact in
    floating point; a congruence keeps every eigenvalue's sign). ``K_top`` is Q's top-left
    block at the envelope's worst case, as in :func:`iss_matrices`. Each state term keeps
    its own float coefficient (``eps H``, ``kappa H``): nothing state dependent is folded.
    ``eps_sq`` (default ``eps * eps``) lets cvxpy pass ``eps^2`` as its own Parameter.

    Examples
    --------
    >>> import numpy as np
    >>> one, zero, s = np.eye(1), np.zeros((1, 1)), np.ones(1)
    >>> MP, MQ = weighted_iss_matrices(
    ...     0.5 * one, one, 4 * one, one, zero, 0.5, 0.5, 0.25, 0.5, s, s, NUMPY)
    >>> MP.tolist(), MQ.tolist()
    ([[2.5, 0.5], [0.5, 0.5]], [[0.125, -0.25], [-0.25, 2.75]])
    """
    t = backend.times
    eps_sq = eps * eps if eps_sq is None else eps_sq
    n = np.shape(scale_e)[0]
    eye = np.eye(n, dtype=int)  # integer: stays exact on the rational backend
    ee, ev, vv = np.outer(scale_e, scale_e), np.outer(scale_e, scale_v), np.outer(scale_v, scale_v)
    MP = backend.bmat(
        [
            [t(K_lo + eps * D - c_p * K_lo, ee), t(eps * H, ev)],
            [t(eps * H, ev.T), t(H - c_p * H, vv)],
        ]
    )
    off = t(-(eps / 2) * Hdot - (theta * eps) * eye, ev)
    MQ = backend.bmat(
        [
            [t(K_top - kappa * K_lo - (theta * eps_sq) * eye, ee), off],
            [
                t(-(eps / 2) * Hdot - (theta * eps) * eye, ev.T),
                t(D - eps * H - kappa * H - Hdot / 2 - theta * eye, vv),
            ],
        ]
    )
    return MP, MQ
