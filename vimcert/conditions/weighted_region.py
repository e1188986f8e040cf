"""The region, ISS gain and decay rate the weighted certificate proves (:mod:`iss_weighted`).

The closed forms of steps 2-5 of :mod:`vimcert.conditions.iss_weighted`'s derivation: the
energy-norm sandwich ``c_P/2 |x|_W^2 <= V <= beta/2 |x|_W^2``, the facet radius ``r_W`` of
the operating region, and from them the certified disturbance bound, initial-error bound, ISS
gain and decay rate. Kept apart from the condition so that design (requirement to margins)
and verify (margins to region) share one copy of each formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from vimcert.conditions.base import Gains, MissingValue
from vimcert.conditions.kinetic_speed import SPEED_ROUND_UP as _UP
from vimcert.conditions.kinetic_speed import kinetic_speed_gains
from vimcert.io import to_jsonable

__all__ = [
    "C_P",
    "UNITS",
    "PreparedWeights",
    "WeightedRegion",
    "beta_bound",
    "dyadic_scale",
    "facet_radius",
    "joint_gains",
    "p2_bound",
    "required_theta",
    "sublevel_gains",
    "weighted_region",
]

#: The fixed P margin ``P >= C_P W`` (dimensionless).
C_P = 0.5


class PreparedWeights(Protocol):
    """What the region needs of a prepared weighted condition (:class:`.iss_weighted.WeightedIss`).

    Stated here, not imported, so that the formulas depend on no condition class: the
    condition depends on its formulas, never the other way round.
    """

    @property
    def scale_v(self) -> np.ndarray | None:
        """The speed half of the power-of-two congruence ``S``."""

    @property
    def sigma(self) -> float | None:
        """Certified lower bound of ``lambda_min(S_v H S_v)``."""

    @property
    def h_max(self) -> float | None:
        """Certified upper bound of ``lambda_max(H)``."""

    @property
    def t_eff(self) -> np.ndarray | None:
        """Per-joint effective inertia bounds of the speed facets, or None."""

    @property
    def prep_certified(self) -> bool:
        """Whether ``sigma`` and ``h_max`` are rigorous."""


def dyadic_scale(values: np.ndarray) -> np.ndarray:
    """Powers of two near ``values**-1/2`` (exact scaling factors for a congruence).

    Examples
    --------
    >>> dyadic_scale(np.array([100.0, 1e-4])).tolist()
    [0.125, 128.0]
    """
    v = np.maximum(np.asarray(values, dtype=float), 1e-300)
    return np.exp2(np.round(-0.5 * np.log2(v)))


@dataclass(frozen=True)
class WeightedRegion:
    """What a certified ``iss-weighted`` design guarantees, with units.

    Attributes
    ----------
    c_p, kappa, theta
        The margins: ``P >= c_p W`` (1), ``Q >= kappa W + theta G^T G`` (kappa [1/s],
        theta [N m s/rad]).
    beta
        ``P <= beta W`` (1).
    p2
        ``lambda_max P <= p2`` [N m/rad].
    sigma, h_max
        Certified ``lambda_min(S_v H S_v)`` (1) and ``lambda_max H`` [kg m^2] over the box.
    t_eff
        Certified effective inertias ``t_i <= 1 / (H^-1)_ii`` [kg m^2] per joint (the
        kinetic energy of joint ``i`` moving at unit speed with the others free), or None.
    w
        ``|x|_W^2 >= w |x|^2``.
    r_w2
        Squared energy radius of the region [J] (twice the energy).
    binding_facet
        The facet of the region that sets ``r_w2``.
    d_max
        Certified disturbance bound: ``||d||_inf < d_max`` [N m].
    x0_max
        Certified initial-error radius ``|x(0)| <= x0_max`` [rad, rad/s].
    gamma
        ISS gain: ``limsup |x| <= gamma ||d||_inf`` [(rad, rad/s) per N m].
    decay_rate
        Exponential rate of the transient ``lambda`` [1/s].
    overshoot
        Transient factor ``sqrt(p2 / (c_p w))``.
    q_d
        The set point assumed [rad].
    certified
        Whether every bound used (sigma, h_max) is rigorous.
    gamma_position, gamma_speed
        The ultimate bound per joint and per N m of ``||d||_inf``: ``limsup |e_i| <=
        gamma_position_i ||d||_inf`` [rad per N m] and ``limsup |e'_i| <= gamma_speed_i
        ||d||_inf`` [rad/s per N m]; from ``x(0) = 0`` they hold at every time
        (:func:`joint_gains`).
    """

    c_p: float
    kappa: float
    theta: float
    beta: float
    p2: float
    sigma: float
    h_max: float
    t_eff: list[float] | None
    w: float
    r_w2: float
    binding_facet: str
    d_max: float
    x0_max: float
    gamma: float
    decay_rate: float
    overshoot: float
    q_d: list[float]
    certified: bool
    gamma_position: list[float] | None = None
    gamma_speed: list[float] | None = None

    def joint_bounds(self, d: float) -> dict[str, list[float]] | None:
        """The ultimate bound of each joint at ``||d||_inf = d`` [N m]: rad and rad/s."""
        if self.gamma_position is None or self.gamma_speed is None:
            return None
        return {
            "position_rad": [g * d for g in self.gamma_position],
            "speed_rad_s": [g * d for g in self.gamma_speed],
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form with a ``units`` map."""
        out = dict(self.__dict__)
        out["units"] = dict(UNITS)
        return to_jsonable(out)


