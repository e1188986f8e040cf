r"""The corrected ISS certificate (docs/certificate.md): ``P >= c I`` and ``Q >= c I`` over the region.

Closed loop ``H(q) e'' + D e' + K(t) e = d``, state ``x = (e, e')``, and
``V = 1/2 x^T P x`` with ``P = [[K + eps D, eps H], [eps H, H]]``. Exactly,
``Vdot = -x^T Q x + (e' + eps e)^T d`` with
``Q = [[eps K - 1/2 Kdot, -eps/2 Hdot], [-eps/2 Hdot, D - eps H - 1/2 Hdot]]``.

Reduction of the stiffness envelope to one worst case
-----------------------------------------------------
Admissible stiffness: ``K_lo <= K <= K_hi`` and ``Kdot <= 2 mu K`` (Loewner order).

* ``P(K) - P(K_lo) = diag(K - K_lo, 0) >= 0``, so ``P(K_lo) >= c I`` implies ``P(K) >= c I``.
* ``Q`` depends on ``(K, Kdot)`` only through its top-left block ``eps K - 1/2 Kdot``, and
  ``Q(K, Kdot) - Q_w = diag(eps K - 1/2 Kdot - K_w, 0)`` where ``Q_w`` is Q with that block
  replaced by ``K_w``. From ``Kdot <= 2 mu K``: ``eps K - 1/2 Kdot >= (eps - mu) K``.
  If ``eps >= mu`` then ``(eps - mu) K >= (eps - mu) K_lo``; if ``eps < mu`` then
  ``(eps - mu) K >= (eps - mu) K_hi``. So with ``K_w = (eps - mu) K_lo`` (resp.
  ``(eps - mu) K_hi``), ``Q(K, Kdot) >= Q_w`` for every admissible pair, and
  ``Q_w >= c I`` implies ``Q(K, Kdot) >= c I``. The bound is attained (``K = K_lo``,
  ``Kdot = 2 mu K_lo``), so nothing is lost. :func:`worst_top_block` implements it.

The constant parts (``K_lo + eps D`` and the worst top block) are folded in floats before
the enclosure; :func:`iss_constant_rounding` bounds that rounding exactly and the certified
margin is lowered by it (:mod:`vimcert.conditions.rounding`).

Both P and Q are affine in ``qdot`` (Q through Hdot; P not at all), so at each ``q`` the
velocity box's vertices are the worst velocities.

ISS gain (derivation)
---------------------
Let ``p1 <= lambda_min(P)`` and ``p2 >= lambda_max(P)`` over the region (P at ``K_hi`` for
``p2``, since P is increasing in K). With ``w = e' + eps e``, Cauchy-Schwarz gives
``|w| <= sqrt(1 + eps^2) |x|``, and Young's inequality
``|w||d| <= c/2 |x|^2 + (1 + eps^2)/(2c) |d|^2``, so
``Vdot <= -(c/2)|x|^2 + (1 + eps^2)/(2c)|d|^2 <= -(c/p2) V + (1 + eps^2)/(2c)|d|^2``.
By comparison, ``V(t) <= e^{-ct/p2} V(0) + p2 (1 + eps^2)/(2 c^2) ||d||_inf^2``, and with
``|x|^2 <= 2V/p1``:
``|x(t)| <= sqrt(p2/p1) e^{-ct/(2 p2)} |x(0)| + gamma ||d||_inf``,
``gamma = sqrt(p2 (1 + eps^2) / p1) / c``.

Staying inside the region (assumptions)
---------------------------------------
The certificate only holds while ``q`` stays in the joint box and ``|qdot_i| <= vmax_i``.
Assume a set point ``q_d`` (``qdot_d = 0``, so ``e' = qdot``) and ``K(t)`` kept in its
envelope by the controller. Let ``R`` be the radius of the largest ball (in x) around 0 with
``q_d + e`` in the joint box and ``|e'_i| <= vmax_i``:
``R = min(min_i vmax_i, min_i (q_max - q_d)_i, min_i (q_d - q_min)_i)``.
The sublevel set ``{V <= rho}``, ``rho = p1 R^2 / 2``, lies in that ball. On its boundary
``|x|^2 >= 2 rho / p2``, so ``Vdot < 0`` there whenever
``|d| < c sqrt(2 rho / ((1 + eps^2) p2)) = R / gamma``. Hence for ``||d||_inf < R/gamma``
and ``|x(0)| <= R sqrt(p1/p2)`` (which gives ``V(0) <= rho``) the state never leaves the
region and the ISS bound above applies for all time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import cvxpy as cp
import numpy as np

from vimcert.conditions.base import (
    Certificate,
    ConditionDefaults,
    DesignVariables,
    Gains,
    MissingValue,
    StateBatch,
    active_joints,
    velocity_vertices,
)
from vimcert.conditions.blocks import CASADI, CVXPY, FRACTION, NUMPY, iss_matrices
from vimcert.conditions.enclosure import FamilyMember, certify_family, member_function
from vimcert.conditions.linalg import lambda_min
from vimcert.conditions.paper_eq34 import family_certificate, hdot_at
from vimcert.conditions.rounding import constant_error_bound, exact
from vimcert.io import to_jsonable

__all__ = [
    "IssCertificate",
    "IssGain",
    "iss_constant_rounding",
    "iss_gain",
    "region_radius",
    "worst_top_block",
]


def worst_top_block(K_lo: Any, K_hi: Any, eps: float, mu: float) -> Any:
    """Q's top-left block at the envelope's worst case (module docstring: the reduction)."""
    return (eps - mu) * (K_lo if eps >= mu else K_hi)


def iss_constant_rounding(gains: Gains) -> tuple[float, float]:
    """Proven bounds of ``||P_float - P||_2`` and ``||Q_float - Q||_2`` (constant parts).

    The float side is folded by CasADi exactly as :meth:`IssCertificate.members` folds it
    (``K_lo + eps D`` in DM arithmetic, the worst top block in numpy); the exact side runs
    the same formula on rationals. H and Hdot enter symbolically and are not rounded here.
    """
    if gains.eps is None:
        raise MissingValue("iss_constant_rounding", "gains.eps")
    e: float = gains.eps
    n = gains.n

    def build(which: int) -> Any:
        def evaluate(ex: bool) -> Any:
            if ex:
                K_lo, K_hi, D = exact(gains.k_lo), exact(gains.k_hi), exact(gains.D)
                eps, mu = exact(gains.eps), exact(gains.mu)
                top = worst_top_block(K_lo, K_hi, eps, mu)
                zero = exact(np.zeros((n, n)))
                return iss_matrices(top, K_lo, D, zero, zero, eps, FRACTION)[which]
            top = ca.DM(worst_top_block(gains.k_lo, gains.k_hi, e, gains.mu))
            zero = ca.DM.zeros(n, n)
            mats = iss_matrices(top, ca.DM(gains.k_lo), ca.DM(gains.D), zero, zero, e, CASADI)
            return np.array(mats[which], dtype=float)

        return evaluate

    return constant_error_bound(build(0)), constant_error_bound(build(1))


def region_radius(
    q_min: np.ndarray, q_max: np.ndarray, v_max: np.ndarray, q_d: np.ndarray
) -> float:
    """Radius ``R`` of the largest error ball keeping ``q_d + e`` and ``e'`` in the region."""
    # never negative: a q_d outside the box has no region (not a negative radius)
    return max(float(min(np.min(v_max), np.min(q_max - q_d), np.min(q_d - q_min))), 0.0)


