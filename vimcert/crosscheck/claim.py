"""What a gains file claims, read as the assumptions and the bound a falsification must respect.

A falsification only counts inside the certificate's assumptions, so they are read first:

* the stiffness may vary as ``K(t) = f(t) B`` with ``B = K_lo`` symmetric positive definite,
  ``K_lo <= K(t) <= K_hi`` (so ``1 <= f <= f_hi = lambda_min(K_lo^-1 K_hi)``) and the rate
  bound ``Kdot <= r K`` (Loewner order): ``r = 2 mu`` for the corrected certificate ``iss``,
  ``r = (1 - alpha) / alpha`` for the paper's conditions, whose Theorem 2 allows exactly
  what (12) allows (no upper end of the envelope then);
* the disturbance ``|d(t)| <= d_bar`` with ``d_bar`` just below the certified ``d_max``;
* initial states ``|x(0)| = x0_max``, on the boundary of the certified region about ``q_d``.

The ISS bound (``iss`` only) is ``|x(t)| <= k e^{-lambda t} |x(0)| + gamma sup|d|`` with
``|x| = sqrt(|e|^2 + |e'|^2)`` (Euclidean, rad and rad/s). Fields read from the file's
``iss`` block, each with ``.get`` so that older or newer files still load: ``gamma``,
``d_max``, ``x0_max``, ``q_d``, ``decay_rate`` (default 0, which only loosens the bound),
``overshoot`` (else ``sqrt(p2/p1)``, else ``radius / x0_max``). Envelope and rate come from
the gains (``K_lo``, ``K_hi``, ``mu``), the set point from the file's ``q_d``, the ``iss``
block's, or the box centre.

``iss-weighted`` files state their claim in the ``region`` block (written by
:func:`vimcert.conditions.weighted_region.weighted_region`): ``d_max``, ``x0_max``, ``gamma``,
``overshoot``, ``decay_rate = kappa / beta`` and ``w``, the certified floor
``|x|_W^2 >= w |x|^2`` of the energy norm ``|x|_W^2 = e^T K_lo e + e'^T H(q) e'``. The
certificate proves the bound in ``|x|_W`` (``c_P/2 |x|_W^2 <= V``) and the file's Euclidean
``gamma`` and ``overshoot`` are that bound divided by ``sqrt(w)``. The faithful test is the
one the proof makes before that last, lossy step: ``|x(t)|_W <= sqrt(w) (overshoot
e^{-lambda t} |x(0)| + gamma sup|d|)``, measured with the true ``H(q(t))`` along the
trajectory (:attr:`IssBound.weight_floor`). A Euclidean bound alone would be up to
``1/sqrt(w)`` looser on the fast (light) joints and could hide a wrong ``H`` bound; the
Euclidean statement is still checked too, since it is what the file promises a user.
``|x(0)|`` and ``sup|d|`` stay Euclidean (the proof bounds ``V(0) <= p2/2 |x(0)|^2`` and
completes the square in ``|d(t)|``), so initial states sit on ``|x(0)| = x0_max`` and every
disturbance keeps ``|d(t)| <= d_bar < d_max`` (N m) at every instant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.conditions.registry import condition_class
from vimcert.design.gainsfile import GainsFile
from vimcert.errors import GainsError

__all__ = ["D_SAFETY", "IssBound", "StiffnessAssumption", "iss_bound", "stiffness_assumption"]

#: The disturbance used is this fraction of the certified (strict) bound ``d_max``.
D_SAFETY = 1.0 - 1e-3


@dataclass(frozen=True)
class StiffnessAssumption:
    """The admissible stiffness schedules ``K(t) = f(t) B``.

    Attributes
    ----------
    base
        ``B = K_lo`` (N m/rad).
    f_hi
        Largest admissible factor (``inf``: no upper end).
    rate
        ``r`` of ``Kdot <= r K`` (1/s).
    source
        Which hypothesis the rate comes from.
    """

    base: np.ndarray
    f_hi: float
    rate: float
    source: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return {
            "K_lo": self.base.tolist(),
            "f_hi": self.f_hi if math.isfinite(self.f_hi) else None,
            "rate_1_per_s": self.rate,
            "source": self.source,
        }


@dataclass(frozen=True)
class IssBound:
    """The certified ISS bound and region of an ``iss`` design.

    Attributes
    ----------
    gamma
        ISS gain (rad per N m).
    overshoot
        ``k`` of the transient term.
    decay_rate
        ``lambda`` (1/s).
    d_max, x0_max
        Certified region: ``sup|d| < d_max`` (N m), ``|x(0)| <= x0_max``.
    weight_floor
        ``w`` of ``|x|_W^2 >= w |x|^2`` when the certificate is proved in the energy norm
        ``|x|_W`` (``iss-weighted``): the bound then also holds as
        ``|x(t)|_W <= sqrt(w) * at(t)``, which the falsification tests (None: Euclidean only).
    """

    gamma: float
    overshoot: float
    decay_rate: float
    d_max: float
    x0_max: float
    weight_floor: float | None = None

    def at(self, t: np.ndarray, x0_norm: float, d_sup: float) -> np.ndarray:
        """The bound at the times ``t`` for ``|x(0)| = x0_norm`` and ``sup|d| = d_sup``.

        Examples
        --------
        >>> b = IssBound(gamma=2.0, overshoot=3.0, decay_rate=0.0, d_max=1.0, x0_max=0.5)
        >>> b.at(np.array([0.0, 1.0]), 0.5, 0.25).tolist()
        [2.0, 2.0]
        """
        return self.overshoot * np.exp(-self.decay_rate * t) * x0_norm + self.gamma * d_sup

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return dict(self.__dict__)


def stiffness_assumption(gf: GainsFile, condition: str) -> StiffnessAssumption:
    """The stiffness schedules the condition's certificate covers (module docstring)."""
    g = gf.gains
    base = 0.5 * (g.k_lo + g.k_lo.T)
    # the paper's conditions (searched over alpha) assume (12)'s rate; the ISS certificates
    # (iss, iss-weighted) the envelope K_lo..K_hi and Kdot <= 2 mu K
    if condition_class(condition).parameter != "alpha":
        L = np.linalg.cholesky(base)
        Linv = np.linalg.inv(L)
        hi = Linv @ (0.5 * (g.k_hi + g.k_hi.T)) @ Linv.T
        f_hi = float(np.linalg.eigvalsh(0.5 * (hi + hi.T))[0])
        return StiffnessAssumption(
            base, max(f_hi, 1.0), 2.0 * g.mu, "K_lo <= K <= K_hi, Kdot <= 2 mu K"
        )
    if g.alpha is None:
        raise GainsError(f"{condition} needs alpha, which the gains file does not give")
    return StiffnessAssumption(
        base, math.inf, (1.0 - g.alpha) / g.alpha, "K >= K_lo, (12): Kdot <= (1-alpha)/alpha K"
    )