#: Units of the region's numbers (reported with them).
UNITS = {
    "c_p": "1",
    "kappa": "1/s",
    "theta": "N m s/rad",
    "beta": "1",
    "p2": "N m/rad",
    "h_max": "kg m^2",
    "t_eff": "kg m^2",
    "r_w2": "J (twice the energy)",
    "d_max": "N m",
    "x0_max": "rad, rad/s",
    "gamma": "(rad, rad/s) per N m",
    "decay_rate": "1/s",
    "gamma_position": "rad per N m (per joint)",
    "gamma_speed": "rad/s per N m (per joint)",
}


def beta_bound(gains: Gains, h_max: float) -> float:
    """``P <= beta W`` over the envelope (module docstring, step 2)."""
    if gains.eps is None:
        raise MissingValue("beta_bound", "gains.eps")
    eps = gains.eps
    Li = np.linalg.inv(np.linalg.cholesky(gains.k_lo))
    a = float(np.linalg.eigvalsh(Li @ (gains.k_hi + eps * gains.D) @ Li.T)[-1]) * _UP
    b = h_max / float(np.linalg.eigvalsh(gains.k_lo)[0]) * _UP
    return max(a + eps * b, 1.0 + eps) * _UP


def facet_radius(
    k_lo: np.ndarray,
    scale_v: np.ndarray,
    sigma: float,
    q_min: np.ndarray,
    q_max: np.ndarray,
    v_max: np.ndarray,
    q_d: np.ndarray,
    t_eff: np.ndarray | None = None,
) -> tuple[float, str]:
    """``r_W^2`` and the facet that sets it (module docstring of :mod:`iss_weighted`, step 3).

    Speed facet of joint ``i``: ``|e'_i| = vmax_i`` forces ``e'^T H e' >= t_i vmax_i^2``
    with ``t_i`` the certified effective inertia (``H >= t_i e_i e_i^T`` over the box,
    i.e. ``t_i <= 1 / (H^-1)_ii``), or ``sigma / s_v,i^2`` from ``S_v H S_v >= sigma I``,
    whichever is larger. Every joint has both facets, also a joint ``H`` does not depend
    on: the certificate's matrices never see its position or speed, but the region promises
    the whole joint box and speed box (without its facets a base joint with a narrow box
    left it, and ``x0_max`` exceeded the box's half width).

    Examples
    --------
    >>> k, one = 100.0 * np.eye(2), np.ones(2)
    >>> r, facet = facet_radius(k, one, 0.5, -one, one, one, 0 * one)
    >>> round(r, 6), facet
    (0.5, 'speed of joint 1 (vmax)')
    >>> r, facet = facet_radius(k, one, 0.5, -one, one, one, 0 * one, t_eff=np.array([2.0, 1.0]))
    >>> round(r, 6), facet
    (1.0, 'speed of joint 2 (vmax)')
    """
    kinv = np.diag(np.linalg.inv(k_lo))
    b = np.maximum(np.minimum(q_max - q_d, q_d - q_min), 0.0)  # q_d outside: no region
    pos = b**2 / (kinv * _UP)
    vel = v_max**2 * sigma / scale_v**2 / _UP
    if t_eff is not None:
        vel = np.maximum(vel, v_max**2 * np.asarray(t_eff, dtype=float) / _UP)
    i, j = int(np.argmin(pos)), int(np.argmin(vel))
    if pos[i] <= vel[j]:
        return float(pos[i]), f"position of joint {i + 1} (box edge)"
    return float(vel[j]), f"speed of joint {j + 1} (vmax)"


def p2_bound(gains: Gains, h_max: float) -> float:
    """``lambda_max P <= p2`` (Weyl, as :meth:`vimcert.conditions.IssCertificate.p_upper`)."""
    if gains.eps is None:
        raise MissingValue("p2_bound", "gains.eps")
    top = float(np.linalg.eigvalsh(gains.k_hi + gains.eps * gains.D)[-1])
    return (top + 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * gains.eps**2)) * h_max) * _UP