@dataclass(frozen=True)
class IssGain:
    """The ISS gain and the region guarantees of a certified ``iss`` design.

    Attributes
    ----------
    gamma
        Ultimate bound ``limsup |x| <= gamma ||d||_inf``.
    p1, p2
        Certified bounds ``p1 <= lambda_min(P)``, ``lambda_max(P) <= p2`` over the region.
    decay_rate
        ``c / (2 p2)``: exponential rate of the transient.
    radius
        ``R`` of the module docstring (about ``q_d``).
    d_max
        Largest ``||d||_inf`` (strict) for which the state provably stays in the region.
    x0_max
        Largest initial error ``|x(0)|`` for which it provably does.
    q_d
        The set point assumed for ``radius``.
    """

    gamma: float
    p1: float
    p2: float
    decay_rate: float
    radius: float
    d_max: float
    x0_max: float
    q_d: list[float]

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return to_jsonable(self.__dict__)


def iss_gain(p1: float, p2: float, c: float, eps: float, radius: float, q_d: np.ndarray) -> IssGain:
    """The gain and region limits derived in the module docstring.

    Examples
    --------
    >>> g = iss_gain(1.0, 4.0, 0.5, 0.0, 1.0, np.zeros(2))
    >>> g.gamma, g.d_max, g.x0_max
    (4.0, 0.25, 0.5)
    """
    gamma = math.sqrt(p2 * (1.0 + eps**2) / p1) / c
    return IssGain(
        gamma=gamma,
        p1=p1,
        p2=p2,
        decay_rate=c / (2.0 * p2),
        radius=radius,
        d_max=radius / gamma,
        x0_max=radius * math.sqrt(p1 / p2),
        q_d=[float(v) for v in q_d],
    )