def iss_bound(gf: GainsFile, condition: str = "iss") -> IssBound | None:
    """The ISS bound the file states for ``condition``, or None when it states none.

    The condition's ``region_block`` capability says which block of the file states it.
    """
    block = condition_class(condition).region_block
    if block == "region":
        return _weighted_bound(gf)
    if block is None:
        return None
    iss = gf.report.get(block)
    if not isinstance(iss, dict):
        return None
    if not all(k in iss for k in ("gamma", "d_max", "x0_max")):
        return None  # a file from before the region was reported: nothing to test
    try:
        gamma = float(iss["gamma"])
        d_max = float(iss["d_max"])
        x0_max = float(iss["x0_max"])
    except (TypeError, ValueError) as exc:
        raise GainsError(
            f"the iss block's gamma, d_max and x0_max must be numbers, got {iss}"
        ) from exc
    overshoot = iss.get("overshoot")
    if overshoot is None and iss.get("p1") and iss.get("p2"):
        overshoot = math.sqrt(float(iss["p2"]) / float(iss["p1"]))
    if overshoot is None and iss.get("radius") and x0_max > 0:
        overshoot = float(iss["radius"]) / x0_max
    values = (gamma, d_max, x0_max, float(overshoot or math.nan))
    if not all(math.isfinite(v) and v >= 0 for v in values):
        raise GainsError(f"the iss block's bound is not finite and >= 0: {iss}")
    return IssBound(
        gamma=gamma,
        overshoot=float(overshoot),  # type: ignore[arg-type]
        decay_rate=float(iss.get("decay_rate", 0.0) or 0.0),
        d_max=d_max,
        x0_max=x0_max,
    )


def _weighted_bound(gf: GainsFile) -> IssBound | None:
    """The ``region`` block's claim, in the energy norm it is proved in (module docstring)."""
    region = gf.report.get("region")
    keys = ("gamma", "overshoot", "decay_rate", "d_max", "x0_max", "w")
    if not isinstance(region, dict) or not all(region.get(k) is not None for k in keys):
        return None  # no certified region (an infeasible design): nothing to test
    try:
        values = {k: float(region[k]) for k in keys}
    except (TypeError, ValueError) as exc:
        raise GainsError(
            f"the region block's {', '.join(keys)} must be numbers, got {region}"
        ) from exc
    if not all(math.isfinite(v) and v >= 0 for v in values.values()) or values["w"] <= 0:
        raise GainsError(f"the region block's bound is not finite and >= 0 (w > 0): {region}")
    return IssBound(
        gamma=values["gamma"],
        overshoot=values["overshoot"],
        decay_rate=values["decay_rate"],
        d_max=values["d_max"],
        x0_max=values["x0_max"],
        weight_floor=values["w"],
    )


def set_point(gf: GainsFile, q_min: np.ndarray, q_max: np.ndarray) -> np.ndarray:
    """The set point the region is about: the file's ``q_d``, the ``iss`` or ``region``
    block's, or the centre."""
    if gf.q_d is not None:
        return np.asarray(gf.q_d, dtype=float)
    for block in (gf.report.get("iss"), gf.report.get("region")):
        if isinstance(block, dict) and block.get("q_d") is not None:
            return np.asarray(block["q_d"], dtype=float)
    return 0.5 * (q_min + q_max)