def joint_gains(
    k_lo: np.ndarray,
    g_w: float,
    scale_v: np.ndarray,
    sigma: float,
    t_eff: np.ndarray | None = None,
) -> tuple[list[float], list[float]]:
    """Per-joint ultimate gains from the energy ball ``|x|_W <= g_w ||d||_inf``.

    The ultimate set is ``e^T K_lo e + e'^T H(q) e' <= R^2`` with ``R = g_w ||d||_inf``
    (step 4 of :mod:`iss_weighted`: outside it ``Vdot < 0``, and the sublevel set of V that
    contains it sits inside ``|x|_W <= R``). Over an ellipsoid ``y^T M y <= R^2`` the largest
    ``|y_i|`` is ``R sqrt((M^-1)_ii)``, exactly. For the positions ``M = K_lo``; for the
    speeds ``(H(q)^-1)_ii`` is bounded over the box by ``1 / t_i`` (the certified effective
    inertia ``t_i <= 1 / (H^-1)_ii``) and by ``s_v,i^2 / sigma`` (``S_v H S_v >= sigma I``),
    the smaller of the two taken.

    Examples
    --------
    >>> pos, vel = joint_gains(np.diag([4.0, 1.0]), 2.0, np.ones(2), 0.25)
    >>> [round(v, 6) for v in pos], [round(v, 6) for v in vel]
    ([1.0, 2.0], [4.0, 4.0])
    """
    kinv = np.diag(np.linalg.inv(k_lo))
    hinv = np.asarray(scale_v, dtype=float) ** 2 / sigma
    if t_eff is not None:
        hinv = np.minimum(hinv, 1.0 / np.asarray(t_eff, dtype=float))
    pos = [float(g_w * math.sqrt(v) * _UP) for v in kinv]
    vel = [float(g_w * math.sqrt(v) * _UP) for v in hinv]
    return pos, vel


def sublevel_gains(
    gains: Gains, h_max: float, c_gain: float, hinv: np.ndarray
) -> tuple[list[float], list[float]] | None:
    """Per-joint gains from the sublevel set ``x^T P x <= c`` itself (tighter than the ball).

    ``c = c_gain^2 ||d||_inf^2`` with ``c_gain^2 = beta / (4 kappa theta)``: on the
    invariant set ``{V <= beta/2 |d|^2/(4 kappa theta)}`` (step 4), ``x^T P x <= c``. With
    ``u = e' + eps e``, ``x^T P x = e^T (K + eps D - eps^2 H) e + u^T H u >= e^T A e +
    u^T H u`` for ``A = K_lo + eps D - eps^2 h_max I`` (``K(t) >= K_lo``, ``H <= h_max I``).
    When ``A > 0``: ``|e_i| <= sqrt(c (A^-1)_ii)`` and, by Cauchy-Schwarz on
    ``e'_i = u_i - eps e_i``, ``|e'_i| <= sqrt(c (eps^2 (A^-1)_ii + (H^-1)_ii))`` with
    ``(H(q)^-1)_ii <= hinv_i`` over the box. None when ``A`` is not positive definite.

    Examples
    --------
    >>> g = Gains(K0=np.eye(1), D=np.eye(1), eps=0.5, margin=0.1, theta=1.0)
    >>> pos, vel = sublevel_gains(g, 1.0, 2.0, np.array([1.0]))
    >>> round(pos[0], 6), round(vel[0], 6)   # A = 1 + 0.5 - 0.25 = 1.25
    (1.788854, 2.19089)
    """
    if gains.eps is None:
        return None
    eps = float(gains.eps)
    n = gains.k_lo.shape[0]
    A = gains.k_lo + eps * 0.5 * (gains.D + gains.D.T) - eps**2 * h_max * _UP * np.eye(n)
    eig = np.linalg.eigvalsh(A)
    if not eig[0] > 1e-9 * max(abs(eig[-1]), 1.0):
        return None
    ainv = np.diag(np.linalg.inv(A)) * _UP
    pos = [float(c_gain * math.sqrt(a) * _UP) for a in ainv]
    vel = [float(c_gain * math.sqrt(eps**2 * a + h) * _UP) for a, h in zip(ainv, hinv, strict=True)]
    return pos, vel


