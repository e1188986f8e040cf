"""Stiffness policies: K constant, the paper's update rule (26), symmetrised, and safe.

A policy maps the current stiffness, errors, external torque and Hdot to ``Kdot``. The
simulator integrates ``K`` as part of the state whenever the policy varies it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vimcert.errors import ScenarioError

__all__ = [
    "POLICY_NAMES",
    "ConstantStiffness",
    "PaperUpdateRule",
    "SafeEnvelope",
    "StiffnessPolicy",
    "Symmetrised",
    "generalized_scale_limit",
]

#: Names accepted by ``--policy`` and a scenario's ``policy.kind``.
POLICY_NAMES = ("constant", "paper26", "symmetrised", "safe")


class StiffnessPolicy:
    """Base class: ``Kdot = policy.kdot(K, e, edot, d, Hdot)``.

    Attributes
    ----------
    name
        The policy's name (one of :data:`POLICY_NAMES`).
    varying
        Whether K changes (so it joins the integrated state).
    needs_hdot
        Whether ``kdot`` reads Hdot (skipped otherwise, for speed).
    """

    name: str = "constant"
    varying: bool = False
    needs_hdot: bool = False

    def kdot(
        self, K: np.ndarray, e: np.ndarray, edot: np.ndarray, d: np.ndarray, Hdot: np.ndarray
    ) -> np.ndarray:
        """The stiffness rate at this state."""
        return np.zeros_like(K)

    def to_dict(self) -> dict[str, object]:
        """JSON-safe description."""
        return {"kind": self.name}


class ConstantStiffness(StiffnessPolicy):
    """K(t) = K(0)."""


@dataclass
class PaperUpdateRule(StiffnessPolicy):
    """Park–Choi's update rule (26), implemented faithfully.

    ``Kdot = 2 / (alpha |edot|^2) edot d^T + Hdot / alpha`` when ``|edot| >= epsilon``, else 0.
    ``edot d^T`` is not symmetric, so K leaves the symmetric matrices; the simulator measures
    by how much.

    Attributes
    ----------
    alpha
        Park–Choi's alpha.
    epsilon
        The activation threshold on ``|edot|`` (rad/s), > 0.
    """

    alpha: float
    epsilon: float
    name: str = field(default="paper26", init=False)
    varying: bool = field(default=True, init=False)
    needs_hdot: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        if not self.epsilon > 0:
            raise ScenarioError(f"policy epsilon must be > 0, got {self.epsilon}")

    def kdot(
        self, K: np.ndarray, e: np.ndarray, edot: np.ndarray, d: np.ndarray, Hdot: np.ndarray
    ) -> np.ndarray:
        sq = float(edot @ edot)
        if sq < self.epsilon**2:
            return np.zeros_like(K)
        return (2.0 / (self.alpha * sq)) * np.outer(edot, d) + Hdot / self.alpha

    def to_dict(self) -> dict[str, object]:
        return {"kind": self.name, "alpha": self.alpha, "epsilon": self.epsilon}


@dataclass
class Symmetrised(StiffnessPolicy):
    """The symmetric part of another policy's rate, so K stays symmetric.

    Attributes
    ----------
    inner
        The policy whose rate is symmetrised.
    """

    inner: StiffnessPolicy
    name: str = field(default="symmetrised", init=False)
    varying: bool = field(default=True, init=False)

    @property
    def needs_hdot(self) -> bool:  # type: ignore[override]
        return self.inner.needs_hdot

    def kdot(
        self, K: np.ndarray, e: np.ndarray, edot: np.ndarray, d: np.ndarray, Hdot: np.ndarray
    ) -> np.ndarray:
        R = self.inner.kdot(K, e, edot, d, Hdot)
        return 0.5 * (R + R.T)

    def to_dict(self) -> dict[str, object]:
        return {"kind": self.name, "inner": self.inner.to_dict()}


def generalized_scale_limit(A: np.ndarray, M: np.ndarray, floor: float) -> float:
    """Largest ``s >= 0`` with ``s A <= M + floor I`` (inf when A <= 0 makes it unbounded).

    Parameters
    ----------
    A
        Symmetric direction.
    M
        Symmetric bound (positive semidefinite when the state is admissible).
    floor
        Regularisation so an active bound (M singular) is handled: motions into it are
        limited to ``floor``, motions away from it stay free.
    """
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(M))):
        return 0.0  # a blown-up state (the integrator then stops the run as not completed)
    Mr = M + floor * np.eye(M.shape[0])
    try:
        L = np.linalg.cholesky(Mr)
    except np.linalg.LinAlgError:
        return 0.0  # the state is outside the bound: freeze rather than push further out
    Linv = np.linalg.inv(L)
    top = float(np.linalg.eigvalsh(Linv @ A @ Linv.T)[-1])
    return np.inf if top <= 0 else 1.0 / top


@dataclass
class SafeEnvelope(StiffnessPolicy):
    """A symmetrised rate scaled so K keeps the corrected certificate's envelope and rate.

    With ``S = sym(inner rate)`` the policy returns ``s S`` with the largest ``s in [0, 1]``
    such that

    * ``s S <= 2 mu K`` (the rate bound of the corrected certificate, which needs
      ``mu <= eps`` so that ``eps K - 1/2 Kdot >= (eps - mu) K >= 0``);
    * ``s S <= 2 mu (k_max I - K)`` and ``-s S <= 2 mu (K - k_min I)``, so by a Gronwall
      argument ``k_min I <= K(t) <= k_max I`` for all t when it holds at t = 0.

    Scaling the whole rate (rather than projecting it) keeps the direction the inner rule
    asks for and is conservative.

    Attributes
    ----------
    inner
        The rate to limit (the paper's rule (26), typically).
    k_min, k_max
        The stiffness envelope (scalars, ``0 < k_min < k_max``).
    mu
        The rate bound ``Kdot <= 2 mu K``.
    """

    inner: StiffnessPolicy
    k_min: float
    k_max: float
    mu: float
    name: str = field(default="safe", init=False)
    varying: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        if not (0 < self.k_min < self.k_max and np.isfinite(self.k_max)):
            raise ScenarioError(
                f"safe policy needs 0 < k_min < k_max, got k_min={self.k_min}, k_max={self.k_max}"
            )
        if not self.mu > 0:
            raise ScenarioError(f"safe policy mu must be > 0, got {self.mu}")

    @property
    def needs_hdot(self) -> bool:  # type: ignore[override]
        return self.inner.needs_hdot

    def kdot(
        self, K: np.ndarray, e: np.ndarray, edot: np.ndarray, d: np.ndarray, Hdot: np.ndarray
    ) -> np.ndarray:
        R = self.inner.kdot(K, e, edot, d, Hdot)
        S = 0.5 * (R + R.T)
        if not np.any(S):
            return S
        Ks = 0.5 * (K + K.T)
        eye = np.eye(K.shape[0])
        floor = 1e-12 * self.k_max
        rate = 2.0 * self.mu
        s = min(
            1.0,
            generalized_scale_limit(S, rate * Ks, floor),
            generalized_scale_limit(S, rate * (self.k_max * eye - Ks), floor),
            generalized_scale_limit(-S, rate * (Ks - self.k_min * eye), floor),
        )
        return s * S

    def to_dict(self) -> dict[str, object]:
        return {
            "kind": self.name,
            "inner": self.inner.to_dict(),
            "k_min": self.k_min,
            "k_max": self.k_max,
            "mu": self.mu,
        }
