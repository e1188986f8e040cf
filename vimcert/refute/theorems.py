"""Theorems whose statements ``vimcert refute`` can test, with their hypotheses as predicates.

A hypothesis is a function of sampled closed-loop data returning its *margin*: a number that
is >= 0 exactly when the hypothesis holds at every sample (the worst case over the samples).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from vimcert.conditions.blocks import paper_eq12_matrix, paper_eq13_margin
from vimcert.errors import InputError

__all__ = ["THEOREMS", "HypothesisSamples", "Theorem", "get_theorem", "theorem2_margins"]


@dataclass(frozen=True)
class HypothesisSamples:
    """Closed-loop data at the time samples, for a hypothesis predicate.

    Attributes
    ----------
    alpha
        Park–Choi's alpha.
    K, Kdot
        Stiffness and its time derivative, shape ``(N, n, n)``.
    D
        Damping, ``(n, n)`` (constant by construction).
    H, Hdot
        Inertia and its time derivative along the trajectory, ``(N, n, n)``.
    """

    alpha: float
    K: np.ndarray
    Kdot: np.ndarray
    D: np.ndarray
    H: np.ndarray
    Hdot: np.ndarray


def _sym(A: np.ndarray) -> np.ndarray:
    return 0.5 * (A + np.swapaxes(A, -1, -2))


def theorem2_margins(s: HypothesisSamples) -> dict[str, float]:
    """Worst margins of Park–Choi Theorem 2's hypotheses over the samples.

    * ``cond12``: ``min_t -lambda_max(sym(Kdot) - (1-alpha)/alpha K)``;
    * ``cond13``: ``min_t lambda_min((1-alpha)/2 K + D) - ||1/2 Hdot||_2``;
    * ``K_symmetric_pd``: ``min_t lambda_min(K)`` when K is exactly symmetric, else
      ``-max_t ||K - K^T||``;
    * ``D_constant_pd``: ``lambda_min(D)`` (negative asymmetry when D is not symmetric);
    * ``H_spd``: ``min_t lambda_min(H)``;
    * ``alpha_in_0_1``: ``min(alpha, 1 - alpha)``.

    Parameters
    ----------
    s
        The sampled data.
    """
    Ks = _sym(s.K)
    m12 = -np.linalg.eigvalsh(paper_eq12_matrix(Ks, _sym(s.Kdot), s.alpha))[:, -1]
    m13 = paper_eq13_margin(Ks, s.D[None], s.Hdot, s.alpha)
    asym = float(np.max(np.abs(s.K - np.swapaxes(s.K, 1, 2)))) if s.K.size else 0.0
    kmin = float(np.linalg.eigvalsh(Ks)[:, 0].min())
    d_asym = float(np.max(np.abs(s.D - s.D.T)))
    return {
        "cond12": float(m12.min()),
        "cond13": float(m13.min()),
        "K_symmetric_pd": kmin if asym == 0.0 else -asym,
        "D_constant_pd": float(np.linalg.eigvalsh(_sym(s.D))[0]) if d_asym == 0.0 else -d_asym,
        "H_spd": float(np.linalg.eigvalsh(_sym(s.H))[:, 0].min()),
        "alpha_in_0_1": float(min(s.alpha, 1.0 - s.alpha)),
    }


@dataclass(frozen=True)
class Theorem:
    """A theorem's statement, for falsification.

    Attributes
    ----------
    name
        Identifier, ``paper/theorem-k``.
    statement
        One-line statement.
    hypotheses
        Hypothesis names, in the order their margins are reported.
    margins
        The predicate: sampled data -> worst margin per hypothesis.
    """

    name: str
    statement: str
    hypotheses: tuple[str, ...]
    margins: Callable[[HypothesisSamples], dict[str, float]]


THEOREMS: Mapping[str, Theorem] = {
    "park-choi-2020/theorem-2": Theorem(
        name="park-choi-2020/theorem-2",
        statement=(
            "If Kdot - (1-alpha)/alpha K <= 0 (12) and ||(1-alpha)/2 K + D||_l >= ||1/2 Hdot|| "
            "(13), with K symmetric PD, D constant PD, H SPD, then H e'' + D e' + K(t) e = d "
            "is ISS (so with d = 0 every solution tends to 0)"
        ),
        hypotheses=(
            "cond12",
            "cond13",
            "K_symmetric_pd",
            "D_constant_pd",
            "H_spd",
            "alpha_in_0_1",
        ),
        margins=theorem2_margins,
    ),
}


def get_theorem(name: str) -> Theorem:
    """Look up a theorem by name; :class:`~vimcert.errors.InputError` when unknown."""
    try:
        return THEOREMS[name]
    except KeyError as exc:
        raise InputError(
            f"unknown theorem {name!r}; known theorems: {', '.join(sorted(THEOREMS))}"
        ) from exc