def weighted_region(
    gains: Gains,
    prep: PreparedWeights,
    ws: Any,
    q_d: np.ndarray | None = None,
    *,
    beta: float | None = None,
) -> WeightedRegion:
    """The region, gain and decay rate a certified design guarantees (module docstring).

    ``beta`` overrides the bound of ``P <= beta W`` (a cap the design SDP imposed).
    """
    if gains.eps is None or gains.theta is None:
        missing = "gains.eps" if gains.eps is None else "gains.theta"
        raise MissingValue("weighted_region", missing)
    assert prep.sigma is not None and prep.h_max is not None and prep.scale_v is not None
    q_d = 0.5 * (ws.q_min + ws.q_max) if q_d is None else np.asarray(q_d, dtype=float)
    kappa, theta = gains.margin, gains.theta
    b = beta_bound(gains, prep.h_max) if beta is None else min(beta, beta_bound(gains, prep.h_max))
    r_w2, facet = facet_radius(
        gains.k_lo,
        prep.scale_v,
        prep.sigma,
        ws.q_min,
        ws.q_max,
        ws.v_max,
        q_d,
        prep.t_eff,
    )
    p2 = p2_bound(gains, prep.h_max)
    w = min(float(np.linalg.eigvalsh(gains.k_lo)[0]), prep.sigma * float(np.min(prep.scale_v**-2)))
    w /= _UP
    return WeightedRegion(
        c_p=C_P,
        kappa=kappa,
        theta=theta,
        beta=b,
        p2=p2,
        sigma=prep.sigma,
        h_max=prep.h_max,
        t_eff=None if prep.t_eff is None else [float(v) for v in prep.t_eff],
        w=w,
        r_w2=r_w2,
        binding_facet=facet,
        d_max=2.0 * math.sqrt(r_w2 * kappa * theta * C_P / b) / _UP,
        x0_max=math.sqrt(C_P * r_w2 / p2) / _UP,
        # theta = 0 (no disturbance damping): d_max = 0 and no finite ISS gain
        gamma=math.sqrt(b / (4.0 * kappa * theta * C_P * w)) * _UP if theta > 0 else math.inf,
        decay_rate=kappa / b / _UP,
        overshoot=math.sqrt(p2 / (C_P * w)) * _UP,
        q_d=[float(v) for v in q_d],
        certified=prep.prep_certified,
        **_joint_fields(gains, prep, b, kappa, theta),
    )


def _joint_fields(
    gains: Gains, prep: PreparedWeights, beta: float, kappa: float, theta: float
) -> dict[str, list[float] | None]:
    """``gamma_position``/``gamma_speed`` of the region (None without a finite gain)."""
    if not theta > 0:
        return {"gamma_position": None, "gamma_speed": None}
    assert prep.scale_v is not None and prep.sigma is not None
    # |x|_W <= g_w ||d||: the energy-norm gain, sqrt(beta / (4 kappa theta c_P))
    g_w = math.sqrt(beta / (4.0 * kappa * theta * C_P)) * _UP
    pos, vel = joint_gains(gains.k_lo, g_w, prep.scale_v, prep.sigma, prep.t_eff)
    # the sublevel set of V itself (no c_P): both are rigorous, each joint takes the smaller
    hinv = np.asarray(prep.scale_v, dtype=float) ** 2 / prep.sigma
    if prep.t_eff is not None:
        hinv = np.minimum(hinv, 1.0 / np.asarray(prep.t_eff, dtype=float))
    assert prep.h_max is not None
    tight = sublevel_gains(gains, prep.h_max, g_w * math.sqrt(C_P), hinv)
    if tight is not None:
        pos = [min(a, b) for a, b in zip(pos, tight[0], strict=True)]
        vel = [min(a, b) for a, b in zip(vel, tight[1], strict=True)]
    # the sharper inertia bounds of the speeds, when the preparation proved them
    speed = getattr(prep, "speed_inertia", None)
    h_upper = None if speed is None else speed.h_upper
    hinv_k = hinv if speed is None or speed.hinv is None else np.minimum(hinv, speed.hinv)
    kinetic = kinetic_speed_gains(gains, prep.h_max, hinv_k, g_w * math.sqrt(C_P), g_w, h_upper)
    if kinetic is not None:
        vel = [min(a, b) for a, b in zip(vel, kinetic, strict=True)]
    return {"gamma_position": pos, "gamma_speed": vel}


def required_theta(d_req: float, kappa: float, beta: float, r_w2: float) -> float:
    """The smallest ``theta`` for which step 4 certifies ``|d| < d_req``.

    Examples
    --------
    >>> t = required_theta(2.0, 0.5, 2.0, 1.0)
    >>> round(2.0 * math.sqrt(1.0 * 0.5 * t * C_P / 2.0), 6)
    2.0
    """
    # _UP**3: d_max divides by _UP once; the margin keeps d_max >= d_req after rounding
    return d_req**2 * beta / (4.0 * kappa * C_P * r_w2) * _UP**3