class IssCertificate(ConditionDefaults):
    """The corrected certificate: LMIs in (K, D) for fixed eps, and its workspace check.

    Examples
    --------
    >>> import numpy as np
    >>> from vimcert.conditions.base import Gains, StateBatch
    >>> g = Gains(K0=np.eye(1), D=4 * np.eye(1), eps=0.5, margin=0.1)
    >>> s = StateBatch(q=np.zeros((1, 1)), qd=np.zeros((1, 1)), H=np.eye(1)[None], Hdot=np.zeros((1, 1, 1)))
    >>> bool(IssCertificate().margin(s, g)[0] >= 0.1)
    True
    """

    name = "iss"
    summary = "the corrected certificate P >= c I, Q >= c I (plain margin, not scale invariant)"
    parameter = "eps"
    designable = True
    margin_name: str | None = "c"
    margin_unit = "mixed (N m/rad, kg m^2, 1/s)"
    has_region = True
    region_block: str | None = "iss"
    positive_margin = True

    def required_margin(self, gains: Gains) -> float:
        """The eigenvalue margin the check asks for: ``c = gains.margin``."""
        return float(gains.margin)

    def constraints(self, samples: StateBatch, variables: DesignVariables) -> list[cp.Constraint]:
        """``P_i >= m I`` and ``Q_i >= m I`` at every sampled state (``m`` = margin + slack)."""
        if variables.eps is None:
            raise MissingValue(self.name, "variables.eps")
        eps, m = variables.eps, variables.margin
        if isinstance(eps, cp.Parameter):
            # a searched eps is kept above mu (else Q's top-left block is not positive)
            top = (eps - variables.mu) * variables.K_lo
        else:
            K_hi = variables.K_hi if variables.K_hi is not None else variables.K_lo
            top = worst_top_block(variables.K_lo, K_hi, eps, variables.mu)
        n = samples.q.shape[1]
        eye = np.eye(2 * n)
        out: list[cp.Constraint] = []
        seen_q: set[bytes] = set()
        for q, H, Hdot in zip(samples.q, samples.H, samples.Hdot):
            P, Q = iss_matrices(top, variables.K_lo, variables.D, H, Hdot, eps, CVXPY)
            key = q.tobytes()
            if key not in seen_q:  # P does not depend on qdot: once per configuration
                seen_q.add(key)
                out.append(0.5 * (P + P.T) - m * eye >> 0)
            out.append(0.5 * (Q + Q.T) - m * eye >> 0)
        return out

    def matrices(self, state: StateBatch, gains: Gains) -> tuple[np.ndarray, np.ndarray]:
        """``P`` and ``Q`` (worst case of the envelope) at each state, ``(N, 2n, 2n)``."""
        if gains.eps is None:
            raise MissingValue(self.name, "gains.eps")
        top = worst_top_block(gains.k_lo, gains.k_hi, gains.eps, gains.mu)
        return iss_matrices(top, gains.k_lo, gains.D, state.H, state.Hdot, gains.eps, NUMPY)

    def margin(self, state: StateBatch, gains: Gains) -> np.ndarray:
        """``min(lambda_min P, lambda_min Q)`` at each state (>= ``gains.margin``: holds)."""
        P, Q = self.matrices(state, gains)
        return np.minimum(np.atleast_1d(lambda_min(P)), np.atleast_1d(lambda_min(Q)))

    def members(self, gains: Gains, dyn: Any, ws: Any) -> list[FamilyMember]:
        """The matrix family to certify: P once, Q at each velocity vertex."""
        if gains.eps is None:
            raise MissingValue(self.name, "gains.eps")
        top = ca.DM(worst_top_block(gains.k_lo, gains.k_hi, gains.eps, gains.mu))
        K_lo, D = ca.DM(gains.k_lo), ca.DM(gains.D)
        zero = np.zeros(gains.n)
        r_P, r_Q = iss_constant_rounding(gains)
        P, _ = iss_matrices(
            top, K_lo, D, dyn.H_expr, ca.SX.zeros(gains.n, gains.n), gains.eps, CASADI
        )
        out = [FamilyMember(member_function("iss_P", dyn.q, P), zero, "P", r_P)]
        for j, v in enumerate(velocity_vertices(ws.v_max, active_joints(dyn))):
            _, Q = iss_matrices(top, K_lo, D, dyn.H_expr, hdot_at(dyn, v), gains.eps, CASADI)
            out.append(
                FamilyMember(
                    member_function(f"iss_Q{j}", dyn.q, Q), v, f"Q at qd={v.tolist()}", r_Q
                )
            )
        return out

    def certify(
        self, gains: Gains, dyn: Any, ws: Any, *, tol: float = 1e-3, budget_s: float = 60.0
    ) -> Certificate:
        """Certify ``P >= c I`` and ``Q >= c I`` over the joint box and velocity vertices."""
        result = certify_family(
            self.members(gains, dyn, ws),
            ws.q_min,
            ws.q_max,
            gains.margin,
            tol=tol,
            budget_s=budget_s,
        )
        return family_certificate(self.name, result, gains.margin, eps=gains.eps, mu=gains.mu)

    @staticmethod
    def p_upper(gains: Gains, H_eig_max: float) -> float:
        """An upper bound of ``lambda_max P(K_hi)`` from an upper bound of ``lambda_max H``.

        ``P = diag(K_hi + eps D, 0) + [[0, eps], [eps, 1]] (x) H`` and the Kronecker factor's
        largest eigenvalue is ``(1 + sqrt(1 + 4 eps^2)) / 2`` (H > 0), so by Weyl
        ``lambda_max P <= lambda_max(K_hi + eps D) + (1 + sqrt(1 + 4 eps^2)) / 2 H_eig_max``.
        """
        if gains.eps is None:
            raise MissingValue("iss", "gains.eps")
        top = float(np.linalg.eigvalsh(gains.k_hi + gains.eps * gains.D)[-1])
        return top * (1 + 1e-12) + 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * gains.eps**2)) * H_eig_max
