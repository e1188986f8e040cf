"""Shared types of the stability conditions: gains, sampled states, design variables, verdicts.

A condition is checked on *states* ``(q, qdot)`` of the operating region: ``q`` in the joint
box, ``qdot`` in the velocity box ``|qdot_i| <= vmax_i``. Every condition below is affine in
``qdot`` (through ``Hdot``), so on a fixed ``q`` the velocity box's vertices are the worst
cases; :func:`velocity_vertices` enumerates them.

Stiffness is time varying inside an *envelope*: ``K_lo <= K(t) <= K_hi`` (Loewner order) with
the relative rate bound ``Kdot <= 2 mu K`` (Loewner order), ``mu >= 0`` given by the user.
``K0`` is the initial stiffness; when no envelope is given, ``K_lo = K_hi = K0``.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import cvxpy as cp
import numpy as np

from vimcert.errors import GainsError
from vimcert.io import to_jsonable

__all__ = [
    "Certificate",
    "Condition",
    "ConditionDefaults",
    "DesignVariables",
    "Gains",
    "MissingValue",
    "StateBatch",
    "active_joints",
    "sym",
    "velocity_vertices",
]


class MissingValue(GainsError):
    """A condition was given gains (or design variables, states) without a value it needs.

    Parameters
    ----------
    owner
        The condition (or function) that needs it.
    what
        The missing value, e.g. ``gains.alpha``.

    Examples
    --------
    >>> MissingValue("paper-eq34", "gains.alpha").message
    'paper-eq34 needs gains.alpha, which is not given'
    """

    def __init__(self, owner: str, what: str) -> None:
        self.owner = owner
        self.what = what
        super().__init__(f"{owner} needs {what}, which is not given")


def sym(matrix: np.ndarray) -> np.ndarray:
    """The symmetric part of a square matrix (rounding makes computed H slightly asymmetric)."""
    return 0.5 * (matrix + np.swapaxes(matrix, -1, -2))


def velocity_vertices(v_max: np.ndarray, active: Sequence[bool] | None = None) -> np.ndarray:
    """The vertices of the velocity box ``|qdot_i| <= v_max_i`` over the active joints.

    ``Hdot = sum_i dH/dq_i qdot_i``, so a joint whose ``dH/dq_i`` is identically zero (H does
    not depend on ``q_i``, e.g. a base joint about the gravity axis) does not enter any
    condition through its speed; its coordinate is 0 and the vertex count halves
    (:func:`active_joints`). Shape ``(2**k, n)`` with ``k`` active joints.
    """
    v = np.asarray(v_max, dtype=float)
    mask = np.ones(v.size, dtype=bool) if active is None else np.asarray(active, dtype=bool)
    signs = np.zeros((2 ** int(mask.sum()), v.size))
    signs[:, mask] = np.array(list(itertools.product((-1.0, 1.0), repeat=int(mask.sum()))))
    return signs * v


def active_joints(dyn: Any) -> list[bool]:
    """Whether each ``dH/dq_i`` is structurally nonzero (CasADi sparsity: exact, not sampled)."""
    return [int(d.nnz()) > 0 for d in dyn.dH_expr]


@dataclass(frozen=True)
class Gains:
    """Impedance gains and the constants of the condition that certifies them.

    Attributes
    ----------
    K0
        Initial stiffness, symmetric positive definite ``(n, n)``.
    D
        Damping, symmetric positive definite ``(n, n)``.
    alpha
        The paper's Lyapunov scaling ``0 < alpha < 1`` (paper conditions), or None.
    eps
        Cross-term weight ``eps > 0`` of the corrected certificate (``iss``), or None.
    mu
        Relative stiffness rate bound: ``Kdot <= 2 mu K``.
    margin
        Required margin ``c``: the ``iss`` certificate asks ``P >= c I`` and ``Q >= c I``;
        ``iss-weighted``: the rate ``kappa`` [1/s] of ``Q >= kappa W + theta G^T G``.
    K_lo, K_hi
        Stiffness envelope; None means ``K0``.
    theta
        ``iss-weighted``: the disturbance damping ``theta`` [N m s/rad], or None.
    """

    K0: np.ndarray
    D: np.ndarray
    alpha: float | None = None
    eps: float | None = None
    mu: float = 0.0
    margin: float = 0.0
    K_lo: np.ndarray | None = None
    K_hi: np.ndarray | None = None
    theta: float | None = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.K0.shape[0])

    @property
    def k_lo(self) -> np.ndarray:
        """Lower end of the stiffness envelope."""
        return self.K0 if self.K_lo is None else self.K_lo

    @property
    def k_hi(self) -> np.ndarray:
        """Upper end of the stiffness envelope."""
        return self.K0 if self.K_hi is None else self.K_hi

    def scaled(self, *, d: float = 1.0, k: float = 1.0) -> Gains:
        """A copy with D scaled by ``d`` and the whole stiffness envelope by ``k``."""

        def scale(m: np.ndarray | None) -> np.ndarray | None:
            return None if m is None else k * m

        return Gains(
            K0=k * self.K0,
            D=d * self.D,
            alpha=self.alpha,
            eps=self.eps,
            mu=self.mu,
            margin=self.margin,
            K_lo=scale(self.K_lo),
            K_hi=scale(self.K_hi),
            theta=self.theta,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (matrices as lists of rows)."""
        out: dict[str, Any] = {"K0": self.K0, "D": self.D}
        for key in ("alpha", "eps"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        out["mu"] = self.mu
        out["margin"] = self.margin
        if self.K_lo is not None:
            out["K_lo"] = self.K_lo
        if self.K_hi is not None:
            out["K_hi"] = self.K_hi
        if self.theta is not None:
            out["theta"] = self.theta
        return to_jsonable(out)


@dataclass(frozen=True)
class StateBatch:
    """Sampled states with the dynamics evaluated there (plain numpy).

    Attributes
    ----------
    q, qd
        Joint positions and velocities, ``(N, n)``.
    H
        Inertia matrices ``(N, n, n)``.
    Hdot
        ``dH/dt`` at ``(q, qd)``, ``(N, n, n)``.
    dH
        Partial derivatives ``dH/dq_i`` stacked on axis 1, ``(N, n, n, n)``, or None.
    """

    q: np.ndarray
    qd: np.ndarray
    H: np.ndarray
    Hdot: np.ndarray
    dH: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @classmethod
    def from_dynamics(
        cls, dyn: Any, q: np.ndarray, qd: np.ndarray, *, with_dH: bool = False
    ) -> StateBatch:
        """Evaluate ``dyn`` (a :class:`vimcert.dynamics.Dynamics`) at the states ``(q, qd)``."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        qd = np.atleast_2d(np.asarray(qd, dtype=float))
        H = sym(np.asarray(dyn.H_batch(q), dtype=float))
        Hdot = sym(np.asarray(dyn.Hdot_batch(q, qd), dtype=float))
        dH = sym(np.asarray(dyn.dH_batch(q), dtype=float)) if with_dH else None
        return cls(q=q, qd=qd, H=H, Hdot=Hdot, dH=dH)

    def concat(self, other: StateBatch) -> StateBatch:
        """Both batches' states, this one's first."""
        dH = None
        if self.dH is not None and other.dH is not None:
            dH = np.concatenate([self.dH, other.dH])
        return StateBatch(
            q=np.concatenate([self.q, other.q]),
            qd=np.concatenate([self.qd, other.qd]),
            H=np.concatenate([self.H, other.H]),
            Hdot=np.concatenate([self.Hdot, other.Hdot]),
            dH=dH,
        )


@dataclass(frozen=True)
class DesignVariables:
    """What an LMI builder may use: cvxpy expressions for the gains, fixed scalars otherwise.

    Attributes
    ----------
    K_lo
        Lower end of the stiffness envelope (a variable when stiffness is designed).
    D
        Damping (variable or constant).
    K_hi
        Upper end of the envelope, used by ``iss`` only when ``eps < mu``.
    alpha, eps, mu
        Fixed scalars of the solve.
    margin
        The margin the constraints must hold with (design slack included).
    rate
        ``iss-weighted``: the rate ``kappa`` [1/s] (a Parameter in the search).
    theta, eps_sq
        ``iss-weighted``: the disturbance damping (a Variable) and ``eps^2`` (a Parameter).
    beta
        ``iss-weighted``: the cap of ``P <= beta W`` imposed in the SDP, or None.
    p_cap
        ``iss-weighted``: cap ``K_hi + eps D <= p_cap I`` (the initial-error requirement).
    """

    K_lo: cp.Expression
    D: cp.Expression
    K_hi: cp.Expression | None = None
    alpha: Any = None
    eps: Any = None
    mu: float = 0.0
    margin: Any = 0.0
    rate: Any = None
    beta: Any = None
    p_cap: Any = None
    theta: Any = None
    eps_sq: Any = None


@dataclass(frozen=True)
class Certificate:
    """The verdict of one condition over the operating region.

    Attributes
    ----------
    condition
        The condition's name.
    holds
        Whether the condition was shown to hold with the required margin.
    certified
        True only when ``holds`` rests on a rigorous enclosure or exact computation.
    margin_lower
        A lower bound of the condition's smallest eigenvalue margin over the region
        (certified when ``certified``); compare with ``required``.
    required
        The margin asked for (0, or ``c`` for ``iss``).
    worst_state
        The worst state found, ``{"q": [...], "qd": [...]}``, or None.
    worst_margin
        The margin evaluated at ``worst_state`` (an upper bound of the true minimum).
    method
        How the check was made (``"enclosure"``, ``"vertex"``, ``"exact"``, ``"closed-form"``).
    detail
        Anything else worth reporting.
    """

    condition: str
    holds: bool
    certified: bool
    margin_lower: float
    required: float
    worst_state: dict[str, list[float]] | None = None
    worst_margin: float | None = None
    method: str = ""
    detail: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return to_jsonable(
            {
                "condition": self.condition,
                "holds": self.holds,
                "certified": self.certified,
                "margin_lower": self.margin_lower,
                "required": self.required,
                "worst_state": self.worst_state,
                "worst_margin": self.worst_margin,
                "method": self.method,
                "detail": self.detail,
            }
        )


class Condition(Protocol):
    """A stability condition: LMIs on samples, a numpy margin, and a workspace certificate.

    Capability attributes (read by the registry's users instead of switching on names):

    ``summary``
        One line for help texts and tables.
    ``needs_samples``
        Whether the LMIs depend on sampled states (else one solve is exact).
    ``parameter``
        The scalar the design searches (``"alpha"``, ``"eps"``), or None.
    ``designs_stiffness``
        Whether a design may choose K0 (else K is the given envelope and only D is designed).
    ``designable``
        Whether ``vimcert design`` may target it.
    ``margin_name``, ``margin_unit``
        What ``gains.margin`` means for it (None: no margin).
    ``has_region``
        Whether a certified design states an ISS region and gain.
    ``requirement_driven``
        Whether a design is made to a stated requirement (``--d-max``, ``--x0-max``,
        ``--wrench-max``) by :mod:`vimcert.design.weighted_design`.
    ``needs_gains``
        The optional :class:`Gains` fields it cannot be checked without (``alpha``,
        ``theta``); a gains file lacking one is not checked against it.
    ``region_block``
        The gains-file block that states its certified region and ISS gain (``"iss"``,
        ``"region"``), or None.
    ``positive_margin``
        Whether ``gains.margin`` must be > 0 (the plain margin ``c`` of ``P >= c I``).
    ``bisects_vmax``
        Whether its verdict depends on the speed bound (else no vmax bisection).
    ``companions``
        Conditions certified alongside it (the paper conditions need Eq. 12).
    ``finding``
        A computed-fact caveat printed with every design for it, or None.
    """

    name: str
    summary: str
    needs_samples: bool
    parameter: str | None
    designs_stiffness: bool
    designable: bool
    margin_name: str | None
    margin_unit: str
    has_region: bool
    requirement_driven: bool
    needs_gains: tuple[str, ...]
    region_block: str | None
    positive_margin: bool
    bisects_vmax: bool
    companions: tuple[str, ...]
    finding: str | None

    @classmethod
    def prepare(
        cls, ctx: Any, *, k_lo: np.ndarray | None, tol: float, budget_s: float
    ) -> Condition:
        """A ready condition for a robot context (certifies constants such as eq37's c_H)."""
        ...

    def required_margin(self, gains: Gains) -> float:
        """The eigenvalue threshold ``certify`` must prove for these gains."""
        ...

    def constraints(self, samples: StateBatch, variables: DesignVariables) -> list[cp.Constraint]:
        """cvxpy constraints that impose the condition at the sampled states."""
        ...

    def margin(self, state: StateBatch, gains: Gains) -> np.ndarray:
        """The condition's eigenvalue margin at each state (numpy only; >= required: holds)."""
        ...

    def certify(
        self, gains: Gains, dyn: Any, ws: Any, *, tol: float, budget_s: float
    ) -> Certificate:
        """Check the condition over the whole operating region."""
        ...


class ConditionDefaults:
    """The default capability values and steps of a :class:`Condition`.

    A condition class derives from this and states only what differs, so a capability
    added here reaches every condition with its default and each class shows what makes
    it different.
    """

    needs_samples = True
    parameter: str | None = None
    designs_stiffness = False
    designable = False
    margin_name: str | None = None
    margin_unit = ""
    has_region = False
    requirement_driven = False
    needs_gains: tuple[str, ...] = ()
    region_block: str | None = None
    positive_margin = False
    bisects_vmax = True
    companions: tuple[str, ...] = ()
    finding: str | None = None

    @classmethod
    def prepare(
        cls, ctx: Any, *, k_lo: np.ndarray | None = None, tol: float, budget_s: float
    ) -> Any:
        """Nothing to prepare: a fresh condition."""
        return cls()

    def required_margin(self, gains: Gains) -> float:
        """The eigenvalue margin the check asks for: 0."""
        return 0.0
